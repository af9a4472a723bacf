"""Sub-grain refinement: the hand's and the arm's goals taken off the lattice.

An extension beyond the article (``PlannerParams.refine``; the article's goals lie on the
lattice).  With the hand's shape fixed, the arm postures that put the pads' midpoint exactly
on the object's centre form a one-parameter family indexed by the hand's angle
(:func:`arm_family`); the refinement takes the cheapest clear member (:func:`refine_arm`),
goal re-choice takes others (:func:`arm_alternatives`), and the hand's aperture is brought
into constraint 2's window by Newton steps on the finger joints (:func:`refine_hand`).
When no arm posture grasps with the chosen hand, hand re-choice takes the hand's next-best
goals (:func:`other_hands`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from prehension.constraints import Hierarchy
from prehension.costs import TravelCost
from prehension.goal_requirements import BodyClear, GraspOnTarget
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
    ``None`` for)."""
    q = np.array(postures, dtype=np.float64, copy=True)
    fj = list(FINGER_JOINTS)
    lo, hi = arm.lower[fj], arm.upper[fj]
    for _ in range(10):
        ap = arm.aperture(q)
        err = aperture - ap
        if not np.any(np.abs(err) >= 1e-6):
            break
        grad = np.empty((len(q), len(fj)))
        for c, j in enumerate(fj):
            dq = q.copy()
            dq[:, j] += 1e-6
            grad[:, c] = (arm.aperture(dq) - ap) / 1e-6
        move = np.abs(err) >= 1e-6
        step = grad * (err / np.maximum((grad * grad).sum(axis=1), 1e-12))[:, None]
        sel = np.ix_(np.flatnonzero(move), np.asarray(fj))
        q[sel] = np.clip(q[sel] + step[move], lo, hi)
    return q, np.abs(aperture - arm.aperture(q)) <= 1e-4


def other_hands(
    arm: Arm,
    hand: Hierarchy,
    pool: NDArray[np.float64],
    aperture: float,
    count: int,
    spacing: float = np.radians(10.0),
    chunk: int = 16,
) -> list[NDArray[np.float64]]:
    """The hand's next-best goals: up to ``count`` other acceptable hands (constraints 1-3).

    Each posture of ``pool`` (n, 9: the start's arm with stored finger postures) is brought
    to ``aperture`` [m] by :func:`refine_hands`, in the order of the pool's finger travel
    cost (constraint 3), cheapest first; those the hand's hierarchy accepts are taken, each
    at least ``spacing`` [rad] from those taken before in some finger joint.

    The hierarchy judges ``chunk`` candidates at a time (one batch of its levels instead
    of one per candidate); a candidate it accepts, or rejects by less than
    :data:`_NEAR_MISS` on every level it misses, is judged again alone, so the hands taken
    are those of judging each alone, in the same order.
    """
    fj = list(FINGER_JOINTS)
    out: list[NDArray[np.float64]] = []
    if count <= 0 or not len(pool):
        return out
    cost = hand.constraints[-1]
    refined, converged = refine_hands(arm, pool, aperture)
    order = np.argsort(cost.evaluate(pool), kind="stable")
    order = order[converged[order]]

    def spaced(q: NDArray[np.float64]) -> bool:
        return all(float(np.abs(q[fj] - t[fj]).max()) >= spacing for t in out)

    for at in range(0, len(order), max(1, chunk)):
        rows = [int(i) for i in order[at : at + chunk] if spaced(refined[i])]
        if not rows:
            continue
        values = hand.evaluate_all(refined[rows])
        for i, vals in zip(rows, values):
            q = refined[i]
            if not spaced(q) or not _maybe_acceptable(hand, vals):
                continue
            if hand.acceptable(hand.evaluate_all(q[None, :])[0]):
                out.append(q)
                if len(out) >= count:
                    return out
    return out


#: A miss [m or cost units] below which a level judged within a batch is judged again alone
#: (a batch's values may differ from a lone row's in the last bits).
_NEAR_MISS = 1e-9


