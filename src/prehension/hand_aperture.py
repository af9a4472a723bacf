"""The hand's aperture brought to a width by Newton steps on the finger joints.

Part of the sub-grain refinement (:mod:`prehension.refine`): when the lattice's hand misses
constraint 2's window, minimum-norm Newton steps on the digits bring the pads' distance to
the object's width (:func:`refine_hand`), or a whole pool of hands at once, each row as
alone (:func:`refine_hands`).  The finite differences of a batch recompute only the moved
joint's turn and its digit's chain, in :meth:`~prehension.model.Arm.pads`' own arithmetic
(:class:`_Chains`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from prehension.model import FINGER_JOINTS, Arm


def refine_hand(
    arm: Arm, posture: NDArray[np.float64], aperture: float
) -> NDArray[np.float64] | None:
    """Sub-grain refinement of the hand's goal when the lattice misses constraint 2's window.

    Minimum-norm Newton steps on the finger joints bring the aperture to ``aperture`` [m];
    ``None`` if that leaves the joint limits.  The caller re-judges the result by the hand's
    hierarchy (constraint 1 asks MuJoCo again).
    """
    q = posture.copy()
    fj = list(FINGER_JOINTS)
    for _ in range(10):
        err = aperture - float(arm.aperture(q))
        if abs(err) < 1e-6:
            break
        grad = np.empty(len(fj))
        for c, j in enumerate(fj):
            dq = q.copy()
            dq[j] += 1e-6
            grad[c] = (float(arm.aperture(dq)) - float(arm.aperture(q))) / 1e-6
        q[fj] = np.clip(
            q[fj] + grad * err / max(float(grad @ grad), 1e-12), arm.lower[fj], arm.upper[fj]
        )
    if abs(aperture - float(arm.aperture(q))) > 1e-4:
        return None
    return q


def refine_hands(
    arm: Arm, postures: NDArray[np.float64], aperture: float
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """:func:`refine_hand` for a batch (n, 9) at once: the refined postures and whether each
    reached ``aperture`` [m] within 0.1 mm (the rows :func:`refine_hand` would not return
    ``None`` for).

    Each Newton step asks about the rows still more than 1 um off alone, with the whole
    batch's varying joints (:meth:`~prehension.model.Arm.pads`: the values of the whole
    batch, bit for bit); a row that reached the aperture keeps its posture and its value.
    The digit chains of a step's rows are drawn once (:class:`_Chains`) for their apertures
    and, for the rows still off, for the finite differences; the final verdicts reuse each
    row's last aperture where its posture has not moved since.
    """
    q = np.array(postures, dtype=np.float64, copy=True)
    n = len(q)
    if not n:
        return q, np.zeros(0, dtype=bool)
    fj = list(FINGER_JOINTS)
    columns = np.asarray(fj)
    lo, hi = arm.lower[fj], arm.upper[fj]
    ap = np.zeros(n)
    active = np.zeros(0, dtype=np.int64)
    varying: NDArray[np.bool_] | None = None
    moved_since = False  # whether the rows of ``active`` moved after their last aperture
    for _ in range(10):
        now = _varying(q)
        if varying is None or not np.array_equal(now, varying):
            # (The batch's joints that vary changed: every row's value again, as the whole
            # batch's would be.)
            rows = np.arange(n)
        elif len(active):
            rows = active
        else:
            break
        varying = now
        chains = _Chains(arm, q[rows], now)
        values = chains.apertures()
        ap[rows] = values
        off = np.abs(aperture - values) >= 1e-6
        active = rows[off]
        moved_since = False
        if not len(active):
            break
        chains = chains.rows(np.flatnonzero(off))
        qa, apa = q[active], ap[active]
        err = aperture - apa
        grad = np.empty((len(active), len(fj)))
        # (Whether each digit column still varies once moved by 1e-6, every column at once.)
        shifted = q[:, fj] + 1e-6
        still = (shifted != shifted[0]).any(axis=0).tolist()
        for c, j in enumerate(fj):
            moved = now.copy()
            moved[j] = still[c]
            if moved[j] == now[j]:  # (the rows' joint j moved by 1e-6, as dq[:, j] += 1e-6)
                grad[:, c] = (chains.aperture_moved(j, qa[:, j] + 1e-6) - apa) / 1e-6
            else:  # (the step makes a joint's column equal: its value as the batch's)
                dq = qa.copy()
                dq[:, j] += 1e-6
                grad[:, c] = (_apertures(arm, dq, moved) - apa) / 1e-6
        step = grad * (err / np.maximum((grad * grad).sum(axis=1), 1e-12))[:, None]
        q[np.ix_(active, columns)] = np.clip(qa[:, fj] + step, lo, hi)
        moved_since = True
    final = _varying(q)
    if varying is None or not np.array_equal(final, varying):
        return q, np.abs(aperture - arm.aperture(q)) <= 1e-4
    # (Each row's last aperture was drawn with the batch's varying joints: its value in the
    # whole batch, bit for bit; the rows stepped after it are drawn again.)
    if moved_since:
        ap[active] = _Chains(arm, q[active], final).apertures()
    return q, np.abs(aperture - ap) <= 1e-4


def _varying(q: NDArray[np.float64]) -> NDArray[np.bool_]:
    """:func:`~prehension.model.varying_joints` of a batch of one's own (no lattice's)."""
    return np.asarray((q != q[0]).any(axis=0))


def _apertures(
    arm: Arm, postures: NDArray[np.float64], varying: NDArray[np.bool_]
) -> NDArray[np.float64]:
    """``arm.aperture`` of rows of a batch whose varying joints are ``varying`` [m]."""
    index, thumb = arm.pads(postures, varying=varying)
    return np.asarray(np.abs(index - thumb))


#: The joints of each digit's chain (Table 1 order): the index finger's, the thumb's.
_INDEX_CHAIN, _THUMB_CHAIN = (4, 5, 6), (3, 7, 8)


class _Chains:
    """The two digit chains of :meth:`~prehension.model.Arm.pads` for a batch (n, 9) whose
    varying joints are ``varying``, in its own arithmetic (the same complex exponentials of
    the same layout, the same nested products): the pads of ``arm.pads(postures,
    varying=varying)``, bit for bit.  Each chain's inner sums are kept, so that the aperture
    with one digit joint moved recomputes only that joint's exponential and its digit's
    chain from that joint outward: the value of ``arm.pads(moved, varying=varying)``, bit
    for bit, the other digit's pad unchanged."""

    def __init__(self, arm: Arm, postures: NDArray[np.float64], varying: NDArray[np.bool_]) -> None:
        o = self.o = arm._complex_offsets
        self.varying = varying
        self.n = len(postures)
        table = np.exp(1j * postures[:, varying]).T  # (k, n), as Arm.pads draws it
        first = postures[0]
        e: list[Any] = []
        k = 0
        for j in range(9):
            if varying[j]:
                e.append(table[k])
                k += 1
            else:
                e.append(complex(np.exp(1j * first[j])))
        self.e = e
        self.hand = e[0] * e[1] * e[2]
        self.wrist = complex(*arm.shoulder_xy) + e[0] * (o["upper"] + e[1] * o["fore"])
        # (The nested sums of each chain, innermost first: Arm.pads' own products.)
        self.i6 = o["i2"] + e[6] * o["ipad"]
        self.i5 = o["i1"] + e[5] * self.i6
        self.i4 = o["palm"] + e[4] * self.i5
        self.index = self.wrist + self.hand * self.i4
        self.t8 = o["t2"] + e[8] * o["tpad"]
        self.t7 = o["t1"] + e[7] * self.t8
        self.t3 = o["thumb0"] + e[3] * self.t7
        self.thumb = self.wrist + self.hand * self.t3

    def rows(self, rows: NDArray[np.int64]) -> _Chains:
        """The chains of the batch's ``rows`` alone (the same values)."""
        out = object.__new__(_Chains)
        out.o, out.varying, out.n = self.o, self.varying, len(rows)
        out.e = [_take(v, rows) for v in self.e]
        for name in _KEPT:
            setattr(out, name, _take(getattr(self, name), rows))
        return out

    def _batch(self, point: Any) -> Any:
        # (A pad no varying joint moves: as Arm.pads, one value for every row.)
        return point if isinstance(point, np.ndarray) else np.broadcast_to(point, (self.n,))

    def apertures(self) -> NDArray[np.float64]:
        """The batch's apertures [m], ``arm.aperture`` of its rows."""
        return np.asarray(np.abs(self._batch(self.index) - self._batch(self.thumb)))

    def aperture_moved(self, joint: int, column: NDArray[np.float64]) -> NDArray[np.float64]:
        """The aperture [m] of the batch with digit ``joint`` at the angles ``column`` (n,)
        [rad] instead, every other joint as it was."""
        o, e = self.o, self.e
        if self.varying[joint]:
            turn: Any = np.exp(1j * column)
        else:
            turn = complex(np.exp(1j * column[0]))
        index, thumb = self.index, self.thumb
        if joint == 6:
            i4 = o["palm"] + e[4] * (o["i1"] + e[5] * (o["i2"] + turn * o["ipad"]))
        elif joint == 5:
            i4 = o["palm"] + e[4] * (o["i1"] + turn * self.i6)
        elif joint == 4:
            i4 = o["palm"] + turn * self.i5
        elif joint == 8:
            t3 = o["thumb0"] + e[3] * (o["t1"] + e[7] * (o["t2"] + turn * o["tpad"]))
        elif joint == 7:
            t3 = o["thumb0"] + e[3] * (o["t1"] + turn * self.t8)
        else:  # (joint 3, the thumb's first)
            t3 = o["thumb0"] + turn * self.t7
        if joint in _INDEX_CHAIN:
            index = self.wrist + self.hand * i4
        else:
            thumb = self.wrist + self.hand * t3
        return np.asarray(np.abs(self._batch(index) - self._batch(thumb)))


#: The per-row values :meth:`_Chains.rows` keeps.
_KEPT = ("hand", "wrist", "i6", "i5", "i4", "index", "t8", "t7", "t3", "thumb")


def _take(value: Any, rows: NDArray[np.int64]) -> Any:
    """``value[rows]`` of a per-row array; a value shared by every row as it is."""
    return value[rows] if isinstance(value, np.ndarray) else value


__all__ = ["refine_hand", "refine_hands"]
