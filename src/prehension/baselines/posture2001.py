"""The 2001 posture-based planner behind the common baseline interface.

A thin adapter over :class:`prehension.planner.Planner` (Rosenbaum et al. 2001): the goal and
via postures and the compound movement (eqs. 14-16) are the planner's own.  It also lends its
goal posture to the models that need one (minimum torque change, RRTConnect).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from prehension.baselines.base import BaselinePlan, BaselinePlanner
from prehension.planner import Plan, Planner, PlannerParams
from prehension.scene import Scene


class Posture2001(BaselinePlanner):
    """The article's model (constraint hierarchy, memory, diffusion, via posture).

    Args:
        rng: seeded generator for every random choice of the planner.
        params: the planner's parameters (default: Table 1).
        planner: an existing planner to reuse (its memory and deadlines persist); overrides
            ``params`` and ``rng``.
    """

    name = "posture2001"

    def __init__(
        self,
        rng: np.random.Generator,
        params: PlannerParams | None = None,
        planner: Planner | None = None,
    ) -> None:
        self.planner = planner if planner is not None else Planner(params, rng=rng)
        self.last: Plan | None = None

    def plan(self, scene: Scene, goal: NDArray[np.float64] | None = None) -> BaselinePlan:
        """Plan with the 2001 model (``goal`` is ignored: the model chooses its own)."""
        p = self.planner.plan(scene)
        self.last = p
        return from_plan(p)


def from_plan(p: Plan) -> BaselinePlan:
    """The common-interface view of a 2001 :class:`~prehension.planner.Plan`."""
    return BaselinePlan(
        model=Posture2001.name,
        feasible=p.feasible,
        reason=p.reason,
        start=p.start,
        goal=p.goal,
        via=p.via,
        trajectory=p.trajectory,
        planning_s=p.planning_s,
        moments_checked=p.moments_checked,
        diagnostics={
            "postures_evaluated": float(p.postures_evaluated),
            "collision_queries": float(p.collision_queries),
            "has_via": float(p.trajectory.has_via),
            "travel_cost": float(p.travel_cost),
        },
    )


def goal_2001(scene: Scene, rng: np.random.Generator) -> tuple[NDArray[np.float64], float, bool]:
    """The 2001 planner's goal posture for ``scene`` [rad] (9,), its planning time [s] and
    whether that plan was feasible (a fresh planner with Table 1's parameters)."""
    p = Planner(PlannerParams(), rng=rng).plan(scene)
    return p.goal.copy(), p.planning_s, p.feasible
