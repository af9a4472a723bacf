"""Cascades of compound movements through intermediate postures, planned and replayed."""

from __future__ import annotations

import numpy as np
import pytest

from prehension.cascade import CascadeTrajectory, pre_grasps
from prehension.errors import InvalidInputError
from prehension.measures import physics_summary
from prehension.model import Arm
from prehension.movement import Trajectory
from prehension.planner import ARTICLE_SETTINGS, Planner, PlannerParams
from prehension.scene import Cylinder, compose
from prehension.simulate import replay

#: A start with the forearm reaching out to the right, a 2 cm post behind the elbow and the
#: object far to the left: no single via posture clears the movement.
START_DEG = [-17.077, 45.686, 28.976, 44.914, 30.171, 14.825, 31.933, -5.908, -38.207]


def _scene():  # type: ignore[no-untyped-def]
    return compose(
        Cylinder(pos=(-0.2297, 0.466), diameter=0.0449),
        [Cylinder(pos=(0.412, 0.292), diameter=0.021)],
        start=np.radians(START_DEG),
    )


def test_scene_that_needs_a_cascade_is_grasped_in_physics() -> None:
    scene = _scene()
    single = Planner(PlannerParams(cascade_segments=1), rng=np.random.default_rng(6)).plan(scene)
    assert not single.feasible
    assert single.reason.startswith("movement clear")
    planner = Planner(PlannerParams(), rng=np.random.default_rng(6))
    plan = planner.plan(scene)
    assert plan.feasible, plan.reason
    assert 2 <= len(plan.segments) <= PlannerParams().cascade_segments
    assert plan.via_source == "cascade"
    traj = plan.trajectory
    assert isinstance(traj, CascadeTrajectory) and isinstance(traj, Trajectory)
    # Segments back to back: each starts where the last ended, at rest.
    for a, b in zip(plan.segments, plan.segments[1:], strict=False):
        np.testing.assert_array_equal(a.goal, b.start)
    np.testing.assert_allclose(traj.position(0.0), plan.start)
    np.testing.assert_allclose(traj.position(traj.duration), plan.goal)
    first = plan.segments[0].movement_time * traj.seconds_per_unit
    np.testing.assert_allclose(traj.position(first), plan.segments[0].goal, atol=1e-12)
    assert np.abs(traj.velocity(first)).max() < 1e-9
    # Dense re-check of the whole cascade: nothing penetrates (the pads' final touch aside).
    assert planner.recheck(scene, plan).min_distance > -0.0005
    phys = physics_summary(replay(scene, traj))
    assert phys["ok"], phys


def test_cascade_trajectory_derivatives_match_its_positions() -> None:
    arm = Arm.load()
    a, b, c = arm.home, arm.home + 0.2, arm.home + np.linspace(-0.1, 0.3, 9)
    traj = CascadeTrajectory.of([Trajectory(a, b, a + 0.05, 60.0), Trajectory(b, c, b, 40.0)])
    assert traj.movement_time == 100.0 and traj.has_via
    t = np.linspace(0.01, traj.duration - 0.01, 400)
    h = 1e-6
    num = (traj.position(t + h) - traj.position(t - h)) / (2 * h)
    np.testing.assert_allclose(traj.velocity(t), num, atol=1e-5)
    numa = (traj.velocity(t + h) - traj.velocity(t - h)) / (2 * h)
    np.testing.assert_allclose(traj.acceleration(t), numa, atol=1e-3)


def test_pre_grasp_backs_the_hand_out_across_the_pad_line() -> None:
    arm = Arm.load()
    goal = arm.home.copy()
    pts = arm.planar(goal)
    line = np.asarray(pts.thumb_pad) - np.asarray(pts.index_pad)
    line /= np.linalg.norm(line)
    towards_wrist = np.asarray(pts.wrist) - arm.grasp_point(goal)
    # The arm's part alone (fingers kept): the grasp point backs out across the pad line.
    for q, back in zip(pre_grasps(arm, goal, opening=0.0), (0.03, 0.06, 0.1), strict=True):
        moved = arm.grasp_point(q) - arm.grasp_point(goal)
        assert float(np.linalg.norm(moved)) == pytest.approx(back, rel=0.2)
        if back < 0.05:  # across the pad line (first-order steps: nearly so only near the goal)
            assert abs(float(moved @ line)) < 0.15 * back
        assert float(moved @ towards_wrist) > 0  # the way the hand came in
        assert float(arm.planar(q).hand_angle) == pytest.approx(float(pts.hand_angle), abs=0.02)
    # With the opening, the hand is wider than at the goal.
    for q in pre_grasps(arm, goal):
        assert float(arm.aperture(q)) > float(arm.aperture(goal)) + 0.01


def test_cascade_segments_is_a_validated_parameter_off_in_the_article_preset() -> None:
    assert ARTICLE_SETTINGS["cascade_segments"] == 1
    assert PlannerParams.article().cascade_segments == 1
    assert PlannerParams().cascade_segments > 1
    with pytest.raises(InvalidInputError, match="cascade_segments"):
        PlannerParams(cascade_segments=0)


def test_tucked_postures_move_one_way_at_a_time_with_the_arm_drawn_in() -> None:
    from prehension.cascade import tucked

    arm = Arm.load()
    start = np.radians([80.0, 30.0, 0.0, 40.0, 5.0, 15.0, 20.0, -15.0, -30.0])
    goal = np.radians([-15.0, 110.0, 5.0, 45.0, 25.0, 20.0, 25.0, -15.0, -20.0])
    hand = pre_grasps(arm, goal)[-1]
    out = tucked(arm, start, goal, hand)
    assert out.shape == (12, 9)
    assert np.array_equal(out[:, 3:], np.repeat(hand[None, 3:], 12, axis=0))
    for q in out:
        assert q[0] in (start[0], goal[0]) and q[2] in (start[2], goal[2])
        assert q[1] <= arm.upper[1]
    drawn = out[out[:, 1] > max(start[1], goal[1])]
    assert len(drawn) == 8  # half-way and nine tenths to the flexion limit, per corner
    # The corners: start's shoulder with the goal's elbow, and the goal's with the start's.
    assert any(q[0] == start[0] and q[1] == goal[1] for q in out)
    assert any(q[0] == goal[0] and q[1] == start[1] for q in out)
