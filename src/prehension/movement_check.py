"""The movement check (article constraint 7, via level (a)): the compound movement through
a candidate via posture (eq. 16) clear of everything at g moments, within the joint ranges.

Distances ask MuJoCo (:mod:`prehension.collision`); the moments follow the profiles of
:mod:`prehension.movement`.  The via level's cost, level (b), is
:class:`prehension.costs.ViaCost`; the candidates judged beside the stored vias come from
:mod:`prehension.via_candidates`; the joint-range bounds along the movement are
:mod:`prehension.movement_ranges`.
"""

from __future__ import annotations

import functools
from collections.abc import Hashable
from itertools import accumulate
from operator import mul as _mul
from operator import sub as _sub

import numpy as np
from numpy.typing import NDArray

from prehension.collision import CollisionChecker
from prehension.constraints import Requirement
from prehension.model import Arm
from prehension.movement import compound_weights, main_fraction, via_offset
from prehension.movement_ranges import RangeBound

#: Most via answers a movement check keeps (:meth:`MovementClear.violation`).
_KNOWN_VIAS = 100_000


def _coarse_to_fine(n: int) -> np.ndarray:
    """Indices 0..n-1 ordered coarse to fine (halving strides), ending with the rest."""
    return np.array(_coarse_to_fine_order(n), dtype=np.int64)


