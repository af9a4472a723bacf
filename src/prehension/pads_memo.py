"""The pads of a batch of candidate postures, computed once and shared between its levels.

A shell's candidates are judged by several levels valued from where the two pads lie (the
aperture, the grasp point, the object placed between the pads for the hand's own check):
:func:`batch_pads` computes a large batch's pads once, :func:`rows_pads` those of the rows a
lazy level asks about, each bit for bit the batch's :meth:`prehension.model.Arm.pads`, and
:func:`pads_context` is those levels' common batch context.  Each thread keeps its own memos
(threads plan independently).
"""

from __future__ import annotations

import threading
from collections.abc import Hashable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from prehension import lattice
from prehension.model import Arm, varying_joints

#: Batches at least this large share their pads between levels (:func:`batch_pads`): every
#: batch (a chunk of hand re-choice's candidates, a lone candidate judged again, is judged by
#: two pads levels too; a copy and a comparison cost far less than its pads).
_MEMO_ROWS = 1


class _PadsMemo:
    """The pads of the last batch: a shell's candidates are judged by two levels that
    both need them (the aperture and the object's placement between the pads)."""

    def __init__(self) -> None:
        self.arm: Arm | None = None
        self.postures: NDArray[np.float64] | None = None
        self.pads: tuple[NDArray[np.complex128], NDArray[np.complex128]] | None = None


class _RowsMemo:
    """The pads known so far of the rows of the last batch asked about
    (:func:`rows_pads`): the levels of a selection ask about the same candidates (the
    aperture, then the object's placement between the pads of the few that reach it)."""

    def __init__(self) -> None:
        self.arm: Arm | None = None
        self.postures: NDArray[np.float64] | None = None
        self.varying: NDArray[np.bool_] | None = None
        self.index = np.zeros(0, dtype=np.complex128)
        self.thumb = np.zeros(0, dtype=np.complex128)
        self.known = np.zeros(0, dtype=bool)

    def start(self, arm: Arm, postures: NDArray[np.float64]) -> None:
        """A new batch, none of its rows known."""
        self.arm, self.postures, self.varying = arm, postures, varying_joints(postures)
        self.index = np.zeros(len(postures), dtype=np.complex128)
        self.thumb = np.zeros(len(postures), dtype=np.complex128)
        self.known = np.zeros(len(postures), dtype=bool)

    def known_all(
        self,
        arm: Arm,
        postures: NDArray[np.float64],
        pads: tuple[NDArray[np.complex128], NDArray[np.complex128]],
    ) -> None:
        """A batch whose pads were all computed."""
        self.arm, self.postures, self.varying = arm, postures, None
        self.index, self.thumb = pads
        self.known = np.ones(len(postures), dtype=bool)


class _Memos(threading.local):
    """Each thread's memos (threads plan independently)."""

    def __init__(self) -> None:
        self.pads = _PadsMemo()
        self.rows = _RowsMemo()


_MEMOS = _Memos()


def batch_pads(
    arm: Arm, postures: NDArray[np.float64]
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """``arm.pads(postures)``, computed once for a large batch asked about again (same arm,
    equal contents; the values are those of the first call, bit for bit)."""
    if len(postures) < _MEMO_ROWS:
        pads = arm.pads(postures)
    else:
        memo = _MEMOS.pads
        if (
            memo.arm is arm
            and memo.postures is not None
            and memo.pads is not None
            and memo.postures.shape == postures.shape
            and (memo.postures is postures or np.array_equal(memo.postures, postures))
        ):
            pads = memo.pads
        else:
            pads = arm.pads(postures)
            # (A batch of shells is not changed once drawn: kept as it is, not copied.)
            kept = postures if lattice.holds(postures) else np.array(postures, copy=True)
            memo.arm, memo.postures, memo.pads = arm, kept, pads
    _MEMOS.rows.known_all(arm, postures, pads)
    return pads


def pads_context(level: Any, postures: NDArray[np.float64]) -> Hashable:
    """The :meth:`~prehension.constraints.Constraint.batch_context` of a level valued from
    the pads: the joints that vary in the batch (:meth:`~prehension.model.Arm.pads`,
    :func:`rows_pads`), those of :func:`~prehension.model.varying_joints`.  (One function
    for every such level, so that a hierarchy asks once per batch.)"""
    known = lattice.varying(postures)
    if known is not None:
        return tuple(known.tolist())
    flat = np.asarray(postures, dtype=np.float64).reshape(-1, 9)
    if not len(flat):
        return (False,) * 9
    # (Column by column: the same answer, faster than a reduction across the rows.)
    return tuple((flat != flat[0]).T.copy().any(axis=1).tolist())


def rows_pads(
    arm: Arm, postures: NDArray[np.float64], rows: NDArray[np.int64]
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """The pads of ``postures[rows]``, bit for bit those of ``arm.pads(postures)`` (the
    batch's varying joints, :meth:`~prehension.model.Arm.pads`), computed for the rows
    alone and kept for the batch (``postures`` is recognised by identity: a selection's
    candidates, not changed while it runs)."""
    memo = _MEMOS.rows
    if memo.postures is not postures or memo.arm is not arm:
        memo.start(arm, postures)
    missing = rows[~memo.known[rows]]
    if len(missing):
        # (A batch of shells: the rows' complex exponentials gathered from its table.)
        turns = None if memo.varying is None else lattice.turns(postures, memo.varying, missing)
        index, thumb = arm.pads(postures[missing], varying=memo.varying, turns=turns)
        memo.index[missing], memo.thumb[missing] = index, thumb
        memo.known[missing] = True
    return memo.index[rows], memo.thumb[rows]


def row_pads(arm: Arm, postures: NDArray[np.float64], row: int) -> tuple[complex, complex]:
    """The pads of ``postures[row]`` as two complex numbers: :func:`rows_pads` of that one
    row, bit for bit, read from the batch's memo where it holds them."""
    memo = _MEMOS.rows
    if memo.postures is postures and memo.arm is arm and memo.known.item(row):
        return memo.index.item(row), memo.thumb.item(row)
    index, thumb = rows_pads(arm, postures, np.array([row]))
    return index.item(0), thumb.item(0)
