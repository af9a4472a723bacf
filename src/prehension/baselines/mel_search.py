"""Mel's (1990, 1991) search: random small submovements toward the target, with backtracking.

From the current posture, a handful of random joint displacements of a small size are drawn
(each joint uniform within ``+- step * span_j / max span``, the step shrinking with the
remaining error so that the search can home in); the candidates that bring the pads closer
to their targets (:func:`~prehension.baselines.base.grasp_error`: each pad to its side of the
object) are tried best first, and the first that MuJoCo's contact query finds clear
(:meth:`~prehension.collision.CollisionChecker.clearance` >= 0) is taken.  A posture from
which ``tries`` rounds of candidates all fail is a dead end: the search backtracks to the
posture before it.  The search ends when the pads are within ``tolerance`` of their targets
or after ``budget`` rounds.  The path from the start to the final posture, timed along its
joint-space arc by the minimum-jerk fraction, is the movement.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import NDArray

from prehension import validation as v
from prehension.baselines.base import BaselinePlan, BaselinePlanner, PathTrajectory, grasp_error
from prehension.collision import CollisionChecker
from prehension.movement import SECONDS_PER_UNIT
from prehension.scene import Scene


class MelSearch(BaselinePlanner):
    """Random small submovements toward the target, collisions rejected, backtracking.

    Args:
        rng: seeded generator for every random submovement.
        max_step: largest submovement of the widest joint [rad], in (0, 0.5].
        min_step: smallest submovement [rad], in (0, max_step].
        candidates: random submovements drawn per round, in [1, 1000].
        tries: failed rounds at a posture before backtracking from it, in [1, 1000].
        budget: most rounds in all, in [1, 10^6].
        tolerance: summed distance of the pads from their targets that ends the search [m].
        movement_time: duration [time units].
        seconds_per_unit: [s] per time unit.
        samples: knots of the timed trajectory, in [3, 10000].
    """

    name = "mel_search"

    def __init__(
        self,
        rng: np.random.Generator,
        max_step: float = 0.05,
        min_step: float = 0.002,
        candidates: int = 12,
        tries: int = 4,
        budget: int = 4000,
        tolerance: float = 0.004,
        movement_time: float = 100.0,
        seconds_per_unit: float = SECONDS_PER_UNIT,
        samples: int = 81,
    ) -> None:
        self.rng = rng
        self.max_step = v.in_range("max_step", max_step, 0.0, 0.5, unit="rad", low_open=True)
        self.min_step = v.in_range("min_step", min_step, 0.0, self.max_step, low_open=True)
        self.candidates = v.integer("candidates", candidates, 1, 1000)
        self.tries = v.integer("tries", tries, 1, 1000)
        self.budget = v.integer("budget", budget, 1, 1_000_000)
        self.tolerance = v.in_range("tolerance", tolerance, 0.0, 0.1, unit="m", low_open=True)
        self.movement_time = v.positive("movement_time", movement_time, unit="time units")
        self.seconds_per_unit = v.positive("seconds_per_unit", seconds_per_unit, unit="s")
        self.samples = v.integer("samples", samples, 3, 10_000)

    def plan(self, scene: Scene, goal: NDArray[np.float64] | None = None) -> BaselinePlan:
        """Search from the scene's start until the pads reach the object (``goal`` ignored)."""
        t0 = time.perf_counter()
        arm = scene.arm
        checker = CollisionChecker(scene)
        centre, width = scene.target.centre, float(scene.target.width)
        q0 = scene.start.copy()
        scale = arm.span / arm.span.max()
        # Keep 0.2 deg inside the limits so that the spline through the path cannot leave them.
        margin = np.radians(0.2)
        lo = np.minimum(arm.lower + margin, q0)
        hi = np.maximum(arm.upper - margin, q0)

        def error(q: NDArray[np.float64]) -> NDArray[np.float64]:
            return grasp_error(arm, q, centre, width)

        stack = [q0]
        errs = [float(error(q0))]
        fails = [0]
        best_e = errs[0]
        rounds = backtracks = checks = 0
        while rounds < self.budget and errs[-1] > self.tolerance:
            rounds += 1
            q, e = stack[-1], errs[-1]
            step = float(np.clip(e, self.min_step, self.max_step))
            cands = q + self.rng.uniform(-1.0, 1.0, (self.candidates, 9)) * step * scale
            cands = np.clip(cands, lo, hi)
            ce = error(cands)
            moved = False
            for i in np.argsort(ce):
                if ce[i] >= e:
                    break
                checks += 1
                if checker.clearance(cands[i]) >= 0.0:
                    stack.append(cands[i])
                    errs.append(float(ce[i]))
                    fails.append(0)
                    moved = True
                    if ce[i] < best_e:
                        best_e = float(ce[i])
                    break
            if moved:
                continue
            fails[-1] += 1
            if fails[-1] >= self.tries and len(stack) > 1:
                stack.pop()
                errs.pop()
                fails.pop()
                fails[-1] += 1
                backtracks += 1
        reached = errs[-1] <= self.tolerance
        path = np.array(stack)
        reason = (
            ""
            if reached
            else f"no clear submovement brings the pads within {1000 * self.tolerance:.0f} mm "
            f"after {rounds} rounds (best {1000 * best_e:.1f} mm)"
        )
        traj = PathTrajectory.along_path(
            path, self.movement_time, self.seconds_per_unit, samples=self.samples
        )
        return BaselinePlan(
            model=self.name,
            feasible=reached,
            reason=reason,
            start=q0,
            goal=path[-1].copy(),
            via=q0.copy(),
            trajectory=traj,
            planning_s=time.perf_counter() - t0,
            moments_checked=checks,
            diagnostics={
                "rounds": float(rounds),
                "backtracks": float(backtracks),
                "path_postures": float(len(path)),
                "final_error_m": float(errs[-1]),
                "best_error_m": best_e,
                "collision_checks": float(checks),
            },
        )
