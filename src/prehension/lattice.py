"""A batch of lattice postures and the table of joint angles it was gathered from.

A diffusion's shells hold thousands of postures, but each joint takes only a few angles in
them (``2 d + 1`` for shells up to ``d``): the postures are gathered from a table of each
joint's angles (:func:`prehension.search.draw_shells`).  Registering that table beside the
batch lets a per-angle function of the postures be computed once per angle and gathered,
the same numbers as computing it for every posture (the forward kinematics' complex
exponentials, :meth:`prehension.model.Arm.pads`), and questions about the batch's columns
(which joints vary in it or in a shell of it, :func:`prehension.model.varying_joints`) be
answered from the joints' columns, contiguous, rather than across the rows.

The batch is recognised by identity (the array object drawn, not changed while it is
judged), and so are its row slices (views of it); each thread keeps its own registration.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray


class _Registered(threading.local):
    """Each thread's last registered batch."""

    def __init__(self) -> None:
        self.postures: NDArray[np.float64] | None = None
        self.columns = np.zeros((9, 0))
        self.angles = np.zeros((9, 0))
        self.index: Sequence[NDArray[np.int64] | int] = ()
        self.turns: NDArray[np.complex128] | None = None
        self.changes: NDArray[np.bool_] | None = None
        self.varying: dict[tuple[int, int], NDArray[np.bool_]] = {}
        self.views: dict[int, tuple[NDArray[np.float64], slice]] = {}
        self.address = 0


_LAST = _Registered()


def register(
    postures: NDArray[np.float64],
    columns: NDArray[np.float64],
    angles: NDArray[np.float64],
    index: Sequence[NDArray[np.int64] | int],
) -> None:
    """Record that ``postures[i, j]`` is ``columns[j, i]`` and ``angles[j, index[j][i]]``
    (``angles[j, index[j]]`` for a joint whose entry is one number).

    Args:
        postures: the batch, shape (n, 9), C-contiguous, as it will be judged (this very
            object; neither it nor the other arrays may change afterwards).
        columns: the batch transposed, shape (9, n), C-contiguous.
        angles: each joint's angles [rad], shape (9, a).
        index: each joint's entries of ``angles``, shape (n,) each, or one entry for all.
    """
    last = _LAST
    last.postures, last.columns, last.angles, last.index = postures, columns, angles, index
    last.turns = last.changes = None
    last.varying, last.views = {}, {}
    last.address = int(postures.__array_interface__["data"][0])


def take_into(table: NDArray[Any], at: NDArray[np.int64], out: NDArray[Any]) -> None:
    """``out[:] = table[at]``, for indices ``at`` that lie within ``table`` (a batch's
    entries of its table).  NumPy's ``take`` into ``out`` in its default mode fills a copy
    of ``out`` and copies it back (an error then leaves ``out`` as it was); clipping, which
    changes no index within ``table``, fills ``out`` itself."""
    np.take(table, at, out=out, mode="clip")


def parts(postures: NDArray[np.float64], sizes: Sequence[int]) -> list[NDArray[np.float64]]:
    """``postures`` cut into consecutive row slices of ``sizes`` rows each (views); where
    ``postures`` is the registered batch, each slice's rows are known from the start."""
    out, begin = [], 0
    known = _LAST.views if postures is _LAST.postures else None
    for m in sizes:
        view = postures[begin : begin + m]
        if known is not None:
            known[id(view)] = (view, slice(begin, begin + m))
        out.append(view)
        begin += m
    return out


def _rows(postures: NDArray[np.float64]) -> slice | None:
    """The rows of the registered batch that ``postures`` is (itself or a row slice of it)."""
    last = _LAST
    whole = last.postures
    if whole is None:
        return None
    if postures is whole:
        return slice(0, len(postures))
    # (A view asked about before: its rows as found then, the view kept so that its id
    # stays its own until the next registration.)
    seen = last.views.get(id(postures))
    if seen is not None and seen[0] is postures:
        return seen[1]
    if (
        not isinstance(postures, np.ndarray)
        or postures.ndim != 2
        or postures.strides != whole.strides
        or postures.shape[1] != whole.shape[1]
        or postures.base is not whole
    ):
        return None
    start, rest = divmod(
        int(postures.__array_interface__["data"][0]) - last.address, postures.strides[0]
    )
    if rest or start < 0 or start + postures.shape[0] > len(last.columns[0]):
        return None
    rows = slice(start, start + len(postures))
    last.views[id(postures)] = (postures, rows)
    return rows


