"""The grasp's constraint hierarchies (article constraints 1-7) and the pointing task.

The hand's goal is found before the arm's (constraints 1-3 act on the digits, 4-6 on
shoulder, elbow and wrist); constraint 7 is served by the via posture (:class:`MovementClear`
and :class:`ViaCost`).  Collision levels ask MuJoCo (:mod:`prehension.collision`); the others
use the article's planar forward kinematics (equation 2, :meth:`prehension.model.Arm.planar`).
"""

from __future__ import annotations

import threading
from collections.abc import Hashable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from prehension import lattice
from prehension.collision import CollisionChecker
from prehension.constraints import Constraint, Cost, Requirement
from prehension.costs import (
    SEQUENTIAL_ROW,
    displacement_deg,
    joint_costs,
    row_sums,
    travel_cost,
)
from prehension.model import ARM_JOINTS, FINGER_JOINTS, Arm, varying_joints
from prehension.movement import compound_weights, main_fraction, via_offset

#: Batches at least this large share their pads between levels (:func:`_batch_pads`).
_MEMO_ROWS = 32

#: Lazy hand checks of a batch that place the object for their candidate alone; later ones
#: use the placements of the whole batch (:meth:`HandClear.evaluate_at`).
_ROWS_ALONE = 8

#: ... or, in a larger batch (many shells judged at once), one check per this many rows.
_ROWS_PER_CALL = 256

#: Most via answers a movement check keeps (:meth:`MovementClear.violation`).
_KNOWN_VIAS = 100_000


class _PadsMemo:
    """The pads of the last large batch: a shell's candidates are judged by two levels that
    both need them (the aperture and the object's placement between the pads)."""

    def __init__(self) -> None:
        self.arm: Arm | None = None
        self.postures: NDArray[np.float64] | None = None
        self.pads: tuple[NDArray[np.complex128], NDArray[np.complex128]] | None = None


