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

from prehension.model import FINGER_JOINTS, Arm, varying_joints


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
    """
    q = np.array(postures, dtype=np.float64, copy=True)
    fj = list(FINGER_JOINTS)
    lo, hi = arm.lower[fj], arm.upper[fj]
    ap = np.zeros(len(q))
    active = np.zeros(0, dtype=np.int64)
    varying: NDArray[np.bool_] | None = None
    for _ in range(10):
        now = varying_joints(q)
        if varying is None or not np.array_equal(now, varying):
            # (The batch's joints that vary changed: every row's value again, as the whole
            # batch's would be.)
            ap = _apertures(arm, q, now)
            active = np.flatnonzero(np.abs(aperture - ap) >= 1e-6)
        elif len(active):
            ap[active] = _apertures(arm, q[active], now)
            active = active[np.abs(aperture - ap[active]) >= 1e-6]
        varying = now
        if not len(active):
            break
        qa, apa = q[active], ap[active]
        err = aperture - apa
        grad = np.empty((len(active), len(fj)))
        chains = _Chains(arm, qa, now)
        for c, j in enumerate(fj):
            moved = now.copy()
            moved[j] = bool(np.any(q[:, j] + 1e-6 != q[0, j] + 1e-6))
            if moved[j] == now[j]:  # (the rows' joint j moved by 1e-6, as dq[:, j] += 1e-6)
                grad[:, c] = (chains.aperture_moved(j, qa[:, j] + 1e-6) - apa) / 1e-6
            else:  # (the step makes a joint's column equal: its value as the batch's)
                dq = qa.copy()
                dq[:, j] += 1e-6
                grad[:, c] = (_apertures(arm, dq, moved) - apa) / 1e-6
        step = grad * (err / np.maximum((grad * grad).sum(axis=1), 1e-12))[:, None]
        q[np.ix_(active, np.asarray(fj))] = np.clip(qa[:, fj] + step, lo, hi)
    return q, np.abs(aperture - arm.aperture(q)) <= 1e-4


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
    the same layout, the same nested products), so that the aperture with one digit joint
    moved recomputes only that joint's exponential and that digit's chain: the value of
    ``arm.pads(moved, varying=varying)``, bit for bit, the other digit's pad unchanged."""

    def __init__(self, arm: Arm, postures: NDArray[np.float64], varying: NDArray[np.bool_]):
        self.o = arm._complex_offsets
        self.varying = varying
        self.columns = np.cumsum(varying) - 1
        self.table = np.exp(1j * postures[:, varying])  # (n, k), as Arm.pads draws it
        self.first = postures[0].copy()
        self.e = self._turns(self.table, postures[0])
        e, o = self.e, self.o
        self.hand = e[0] * e[1] * e[2]
        self.wrist = complex(*arm.shoulder_xy) + e[0] * (o["upper"] + e[1] * o["fore"])
        self.index = self._index(e)
        self.thumb = self._thumb(e)

    def _turns(self, table: NDArray[np.complex128], first: NDArray[np.float64]) -> list[Any]:
        """The nine joints' turns: rows of ``table`` (n, k) for the varying joints, else
        the first posture's (``first``, (9,)) as one complex number."""
        rows = table.T
        return [
            rows[int(self.columns[j])] if self.varying[j] else complex(np.exp(1j * first[j]))
            for j in range(9)
        ]

    def _index(self, e: list[Any]) -> Any:
        o = self.o
        return self.wrist + self.hand * (
            o["palm"] + e[4] * (o["i1"] + e[5] * (o["i2"] + e[6] * o["ipad"]))
        )

    def _thumb(self, e: list[Any]) -> Any:
        o = self.o
        return self.wrist + self.hand * (
            o["thumb0"] + e[3] * (o["t1"] + e[7] * (o["t2"] + e[8] * o["tpad"]))
        )

    def aperture_moved(self, joint: int, column: NDArray[np.float64]) -> NDArray[np.float64]:
        """The aperture [m] of the batch with digit ``joint`` at the angles ``column`` (n,)
        [rad] instead, every other joint as it was."""
        first = self.first.copy()
        first[joint] = column[0]
        if self.varying[joint]:
            table = self.table.copy()
            table[:, int(self.columns[joint])] = np.exp(1j * column)
            e = self.e.copy()
            e[joint] = table.T[int(self.columns[joint])]
        else:
            e = self._turns(self.table, first)
        if joint in _INDEX_CHAIN:
            index, thumb = self._index(e), self.thumb
        else:
            index, thumb = self.index, self._thumb(e)
        if not isinstance(index, np.ndarray):  # (a pad no varying joint moves: as Arm.pads)
            index = np.broadcast_to(index, (len(column),))
        if not isinstance(thumb, np.ndarray):
            thumb = np.broadcast_to(thumb, (len(column),))
        return np.asarray(np.abs(index - thumb))


__all__ = ["refine_hand", "refine_hands"]
