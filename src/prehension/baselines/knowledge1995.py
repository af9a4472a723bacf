"""The knowledge model of Rosenbaum, Loukopoulos, Meulenbroek, Vaughan & Engelbrecht (1995),
as summarised in Rosenbaum et al. (2001), equations 1 and 7-10.

Every stored posture ``p`` gets a total cost ``C_p = w_s S_p / MaxS + w_v V_p / MaxV``
(``w_s + w_v = 1``): ``S_p`` its spatial error (the contact point's distance from the target),
``V_p`` its travel cost from the start (eqs. 3-6), ``MaxS``/``MaxV`` the largest over the store.
The goal is the Gaussian-weighted mean of the stored postures, weights
``exp(-C_p^2 / (2 sigma^2))`` with ``mu = 0`` and ``sigma = min_p C_p``.  A weighted mean can
miss the target (the convex hull problem), so feedforward correction follows: while the goal's
contact point misses by more than the tolerance, a virtual target is put on the far side of the
real target at half the miss distance (``T' = T + (T - P) / 2``, with ``P`` the last contact
point) and the weighted mean recomputed against it.  The movement is the straight joint-space
one on the 1995 profile (eqs. 11-13).

Learning (our reading of "cumulative strength"): each stored posture has a strength; after
every task it becomes ``decay * strength + w_p / sum(w)`` (the normalised weight it received,
whether or not it was adopted); a posture whose strength falls below ``threshold`` is replaced
by a new random posture within the limits, with the initial strength.  The initial strength is
the steady state of an average posture, ``1 / (m (1 - decay))``, and the threshold a fraction
of it, so a posture never used is forgotten after about ``log(threshold_fraction) / log(decay)``
tasks (58 with the defaults).

Two tasks:

* :meth:`Knowledge1995.point`: any contact point of :class:`~prehension.goal_requirements.PointAt`
  (wrist, tips, pads) to a target location, the 1995 pointing task;
* :meth:`Knowledge1995.plan`: the grasp, adapted: two contact points, each pad to its side of
  the object (:func:`~prehension.baselines.base.pad_targets`, on the candidate's own pad line),
  ``S_p`` the sum of the two pads' distances; feedforward correction shifts each pad's target by
  half its miss, on the far side.  The 1995 model has no obstacles and no collision checks.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from prehension import validation as v
from prehension.baselines.base import BaselinePlan, BaselinePlanner, pad_targets
from prehension.costs import displacement_deg, travel_cost
from prehension.goal_requirements import PointAt
from prehension.model import Arm
from prehension.movement import SECONDS_PER_UNIT, Trajectory
from prehension.scene import Scene


class Knowledge1995(BaselinePlanner):
    """The 1995 knowledge model: Gaussian-weighted stored postures and feedforward correction.

    Args:
        rng: seeded generator (the initial store and the postures that replace forgotten ones).
        arm: the arm whose limits bound the stored postures (default: ``models/scene.xml``).
        memory: number of stored postures m, in [1, 100000].
        spatial_weight: w_s, in [0, 1]; w_v = 1 - w_s.
        expense: expense factors of the nine joints, each in (0, 100].
        instructed_time: movement time [time units] (also the time of the travel cost).
        seconds_per_unit: [s] per time unit.
        tolerance: the contact point's allowed distance from the target [m] (for the grasp:
            the sum over both pads).
        max_cycles: feedforward correction cycles at most, in [0, 1000].
        decay: strength kept from one task to the next, in (0, 1).
        threshold_fraction: forgetting threshold as a fraction of the initial strength, (0, 1).
        correction: ``"article"``: each virtual target is ``T + (T - P) / 2`` from the last
            contact point ``P`` (the article's wording); ``"cumulative"``: the virtual target
            keeps moving, ``T'_{k+1} = T'_k + (T - P_k) / 2``, which converges where the
            article's rule stalls (the mean of many postures undershoots by more than 1/3).
    """

    name = "knowledge1995"

    def __init__(
        self,
        rng: np.random.Generator,
        arm: Arm | None = None,
        memory: int = 1000,
        spatial_weight: float = 0.9,
        expense: tuple[float, ...] = (1.0,) * 9,
        instructed_time: float = 100.0,
        seconds_per_unit: float = SECONDS_PER_UNIT,
        tolerance: float = 0.004,
        max_cycles: int = 30,
        decay: float = 0.95,
        threshold_fraction: float = 0.05,
        correction: str = "cumulative",
    ) -> None:
        self.rng = rng
        self.arm = Arm.load() if arm is None else arm
        self.memory = v.integer("memory", memory, 1, 100_000)
        self.w_s = v.in_range("spatial_weight", spatial_weight, 0.0, 1.0)
        k = v.vector("expense", expense, 9)
        for i, x in enumerate(k):
            v.in_range(f"expense[{i}]", x, 0.0, 100.0, low_open=True)
        self.expense = k
        self.instructed_time = v.positive("instructed_time", instructed_time, unit="time units")
        self.seconds_per_unit = v.positive("seconds_per_unit", seconds_per_unit, unit="s")
        self.tolerance = v.in_range("tolerance", tolerance, 0.0, 0.1, unit="m", low_open=True)
        self.max_cycles = v.integer("max_cycles", max_cycles, 0, 1000)
        self.decay = v.in_range("decay", decay, 0.0, 1.0, low_open=True)
        if self.decay >= 1.0:
            raise v.InvalidInputError("decay", f"must be in (0, 1), got {decay}")
        self.threshold_fraction = v.in_range(
            "threshold_fraction", threshold_fraction, 0.0, 1.0, low_open=True
        )
        if correction not in ("article", "cumulative"):
            raise v.InvalidInputError(
                "correction", f"must be 'article' or 'cumulative', got {correction!r}"
            )
        self.correction = correction
        self.initial_strength = 1.0 / (self.memory * (1.0 - self.decay))
        self.store = rng.uniform(self.arm.lower, self.arm.upper, size=(self.memory, 9))
        self.strength = np.full(self.memory, self.initial_strength)
        self.forgotten = 0

    # -- the model ---------------------------------------------------------------------------
    def _weighted_goal(
        self, start: NDArray[np.float64], spatial: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Eqs. 7-10: the Gaussian-weighted mean of the store and the normalised weights."""
        V = travel_cost(displacement_deg(self.store, start), self.expense, self.instructed_time)
        max_s = max(float(spatial.max()), 1e-12)
        max_v = max(float(V.max()), 1e-12)
        C = self.w_s * spatial / max_s + (1.0 - self.w_s) * V / max_v
        sigma = max(float(C.min()), 1e-12)
        w = np.exp(-(C**2) / (2.0 * sigma**2))
        w = w / w.sum()
        return np.asarray(w @ self.store), np.asarray(w)

    def _learn(self, weights: NDArray[np.float64]) -> None:
        self.strength = self.decay * self.strength + weights
        weak = self.strength < self.threshold_fraction * self.initial_strength
        n = int(weak.sum())
        if n:
            self.store[weak] = self.rng.uniform(self.arm.lower, self.arm.upper, size=(n, 9))
            self.strength[weak] = self.initial_strength
            self.forgotten += n

    def _solve(
        self,
        start: NDArray[np.float64],
        spatial: Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]],
        miss: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    ) -> tuple[NDArray[np.float64], float, int, NDArray[np.float64]]:
        """Weighted goal plus feedforward correction.

        ``spatial(postures, shift)`` is S_p against the targets shifted by ``shift``; ``miss(q)``
        is the target minus the contact point(s) at ``q`` (shape like ``shift``).
        Returns the goal, its spatial error [m], the correction cycles and the weights.
        """
        shift = np.zeros_like(miss(start))
        goal, w = self._weighted_goal(start, spatial(self.store, shift))
        best = (goal, float(np.linalg.norm(miss(goal), axis=-1).sum()), 0, w)
        cycles = 0
        while best[1] > self.tolerance and cycles < self.max_cycles:
            cycles += 1
            # The far side of the target, half the miss away (from the target or, cumulative,
            # from the last virtual target).
            half = 0.5 * miss(goal)
            shift = shift + half if self.correction == "cumulative" else half
            goal, w = self._weighted_goal(start, spatial(self.store, shift))
            err = float(np.linalg.norm(miss(goal), axis=-1).sum())
            if err < best[1]:
                best = (goal, err, cycles, w)
        return best[0], best[1], cycles, best[3]

    def _result(
        self,
        start: NDArray[np.float64],
        goal: NDArray[np.float64],
        err: float,
        cycles: int,
        weights: NDArray[np.float64],
        t0: float,
    ) -> BaselinePlan:
        self._learn(weights)
        ok = err <= self.tolerance
        traj = Trajectory.direct(
            start, goal, self.instructed_time, self.seconds_per_unit, profile="1995"
        )
        return BaselinePlan(
            model=self.name,
            feasible=ok,
            reason=""
            if ok
            else f"feedforward correction: contact point still {1000 * err:.1f} mm off after "
            f"{cycles} cycles (tolerance {1000 * self.tolerance:.1f} mm)",
            start=start.copy(),
            goal=goal,
            via=start.copy(),
            trajectory=traj,
            planning_s=time.perf_counter() - t0,
            diagnostics={
                "spatial_error_m": err,
                "correction_cycles": float(cycles),
                "effective_postures": float(1.0 / np.sum(weights**2)),
                "forgotten": float(self.forgotten),
            },
        )

    # -- tasks ----------------------------------------------------------------------------
    def point(
        self, start: NDArray[np.float64], point: str, target: NDArray[np.float64]
    ) -> BaselinePlan:
        """The 1995 pointing task: bring contact point ``point`` (a
        :class:`~prehension.goal_requirements.PointAt` name) to ``target`` (x, y) [m] from
        ``start``."""
        t0 = time.perf_counter()
        start = v.vector("start", start, 9)
        tgt = v.vector("target", target, 2)
        PointAt(self.arm, point, tgt)  # validates the point's name

        def spatial(q: NDArray[np.float64], shift: NDArray[np.float64]) -> NDArray[np.float64]:
            return PointAt(self.arm, point, tgt + shift, tolerance=0.0).evaluate(q)

        def miss(q: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.asarray(tgt - getattr(self.arm.planar(q), point))

        goal, err, cycles, w = self._solve(start, spatial, miss)
        return self._result(start, goal, err, cycles, w, t0)

    def plan(self, scene: Scene, goal: NDArray[np.float64] | None = None) -> BaselinePlan:
        """The grasp, adapted: each pad to its side of the object (``goal`` ignored)."""
        t0 = time.perf_counter()
        arm = self.arm
        centre, width = scene.target.centre, float(scene.target.width)
        start = scene.start.copy()

        def spatial(q: NDArray[np.float64], shift: NDArray[np.float64]) -> NDArray[np.float64]:
            pts = arm.planar(q)
            ti, tt = pad_targets(arm, q, centre, width)
            return np.asarray(
                np.linalg.norm(pts.index_pad - (ti + shift[0]), axis=-1)
                + np.linalg.norm(pts.thumb_pad - (tt + shift[1]), axis=-1)
            )

        def miss(q: NDArray[np.float64]) -> NDArray[np.float64]:
            pts = arm.planar(q)
            ti, tt = pad_targets(arm, q, centre, width)
            return np.stack((ti - pts.index_pad, tt - pts.thumb_pad))

        g, err, cycles, w = self._solve(start, spatial, miss)
        if not math.isfinite(err):
            err = math.inf
        return self._result(start, g, err, cycles, w, t0)
