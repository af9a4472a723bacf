"""The approach vias' joint steps: what they do, and their numbers against the plain
finite differences of the arm's kinematics."""

from __future__ import annotations

import numpy as np
import pytest

from prehension.model import ARM_JOINTS, FINGER_JOINTS, Arm
from prehension.via_candidates import END_RATIO, approach_vias, backout_steps


@pytest.fixture(scope="module")
def arm() -> Arm:
    return Arm.load()


def _plain_backout_steps(
    arm: Arm, goal: np.ndarray, heading: np.ndarray, eps: float = 1e-6
) -> tuple[np.ndarray, np.ndarray]:
    """backout_steps written with the arm's own grasp point and aperture at each displaced
    posture (as it was before it reused each joint's turn)."""
    jac = np.empty((3, 3))
    base = arm.grasp_point(goal)
    for c, j in enumerate(ARM_JOINTS):
        dq = goal.copy()
        dq[j] += eps
        jac[:2, c] = (arm.grasp_point(dq) - base) / eps
        jac[2, c] = 1.0
    w_arm = np.linalg.lstsq(jac, np.array([-heading[0], -heading[1], 0.0]), rcond=None)[0]
    grad = np.empty(len(FINGER_JOINTS))
    a0 = float(arm.aperture(goal))
    for c, j in enumerate(FINGER_JOINTS):
        dq = goal.copy()
        dq[j] += eps
        grad[c] = (float(arm.aperture(dq)) - a0) / eps
    return w_arm, grad / max(float(grad @ grad), 1e-12)


def test_backout_steps_are_the_kinematics_finite_differences_bit_for_bit(arm) -> None:
    rng = np.random.default_rng(8)
    for _ in range(200):
        goal = rng.uniform(arm.lower, arm.upper)
        heading = rng.normal(size=2)
        heading /= np.linalg.norm(heading)
        got, want = backout_steps(arm, goal, heading), _plain_backout_steps(arm, goal, heading)
        assert got[0].tobytes() == want[0].tobytes()
        assert got[1].tobytes() == want[1].tobytes()
        index, thumb = arm.pads_of_turns([complex(np.exp(1j * x)) for x in goal])
        pads = arm.pads(goal)
        assert (index, thumb) == (complex(pads[0]), complex(pads[1]))


def test_backout_steps_back_the_grasp_point_out_and_open_the_hand(arm) -> None:
    # First order: the arm step moves the grasp point by -heading per metre with the hand's
    # angle kept, and the finger step opens the aperture by a metre per metre.
    goal = arm.home.copy()
    heading = np.array([0.6, 0.8])
    w_arm, w_f = backout_steps(arm, goal, heading)
    t = 1e-4
    moved = goal.copy()
    moved[list(ARM_JOINTS)] += t * w_arm
    shift = (arm.grasp_point(moved) - arm.grasp_point(goal)) / t
    np.testing.assert_allclose(shift, -heading, atol=1e-3)
    assert abs(float(np.sum(w_arm))) < 1e-9  # (shoulder + elbow + wrist: the hand's angle)
    opened = goal.copy()
    opened[list(FINGER_JOINTS)] += t * w_f
    opening = (float(arm.aperture(opened)) - float(arm.aperture(goal))) / t
    assert opening == pytest.approx(1.0, abs=1e-2)


def test_approach_vias_are_the_candidates_one_by_one(arm) -> None:
    rng = np.random.default_rng(9)
    for _ in range(40):
        start, goal = rng.uniform(arm.lower, arm.upper, (2, 9))
        hand = arm.planar(goal).hand_angle
        w_arm, w_f = backout_steps(arm, goal, np.array([np.cos(hand), np.sin(hand)]))
        rows = []
        for b in (0.02, 0.04, 0.07):
            for o in (0.01, 0.02, 0.035):
                w = np.zeros(9)
                w[list(ARM_JOINTS)] = b * w_arm
                w[list(FINGER_JOINTS)] = o * w_f
                rows.append(arm.clip(start + (goal - start + w) / END_RATIO))
        assert approach_vias(arm, start, goal).tobytes() == np.array(rows).tobytes()
