"""Sub-grain refinement: the hand's and the arm's goals taken off the lattice.

An extension beyond the article (``PlannerParams.refine``; the article's goals lie on the
lattice).  With the hand's shape fixed, the arm postures that put the pads' midpoint exactly
on the object's centre form a one-parameter family indexed by the hand's angle
(:func:`arm_family`); the refinement takes the cheapest clear member (:func:`refine_arm`),
goal re-choice takes others (:func:`arm_alternatives`), and the hand's aperture is brought
into constraint 2's window by Newton steps on the finger joints (:func:`refine_hand`, in
:mod:`prehension.hand_aperture`).
When no arm posture grasps with the chosen hand, hand re-choice takes the hand's next-best
goals (:func:`other_hands`).  The family's members and their body checks live in
:mod:`prehension.grasp_family`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from prehension.constraints import Hierarchy
from prehension.costs import TravelCost
from prehension.goal_requirements import BodyClear, GraspOnTarget
from prehension.grasp_family import SURE_MISS, Members, aligned_family, arm_family, on_axis
from prehension.hand_aperture import refine_hand, refine_hands
from prehension.model import FINGER_JOINTS, Arm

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
    refined within :data:`SAME_HAND` of them misses it there too and is not judged again.

    :attr:`exhausted`: whether a call of :func:`other_hands` went through its whole pool and
    found fewer hands than it asked for (every acceptable stored hand then was taken, or lies
    within the spacing of one taken)."""

    def __init__(self) -> None:
        self.exhausted = False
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
    judged before is not judged again; :attr:`HandMemo.exhausted` set if the whole pool
    yields fewer than ``count`` hands).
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
    stored: NDArray[np.float64] | None = None  # (the pool's digits, once a miss is kept)
    # (Which rows an earlier round saw miss surely, every row at once.)
    sure = None if memo is None or not memo.misses else _sure_misses(memo, pool, digits, aperture)
    for at in range(0, len(order), max(1, chunk)):
        block = order[at : at + chunk]
        if len(out):  # (the chunk's rows against every taken hand at once: the same answers)
            apart = np.abs(taken[None, :, :] - digits[block][:, None, :]).max(axis=2).min(axis=1)
            block = block[apart >= spacing]
        rows = block.tolist()
        if not rows:
            continue
        keys = [refined[i].tobytes() for i in rows] if verdicts is not None else []
        fresh = rows if verdicts is None else [i for i, k in zip(rows, keys) if k not in verdicts]
        if sure is not None:
            fresh = [i for i in fresh if not sure[i]]
        judged: dict[int, bool] = {}
        if fresh:
            values = hand.evaluate_all(refined[fresh])
            judged = dict(zip(fresh, _maybe_acceptable_rows(hand, values).tolist()))
            if memo is not None:
                missed = np.asarray(fresh)[_misses_surely_rows(hand, values)].tolist()
                if missed:
                    if stored is None:
                        stored = pool[:, fj]
                    for i in missed:
                        memo.misses[(stored[i].tobytes(), float(aperture))] = digits[i].copy()
        grown = False  # whether a hand was taken since the chunk's rows were spaced
        for n, i in enumerate(rows):
            q = refined[i]
            if grown and not spaced(q):
                continue
            if i in judged:
                ok = judged[i] and hand.acceptable(hand.evaluate_all(q[None, :])[0])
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
    if memo is not None:
        memo.exhausted = True
    return out


#: A miss [m or cost units] below which a level judged within a batch is judged again alone
#: (a batch's values may differ from a lone row's in the last bits).
_NEAR_MISS = 1e-9


def _misses_surely_rows(hierarchy: Hierarchy, values: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether each row of ``values`` (candidates', (n, levels)) misses some requirement by
    more than :data:`~prehension.grasp_family.SURE_MISS`: a requirement a miss that much
    smaller would still fail."""
    out = np.zeros(len(values), dtype=bool)
    for k, c in enumerate(hierarchy.constraints):
        if c.kind == "requirement":
            out |= ~np.asarray(c.satisfied(np.asarray(values[:, k] - SURE_MISS)), dtype=bool)
    return out


def _sure_misses(
    memo: HandMemo, pool: NDArray[np.float64], digits: NDArray[np.float64], aperture: float
) -> NDArray[np.bool_]:
    """Whether an earlier round refined the stored digits of each row of ``pool`` to within
    :data:`SAME_HAND` of ``digits`` (the row's refined digits now) and saw that hand miss
    surely, shape (n,)."""
    fj = list(FINGER_JOINTS)
    stored = pool[:, fj]
    sure = np.zeros(len(pool), dtype=bool)
    rows, before = [], []
    for i in range(len(pool)):
        seen = memo.misses.get((stored[i].tobytes(), float(aperture)))
        if seen is not None:
            rows.append(i)
            before.append(seen)
    if rows:
        apart = np.abs(np.asarray(before) - digits[rows]).max(axis=1)
        sure[rows] = apart <= SAME_HAND
    return sure


def _maybe_acceptable_rows(hierarchy: Hierarchy, values: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether each row of ``values`` (candidates', judged within a batch, (n, levels))
    meets every requirement or misses each one it misses by less than :data:`_NEAR_MISS`."""
    out = np.ones(len(values), dtype=bool)
    for k, c in enumerate(hierarchy.constraints):
        col = values[:, k]
        met = np.asarray(c.satisfied(np.asarray(col)), dtype=bool)
        if c.kind == "requirement":
            met = met | (col < _NEAR_MISS)
        out &= met
    return out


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
    circle = Members(arm, goal, centre, cost, clear, on_target, np.pi, frame=near.frame)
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
