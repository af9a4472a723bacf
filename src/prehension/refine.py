"""Sub-grain refinement: the hand's and the arm's goals taken off the lattice.

An extension beyond the article (``PlannerParams.refine``; the article's goals lie on the
lattice).  With the hand's shape fixed, the arm postures that put the pads' midpoint exactly
on the object's centre form a one-parameter family indexed by the hand's angle
(:func:`arm_family`); the refinement takes the cheapest clear member (:func:`refine_arm`),
goal re-choice takes others (:func:`arm_alternatives`), and the hand's aperture is brought
into constraint 2's window by Newton steps on the finger joints (:func:`refine_hand`).
When no arm posture grasps with the chosen hand, hand re-choice takes the hand's next-best
goals (:func:`other_hands`).  The family's members and their body checks live in
:mod:`prehension.grasp_family`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from prehension.constraints import Hierarchy
from prehension.costs import TravelCost
from prehension.goal_requirements import BodyClear, GraspOnTarget
from prehension.grasp_family import SURE_MISS, Members, aligned_family, arm_family, on_axis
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


#: Largest difference of two refined hands' digit angles [rad] for which a sure miss of
#: one (:attr:`HandMemo.misses`) holds for the other: the pads move by less than a
#: nanometre, a ten-thousandth of :data:`~prehension.grasp_family.SURE_MISS`.
SAME_HAND = 1e-9


class HandMemo:
    """What hand re-choice found for one set of hand requirements (one way of taking the
    object, within one plan), for a later round that meets the same candidates: the pools
    refined (:func:`refine_hands`), by their bytes and aperture; each candidate's verdict,
    by its bytes; each hand's grasp over the whole circle (:func:`circle_grasp`), by its
    bytes.  The verdicts are those of the requirements alone (constraints 1-2): the same
    whatever posture the finger travel cost is counted from.

    A later round whose arm differs (another goal) refines the same stored digits to hands
    that differ from this round's in their last bits only: :attr:`misses` keeps, by the
    stored digits' bytes and the aperture, the refined digits of each candidate that missed
    a requirement by more than :data:`~prehension.grasp_family.SURE_MISS`; such a candidate
    refined within :data:`SAME_HAND` of them misses it there too and is not judged again."""

    def __init__(self) -> None:
        self.pools: dict[tuple[bytes, float], tuple[NDArray[np.float64], NDArray[np.bool_]]] = {}
        self.verdicts: dict[bytes, bool] = {}
        self.grasps: dict[bytes, NDArray[np.float64] | None] = {}
        self.misses: dict[tuple[bytes, float], NDArray[np.float64]] = {}

    def refined(
        self, arm: Arm, pool: NDArray[np.float64], aperture: float
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """:func:`refine_hands` of ``pool``, computed once."""
        key = (np.ascontiguousarray(pool).tobytes(), float(aperture))
        found = self.pools.get(key)
        if found is None:
            found = self.pools[key] = refine_hands(arm, pool, aperture)
        return found


def other_hands(
    arm: Arm,
    hand: Hierarchy,
    pool: NDArray[np.float64],
    aperture: float,
    count: int,
    spacing: float = np.radians(10.0),
    chunk: int = 16,
    memo: HandMemo | None = None,
) -> list[NDArray[np.float64]]:
    """The hand's next-best goals: up to ``count`` other acceptable hands (constraints 1-3).

    Each posture of ``pool`` (n, 9: the start's arm with stored finger postures) is brought
    to ``aperture`` [m] by :func:`refine_hands`, in the order of the pool's finger travel
    cost (constraint 3), cheapest first; those the hand's hierarchy accepts are taken, each
    at least ``spacing`` [rad] from those taken before in some finger joint.

    The hierarchy judges ``chunk`` candidates at a time (one batch of its levels instead
    of one per candidate); a candidate it accepts, or rejects by less than
    :data:`_NEAR_MISS` on every level it misses, is judged again alone, so the hands taken
    are those of judging each alone, in the same order.  ``memo``: the refined pools and
    verdicts of earlier calls with the same requirements, used and extended (a candidate
    judged before is not judged again).
    """
    fj = list(FINGER_JOINTS)
    out: list[NDArray[np.float64]] = []
    if count <= 0 or not len(pool):
        return out
    cost = hand.constraints[-1]
    if memo is None:
        refined, converged = refine_hands(arm, pool, aperture)
    else:
        refined, converged = memo.refined(arm, pool, aperture)
    verdicts = None if memo is None else memo.verdicts
    order = np.argsort(cost.evaluate(pool), kind="stable")
    order = order[converged[order]]

    taken = np.zeros((0, len(fj)))

    def spaced(q: NDArray[np.float64]) -> bool:
        # (Every taken hand at once: the same maxima, the same answer.)
        return not len(out) or float(np.abs(taken - q[fj]).max(axis=1).min()) >= spacing

    digits = refined[:, fj]
    for at in range(0, len(order), max(1, chunk)):
        block = order[at : at + chunk]
        if len(out):  # (the chunk's rows against every taken hand at once: the same answers)
            apart = np.abs(taken[None, :, :] - digits[block][:, None, :]).max(axis=2).min(axis=1)
            block = block[apart >= spacing]
        rows = [int(i) for i in block]
        if not rows:
            continue
        keys = [refined[i].tobytes() for i in rows] if verdicts is not None else []
        fresh = rows if verdicts is None else [i for i, k in zip(rows, keys) if k not in verdicts]
        if memo is not None and memo.misses:
            fresh = [i for i in fresh if not _sure_miss(memo, pool[i], refined[i], aperture)]
        judged = dict(zip(fresh, hand.evaluate_all(refined[fresh]))) if fresh else {}
        if memo is not None:
            for i, values in judged.items():
                if _misses_surely(hand, values):
                    memo.misses[(pool[i, fj].tobytes(), float(aperture))] = refined[i, fj]
        grown = False  # whether a hand was taken since the chunk's rows were spaced
        for n, i in enumerate(rows):
            q = refined[i]
            if grown and not spaced(q):
                continue
            if i in judged:
                ok = _maybe_acceptable(hand, judged[i]) and hand.acceptable(
                    hand.evaluate_all(q[None, :])[0]
                )
                if verdicts is not None:
                    verdicts[keys[n]] = ok
            else:  # judged before, or a sure miss of an earlier round's
                ok = verdicts is not None and verdicts.get(keys[n], False)
            if ok:
                out.append(q.copy())
                taken = np.vstack((taken, q[fj][None, :]))
                grown = True
                if len(out) >= count:
                    return out
    return out


#: A miss [m or cost units] below which a level judged within a batch is judged again alone
#: (a batch's values may differ from a lone row's in the last bits).
_NEAR_MISS = 1e-9


def _misses_surely(hierarchy: Hierarchy, values: NDArray[np.float64]) -> bool:
    """Whether ``values`` (one candidate's) miss some requirement by more than
    :data:`~prehension.grasp_family.SURE_MISS`: a requirement a miss that much smaller
    would still fail."""
    return any(
        c.kind == "requirement" and not bool(c.satisfied(np.asarray(val - SURE_MISS)))
        for c, val in zip(hierarchy.constraints, values)
    )


def _sure_miss(
    memo: HandMemo, row: NDArray[np.float64], refined: NDArray[np.float64], aperture: float
) -> bool:
    """Whether an earlier round refined the stored digits of ``row`` (the pool's row) to
    within :data:`SAME_HAND` of ``refined`` and saw that hand miss surely."""
    fj = list(FINGER_JOINTS)
    before = memo.misses.get((row[fj].tobytes(), float(aperture)))
    return before is not None and float(np.abs(before - refined[fj]).max()) <= SAME_HAND


def _maybe_acceptable(hierarchy: Hierarchy, values: NDArray[np.float64]) -> bool:
    """Whether ``values`` (one candidate's, judged within a batch) meet every requirement
    or miss each one they miss by less than :data:`_NEAR_MISS`."""
    return all(
        bool(c.satisfied(np.asarray(val))) or (c.kind == "requirement" and val < _NEAR_MISS)
        for c, val in zip(hierarchy.constraints, values)
    )


def refine_arm(
    arm: Arm,
    goal: NDArray[np.float64],
    centre: NDArray[np.float64],
    cost: TravelCost,
    clear: BodyClear,
    on_target: GraspOnTarget | None = None,
    span: float = np.radians(90.0),
) -> NDArray[np.float64] | None:
    """Sub-grain refinement of the arm's goal (constraints 4-6 off the lattice).

    The cheapest (constraint 6) member of :func:`arm_family` (hand angles within ``span``
    [rad] of ``goal``'s) whose body is clear (constraint 4, MuJoCo) and, for a grasp axis,
    whose pad line lies along it (constraint 5); ``None`` if none is.
    """
    return Members(arm, goal, centre, cost, clear, on_target, span).cheapest_clear()


def refine_arm_widening(
    arm: Arm,
    goal: NDArray[np.float64],
    centre: NDArray[np.float64],
    cost: TravelCost,
    clear: BodyClear,
    on_target: GraspOnTarget | None = None,
) -> NDArray[np.float64] | None:
    """:func:`refine_arm` within a quarter turn of ``goal``'s hand angle, and, if no member
    there is clear (a start far from the object's side), over the whole circle: the answer of
    ``refine_arm(...)``, else of ``refine_arm(..., np.pi)``.

    The whole circle's members at the hand angles that the quarter turn found missing
    constraint 4 by more than :data:`~prehension.grasp_family.SURE_MISS` are not asked about
    again (:meth:`Members.cheapest_clear`)."""
    near = Members(arm, goal, centre, cost, clear, on_target, np.radians(90.0))
    found = near.cheapest_clear()
    if found is not None:
        return found
    circle = Members(arm, goal, centre, cost, clear, on_target, np.pi)
    return circle.cheapest_clear(known=near.misses_by_step())


def sparse_refine(
    arm: Arm,
    goal: NDArray[np.float64],
    centre: NDArray[np.float64],
    cost: TravelCost,
    clear: BodyClear,
    on_target: GraspOnTarget | None = None,
    members: int = 96,
) -> NDArray[np.float64] | None:
    """:func:`refine_arm` over the whole circle of hand angles at ``members`` evenly spaced
    members first (cheapest first), then, around the first clear one, the cheapest clear
    member of the full family within one spacing of it; ``None`` if no spaced member is
    clear.  The cheap test of a hand that hand re-choice tries."""
    return _sparse(Members(arm, goal, centre, cost, clear, on_target, np.pi), members)


def circle_grasp(
    arm: Arm,
    hand: NDArray[np.float64],
    centre: NDArray[np.float64],
    cost: TravelCost,
    clear: BodyClear,
    on_target: GraspOnTarget | None = None,
    members: int = 96,
) -> NDArray[np.float64] | None:
    """Hand re-choice's test of one hand: :func:`sparse_refine`'s screen, and, if it finds a
    clear member, the cheapest clear member of the whole circle (``refine_arm(..., np.pi)``);
    ``None`` if the screen finds none.  The answers of the two calls, with each member's
    body asked about once (both scan the same family)."""
    family = Members(arm, hand, centre, cost, clear, on_target, np.pi)
    screened = _sparse(family, members)
    if screened is None:
        return None
    exact = family.cheapest_clear()
    return screened if exact is None else exact


def _sparse(family: Members, members: int) -> NDArray[np.float64] | None:
    """:func:`sparse_refine` over the members of ``family``."""
    n = len(family.postures)
    if not n:
        return None
    stride = max(1, n // members)
    coarse = np.arange(0, n, stride)
    costs = family.costs
    for i in coarse[np.argsort(costs[coarse], kind="stable")].tolist():
        if family.miss(i) != 0.0:
            continue
        near = np.arange(max(0, i - stride + 1), min(n, i + stride))
        for j in near[np.argsort(costs[near], kind="stable")].tolist():
            if j == i or family.miss(j) == 0.0:
                return family.postures[j].copy()
    return None


def arm_alternatives(
    arm: Arm,
    goal: NDArray[np.float64],
    centre: NDArray[np.float64],
    cost: TravelCost,
    clear: BodyClear,
    count: int,
    on_target: GraspOnTarget | None = None,
    spacing: float = np.radians(15.0),
) -> list[NDArray[np.float64]]:
    """Up to ``count`` other clear grasps of the family, cheapest first, hand angles apart."""
    family = aligned_family(arm, goal, centre, on_target)
    if not len(family):
        return []
    taken = [float(goal[:3].sum())]
    out: list[NDArray[np.float64]] = []
    for i in np.argsort(cost.evaluate(family), kind="stable"):
        angle = float(family[i, :3].sum())
        if min(abs(angle - t) for t in taken) < spacing:
            continue
        if clear.evaluate(family[i : i + 1])[0] == 0.0:
            out.append(family[i].copy())
            taken.append(angle)
            if len(out) >= count:
                break
    return out


__all__ = [
    "HandMemo",
    "Members",
    "arm_alternatives",
    "arm_family",
    "circle_grasp",
    "on_axis",
    "other_hands",
    "refine_arm",
    "refine_arm_widening",
    "refine_hand",
    "refine_hands",
    "sparse_refine",
]
