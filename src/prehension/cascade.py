"""Cascades of movements: through intermediate postures when no single via clears the way.

The article closes by naming connected strokes through intermediate postures as a remaining
challenge.  When no via posture makes the compound movement (eqs. 14-16) to any candidate goal
clear, a person moves first to a posture from which the goal can be reached, then on.  The
intermediate posture is chosen by the planner's own machinery, as a small hierarchy:

1. the posture is clear (constraint 4's MuJoCo query, with the goal's clearance);
2. it is as cheap as possible to reach from the start and to leave for the goal (travel
   cost, eqs. 3-6);
3. it is reachable with its own via (the via search of constraint 7) and the goal is
   reachable from it the same way; or, within ``cascade_segments``, one of the two is, and
   the other through a further intermediate posture.

Candidates come from retrieval and from the task: the goal backed out along the hand's axis
with the fingers opened (a pre-grasp: the final stroke is then a short approach), stored
goal postures, postures part-way between start and goal, and postures that move one way at
a time with the arm drawn in (:func:`tucked`).  Each segment is one compound
movement; :class:`CascadeTrajectory` plays them back to back and is itself a
:class:`~prehension.movement.Trajectory`, so the replay, the measures and the renderer see
one sampled movement.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from prehension.model import ARM_JOINTS, FINGER_JOINTS, Arm
from prehension.movement import Trajectory
from prehension.via_candidates import backout_steps


class _Found(Protocol):
    @property
    def ok(self) -> bool: ...

    @property
    def via(self) -> NDArray[np.float64]: ...

    @property
    def time(self) -> float: ...

    @property
    def source(self) -> str: ...


@dataclass(frozen=True)
class Segment:
    """One compound movement of a cascade.

    Attributes:
        start, via, goal: postures [rad], shape (9,).
        movement_time: its common movement time [time units].
        via_source: where the via came from (``"start"``, ``"retrieval"``, ``"shell k"``).
    """

    start: NDArray[np.float64]
    via: NDArray[np.float64]
    goal: NDArray[np.float64]
    movement_time: float
    via_source: str

    def as_dict(self) -> dict[str, object]:
        """JSON-ready description (degrees, Table 1 order)."""
        return {
            "start_deg": np.degrees(self.start).tolist(),
            "via_deg": np.degrees(self.via).tolist(),
            "goal_deg": np.degrees(self.goal).tolist(),
            "movement_time": self.movement_time,
            "via_source": self.via_source,
        }


@dataclass(frozen=True)
class CascadeTrajectory(Trajectory):
    """Compound movements played back to back: one :class:`Trajectory` to its users.

    ``start`` is the first segment's start, ``goal`` the last one's goal, ``via`` the first
    one's via, ``movement_time`` the sum; positions and derivatives come from the segment
    that holds each moment.

    Attributes:
        parts: the segments' trajectories, in order (each starts where the last ended).
    """

    parts: tuple[Trajectory, ...] = field(default=())

    @classmethod
    def of(cls, parts: Sequence[Trajectory]) -> CascadeTrajectory:
        """The cascade of ``parts`` (at least one)."""
        parts = tuple(parts)
        return cls(
            parts[0].start,
            parts[-1].goal,
            parts[0].via,
            float(sum(p.movement_time for p in parts)),
            parts[0].seconds_per_unit,
            "2001",
            parts,
        )

    @property
    def has_via(self) -> bool:
        return len(self.parts) > 1 or any(p.has_via for p in self.parts)

    def at_fraction(self, u: ArrayLike, order: int = 0) -> NDArray[np.float64]:
        uu = np.clip(np.asarray(u, dtype=np.float64), 0.0, 1.0)
        total = self.movement_time
        ends = np.cumsum([p.movement_time for p in self.parts]) / total
        begins = np.concatenate(([0.0], ends[:-1]))
        which = np.minimum(np.searchsorted(ends, uu, side="left"), len(self.parts) - 1)
        out = np.empty(uu.shape + (self.start.size,))
        for i, part in enumerate(self.parts):
            mask = which == i
            if not mask.any():
                continue
            share = ends[i] - begins[i]
            local = (uu[mask] - begins[i]) / share
            out[mask] = part.at_fraction(local, order) / share**order
        return out


def pre_grasps(
    arm: Arm,
    goal: NDArray[np.float64],
    backoffs: Sequence[float] = (0.03, 0.06, 0.1),
    opening: float = 0.02,
) -> NDArray[np.float64]:
    """The goal with the grasp point backed out by each of ``backoffs`` [m] across the pad
    line towards the wrist (the way the hand comes in), hand orientation kept, and the
    aperture opened by ``opening`` [m] (first-order steps of the planar kinematics), within
    the joint limits, shape (n, 9)."""
    arm_j, fing_j = list(ARM_JOINTS), list(FINGER_JOINTS)
    pts = arm.planar(goal)
    base = arm.grasp_point(goal)
    # Back out across the pad line, towards the wrist: the way the hand came in.
    line = np.asarray(pts.thumb_pad) - np.asarray(pts.index_pad)
    line = line / max(float(np.linalg.norm(line)), 1e-12)
    back = np.asarray(pts.wrist) - base
    back = back - (back @ line) * line
    heading = -back / max(float(np.linalg.norm(back)), 1e-12)
    w_arm, w_f = backout_steps(arm, goal, heading)
    out = []
    for b in backoffs:
        q = goal.copy()
        q[arm_j] += b * w_arm
        q[fing_j] += opening * w_f
        out.append(arm.clip(q))
    return np.array(out)


def intermediate_candidates(
    arm: Arm,
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    stored: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Candidate intermediate postures: pre-grasps of the goal, the resting posture (the
    hand back in front of the body), the stored goal postures, the postures a quarter,
    half and three quarters of the way from start to goal, and the one-way-at-a-time
    postures of :func:`tucked` with the widest pre-grasp's digits, shape (n, 9)."""
    part_way = np.array([start + f * (goal - start) for f in (0.25, 0.5, 0.75)])
    pre = pre_grasps(arm, goal)
    return np.vstack(
        (
            pre,
            arm.home[None, :],
            stored.reshape(-1, start.size),
            part_way,
            tucked(arm, start, goal, pre[-1]),
        )
    )


