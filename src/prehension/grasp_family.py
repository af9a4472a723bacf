"""The arm postures that grasp with a fixed hand, and their body checks, asked once.

With the hand's shape fixed, the arm postures that put the pads' midpoint exactly on the
object's centre form a one-parameter family indexed by the hand's angle (:func:`arm_family`).
The refinements (:mod:`prehension.refine`) scan its members cheapest first for one whose
body is clear (constraint 4); :class:`Members` asks MuJoCo about each member at most once,
however many scans of the same family ask, and hands its answers to a wider sampling of the
family around the same hand angle.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from prehension.costs import TravelCost
from prehension.goal_requirements import BodyClear, GraspOnTarget
from prehension.model import Arm

#: Constraint 4's miss [m] beyond which a member's verdict holds for the member of another
#: sampling of the family at the same hand angle (the two angles differ in their last bits;
#: a body that misses its clearance by a tenth of a millimetre still misses it there).
SURE_MISS = 1e-4

#: The hand angle's step between members [rad].
STEP = np.radians(0.25)


def arm_family(
    arm: Arm,
    goal: NDArray[np.float64],
    centre: NDArray[np.float64],
    span: float = np.radians(90.0),
    step: float = STEP,
) -> NDArray[np.float64]:
    """Arm postures that put the pads' midpoint exactly on ``centre`` with ``goal``'s hand.

    With the hand's shape fixed they form a one-parameter family, indexed by the hand's
    angle; this samples it within ``span`` of ``goal``'s hand angle every ``step``: shoulder
    and elbow by two-link inverse kinematics (the elbow's positive branch, Table 1), the wrist
    from the hand angle.  Only members within the joint limits are returned, shape (n, 9).
    """
    return _sampled(arm, goal, centre, span, step)[0]


class _Frame:
    """What every sampling of the family around ``goal`` shares, drawn once: the hand
    angle [rad], the grasp point in the hand's frame [m], the two link lengths [m] and the
    pad line's angle [rad] (each as :func:`_sampled` and :func:`_aligned` draw them)."""

    def __init__(self, arm: Arm, goal: NDArray[np.float64]) -> None:
        pts = arm.planar(goal)
        self.phi0 = float(pts.hand_angle)
        c, s_ = np.cos(self.phi0), np.sin(self.phi0)
        # (The pads of the lone posture once: Arm.grasp_point's midpoint, _aligned's line.)
        index, thumb = arm.pads(goal[None, :])
        mid = 0.5 * (index + thumb)
        rel = np.stack((mid.real, mid.imag), axis=-1)[0] - pts.wrist
        self.in_hand = np.array([c * rel[0] + s_ * rel[1], -s_ * rel[0] + c * rel[1]])
        self.l1 = float(np.linalg.norm(pts.elbow - pts.shoulder))
        self.l2 = float(np.linalg.norm(pts.wrist - pts.elbow))
        self.line = float(np.angle(thumb[0] - index[0]))


def _sampled(
    arm: Arm,
    goal: NDArray[np.float64],
    centre: NDArray[np.float64],
    span: float,
    step: float,
    near: GraspOnTarget | None = None,
    frame: _Frame | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """:func:`arm_family`, and each member's hand angle in steps from ``goal``'s (n,).

    ``near``: sample only the hand angles at which the pad line could lie along its grasp
    axis (:func:`_aligned`); each sampled member as in the whole family, bit for bit.
    ``frame``: ``_Frame(arm, goal)`` where already drawn."""
    if frame is None:
        frame = _Frame(arm, goal)
    phi0, in_hand = frame.phi0, frame.in_hand
    offsets = np.arange(-span, span + step / 2, step)
    steps = np.rint(offsets / step).astype(np.int64)
    if near is not None:
        keep = _aligned(frame, offsets, near)
        offsets, steps = offsets[keep], steps[keep]
    phi = phi0 + offsets
    cp, sp = np.cos(phi), np.sin(phi)
    wrist = centre[None, :] - np.stack(
        (cp * in_hand[0] - sp * in_hand[1], sp * in_hand[0] + cp * in_hand[1]), axis=1
    )
    l1, l2 = frame.l1, frame.l2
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
    return family[ok], steps[ok]


#: Slack [m] on constraint 5's tolerance within which :func:`_aligned` keeps a hand angle:
#: far above the rounding of the hand angles (1e-12 rad at the lever), far below a step.
ALIGN_SLACK = 1e-6


def _aligned(
    frame: _Frame, offsets: NDArray[np.float64], on_target: GraspOnTarget
) -> NDArray[np.bool_]:
    """The hand-angle offsets from ``goal``'s [rad] (``frame``'s) at which a member's pad
    line could lie along ``on_target``'s grasp axis: those whose angle off it, weighed at
    the lever, is within the tolerance and :data:`ALIGN_SLACK` (the member's pad line is
    ``goal``'s turned by the offset; its grasp point's miss only adds to constraint 5's)."""
    direction = on_target.direction
    if direction is None:  # a round object: every hand angle
        return np.ones(len(offsets), dtype=bool)
    off = np.abs((frame.line + offsets - direction + np.pi / 2) % np.pi - np.pi / 2)
    return np.asarray(on_target.lever * off <= on_target.tolerance + ALIGN_SLACK)


def _members(
    arm: Arm,
    goal: NDArray[np.float64],
    centre: NDArray[np.float64],
    span: float,
    step: float,
    on_target: GraspOnTarget | None,
    frame: _Frame | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """:func:`on_axis` of :func:`_sampled` (the members and their steps), bit for bit.

    For a grasp axis only the hand angles :func:`_aligned` keeps are sampled; the pads of
    those members are then computed as within the whole family when the shoulder, elbow
    and wrist each vary among them, as they vary in the whole family (:meth:`Arm.pads`),
    and else the whole family is sampled."""
    if frame is None:
        frame = _Frame(arm, goal)
    if on_target is None or on_target.direction is None:
        return _sampled(arm, goal, centre, span, step, frame=frame)
    family, steps = _sampled(arm, goal, centre, span, step, near=on_target, frame=frame)
    if not len(family):  # no member near the axis: none on it
        return family, steps
    if len(family) < 2 or not bool((family[:, :3] != family[0, :3]).any(axis=0).all()):
        family, steps = _sampled(arm, goal, centre, span, step, frame=frame)
    keep = _on_axis(family, on_target)
    return family[keep], steps[keep]


def on_axis(family: NDArray[np.float64], on_target: GraspOnTarget | None) -> NDArray[np.float64]:
    """The members of an arm family whose pad line lies along ``on_target``'s grasp axis
    (all of them for a round object)."""
    return family[_on_axis(family, on_target)]


def aligned_family(
    arm: Arm,
    goal: NDArray[np.float64],
    centre: NDArray[np.float64],
    on_target: GraspOnTarget | None,
    span: float = np.radians(90.0),
    step: float = STEP,
) -> NDArray[np.float64]:
    """``on_axis(arm_family(arm, goal, centre, span, step), on_target)``, bit for bit,
    sampling only the hand angles near the grasp axis."""
    return _members(arm, goal, centre, span, step, on_target)[0]


def _on_axis(family: NDArray[np.float64], on_target: GraspOnTarget | None) -> NDArray[np.bool_]:
    if on_target is None or on_target.direction is None or not len(family):
        return np.ones(len(family), dtype=bool)
    return np.asarray(on_target.evaluate(family) == 0.0)


class Members:
    """The members of :func:`arm_family` on the grasp axis (:func:`on_axis`), their travel
    costs, and constraint 4's miss of each, asked of MuJoCo at most once.

    Args:
        arm: the arm's kinematics.
        goal: the posture whose hand the family keeps [rad], shape (9,).
        centre: the grasp point (x, y) [m].
        cost: constraint 6, the arm's travel cost.
        clear: constraint 4, the body clear at the goal.
        on_target: constraint 5, whose grasp axis the pad line must lie along.
        span: the hand angles sampled around ``goal``'s [rad].
        frame: what the samplings around ``goal`` share, where another family around it
            drew it (:attr:`frame`).

    Attributes:
        postures: the members, shape (n, 9).
        steps: each member's hand angle in steps of :data:`STEP` from ``goal``'s, (n,).
        costs: each member's travel cost, (n,).
        frame: what every sampling of the family around ``goal`` shares.
    """

    def __init__(
        self,
        arm: Arm,
        goal: NDArray[np.float64],
        centre: NDArray[np.float64],
        cost: TravelCost,
        clear: BodyClear,
        on_target: GraspOnTarget | None = None,
        span: float = np.radians(90.0),
        frame: _Frame | None = None,
    ) -> None:
        self.frame = _Frame(arm, goal) if frame is None else frame
        self.postures, self.steps = _members(arm, goal, centre, span, STEP, on_target, self.frame)
        self.costs = cost.evaluate(self.postures) if len(self.postures) else np.zeros(0)
        self._clear = clear
        self._misses: dict[int, float] = {}

    def miss(self, i: int) -> float:
        """Constraint 4's miss of member ``i`` [m] (0: clear), asked of MuJoCo once."""
        value = self._misses.get(i)
        if value is None:
            value = self._misses[i] = self._clear.miss(self.postures[i])
        return value

    def cheapest_clear(
        self, known: Mapping[int, float] | None = None
    ) -> NDArray[np.float64] | None:
        """The cheapest member whose body is clear (a copy), ``None`` if none is.

        Args:
            known: misses [m] found for members of another sampling of the same family (the
                same ``goal`` and ``centre``) by their hand-angle steps; a member whose
                step missed there by more than :data:`SURE_MISS` misses here too and is
                not asked about.
        """
        for i in np.argsort(self.costs, kind="stable").tolist():
            if known is not None and known.get(int(self.steps[i]), 0.0) > SURE_MISS:
                continue
            if self.miss(i) == 0.0:
                return self.postures[i].copy()
        return None

    def misses_by_step(self) -> dict[int, float]:
        """The misses asked about so far [m], by their members' hand-angle steps."""
        return {int(self.steps[i]): value for i, value in self._misses.items()}
