"""Prominent peaks of a sampled signal, as SciPy's ``find_peaks`` with a ``prominence``.

The low-velocity phase of a movement (:func:`prehension.measures.low_velocity_phase`) looks
for the wrist speed's prominent peaks once per measured movement.  SciPy's signal package
takes about two seconds of CPU to import (it brings :mod:`scipy.stats` along), which a
sweep's worker process pays before its first result: here the same peaks, by the same
definitions, in NumPy.

Definitions (those of ``scipy.signal.find_peaks``, ``wlen=None``):

* a **peak** is a sample, or a run of equal samples (a plateau), with a smaller neighbour on
  each side; a plateau's peak is its middle sample (the left one of two middles); the first
  and the last sample are never peaks;
* a peak's **prominence** is its height above the higher of its two bases, each base the
  lowest sample between the peak and the nearest sample on that side higher than the peak
  (or the signal's end).

A signal that is not finite everywhere goes to SciPy itself (its comparisons with NaN are
its own).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def local_maxima(x: NDArray[np.float64]) -> NDArray[np.int64]:
    """The peaks of ``x``, shape (1-d), in increasing order (see the module's definitions)."""
    x = np.asarray(x, dtype=np.float64)
    if len(x) < 3:
        return np.zeros(0, dtype=np.int64)
    # Runs of equal samples: their first and last indices and their values.
    starts = np.concatenate(([0], np.flatnonzero(x[1:] != x[:-1]) + 1))
    ends = np.concatenate((starts[1:] - 1, [len(x) - 1]))
    values = x[starts]
    # A run with a smaller run on each side (neither the first nor the last run).
    inner = (values[1:-1] > values[:-2]) & (values[1:-1] > values[2:])
    runs = np.flatnonzero(inner) + 1
    return np.asarray((starts[runs] + ends[runs]) // 2, dtype=np.int64)


def prominences(x: NDArray[np.float64], peaks: NDArray[np.int64]) -> NDArray[np.float64]:
    """Each peak's prominence (see the module's definitions), shape (len(peaks),)."""
    x = np.asarray(x, dtype=np.float64)
    out = np.empty(len(peaks))
    for n, p in enumerate(np.asarray(peaks).tolist()):
        height = x[p]
        higher = np.flatnonzero(x[:p] > height)
        left = float(x[(int(higher[-1]) + 1 if len(higher) else 0) : p + 1].min())
        higher = np.flatnonzero(x[p + 1 :] > height)
        right = float(x[p : (p + 1 + int(higher[0]) if len(higher) else len(x))].min())
        out[n] = height - max(left, right)
    return out


def prominent_peaks(x: NDArray[np.float64], prominence: float) -> NDArray[np.int64]:
    """The peaks of ``x`` whose prominence is at least ``prominence``, in increasing order:
    ``scipy.signal.find_peaks(x, prominence=prominence)[0]``.

    Args:
        x: the signal, shape (n,).
        prominence: the least prominence [units of ``x``].
    """
    x = np.ascontiguousarray(x, dtype=np.float64).reshape(-1)
    if not np.isfinite(x).all():
        from scipy.signal import find_peaks

        return np.asarray(find_peaks(x, prominence=prominence)[0], dtype=np.int64)
    peaks = local_maxima(x)
    return peaks[prominence <= prominences(x, peaks)]


__all__ = ["local_maxima", "prominences", "prominent_peaks"]
