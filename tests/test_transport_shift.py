"""The transport's arm goal: the grasp point moves by the displacement asked, from the
solution next to the grasp posture, also where the elbow is nearly stretched; and a grasp
taken with a stretched elbow carries its object through the transport."""

from __future__ import annotations

import numpy as np
import pytest

from prehension.measures import physics_summary
from prehension.model import ARM_JOINTS, Arm
from prehension.movement import Trajectory
from prehension.planner import Planner, PlannerParams
from prehension.scene import Cylinder, Scene, compose, default_scene_spec
from prehension.simulate import ReplayParams, _Replay, replay
from prehension.transport_shift import arm_shift

#: A start posture (Table 1 order) from which the planner reaches the cylinder below with the
#: elbow nearly stretched (0.06 rad from its limit of 0).
STRETCHED_START = (1.867, 1.311, 1.015, 0.762, 0.450, 0.450, 0.331, -0.330, -0.153)

Case = tuple[Scene, np.ndarray, Trajectory]


@pytest.fixture(scope="module")
def stretched() -> Case:
    scene = compose(
        Cylinder(pos=(-0.1119, 0.5203), diameter=0.0639, height=0.09),
        (),
        start=STRETCHED_START,
        object_mass=0.1,
        friction=1.0,
    )
    plan = Planner(PlannerParams(), rng=np.random.default_rng(45)).plan(scene)
    assert plan.feasible, plan.reason
    return scene, plan.goal, plan.trajectory


def _grasp_point_and_angle(arm: Arm, postures: np.ndarray) -> np.ndarray:
    """The grasp point (the pads' midpoint) [m] and the hand angle [rad], (k, 3)."""
    pts = arm.planar(postures)
    mid = 0.5 * (pts.index_pad + pts.thumb_pad)
    return np.concatenate((mid, pts.hand_angle[..., None]), axis=-1)


def _moved(scene: Scene, posture: np.ndarray, arm: np.ndarray) -> np.ndarray:
    q = posture.copy()
    q[list(ARM_JOINTS)] = arm
    f = _grasp_point_and_angle(scene.arm, np.stack((posture, q)))
    return np.asarray(f[1] - f[0])


@pytest.mark.parametrize("disp", [(0.0, -0.05), (0.05, 0.0), (-0.035, -0.035)])
def test_shift_meets_the_displacement_near_a_stretched_elbow(
    stretched: Case, disp: tuple[float, float]
) -> None:
    scene, goal, _ = stretched
    assert goal[1] < 0.15  # the elbow is nearly stretched: the Jacobian nearly singular
    arm, miss = arm_shift(scene.arm, goal, np.array(disp))
    moved = _moved(scene, goal, arm)
    assert np.allclose(moved[:2], disp, atol=1e-4), moved
    assert abs(moved[2]) < 1e-4  # the hand keeps its orientation
    assert miss < 1e-4
    assert scene.arm.in_limits(np.concatenate((arm, goal[3:])))


def test_replay_arm_goal_is_the_solution_next_to_the_grasp(
    stretched: Case,
) -> None:
    """The replay's own transport goal (a plain Newton iteration jumped to the joint limits
    here, 65 cm from the displaced grasp point)."""
    scene, goal, traj = stretched
    run = _Replay(scene, traj, ReplayParams())
    arm = run._arm_shift(goal, np.array([0.0, -0.05]))
    moved = _moved(scene, goal, arm)
    assert np.allclose(moved[:2], (0.0, -0.05), atol=1e-4), moved
    assert np.abs(arm - goal[list(ARM_JOINTS)]).max() < 1.0


def test_unreachable_displacement_reports_its_miss() -> None:
    scene = compose(default_scene_spec())
    plan = Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(scene)
    assert plan.feasible, plan.reason
    # 2 m is beyond the arm's reach: the miss says how far short the hand stops.
    arm, miss = arm_shift(scene.arm, plan.goal, np.array([0.0, 2.0]))
    moved = _moved(scene, plan.goal, arm)
    assert miss == pytest.approx(float(np.hypot(*(np.array([0.0, 2.0]) - moved[:2]))), abs=1e-9)
    assert miss > 1.0


def test_stretched_grasp_carries_its_object(stretched: Case) -> None:
    scene, _, traj = stretched
    s = physics_summary(replay(scene, traj))
    assert s["pads_in_contact_after_close"]
    assert s["transport_slip_mm"] < 10.0, s["transport_slip_mm"]
    assert min(s["grip_force_n"]) > 2.0, s["grip_force_n"]
    assert s["ok"], s


def test_plain_float_features_are_the_arrays_to_rounding() -> None:
    """The Newton steps' one-posture kinematics (Python's complex arithmetic) match
    :meth:`Arm.planar` (NumPy's) to a few units in the last place."""
    from prehension.transport_shift import _SEGMENTS, _features

    arm = compose(default_scene_spec()).arm
    o = arm._complex_offsets
    offsets = tuple(o[name] for name in _SEGMENTS)
    shoulder = complex(*arm.shoulder_xy)
    rng = np.random.default_rng(5)
    q = rng.uniform(arm.lower, arm.upper, size=(500, 9))
    want = _grasp_point_and_angle(arm, q)
    got = np.array([_features(offsets, shoulder, row.tolist()) for row in q])
    assert np.abs(got - want).max() < 1e-15
    assert (got[:, 2] == want[:, 2]).all()  # the hand angle: the same sums


def test_plain_float_solve_is_numpys_to_rounding() -> None:
    from prehension.transport_shift import _solve3

    rng = np.random.default_rng(6)
    for _ in range(200):
        a = rng.normal(size=(3, 3))
        a = a @ a.T + 1e-6 * np.eye(3)  # the damped normal matrix's kind
        b = rng.normal(size=3)
        got = np.array(_solve3(a.tolist(), b.tolist()))
        want = np.linalg.solve(a, b)
        assert np.allclose(got, want, rtol=1e-9, atol=1e-12)


def test_shift_converges_on_reachable_displacements() -> None:
    """From grasp-like postures, every displacement the arm can make is met to the
    Newton steps' tolerance, with the hand's angle kept and the joints in range."""
    scene = compose(default_scene_spec())
    arm = scene.arm
    rng = np.random.default_rng(8)
    met = 0
    for _ in range(60):
        posture = np.array(scene.start) + rng.uniform(-0.3, 0.3, 9)
        posture = np.clip(posture, arm.lower + 0.05, arm.upper - 0.05)
        disp = rng.uniform(-0.05, 0.05, 2)
        angles, miss = arm_shift(arm, posture, disp)
        q = posture.copy()
        q[list(ARM_JOINTS)] = angles
        assert scene.arm.in_limits(q)
        moved = _moved(scene, posture, angles)
        if miss < 1e-9:
            met += 1
            assert np.abs(moved[:2] - disp).max() < 1e-8
            assert abs(moved[2]) < 1e-8
        else:
            assert abs(np.hypot(*(moved[:2] - disp)) - miss) < 1e-9
    assert met >= 40
