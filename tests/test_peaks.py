"""prehension.peaks: SciPy's prominent peaks in NumPy, and the measures without SciPy."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.signal import find_peaks, peak_prominences

from prehension.peaks import local_maxima, prominences, prominent_peaks


def _signals(count: int, seed: int) -> list[np.ndarray]:
    """Random signals of every kind the definitions distinguish: noise, plateaus (runs of
    equal samples, at the ends too), walks, smooth bumps; lengths 0 to 60."""
    rng = np.random.default_rng(seed)
    out = []
    for t in range(count):
        n = int(rng.integers(0, 60))
        kind = t % 5
        if kind == 0:
            x = rng.random(n)
        elif kind == 1:
            x = rng.integers(0, 4, n).astype(np.float64)
        elif kind == 2:
            x = np.round(np.cumsum(rng.normal(size=n)), 1)
        elif kind == 3:
            x = np.sin(np.linspace(0.0, rng.uniform(1.0, 20.0), n)) ** 2
        else:
            x = np.repeat(rng.integers(0, 3, max(1, n // 3)), 3).astype(np.float64)
        out.append(x)
    return out


def test_peaks_and_prominences_are_scipys() -> None:
    """Every signal's peaks, their prominences and the prominent ones, as SciPy finds them
    (bit for bit)."""
    rng = np.random.default_rng(1)
    plateaus = 0
    for x in _signals(1200, 0):
        peaks = local_maxima(x)
        want = find_peaks(x)[0]
        assert np.array_equal(peaks, want)
        if len(peaks):
            got = prominences(x, peaks)
            assert got.tobytes() == peak_prominences(x, peaks)[0].tobytes()
            plateaus += bool(np.any(x[peaks] == x[np.minimum(peaks + 1, len(x) - 1)]))
        least = float(rng.choice([0.0, 0.05, 0.3, 1.0, 2.5]))
        assert np.array_equal(prominent_peaks(x, least), find_peaks(x, prominence=least)[0])
    assert plateaus > 40  # plateau peaks were among them


def test_a_signal_with_nan_goes_to_scipy() -> None:
    x = np.array([0.0, 1.0, np.nan, 2.0, 0.5, 3.0, 0.0])
    assert np.array_equal(prominent_peaks(x, 0.1), find_peaks(x, prominence=0.1)[0])


@pytest.mark.parametrize("x", [np.zeros(0), np.ones(2), np.array([0.0, 1.0, 1.0])])
def test_short_and_flat_signals_have_no_peaks(x: np.ndarray) -> None:
    assert prominent_peaks(x, 0.0).size == 0 == find_peaks(x, prominence=0.0)[0].size


def test_a_grasp_tasks_measures_import_no_scipy() -> None:
    """A sweep's worker measures a planned grasp without importing SciPy (seconds of CPU
    before its first result)."""
    code = (
        "import sys\n"
        "from prehension.reproduction.tasks import plan_measures, plan_task\n"
        "_, plan = plan_task({'x': 0.0, 'y': 0.5, 'diameter': 0.04}, 0)\n"
        "out = plan_measures(plan)\n"
        "assert 'low_velocity_phase' in out\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] == 'scipy'))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert done.stdout.strip() == "[]"