class _RowsMemo:
    """The pads known so far of the rows of the last batch asked about
    (:func:`_rows_pads`): the levels of a selection ask about the same candidates (the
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


def _batch_pads(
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


def _pads_context(level: Any, postures: NDArray[np.float64]) -> Hashable:
    """The :meth:`~prehension.constraints.Constraint.batch_context` of a level valued from
    the pads: the joints that vary in the batch (:meth:`~prehension.model.Arm.pads`,
    :func:`_rows_pads`), those of :func:`~prehension.model.varying_joints`.  (One function
    for every such level, so that a hierarchy asks once per batch.)"""
    known = lattice.varying(postures)
    if known is not None:
        return tuple(known.tolist())
    flat = np.asarray(postures, dtype=np.float64).reshape(-1, 9)
    if not len(flat):
        return (False,) * 9
    # (Column by column: the same answer, faster than a reduction across the rows.)
    return tuple((flat != flat[0]).T.copy().any(axis=1).tolist())


def _rows_pads(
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
        index, thumb = arm.pads(postures[missing], varying=memo.varying)
        memo.index[missing], memo.thumb[missing] = index, thumb
        memo.known[missing] = True
    return memo.index[rows], memo.thumb[rows]


class HandClear(Requirement):
    """Constraint 1: the hand at its goal neither overlaps itself nor the object.

    The object is placed between the pads (its grasp axis along the pad line), wherever the
    start posture's arm holds the hand, so only the hand's shape matters.  Constraint 5 lets
    either pad take either contact; for an object whose section differs turned half a turn
    about the grasp point, ``either_way`` also places it turned so, and the hand is clear
    when it is clear of either placement (the arm's body check then judges the real one).

    Args:
        checker: MuJoCo queries for the scene.
        arm: the arm's kinematics.
        object_axis: direction of the object's grasp width in its own frame [rad].
        clearance: distance the hand must keep [m] (negative: penetration allowed).
        offset: the grasp point in the object's frame (x, y) [m]; ``None`` is its origin.
        either_way: judge the object placed both ways between the pads, the smaller miss.
    """

    name = "hand clear of object and itself"
    expensive = True

    def __init__(
        self,
        checker: CollisionChecker,
        arm: Arm,
        object_axis: float = 0.0,
        clearance: float = 0.0005,
        offset: NDArray[np.float64] | None = None,
        either_way: bool = False,
    ) -> None:
        self.checker = checker
        self.arm = arm
        self.axis = object_axis
        self.either_way = either_way
        self.clearance = clearance
        self.offset = None if offset is None else np.asarray(offset, dtype=np.float64)
        # The batch last asked about, how often, and its placements once computed for all.
        self._batch: list[Any] | None = None

    def _placements(
        self, postures: NDArray[np.float64], rows: NDArray[np.int64] | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Where the object goes for each posture (or each of ``rows``, as within the whole
        batch): the pads' midpoint (n, 2) and a yaw (n,)."""
        if rows is None:
            index, thumb = _batch_pads(self.arm, postures)
        else:
            index, thumb = _rows_pads(self.arm, postures, rows)
        mid = 0.5 * (index + thumb)
        line = thumb - index
        yaw = np.angle(line) - self.axis
        xy = np.stack((mid.real, mid.imag), axis=-1)
        if self.offset is not None:  # the grasp point lies off the object's origin
            c, s = np.cos(yaw), np.sin(yaw)
            ox, oy = self.offset
            xy = xy - np.stack((c * ox - s * oy, s * ox + c * oy), axis=-1)
        return xy, yaw

    def _distance(self, q: NDArray[np.float64], mid: NDArray[np.float64], yaw: float) -> float:
        miss = max(0.0, self.clearance - self.checker.hand_min_distance(q, mid, yaw))
        if miss == 0.0 or not self.either_way:
            return miss
        # The other way: the object turned half a turn about the grasp point.
        if self.offset is not None:
            c, s = np.cos(yaw), np.sin(yaw)
            ox, oy = self.offset
            mid = mid + 2.0 * np.array([c * ox - s * oy, s * ox + c * oy])
        turned = max(0.0, self.clearance - self.checker.hand_min_distance(q, mid, yaw + np.pi))
        return min(miss, turned)

    def evaluate_at(self, postures: NDArray[np.float64], index: int) -> float:
        # The placement of this candidate alone, as within the whole batch; once a batch has
        # been asked about more than a few times (a wide object: many hands touch it), the
        # placements of all its candidates at once.
        batch = self._batch
        if batch is None or batch[0] is not postures:
            batch = self._batch = [postures, 0, None]
        batch[1] += 1
        if batch[2] is None and batch[1] > max(_ROWS_ALONE, len(postures) // _ROWS_PER_CALL):
            batch[2] = self._placements(postures, np.arange(len(postures)))
        if batch[2] is not None:
            mid, yaw = batch[2]
            return self._distance(postures[index], mid[index], float(yaw[index]))
        mid, yaw = self._placements(postures, np.array([index]))
        return self._distance(postures[index], mid[0], float(yaw[0]))

    def evaluate(self, postures: NDArray[np.float64]) -> NDArray[np.float64]:
        mid, yaw = self._placements(postures)
        return np.array([self._distance(q, mid[i], float(yaw[i])) for i, q in enumerate(postures)])

    batch_context = _pads_context


class _PadsRequirement(Requirement):
    """A requirement on where the two pads lie, valued from their positions (the batch's
    pads, memoised); ``ranked``: every value satisfies it, the smallest miss wins."""

    arm: Arm
    ranked: bool

    def satisfied(self, values: NDArray[np.float64]) -> NDArray[np.bool_]:
        if self.ranked:
            return np.ones(np.shape(values), dtype=bool)
        return super().satisfied(values)

    def evaluate(self, postures: NDArray[np.float64]) -> NDArray[np.float64]:
        return self._values(*_batch_pads(self.arm, postures))

    batch_context = _pads_context

    def evaluate_rows(
        self, postures: NDArray[np.float64], rows: NDArray[np.int64]
    ) -> NDArray[np.float64]:
        return self._values(*_rows_pads(self.arm, postures, rows))

    def _values(
        self, index: NDArray[np.complex128], thumb: NDArray[np.complex128]
    ) -> NDArray[np.float64]:
        raise NotImplementedError


class ApertureMatch(_PadsRequirement):
    """Constraint 2: the pads' distance equals the object's width, within a window.

    The window is one-sided, ``[width + low, width + high]``: the pads end just clear of
    the surface, so a grasp never starts with a pad inside the object.

    Args:
        arm: the arm's kinematics.
        width: the object's grasp width [m].
        low, high: the allowed excess [m].
        ranked: rank the hands by their distance from the window and accept the best one
            however far it misses (the article's reading: constraint 2 met as closely as the
            lattice allows); ``False`` fails every hand outside the window.
    """

    name = "aperture equals object width"

    def __init__(
        self,
        arm: Arm,
        width: float,
        low: float = 0.001,
        high: float = 0.004,
        ranked: bool = False,
    ) -> None:
        self.arm, self.width, self.low, self.high = arm, width, low, high
        self.ranked = bool(ranked)

    def _values(
        self, index: NDArray[np.complex128], thumb: NDArray[np.complex128]
    ) -> NDArray[np.float64]:
        excess = np.abs(index - thumb) - self.width
        return np.maximum(0.0, np.maximum(self.low - excess, excess - self.high))


class TravelCost(Cost):
    """Constraints 3 and 6: travel cost (eqs. 3-6) of some joints from the start posture.

    Args:
        joints: Table 1 indices of the joints that count.
        start: start posture [rad], shape (9,).
        expense: expense factors of all nine joints, shape (9,).
        instructed_time: the common time [time units], or ``None`` for eq. 6's optimum.
        name: shown in reports.
    """

    def __init__(
        self,
        joints: Sequence[int],
        start: NDArray[np.float64],
        expense: NDArray[np.float64],
        instructed_time: float | None,
        name: str = "travel cost",
    ) -> None:
        self.joints = np.asarray(joints)
        self.start = np.asarray(start)[self.joints]
        self.k = np.asarray(expense)[self.joints]
        self.time = instructed_time
        self.name = name

    screens = True

    def evaluate(self, postures: NDArray[np.float64]) -> NDArray[np.float64]:
        costs = self._from_table(postures)
        if costs is not None:
            return costs
        alpha = displacement_deg(postures[:, self.joints], self.start)
        return travel_cost(alpha, self.k, self.time)

    def evaluate_rows(
        self, postures: NDArray[np.float64], rows: NDArray[np.int64]
    ) -> NDArray[np.float64]:
        costs = self._from_table(postures, rows)
        if costs is not None:
            return costs
        return self.evaluate(postures[rows])  # each row's value is its own

    def _from_table(
        self, postures: NDArray[np.float64], rows: NDArray[np.int64] | None = None
    ) -> NDArray[np.float64] | None:
        """With an instructed time each joint's cost is a function of its angle alone: for
        a batch of shells, computed once per angle (:func:`prehension.lattice.per_angle`)
        and summed over the joints as :func:`~prehension.costs.travel_cost` sums them
        (:func:`~prehension.costs.row_sums`);
        ``None`` for any other batch, without an instructed time or for 8 joints or more."""
        if self.time is None or len(self.joints) >= SEQUENTIAL_ROW:
            return None
        time = self.time

        def joint_cost(angles: NDArray[np.float64]) -> NDArray[np.float64]:
            alpha = displacement_deg(angles, self.start)
            return joint_costs(alpha, self.k, np.full(len(angles), time))

        costs = lattice.per_angle(postures, self.joints, joint_cost, rows)
        return None if costs is None else row_sums(costs)

    def batch_context(self, postures: NDArray[np.float64]) -> Hashable:
        return ()


class BodyClear(Requirement):
    """Constraint 4: the whole body at its goal overlaps nothing (obstacles, object, itself).

    Args:
        checker: MuJoCo queries for the scene.
        clearance: distance the body must keep [m] (negative: penetration allowed).
        with_object: the object to grasp counts too; ``False`` checks the obstacles and the
            body itself only (the object at the goal is then constraint 1's concern alone).
        obstacle_clearance: distance the body must keep from the obstacles [m] where that
            exceeds ``clearance`` (the digits close and the servos settle at the
            goal; ``PlannerParams.goal_obstacle_clearance``).
    """

    name = "body clear at goal"
    expensive = True

    def __init__(
        self,
        checker: CollisionChecker,
        clearance: float = 0.0005,
        with_object: bool = True,
        obstacle_clearance: float = 0.0,
    ) -> None:
        self.checker = checker
        self.clearance = clearance
        self.with_object = bool(with_object)
        self.obstacle_clearance = obstacle_clearance

    def evaluate(self, postures: NDArray[np.float64]) -> NDArray[np.float64]:
        w, c, oc = self.with_object, self.clearance, self.obstacle_clearance
        if oc <= c or not len(self.checker.scene.obstacle_geoms):
            return np.array([max(0.0, c - self.checker.min_distance(q, w)) for q in postures])
        out = np.empty(len(postures))
        for i, q in enumerate(postures):
            near, obstacles = self.checker.min_distances(q)
            if not w:
                near = self.checker.min_distance(q, False)
            out[i] = max(0.0, c - near, oc - obstacles)
        return out

    def batch_context(self, postures: NDArray[np.float64]) -> Hashable:
        return ()  # one MuJoCo query per posture


class GraspOnTarget(_PadsRequirement):
    """Constraint 5: the wrist placed so the pads' midpoint lands on the object's centre.

    For a box or a mesh the pads must also lie along the chosen grasp axis: the pad line's
    angle off ``direction`` counts as a displacement of ``lever`` times that angle.

    Args:
        arm: the arm's kinematics.
        centre: the object's centre, or the grasp axis's grasp point (x, y) [m].
        tolerance: allowed distance [m].
        direction: world angle of the grasp axis [rad] (modulo pi); ``None`` for a round
            object, taken along any line.
        lever: length that turns the pad line's angular error into a distance [m].
        ranked: rank the postures by their distance beyond ``tolerance`` and accept the best
            however far it misses (the article's reading); ``False`` fails them.
    """

    name = "grasp point on object centre"

    def __init__(
        self,
        arm: Arm,
        centre: NDArray[np.float64],
        tolerance: float = 0.002,
        direction: float | None = None,
        lever: float = 0.05,
        ranked: bool = False,
    ) -> None:
        self.arm, self.centre, self.tolerance = arm, np.asarray(centre), tolerance
        self.direction, self.lever = direction, lever
        self.ranked = bool(ranked)

    def _values(
        self, index: NDArray[np.complex128], thumb: NDArray[np.complex128]
    ) -> NDArray[np.float64]:
        err = np.abs(0.5 * (index + thumb) - complex(self.centre[0], self.centre[1]))
        if self.direction is not None:
            # The pad line along the grasp axis (either pad on either face): its angle off
            # the axis, folded to [0, pi/2], weighed as a displacement of the pads at
            # ``lever`` [m] from the grasp point.
            off = np.abs((np.angle(thumb - index) - self.direction + np.pi / 2) % np.pi - np.pi / 2)
            err = err + self.lever * off
        return np.maximum(0.0, err - self.tolerance)


class PointAt(Requirement):
    """The 1995 pointing task's requirement: bring a named contact point to a target.

    Args:
        arm: the arm's kinematics.
        point: one of ``wrist``, ``index_tip``, ``thumb_tip``, ``index_pad``, ``thumb_pad``.
        target: (x, y) [m].
        tolerance: [m].
    """

    POINTS = ("wrist", "index_tip", "thumb_tip", "index_pad", "thumb_pad")
    name = "contact point on target"

    def __init__(
        self, arm: Arm, point: str, target: NDArray[np.float64], tolerance: float = 0.005
    ) -> None:
        from prehension.errors import InvalidInputError

        if point not in self.POINTS:
            raise InvalidInputError("point", f"must be one of {list(self.POINTS)}, got {point!r}")
        self.arm, self.point, self.target, self.tolerance = (
            arm,
            point,
            np.asarray(target),
            tolerance,
        )

    def evaluate(self, postures: NDArray[np.float64]) -> NDArray[np.float64]:
        xy = getattr(self.arm.planar(postures), self.point)
        return np.maximum(0.0, np.linalg.norm(xy - self.target, axis=-1) - self.tolerance)


class MovementClear(Requirement):
    """Constraint 7 / via level (a): the compound movement is clear at g evenly spaced moments.

    A candidate via posture is judged by the movement start -> goal plus start -> via ->
    start (eq. 16).  At each moment the body must keep a clearance of half the largest
    displacement of any joint or tip since the previous moment (so that the movement between
    moments cannot sweep into anything), never less than 0.  A moment that is clear but
    closer than that has its interval examined more finely: the interval is clear when the
    clearances at its two ends add up to the motion between them (no point of the body can
    then reach anything in between), otherwise it is halved at the compound movement's own
    midpoint posture, up to ``refine_depth`` times.  The moment that failed last is checked
    first next time.  Every moment must also lie within the joint ranges: the compound
    movement is not a convex combination of start, goal and via (eq. 16), so it can leave a
    range that all three respect.

    Args:
        checker: MuJoCo queries for the scene.
        arm: the arm's kinematics.
        start, goal: postures [rad], shape (9,).
        moments: g, the number of moments checked.
        max_clearance: cap on the required clearance at a moment [m].
        refine_depth: how many times a tight interval may be halved (0: the moment rule
            alone).
        grip: hold the hand's non-distal parts to the precision grip's clearance from the
            object along the way (:meth:`~prehension.collision.CollisionChecker.min_distance`),
            so that only the pads arrive at it; ``False`` judges the plain geometric distance
            (:meth:`~prehension.collision.CollisionChecker.clearance`).
    """

    name = "movement clear"
    expensive = True

    def __init__(
        self,
        checker: CollisionChecker,
        arm: Arm,
        start: NDArray[np.float64],
        goal: NDArray[np.float64],
        moments: int,
        max_clearance: float = 0.005,
        refine_depth: int = 3,
        grip: bool = False,
    ) -> None:
        self.checker, self.arm = checker, arm
        self.grip = bool(grip)
        self._distance = checker.min_distance if grip else checker.clearance
        self.refine_depth = int(refine_depth)
        self.lower, self.upper = arm.lower, arm.upper
        self.start, self.goal = np.asarray(start), np.asarray(goal)
        self.u = np.arange(1, moments + 1) / moments
        self.main = main_fraction(self.u)[0]
        self.via = via_offset(self.u)[0]
        self.max_clearance = max_clearance
        self.span = self.goal - self.start
        self.reach = arm.distal_reach
        self._main_part = self.start + self.span * self.main[:, None]  # (g, 9)
        # (Each moment's row of the main part, its via weight and its time, for a moment
        # computed alone: :meth:`_moment_shortfall`.)
        self._main_rows = list(self._main_part)
        self._weights = self.via.tolist()
        self._times = self.u.tolist()
        self._main_high = self._main_part.max(axis=0)
        self._main_low = self._main_part.min(axis=0)
        self._bump_high = float(self.via.max())
        self.killer = moments - 1
        self.order = _coarse_to_fine(moments)
        self._order_list: list[int] = self.order.tolist()
        self.moments_checked = 0
        # Each via's verdicts by moment (-1: the ranges), for :meth:`violation`.
        self._known: dict[bytes, dict[int, float]] = {}
        # The last batch of candidates asked about, a copy, and its range bounds.
        self._batch: (
            tuple[
                NDArray[np.float64],
                NDArray[np.float64],
                NDArray[np.bool_],
                NDArray[np.int64],
                NDArray[np.float64],
            ]
            | None
        ) = None
        self._start_clearance = max(0.0, self._distance(self.start))
        self._last_motion: tuple[bytes, float] = (b"", 0.0)

    def postures(self, via: NDArray[np.float64]) -> NDArray[np.float64]:
        """The g moments of the compound movement through ``via``, shape (g, 9)."""
        return np.asarray(self._main_part + (via - self.start) * self.via[:, None])

    def moment(self, via: NDArray[np.float64], i: int) -> NDArray[np.float64]:
        """Posture at moment ``i`` (0 .. g-1; -1 is the start) of the movement through ``via``."""
        if i < 0:
            return self.start
        # (The main part's row plus the via's: the same numbers as the row of postures.)
        return np.asarray(self._main_rows[i] + (via - self.start) * self._weights[i])

    def bound_clearance(self, prev: NDArray[np.float64], q: NDArray[np.float64]) -> float:
        """Cheap, conservative required clearance [m] between two consecutive moments.

        Half of a bound on how far any point of the body moves: each joint's angular step
        times the reach of everything distal to it.
        """
        return min(0.5 * float(np.abs(q - prev) @ self.reach), self.max_clearance)

    def motion(self, prev: NDArray[np.float64], q: NDArray[np.float64]) -> float:
        """How far any point of the body moves between two postures [m], about.

        The largest displacement of any joint, tip or pad (MuJoCo's kinematics), plus the
        thickest capsule's radius times the largest segment rotation.
        """
        # (The last pair's answer is kept: a tight moment asks about its interval's motion
        # twice, for its required clearance and for the interval's first test.)
        ka, kb = prev.tobytes(), q.tobytes()
        key = ka + kb
        last = self._last_motion
        if last[0] == key:
            return last[1]
        move = self.checker.displacement(prev, q, ka, kb)
        # (The largest magnitude of the running sums as their largest or their negated
        # smallest: the same number as NumPy's reduction, for less.)
        sums = np.cumsum(q - prev).tolist()
        turn = max(max(sums), -min(sums))
        value = move + 0.04 * turn
        self._last_motion = (key, value)
        return value

    def exact_clearance(self, prev: NDArray[np.float64], q: NDArray[np.float64]) -> float:
        """Required clearance [m] from the chain's actual motion between two moments: half of
        :meth:`motion`, capped."""
        return min(0.5 * self.motion(prev, q), self.max_clearance)

    def at(self, via: NDArray[np.float64], u: float) -> NDArray[np.float64]:
        """Posture of the compound movement through ``via`` at normalised time ``u``."""
        m, b = compound_weights(u)
        return np.asarray(self.start + self.span * m + (via - self.start) * b)

    def interval_shortfall(
        self,
        via: NDArray[np.float64],
        ua: float,
        qa: NDArray[np.float64],
        da: float,
        ub: float,
        qb: NDArray[np.float64],
        db: float,
        depth: int,
    ) -> float:
        """By how much [m] the interval from ``ua`` to ``ub`` fails to be provably clear
        (<= 0: clear), given the clearances ``da``, ``db`` at its ends; halved ``depth`` times
        at most."""
        short = self.motion(qa, qb) - (da + db)
        if short <= 0.0 or depth <= 0:
            return short
        um = 0.5 * (ua + ub)
        qm = self.at(via, um)
        dm = self._distance(qm)
        if dm < 0.0:
            return -dm
        left = self.interval_shortfall(via, ua, qa, da, um, qm, dm, depth - 1)
        if left > 0.0:
            return left
        return self.interval_shortfall(via, um, qm, dm, ub, qb, db, depth - 1)

    def violation(
        self, via: NDArray[np.float64], outside: float | None = None, key: bytes | None = None
    ) -> float:
        """0 when the movement through ``via`` is clear, else how badly the first failure fails.

        The moments are checked from the one that failed last, then coarse to fine; the first
        failing moment ends the check, and its shortfall in clearance [m] (plus 1 mm, so that
        any failure counts) is the value.  Ranking failing vias by it makes the search prefer
        movements that collide less.  A moment is first held to a cheap, conservative bound on
        the motion since the previous moment (:meth:`bound_clearance`), and only when it fails
        that to the chain's actual motion (:meth:`exact_clearance`), and only when it fails
        that is its interval examined finely (:meth:`interval_shortfall`).  Distances are
        geometric (:meth:`~prehension.collision.CollisionChecker.clearance`).

        Each moment's verdict on a via (clear, or its value) is kept: the via asked about
        again, from whichever moment failed last, asks MuJoCo only about moments not yet
        examined for it, and gets the same answer as if it asked about them all again.
        ``outside``: :meth:`_outside`'s value for ``via`` where the caller already knows it
        (:meth:`_batch_ranges`); ``key``: ``via``'s bytes where the caller already has them.

        Only the moments examined are computed (:meth:`_moment_shortfall`), each bit for bit
        its row of :meth:`postures`: most failing vias fail at the first moment asked about.
        """
        if key is None:
            key = np.asarray(via, dtype=np.float64).tobytes()
        known = self._known.get(key)
        if known is None:
            known = {}
            if len(self._known) < _KNOWN_VIAS:
                self._known[key] = known
        known_outside = known.get(-1)
        if known_outside is None:
            known_outside = known[-1] = self._outside(via) if outside is None else outside
        if known_outside:
            self.moments_checked += 1
            return known_outside
        # The moment that failed last, then the rest coarse to fine (:attr:`order`).
        killer = self.killer
        offset = via - self.start
        value = known.get(killer)
        if value is None:
            value = known[killer] = self._moment_shortfall(via, offset, killer)
        if value:
            self.moments_checked += 1
            return value
        n = 1
        for i in self._order_list:
            if i == killer:
                continue
            n += 1
            value = known.get(i)
            if value is None:
                value = known[i] = self._moment_shortfall(via, offset, i)
            if value:
                self.killer = i
                self.moments_checked += n
                return value
        self.moments_checked += n
        return 0.0

    def _batch_ranges(
        self, vias: NDArray[np.float64]
    ) -> tuple[NDArray[np.bool_], NDArray[np.int64], NDArray[np.float64]]:
        """:meth:`_outside`'s work for every via of ``vias`` (n, 9) at once, row by row the
        same numbers: whether the bound keeps the movement within the ranges for certain
        (n,); for the rest, their row in the third array (else -1), (n,); and how far each
        joint's moments pass its limits at most [rad], (rows, 9)."""
        offset = vias - self.start
        high = self._main_high + np.maximum(offset, 0.0) * self._bump_high
        low = self._main_low + np.minimum(offset, 0.0) * self._bump_high
        inside = np.asarray(
            np.maximum((high - self.upper).max(axis=1), (self.lower - low).max(axis=1))
            <= 1e-9 - 1e-12
        )
        unsure = np.flatnonzero(~inside)
        rows = np.full(len(vias), -1, dtype=np.int64)
        rows[unsure] = np.arange(len(unsure))
        beyond = np.empty((len(unsure), vias.shape[1]))
        for begin in range(0, len(unsure), 128):  # (the moments of 128 vias at a time)
            part = offset[unsure[begin : begin + 128]]
            path = self._main_part[None, :, :] + part[:, None, :] * self.via[None, :, None]
            beyond[begin : begin + len(part)] = np.maximum(
                path - self.upper, self.lower - path
            ).max(axis=1)
        return inside, rows, beyond

    def _outside(self, via: NDArray[np.float64]) -> float:
        """0 when every moment of the movement through ``via`` lies within the joint ranges,
        else 1 mm plus how far past a limit the body would be carried [m]."""
        offset = via - self.start
        # Within the ranges for certain when each joint's extremes over the moments, bounded
        # from the main part's extremes and the largest via weight, keep clear of the limits
        # by more than rounding; only otherwise is every moment examined.
        high = self._main_high + np.maximum(offset, 0.0) * self._bump_high
        low = self._main_low + np.minimum(offset, 0.0) * self._bump_high
        if (
            float(np.maximum(high - self.upper, self.lower - low).max()) > 1e-9 - 1e-12
            and (path := self.postures(via)) is not None
            and (outside := np.maximum(path - self.upper, self.lower - path).max(axis=0)).max()
            > 1e-9
        ):
            return self._carried(outside)
        return 0.0

    def _carried(self, outside: NDArray[np.float64]) -> float:
        """1 mm plus how far the body is carried past the limits by joints that pass them by
        ``outside`` [rad], (9,) [m]."""
        return float(0.001 + np.maximum(outside, 0.0) @ self.reach)

    def _moment_shortfall(
        self, via: NDArray[np.float64], offset: NDArray[np.float64], i: int
    ) -> float:
        """0 when moment ``i`` of the movement through ``via`` (``offset``: ``via`` less the
        start) keeps its required clearance, else the shortfall plus 1 mm [m].

        The moment (and the one before it, where its bound needs it) is computed alone, the
        same numbers as its row of :meth:`postures`; a clearance of at least the cap
        (:attr:`max_clearance`) meets every requirement the rule can make, so the motion
        since the previous moment is asked about only for a moment closer than that.
        """
        clearance, weights, rows = self._distance, self._weights, self._main_rows
        q = rows[i] + offset * weights[i]
        dist = clearance(q)
        if dist >= 0.0:
            if dist >= self.max_clearance:  # (min(bound, cap) <= cap <= dist)
                return 0.0
            prev = rows[i - 1] + offset * weights[i - 1] if i else self.start
            if dist >= min(0.5 * float(np.abs(q - prev) @ self.reach), self.max_clearance):
                return 0.0
            need = self.exact_clearance(prev, q)
            if dist >= need:
                return 0.0
            if self.refine_depth:
                short = self.interval_shortfall(
                    via,
                    self._times[i - 1] if i else 0.0,
                    prev,
                    clearance(prev) if i else self._start_clearance,
                    self._times[i],
                    q,
                    dist,
                    self.refine_depth,
                )
                if short <= 0.0:
                    return 0.0
                need = dist + short
        else:
            need = 0.0
        return float(need - dist + 0.001)

    def check(self, via: NDArray[np.float64]) -> bool:
        """Whether the movement through ``via`` is clear at every moment."""
        return self.violation(via) == 0.0

    def evaluate(self, postures: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.array([self.violation(v) for v in postures])

    def evaluate_at(self, postures: NDArray[np.float64], index: int) -> float:
        # The range bound of every candidate at once, the first time a batch is asked
        # about (kept with a copy of the batch: a row counts only while it is unchanged).
        batch = self._batch
        if batch is None or batch[0] is not postures or batch[1].shape != postures.shape:
            kept = postures.copy()
            batch = self._batch = (postures, kept, *self._batch_ranges(kept))
        via = postures[index]
        key = via.tobytes()
        if batch[1][index].tobytes() != key:  # (a changed row, or only a zero's sign)
            return self.violation(via, key=key)
        if batch[2][index]:
            return self.violation(via, 0.0, key)
        beyond = batch[4][batch[3][index]]
        return self.violation(via, self._carried(beyond) if beyond.max() > 1e-9 else 0.0, key)

    def batch_context(self, postures: NDArray[np.float64]) -> Hashable:
        return ()  # the via's own movement (and the moment that failed last: stateful)

    #: A failing via's value is the shortfall at the first moment found to fail, checked
    #: from the one that failed last (:attr:`killer`); whether a via is clear is not.
    stateful = True

    def snapshot(self) -> object:
        return self.killer

    def restore(self, state: object) -> None:
        self.killer = int(state)  # type: ignore[call-overload]


class ViaCost(Cost):
    """Via level (b): the back-and-forth as cheap as possible (eqs. 3-5, there and back).

    Args:
        start: start posture [rad], shape (9,).
        expense: expense factors, shape (9,).
        time: the common movement time of the main movement [time units].
    """

    name = "via travel cost"

    def __init__(
        self, start: NDArray[np.float64], expense: NDArray[np.float64], time: float
    ) -> None:
        self.start, self.k, self.time = np.asarray(start), np.asarray(expense), time

    screens = True

    def evaluate(self, postures: NDArray[np.float64]) -> NDArray[np.float64]:
        alpha = displacement_deg(postures, self.start)
        return np.asarray(2.0 * travel_cost(alpha, self.k, self.time))

    def evaluate_rows(
        self, postures: NDArray[np.float64], rows: NDArray[np.int64]
    ) -> NDArray[np.float64]:
        return self.evaluate(postures[rows])  # each row's value is its own

    def batch_context(self, postures: NDArray[np.float64]) -> Hashable:
        return ()


def _coarse_to_fine(n: int) -> np.ndarray:
    """Indices 0..n-1 ordered coarse to fine (halving strides), ending with the rest."""
    seen: list[int] = []
    mark = np.zeros(n, dtype=bool)
    stride = 1 << max(0, (n - 1).bit_length())
    while stride >= 1:
        for i in range(stride - 1, n, stride):
            if not mark[i]:
                mark[i] = True
                seen.append(i)
        stride //= 2
    return np.array(seen, dtype=np.int64)


__all__ = [
    "ApertureMatch",
    "BodyClear",
    "Constraint",
    "GraspOnTarget",
    "HandClear",
    "MovementClear",
    "PointAt",
    "TravelCost",
    "ViaCost",
]


#: Near the end of the compound movement the via offset sin^3 and the main movement's
#: remainder (2/3)(pi - t)^3 / pi shrink at the same rate; their ratio tends to 3 pi / 2.
END_RATIO = 1.5 * np.pi


def backout_steps(
    arm: Arm, goal: NDArray[np.float64], heading: NDArray[np.float64], eps: float = 1e-6
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """First-order joint steps at ``goal`` (finite differences of the planar kinematics).

    Args:
        arm: the arm's kinematics.
        goal: the posture [rad], shape (9,).
        heading: unit direction (x, y) in which the hand comes in to the goal.
        eps: finite-difference step [rad].

    Returns:
        The shoulder, elbow and wrist step that backs the grasp point out by 1 m against
        ``heading`` with the hand's orientation kept, shape (3,), and the finger step that
        opens the aperture by 1 m (minimum norm), shape (6,).
    """
    arm_j, fing_j = list(ARM_JOINTS), list(FINGER_JOINTS)
    jac = np.empty((3, 3))
    base = arm.grasp_point(goal)
    for c, j in enumerate(arm_j):
        dq = goal.copy()
        dq[j] += eps
        jac[:2, c] = (arm.grasp_point(dq) - base) / eps
        jac[2, c] = 1.0
    w_arm = np.linalg.lstsq(jac, np.array([-heading[0], -heading[1], 0.0]), rcond=None)[0]
    grad = np.empty(len(fing_j))
    a0 = float(arm.aperture(goal))
    for c, j in enumerate(fing_j):
        dq = goal.copy()
        dq[j] += eps
        grad[c] = (float(arm.aperture(dq)) - a0) / eps
    return w_arm, grad / max(float(grad @ grad), 1e-12)


def approach_vias(
    arm: Arm,
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    backoffs: Sequence[float] = (0.02, 0.04, 0.07),
    openings: Sequence[float] = (0.01, 0.02, 0.035),
) -> NDArray[np.float64]:
    """Via postures that make the hand's final approach a straight, open-handed one.

    Near its end the compound movement approaches the goal along
    ``-(goal - start) + (3 pi / 2)(via - start)`` in joint space.  Choosing that direction as
    ``w``, a joint-space motion that backs the grasp point out along the hand's axis by
    ``backoff`` [m] (hand orientation kept) while opening the aperture by ``opening`` [m],
    gives ``via = start + (goal - start + w) / (3 pi / 2)``: the hand comes in along its own
    axis with the fingers wider than the object, the way people grasp.  These are candidates
    for via retrieval, judged by the via hierarchy like any stored via.

    Returns:
        Candidate vias within the joint limits, shape (len(backoffs) * len(openings), 9).
    """
    arm_j = list(ARM_JOINTS)
    fing_j = list(FINGER_JOINTS)
    pts = arm.planar(goal)
    heading = np.array([np.cos(pts.hand_angle), np.sin(pts.hand_angle)])
    w_arm, w_f = backout_steps(arm, goal, heading)
    out = []
    for b in backoffs:
        for o in openings:
            w = np.zeros(9)
            w[arm_j] = b * w_arm
            w[fing_j] = o * w_f
            out.append(arm.clip(start + (goal - start + w) / END_RATIO))
    return np.array(out)


def repelled_via(
    clear: MovementClear,
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    iterations: int = 25,
    eps: float = 1e-4,
    via: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """A via posture pushed away from what the compound movement runs into.

    From the start (or ``via``), repeatedly take the moment at which the movement fails,
    ask MuJoCo for the clearance there and at postures one ``eps`` [rad] away along each
    joint (a numerical gradient of the distance), and move the via so that this moment
    clears by its required margin plus 1 mm: the via's influence at moment ``u`` is
    ``sin^3(pi u)`` (eq. 14), so the via moves by the posture change divided by it.  A
    candidate for via retrieval, judged by the via hierarchy like any stored via (and then
    improved by diffusion).
    """
    via = clear.start.copy() if via is None else via.copy()
    for _ in range(iterations):
        if clear.violation(via) == 0.0:
            break
        i = clear.killer
        q = clear.moment(via, i)
        if clear.grip:
            distance = clear._distance
            dist = distance(q)
            grad = np.empty(len(q))
            for j in range(len(q)):
                dq = q.copy()
                dq[j] += eps
                grad[j] = (distance(dq) - dist) / eps
        else:  # the same numbers, without the turns that cannot change the distance
            dist, grad = clear.checker.clearance_gradient(q, eps)
        norm2 = float(grad @ grad)
        weight = float(clear.via[i])
        if norm2 < 1e-12 or weight < 1e-3:
            break
        need = clear.exact_clearance(clear.moment(via, i - 1), q) + 0.001
        step = (need - dist) * grad / norm2 / weight
        # (np.clip's numbers, from the two elementwise bounds: cheaper for one posture.)
        via = np.minimum(np.maximum(via + np.minimum(np.maximum(step, -0.3), 0.3), lower), upper)
    return via
