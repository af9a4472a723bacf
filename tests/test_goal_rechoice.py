"""Hand re-choice and the goal's clearance from obstacles, on cluttered scenes."""

from __future__ import annotations

import numpy as np

from prehension.collision import CollisionChecker
from prehension.measures import physics_summary
from prehension.planner import Planner, PlannerParams
from prehension.scene import Box, Cylinder, compose
from prehension.simulate import replay


def _walled_in():  # type: ignore[no-untyped-def]
    """A 7.5 cm cylinder with a post and two boxes beside it, the hand starting folded in:
    the first hand the hierarchy picks leaves no clear arm posture on the object."""
    return compose(
        Cylinder(pos=(-0.07346, 0.35986), diameter=0.07515),
        [
            Cylinder(pos=(0.0, 0.32802), diameter=0.03256),
            Box(pos=(0.04073, 0.29908), size=(0.04423, 0.03985, 0.09), yaw=0.21427),
            Box(pos=(0.09734, 0.34423), size=(0.02169, 0.04404, 0.09), yaw=2.97788),
        ],
        start=np.array(
            [0.11194, 2.05735, 0.15210, 0.76261, 0.35124, 0.61247, 0.18493, -0.39245, -0.37279]
        ),
    )


def _box_beside():  # type: ignore[no-untyped-def]
    """A 5.7 cm cylinder with a box just beside the thumb's side of the grasp."""
    return compose(
        Cylinder(pos=(0.27666, 0.36244), diameter=0.05726),
        [Box(pos=(0.29510, 0.28927), size=(0.03040, 0.03421, 0.09), yaw=0.40627)],
        start=np.array(
            [0.52177, 2.64452, -0.01454, 0.68487, 0.02591, 0.46433, 0.25678, -0.10831, -0.62566]
        ),
    )


def test_hand_rechoice_finds_a_grasp_the_first_hand_cannot_reach() -> None:
    scene = _walled_in()
    without = Planner(PlannerParams(hand_retries=0), rng=np.random.default_rng(61)).plan(scene)
    assert not without.feasible and without.reason.startswith("arm:")
    plan = Planner(PlannerParams(), rng=np.random.default_rng(61)).plan(scene)
    assert plan.feasible, plan.reason
    assert abs(plan.aperture_error - 0.0025) < 0.0016  # inside the aperture window
    assert plan.grasp_point_error <= 0.002
    assert physics_summary(replay(scene, plan.trajectory))["ok"]


def test_goal_keeps_its_clearance_from_obstacles_and_the_grip_closes_clean() -> None:
    scene = _box_beside()
    params = PlannerParams()
    plan = Planner(params, rng=np.random.default_rng(156)).plan(scene)
    assert plan.feasible, plan.reason
    checker = CollisionChecker(scene, grip_clearance=params.grip_clearance)
    near, rest = checker.min_distances(plan.goal)
    assert rest >= params.goal_obstacle_clearance - 1e-9
    assert near >= params.goal_clearance - 1e-9
    summary = physics_summary(replay(scene, plan.trajectory))
    assert summary["object_moved_before_contact_mm"] < 2.0
    assert summary["ok"]


def test_obstacle_clearance_is_the_goal_clearance_when_not_larger() -> None:
    scene = _box_beside()
    checker = CollisionChecker(scene)
    from prehension.grasp import BodyClear

    q = scene.start
    near, rest = checker.min_distances(q)
    assert near == checker.min_distance(q)
    # The obstacles alone, not the body itself (the margin when none is within it).
    assert rest >= checker.min_distance(q, False) or rest == checker.margin
    plain = BodyClear(checker, 0.0005).evaluate(q[None, :])
    same = BodyClear(checker, 0.0005, obstacle_clearance=0.0002).evaluate(q[None, :])
    assert np.array_equal(plain, same)
    wide = BodyClear(checker, 0.0005, obstacle_clearance=0.05).evaluate(q[None, :])
    assert wide[0] == max(0.0, 0.0005 - near, 0.05 - rest) > 0.0


def test_batched_hand_refinement_matches_the_single_one() -> None:
    from prehension.model import Arm
    from prehension.refine import refine_hand, refine_hands

    arm = Arm.load()
    pool = np.random.default_rng(0).uniform(arm.lower, arm.upper, (60, 9))
    refined, converged = refine_hands(arm, pool, 0.05)
    assert converged.any()
    for row, q, ok in zip(pool, refined, converged, strict=True):
        single = refine_hand(arm, row, 0.05)
        assert (single is None) == (not ok)
        if single is not None:
            np.testing.assert_allclose(q, single, atol=1e-9)
            assert abs(float(arm.aperture(q)) - 0.05) <= 1e-4