def tucked(
    arm: Arm,
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    hand: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Postures that move one way at a time: shoulder and wrist each at the start's or the
    goal's angle, the elbow at the other one's or folded half-way and nine tenths of the
    way from the more flexed of the two to its limit (the hand drawn in towards the body),
    the digits as in ``hand``; within the joint limits, shape (n, 9)."""
    e = max(float(start[1]), float(goal[1]))
    top = float(arm.upper[1])
    out = []
    for sh in dict.fromkeys((float(start[0]), float(goal[0]))):
        for wr in dict.fromkeys((float(start[2]), float(goal[2]))):
            elbows = [
                goal[1] if sh == start[0] else start[1],
                e + 0.5 * (top - e),
                e + 0.9 * (top - e),
            ]
            for el in elbows:
                q = hand.copy()
                q[0], q[1], q[2] = sh, el, wr
                out.append(q)
    return np.array(out)


def plan_cascade(
    search: Callable[[NDArray[np.float64], NDArray[np.float64]], _Found],
    clear: Callable[[NDArray[np.float64]], NDArray[np.bool_]],
    cost: Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]],
    arm: Arm,
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    stored: NDArray[np.float64],
    segments: int,
    tries: int = 8,
) -> list[Segment] | None:
    """A cascade of at most ``segments`` compound movements from ``start`` to ``goal``.

    Args:
        search: the via search (constraint 7) between two postures.
        clear: whether each of a batch of postures (n, 9) is clear (constraint 4).
        cost: travel cost (eqs. 3-6) of each posture of a batch (n, 9) from a posture.
        arm: the arm's kinematics.
        start, goal: postures [rad], shape (9,).
        stored: the posture memory (m, 9), for retrieval.
        segments: most segments, >= 2 for a cascade.
        tries: intermediate postures tried per level, cheapest clear first.

    Returns:
        The segments, or ``None`` if no cascade within ``segments`` is clear.
    """
    if segments < 2:
        return None
    cands = intermediate_candidates(arm, start, goal, stored)
    cands = cands[arm.in_limits(cands)]
    if not len(cands):
        return None
    ok = clear(cands)
    cands = cands[ok]
    # Cheapest first: the travel cost there and on to the goal (eqs. 3-6).
    order = np.argsort(cost(start, cands) + cost(goal, cands), kind="stable")
    deeper = tries
    for i in order[:tries]:
        mid = cands[i]
        first = search(start, mid)
        last = search(mid, goal)
        head = Segment(start.copy(), first.via.copy(), mid.copy(), first.time, first.source)
        tail = Segment(mid.copy(), last.via.copy(), goal.copy(), last.time, last.source)
        if first.ok and last.ok:
            return [head, tail]
        if segments <= 2 or not (first.ok or last.ok):
            continue
        if first.ok:  # on from the intermediate posture through a further one
            rest = plan_cascade(search, clear, cost, arm, mid, goal, stored, segments - 1, deeper)
            if rest is not None:
                return [head, *rest]
        else:  # the goal is reachable from it: reach it through a further one
            rest = plan_cascade(search, clear, cost, arm, start, mid, stored, segments - 1, deeper)
            if rest is not None:
                return [*rest, tail]
    return None


__all__ = [
    "CascadeTrajectory",
    "Segment",
    "intermediate_candidates",
    "plan_cascade",
    "pre_grasps",
    "tucked",
]