def holds(postures: NDArray[np.float64]) -> bool:
    """Whether ``postures`` is the registered batch or a row slice of it."""
    return _rows(postures) is not None


def varying(postures: NDArray[np.float64]) -> NDArray[np.bool_] | None:
    """Which joints' angles differ within the registered batch (or rows of it), shape
    (9,): ``(postures != postures[0]).any(axis=0)``, from whether each column changes
    between consecutive rows, found once per batch (its angles are numbers, each equal to
    itself) and asked over the rows' steps, column by column; ``None`` for any other
    batch."""
    rows = _rows(postures)
    if rows is None:
        return None
    last = _LAST
    if rows.stop - rows.start < 2:
        return np.zeros(len(last.columns), dtype=bool)
    known = last.varying.get((rows.start, rows.stop))
    if known is None:
        changes = last.changes
        if changes is None:
            changes = last.changes = np.asarray(last.columns[:, 1:] != last.columns[:, :-1])
        known = np.asarray(changes[:, rows.start : rows.stop - 1].any(axis=1))
        last.varying[rows.start, rows.stop] = known
    return known.copy()


def turns(
    postures: NDArray[np.float64],
    joints: NDArray[np.bool_],
    rows: NDArray[np.int64] | None = None,
) -> NDArray[np.complex128] | None:
    """``np.exp(1j * postures[rows][:, joints]).T`` of the registered batch (or rows of
    it; ``rows`` default all), shape (joints, n), computed once per angle of the table and
    gathered (the same complex exponential of the same angle, bit for bit); ``None`` for
    any other batch."""
    span = _rows(postures)
    if span is None:
        return None
    last = _LAST
    if last.turns is None:
        last.turns = np.exp(1j * last.angles)
    table = last.turns
    chosen = np.flatnonzero(joints)
    n = span.stop - span.start if rows is None else len(rows)
    out = np.empty((len(chosen), n), dtype=np.complex128)
    for k, j in enumerate(chosen.tolist()):
        at = last.index[j]
        if isinstance(at, int):
            out[k] = table[j, at]
        else:
            at = at[span] if rows is None else at[span][rows]
            take_into(table[j], at, out[k])
    return out


def per_angle(
    postures: NDArray[np.float64],
    joints: NDArray[np.int64],
    values_of: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    rows: NDArray[np.int64] | None = None,
) -> NDArray[np.float64] | None:
    """An elementwise function of some joints' angles for the registered batch (or rows of
    it), computed once per angle of the table and gathered.

    Args:
        postures: the batch (or a row slice of it).
        joints: the joints, shape (m,).
        values_of: maps angles of shape (a, m), column c those of joint ``joints[c]``, to
            values of the same shape, each entry from its own angle alone (the same number
            as in any other batch).
        rows: only these rows of ``postures`` (default all).

    Returns:
        ``values_of(postures[rows][:, joints]).T``, shape (m, n), joint by joint; ``None``
        for a batch that is not the registered one.
    """
    span = _rows(postures)
    if span is None:
        return None
    last = _LAST
    chosen = np.asarray(joints).tolist()
    table = np.ascontiguousarray(values_of(np.ascontiguousarray(last.angles[chosen].T)))
    n = span.stop - span.start if rows is None else len(rows)
    out = np.empty((len(chosen), n))
    for c, j in enumerate(chosen):
        at = last.index[j]
        if isinstance(at, int):
            out[c] = table[at, c]
        else:
            at = at[span] if rows is None else at[span][rows]
            take_into(table[:, c], at, out[c])
    return out