@functools.cache
def _coarse_to_fine_order(n: int) -> tuple[int, ...]:
    """:func:`_coarse_to_fine`'s order, made once per number of moments."""
    seen: list[int] = []
    mark = np.zeros(n, dtype=bool)
    stride = 1 << max(0, (n - 1).bit_length())
    while stride >= 1:
        for i in range(stride - 1, n, stride):
            if not mark[i]:
                mark[i] = True
                seen.append(i)
        stride //= 2
    return tuple(seen)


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
        self._reach: list[float] = np.asarray(self.reach, dtype=np.float64).tolist()
        self._main_part = self.start + self.span * self.main[:, None]  # (g, 9)
        # (Each moment's row of the main part, its via weight and its time, for a moment
        # computed alone: :meth:`_moment_shortfall`.)
        self._main_rows = list(self._main_part)
        self._weights = self.via.tolist()
        self._times = self.u.tolist()
        self._via_column = self.via[:, None]
        self.ranges = RangeBound(self._main_part, self.via, self.lower, self.upper, self.reach)
        self.killer = moments - 1
        self.order = _coarse_to_fine(moments)
        self._order_list: list[int] = self.order.tolist()
        self.moments_checked = 0
        # compound_weights by normalised time, for :meth:`at`.
        self._compound: dict[float, tuple[float, float]] = {}
        # Each via's verdicts by moment (-1: the ranges), for :meth:`violation`.
        self._known: dict[bytes, dict[int, float]] = {}
        # The last batch of candidates asked about: the array, its shape, a copy's bytes,
        # each row's range verdict (sure inside; else its row of the bounds), the bounds and
        # the rows less the start, and by moment every row's posture at that moment.
        self._batch: (
            tuple[
                NDArray[np.float64],
                tuple[int, ...],
                bytes,
                list[bool],
                NDArray[np.int64],
                NDArray[np.float64],
                NDArray[np.float64],
                dict[int, NDArray[np.float64]],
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
        # smallest: the same number as NumPy's reduction, for less; the sums added one by
        # one in Python floats, as NumPy's cumulative sum adds them.)
        sums = list(accumulate((q - prev).tolist()))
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
        # (The weights of the few times the interval halvings ask about, kept: the same
        # numbers as computing them again.)
        weights = self._compound.get(u)
        if weights is None:
            weights = self._compound[u] = compound_weights(u)
        m, b = weights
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
        self,
        via: NDArray[np.float64],
        outside: float | None = None,
        key: bytes | None = None,
        offset: NDArray[np.float64] | None = None,
        killer_moment: tuple[int, NDArray[np.float64]] | None = None,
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
        (:meth:`_batch_ranges`); ``key``: ``via``'s bytes where the caller already has them;
        ``offset``: ``via`` less the start, likewise (the same numbers); ``killer_moment``:
        a moment and the via's posture there, likewise (used where that moment is the one
        that failed last).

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
        value = known.get(killer)
        if value:  # (known to fail there: no moment to compute)
            self.moments_checked += 1
            return value
        if offset is None:
            offset = via - self.start
        if value is None:
            q = None
            if killer_moment is not None and killer_moment[0] == killer:
                q = killer_moment[1]
            value = known[killer] = self._moment_shortfall(via, offset, killer, q=q)
            if value:
                self.moments_checked += 1
                return value
        n = 1
        # (The movement's moments all at once, the first time one past the killer is
        # computed: a via clear at the moment that failed last is examined at several.)
        moments = None
        for i in self._order_list:
            if i == killer:
                continue
            n += 1
            value = known.get(i)
            if value is None:
                if moments is None:
                    moments = self._main_part + offset * self._via_column
                value = known[i] = self._moment_shortfall(via, offset, i, moments)
            if value:
                self.killer = i
                self.moments_checked += n
                return value
        self.moments_checked += n
        return 0.0

    def _batch_ranges(
        self, vias: NDArray[np.float64]
    ) -> tuple[NDArray[np.bool_], NDArray[np.int64], NDArray[np.float64]]:
        """The joint-range verdicts of every via of ``vias`` (n, 9) at once
        (:meth:`RangeBound.batch <prehension.movement_ranges.RangeBound.batch>`)."""
        return self.ranges.batch(vias - self.start)

    def _outside(self, via: NDArray[np.float64]) -> float:
        """0 when every moment of the movement through ``via`` lies within the joint ranges,
        else 1 mm plus how far past a limit the body would be carried [m]."""
        return self.ranges.outside(via - self.start)

    def _moment_shortfall(
        self,
        via: NDArray[np.float64],
        offset: NDArray[np.float64],
        i: int,
        moments: NDArray[np.float64] | None = None,
        q: NDArray[np.float64] | None = None,
    ) -> float:
        """0 when moment ``i`` of the movement through ``via`` (``offset``: ``via`` less the
        start) keeps its required clearance, else the shortfall plus 1 mm [m].

        The moment (and the one before it, where its bound needs it) is computed alone, the
        same numbers as its row of :meth:`postures`; a clearance of at least the cap
        (:attr:`max_clearance`) meets every requirement the rule can make, so the motion
        since the previous moment is asked about only for a moment closer than that.
        ``moments``: every moment of the movement (:meth:`postures`), where the caller has
        them; ``q``: the posture at moment ``i``, likewise (the same numbers).
        """
        clearance = self._distance
        if q is None:
            q = self._main_rows[i] + offset * self._weights[i] if moments is None else moments[i]
        dist = clearance(q)
        if dist >= 0.0:
            if dist >= self.max_clearance:  # (min(bound, cap) <= cap <= dist)
                return 0.0
            if not i:
                prev = self.start
            elif moments is None:
                prev = self._main_rows[i - 1] + offset * self._weights[i - 1]
            else:
                prev = moments[i - 1]
            if self._within_bound(dist, q, prev):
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

    def _within_bound(self, dist: float, q: NDArray[np.float64], prev: NDArray[np.float64]) -> bool:
        """Whether ``dist`` (below the cap) meets :meth:`bound_clearance` from ``prev`` to
        ``q``: decided from the bound summed in Python floats where that is off ``dist`` by
        more than any order of summation could move it (nine positive terms: a relative
        1e-15 at most, against the 1e-12 allowed), else from NumPy's own sum."""
        est = 0.5 * sum(map(_mul, map(abs, map(_sub, q.tolist(), prev.tolist())), self._reach))
        if dist > est * (1.0 + 1e-12):
            return True
        if dist < est * (1.0 - 1e-12):
            return False
        return dist >= min(0.5 * float(np.abs(q - prev) @ self.reach), self.max_clearance)

    def check(self, via: NDArray[np.float64]) -> bool:
        """Whether the movement through ``via`` is clear at every moment."""
        return self.violation(via) == 0.0

    def evaluate(self, postures: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.array([self.violation(v) for v in postures])

    def evaluate_at(self, postures: NDArray[np.float64], index: int) -> float:
        # The range bound of every candidate at once, the first time a batch is asked
        # about (kept with a copy of the batch: a row counts only while it is unchanged).
        # (And each row less the start, the same numbers as the row's own subtraction.)
        batch = self._batch
        if batch is None or batch[0] is not postures or batch[1] != postures.shape:
            kept = postures.copy()
            offsets = kept - self.start
            inside, rows, beyond = self.ranges.batch(offsets)
            batch = self._batch = (
                postures,
                postures.shape,
                kept.tobytes(),
                inside.tolist(),
                rows,
                beyond,
                offsets,
                {},
            )
        via = postures[index]
        key = via.tobytes()
        width = len(key)
        if batch[2][index * width : (index + 1) * width] != key:
            return self.violation(via, key=key)  # (a changed row, or only a zero's sign)
        offset = batch[6][index]
        known = self._known.get(key)
        outside: float | None
        if known is not None and -1 in known:  # (its range verdict known: not asked again)
            outside, fails = None, known[-1]
        elif batch[3][index]:
            outside = fails = 0.0
        else:
            beyond = batch[5][batch[4][index]]
            outside = fails = self.ranges.carried(beyond) if beyond.max() > 1e-9 else 0.0
        # The posture at the moment that failed last, where the check will compute it: from
        # that moment of every row at once, the first time a row of the batch needs it (the
        # batch's candidates mostly fail there, the moment the same from one to the next).
        killer = self.killer
        if fails or (known is not None and killer in known):
            return self.violation(via, outside, key, offset)
        at = batch[7].get(killer)
        if at is None:
            at = batch[7][killer] = self._main_rows[killer] + batch[6] * self._weights[killer]
        return self.violation(via, outside, key, offset, (killer, at[index]))

    def batch_context(self, postures: NDArray[np.float64]) -> Hashable:
        return ()  # the via's own movement (and the moment that failed last: stateful)

    #: A failing via's value is the shortfall at the first moment found to fail, checked
    #: from the one that failed last (:attr:`killer`); whether a via is clear is not.
    stateful = True

    def snapshot(self) -> object:
        return self.killer

    def restore(self, state: object) -> None:
        self.killer = int(state)  # type: ignore[call-overload]
