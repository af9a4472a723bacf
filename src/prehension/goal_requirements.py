"""Requirements on the goal posture: the hand's (article constraints 1, 2 and 5), the whole
body's (constraint 4) and the 1995 pointing task's.

The hand's goal is found before the arm's (constraints 1-3 act on the digits, 4-6 on
shoulder, elbow and wrist; the costs, constraints 3 and 6, are
:class:`prehension.costs.TravelCost`).  Collision levels ask MuJoCo
(:mod:`prehension.collision`); the others use the article's planar forward kinematics
(equation 2, :meth:`prehension.model.Arm.planar`), the pads computed once per batch
(:mod:`prehension.pads_memo`).
"""

from __future__ import annotations

from collections.abc import Hashable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from prehension.collision import CollisionChecker, posture_key
from prehension.constraints import Requirement
from prehension.model import Arm
from prehension.pads_memo import batch_pads, pads_context, row_pads, rows_pads

#: Lazy hand checks of a batch that place the object for their candidate alone; later ones
#: use the placements of the whole batch (:meth:`HandClear.evaluate_at`).
_ROWS_ALONE = 8

#: ... or, in a larger batch (many shells judged at once), one check per this many rows.
_ROWS_PER_CALL = 256

#: Answers a collision level keeps by their questions (emptied when full).
_MEMO_SIZE = 8192

#: The hand checks' misses [m] by the hand's posture bytes and the object's placement
#: (x [m], y [m], yaw [rad]): :class:`HandClear`'s ``memo``.
HandChecks = dict[tuple[bytes, float, float, float], float]


def _remember(memo: dict[Any, float], key: Hashable, value: float) -> float:
    """``value``, stored in ``memo`` under ``key`` (the memo emptied first once it holds
    :data:`_MEMO_SIZE` answers)."""
    if len(memo) >= _MEMO_SIZE:
        memo.clear()
    memo[key] = value
    return value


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
        memo: the misses of earlier checks with the same requirements (``object_axis``,
            ``clearance``, ``offset``, ``either_way`` and ``checker`` alike), by the hand's
            posture and the object's placement, used and extended; default one of its own.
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
        memo: HandChecks | None = None,
    ) -> None:
        self.checker = checker
        self.arm = arm
        # (MuJoCo's answer for one posture and placement never changes: a later round of
        # the same plan asks about the same stored hands again.)
        self.memo: HandChecks = {} if memo is None else memo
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
            index, thumb = batch_pads(self.arm, postures)
        else:
            index, thumb = rows_pads(self.arm, postures, rows)
        mid = 0.5 * (index + thumb)
        line = thumb - index
        yaw = np.angle(line) - self.axis
        xy = np.stack((mid.real, mid.imag), axis=-1)
        if self.offset is not None:  # the grasp point lies off the object's origin
            c, s = np.cos(yaw), np.sin(yaw)
            ox, oy = self.offset
            xy = xy - np.stack((c * ox - s * oy, s * ox + c * oy), axis=-1)
        return xy, yaw

    def _distance(self, q: NDArray[np.float64], x: float, y: float, yaw: float) -> float:
        """The miss of the hand ``q`` with the object placed at ``(x, y)`` [m], turned by
        ``yaw`` [rad] (and the other way round, where that counts too)."""
        key = (q.tobytes(), x, y, yaw)
        memo = self.memo
        known = memo.get(key)
        if known is not None:
            return known
        return _remember(memo, key, self._asked(q, x, y, yaw))

    def _asked(self, q: NDArray[np.float64], x: float, y: float, yaw: float) -> float:
        """:meth:`_distance`, asking MuJoCo."""
        checker = self.checker
        miss = max(0.0, self.clearance - checker.hand_distance(q, x, y, yaw))
        if miss == 0.0 or not self.either_way:
            return miss
        # The other way: the object turned half a turn about the grasp point.
        if self.offset is not None:
            c, s = np.cos(yaw), np.sin(yaw)
            ox, oy = self.offset
            x = float(x + 2.0 * (c * ox - s * oy))
            y = float(y + 2.0 * (s * ox + c * oy))
        turned = max(0.0, self.clearance - checker.hand_distance(q, x, y, yaw + np.pi))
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
            return self._distance(
                postures[index], mid.item(index, 0), mid.item(index, 1), yaw.item(index)
            )
        return self._distance(postures[index], *self._placement(postures, index))

    def _placement(self, postures: NDArray[np.float64], index: int) -> tuple[float, float, float]:
        """:meth:`_placements` of the one row ``index`` (x, y [m], yaw [rad]), bit for bit,
        in floats: the same sums and products of the same numbers, the angles by NumPy's
        own functions."""
        index_pad, thumb_pad = row_pads(self.arm, postures, index)
        mid = 0.5 * (index_pad + thumb_pad)
        line = thumb_pad - index_pad
        yaw = np.arctan2(line.imag, line.real) - self.axis
        x, y = mid.real, mid.imag
        if self.offset is not None:  # the grasp point lies off the object's origin
            c, s = np.cos(yaw), np.sin(yaw)
            ox, oy = self.offset
            x, y = x - (c * ox - s * oy), y - (s * ox + c * oy)
        return float(x), float(y), float(yaw)

    def evaluate(self, postures: NDArray[np.float64]) -> NDArray[np.float64]:
        mid, yaw = self._placements(postures)
        distance = self._distance
        return np.array(
            [distance(q, x, y, w) for q, (x, y), w in zip(postures, mid.tolist(), yaw.tolist())]
        )

    batch_context = pads_context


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
        return self._values(*batch_pads(self.arm, postures))

    batch_context = pads_context

    def evaluate_rows(
        self, postures: NDArray[np.float64], rows: NDArray[np.int64]
    ) -> NDArray[np.float64]:
        return self._values(*rows_pads(self.arm, postures, rows))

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
        # Whether the obstacles' own clearance adds nothing (one distance a posture).
        self._plain = obstacle_clearance <= clearance or not len(checker.scene.obstacle_geoms)
        # The values of the postures asked about, by their bytes (MuJoCo's answer for a
        # posture never changes: a goal search's shells meet some postures again).
        self._memo: dict[bytes, float] = {}

    def miss(self, posture: NDArray[np.float64]) -> float:
        """The value of one posture, shape (9,) [m]: :meth:`evaluate`'s, bit for bit."""
        key = posture_key(posture)
        memo = self._memo
        known = memo.get(key)
        if known is not None:
            return known
        return _remember(memo, key, self._asked(posture))

    def _asked(self, posture: NDArray[np.float64]) -> float:
        """:meth:`miss`, asking MuJoCo."""
        checker = self.checker
        if self._plain:
            return max(0.0, self.clearance - checker.min_distance(posture, self.with_object))
        near, obstacles = checker.min_distances(posture)
        if not self.with_object:
            near = checker.min_distance(posture, False)
        return max(0.0, self.clearance - near, self.obstacle_clearance - obstacles)

    def evaluate(self, postures: NDArray[np.float64]) -> NDArray[np.float64]:
        miss = self.miss
        return np.array([miss(q) for q in postures]).reshape(len(postures))

    def evaluate_at(self, postures: NDArray[np.float64], index: int) -> float:
        return self.miss(postures[index])

    def batch_context(self, postures: NDArray[np.float64]) -> Hashable:
        return ()  # one MuJoCo query per posture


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
