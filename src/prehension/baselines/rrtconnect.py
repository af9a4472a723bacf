"""What a roboticist would use: OMPL's RRTConnect (Kuffner & LaValle 2000) in joint space.

The nine joint angles form a ``RealVectorStateSpace`` bounded by the joint limits; a state is
valid when MuJoCo's contact query finds the body clear of everything
(:meth:`prehension.collision.CollisionChecker.clearance` >= 0); motions are checked at a
resolution of 1% of the space's extent; the goal is a posture (default: the 2001 planner's).
The solution is simplified (OMPL's ``PathSimplifier``: shortcutting and smoothing) and timed
along its joint-space arc by the minimum-jerk fraction
(:meth:`~prehension.baselines.base.PathTrajectory.along_path`).

Seeding: OMPL's random generator is process-wide and can be seeded only before its first
use, so the first plan in a process seeds it from the caller's generator; later plans in the
same process continue that stream.  A fresh process with the same seed repeats a sequence.

Deterministic mode (``max_checks`` given): the search and the simplification end after a
number of MuJoCo validity checks instead of a wall time, and each plan reseeds OMPL's seed
generator from the caller's generator before it builds its planner, so every generator OMPL
makes for that plan (the planner's, its state sampler's, the nearest-neighbour structure's,
the simplifier's) follows from the seed: the same scene, goal and generator state give the
same verdict and path on any machine under any load, whatever ran before in the process.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from prehension import validation as v
from prehension.baselines.base import BaselinePlan, BaselinePlanner, PathTrajectory
from prehension.baselines.posture2001 import goal_2001
from prehension.collision import CollisionChecker
from prehension.errors import PrehensionError
from prehension.movement import SECONDS_PER_UNIT
from prehension.scene import Scene

_SEEDED = False


class MissingDependencyError(PrehensionError, ImportError):
    """An optional package a model needs is not installed (the message names it)."""


def _ompl() -> tuple[Any, Any, Any]:
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise MissingDependencyError(
            "the rrtconnect model needs the OMPL Python bindings: pip install ompl "
            f"(import failed: {exc})"
        ) from exc
    return ob, og, ou


class RRTConnect(BaselinePlanner):
    """OMPL RRTConnect to a goal posture with MuJoCo validity checks and path simplification.

    Args:
        rng: seeded generator: seeds OMPL (see the module note) and finds a 2001 goal when
            none is given.
        solve_time: longest planning time [s], in (0, 600].
        simplify_time: longest simplification time [s], in (0, 600].
        resolution: motion-check resolution as a fraction of the space's extent, (0, 1].
        movement_time: duration [time units].
        seconds_per_unit: [s] per time unit.
        samples: knots of the timed trajectory, in [3, 10000].
        max_checks: ``None`` (default): the search runs for ``solve_time`` and the
            simplification for ``simplify_time``.  Otherwise the deterministic mode (module
            note): the search ends after this many validity checks, in [1, 10**8], and the
            simplification after as many more; both times are then ignored.
    """

    name = "rrtconnect"

    def __init__(
        self,
        rng: np.random.Generator,
        solve_time: float = 5.0,
        simplify_time: float = 1.0,
        resolution: float = 0.01,
        movement_time: float = 100.0,
        seconds_per_unit: float = SECONDS_PER_UNIT,
        samples: int = 81,
        max_checks: int | None = None,
    ) -> None:
        self.rng = rng
        self.solve_time = v.in_range("solve_time", solve_time, 0.0, 600.0, unit="s", low_open=True)
        self.simplify_time = v.in_range(
            "simplify_time", simplify_time, 0.0, 600.0, unit="s", low_open=True
        )
        self.resolution = v.in_range("resolution", resolution, 0.0, 1.0, low_open=True)
        self.movement_time = v.positive("movement_time", movement_time, unit="time units")
        self.seconds_per_unit = v.positive("seconds_per_unit", seconds_per_unit, unit="s")
        self.samples = v.integer("samples", samples, 3, 10_000)
        self.max_checks = (
            None if max_checks is None else v.integer("max_checks", max_checks, 1, 10**8)
        )

    def plan(self, scene: Scene, goal: NDArray[np.float64] | None = None) -> BaselinePlan:
        """Plan a collision-free joint path from the scene's start to ``goal`` [rad], (9,)
        (default: the 2001 planner's goal, timed in ``diagnostics["goal_s"]``).

        Raises:
            MissingDependencyError: the ``ompl`` package is not installed.
        """
        global _SEEDED
        ob, og, ou = _ompl()
        goal_s = 0.0
        if goal is None:
            goal, goal_s, _ = goal_2001(scene, self.rng)
        goal = v.vector("goal", goal, 9)
        seed = int(self.rng.integers(1, 2**31 - 1))
        if self.max_checks is not None:
            # Reseeding after first use is allowed: OMPL logs an error and reseeds its seed
            # generator; every generator made after this (this plan's) follows from the seed.
            ou.setLogLevel(ou.LOG_NONE)
            ou.RNG.setSeed(seed)
            _SEEDED = True
        elif not _SEEDED:
            ou.RNG.setSeed(seed)
            _SEEDED = True
        ou.setLogLevel(ou.LOG_ERROR)
        t0 = time.perf_counter()
        arm = scene.arm
        q0 = scene.start.copy()
        checker = CollisionChecker(scene)
        n = 9
        space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        for i in range(n):
            bounds.setLow(i, float(arm.lower[i]))
            bounds.setHigh(i, float(arm.upper[i]))
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)
        buf = np.empty(n)
        calls = [0]

        def valid(state: Any) -> bool:
            calls[0] += 1
            for i in range(n):
                buf[i] = state[i]
            return bool(checker.clearance(buf) >= 0.0)

        ss.setStateValidityChecker(valid)
        si = ss.getSpaceInformation()
        si.setStateValidityCheckingResolution(self.resolution)
        start, end = space.allocState(), space.allocState()
        for i in range(n):
            start[i] = float(q0[i])
            end[i] = float(goal[i])
        ss.setStartAndGoalStates(start, end)
        ss.setPlanner(og.RRTConnect(si))
        budget = self.max_checks
        if budget is None:
            ss.solve(self.solve_time)
        else:
            ss.solve(ob.PlannerTerminationCondition(lambda: calls[0] >= budget))
        exact = bool(ss.haveExactSolutionPath())
        searched = calls[0]
        reason = ""
        if exact:
            if budget is None:
                ss.simplifySolution(self.simplify_time)
            else:
                limit = searched + budget
                ss.simplifySolution(ob.PlannerTerminationCondition(lambda: calls[0] >= limit))
            path = ss.getSolutionPath()
            states = path.getStates()
            pts = np.array([[s[i] for i in range(n)] for s in states], dtype=np.float64)
            pts[0], pts[-1] = q0, goal
        else:
            within = f"{self.solve_time:g} s" if budget is None else f"{budget} validity checks"
            reason = f"RRTConnect found no path within {within}"
            pts = np.vstack((q0, goal))
        traj = PathTrajectory.along_path(
            pts, self.movement_time, self.seconds_per_unit, samples=self.samples
        )
        return BaselinePlan(
            model=self.name,
            feasible=exact,
            reason=reason,
            start=q0,
            goal=goal.copy(),
            via=q0.copy(),
            trajectory=traj,
            planning_s=time.perf_counter() - t0,
            moments_checked=calls[0],
            diagnostics={
                "goal_s": goal_s,
                "validity_checks": float(calls[0]),
                "search_checks": float(searched),
                "path_states": float(len(pts)),
            },
        )
