"""dm_control tasks, a composer entity for the arm, and the planner as a policy."""

from prehension.tasks.entity import ArmEntity, ArmObservables
from prehension.tasks.grasp import (
    ALL_TASKS,
    SUITE,
    Grasp,
    GraspObstacle,
    Layout,
    Physics,
    ReachBehind,
    load,
)
from prehension.tasks.policy import EpisodeResult, GripParams, PlannerPolicy

__all__ = [
    "ALL_TASKS",
    "SUITE",
    "ArmEntity",
    "ArmObservables",
    "EpisodeResult",
    "GripParams",
    "PlannerPolicy",
    "Grasp",
    "GraspObstacle",
    "Layout",
    "Physics",
    "ReachBehind",
    "load",
]