def _maybe_acceptable(hierarchy: Hierarchy, values: NDArray[np.float64]) -> bool:
    """Whether ``values`` (one candidate's, judged within a batch) meet every requirement
    or miss each one they miss by less than :data:`_NEAR_MISS`."""
    return all(
        bool(c.satisfied(np.asarray(val))) or (c.kind == "requirement" and val < _NEAR_MISS)
        for c, val in zip(hierarchy.constraints, values)
    )


def arm_family(
    arm: Arm,
    goal: NDArray[np.float64],
    centre: NDArray[np.float64],
    span: float = np.radians(90.0),
    step: float = np.radians(0.25),
) -> NDArray[np.float64]:
    """Arm postures that put the pads' midpoint exactly on ``centre`` with ``goal``'s hand.

    With the hand's shape fixed they form a one-parameter family, indexed by the hand's
    angle; this samples it within ``span`` of ``goal``'s hand angle every ``step``: shoulder
    and elbow by two-link inverse kinematics (the elbow's positive branch, Table 1), the wrist
    from the hand angle.  Only members within the joint limits are returned, shape (n, 9).
    """
    pts = arm.planar(goal)
    phi0 = float(pts.hand_angle)
    c, s_ = np.cos(phi0), np.sin(phi0)
    rel = arm.grasp_point(goal) - pts.wrist
    in_hand = np.array([c * rel[0] + s_ * rel[1], -s_ * rel[0] + c * rel[1]])
    phi = phi0 + np.arange(-span, span + step / 2, step)
    cp, sp = np.cos(phi), np.sin(phi)
    wrist = centre[None, :] - np.stack(
        (cp * in_hand[0] - sp * in_hand[1], sp * in_hand[0] + cp * in_hand[1]), axis=1
    )
    l1 = float(np.linalg.norm(pts.elbow - pts.shoulder))
    l2 = float(np.linalg.norm(pts.wrist - pts.elbow))
    d = wrist - arm.shoulder_xy
    cos_e = ((d**2).sum(axis=1) - l1**2 - l2**2) / (2 * l1 * l2)
    ok = np.abs(cos_e) <= 1.0
    elbow = np.arccos(np.clip(cos_e, -1.0, 1.0))
    shoulder = np.arctan2(d[:, 1], d[:, 0]) - np.arctan2(
        l2 * np.sin(elbow), l1 + l2 * np.cos(elbow)
    )
    shoulder = (shoulder + np.pi) % (2 * np.pi) - np.pi
    wrist_angle = (phi - shoulder - elbow + np.pi) % (2 * np.pi) - np.pi
    family = np.repeat(goal[None, :], len(phi), axis=0)
    family[:, 0], family[:, 1], family[:, 2] = shoulder, elbow, wrist_angle
    ok &= arm.in_limits(family)
    return family[ok]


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
    family = on_axis(arm_family(arm, goal, centre, span), on_target)
    if not len(family):
        return None
    for i in np.argsort(cost.evaluate(family), kind="stable"):
        if clear.evaluate(family[i : i + 1])[0] == 0.0:
            return family[i].copy()
    return None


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
    family = on_axis(arm_family(arm, goal, centre, np.pi), on_target)
    if not len(family):
        return None
    stride = max(1, len(family) // members)
    coarse = np.arange(0, len(family), stride)
    costs = cost.evaluate(family)
    for i in coarse[np.argsort(costs[coarse], kind="stable")]:
        if clear.evaluate(family[i : i + 1])[0] != 0.0:
            continue
        near = np.arange(max(0, i - stride + 1), min(len(family), i + stride))
        for j in near[np.argsort(costs[near], kind="stable")]:
            if j == i or clear.evaluate(family[j : j + 1])[0] == 0.0:
                return family[j].copy()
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
    family = on_axis(arm_family(arm, goal, centre), on_target)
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


def on_axis(family: NDArray[np.float64], on_target: GraspOnTarget | None) -> NDArray[np.float64]:
    """The members of an arm family whose pad line lies along ``on_target``'s grasp axis
    (all of them for a round object)."""
    if on_target is None or on_target.direction is None or not len(family):
        return family
    return family[on_target.evaluate(family) == 0.0]
