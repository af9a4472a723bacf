"""Goal and hand re-choice's fast paths give exactly the answers of the plain ones.

Hand re-choice judges its candidates a chunk at a time; each must change nothing: the same
hands, in the same order, bit for bit, as judging one candidate at a time (real MuJoCo
queries, cluttered scenes with boxes and meshes).
"""

from __future__ import annotations

import numpy as np
import pytest

from prehension.clutter import clutter_scenes
from prehension.constraints import Hierarchy
from prehension.grasp import ApertureMatch, HandClear, TravelCost
from prehension.grasp_axes import grasp_options
from prehension.memory import PostureMemory
from prehension.model import FINGER_JOINTS
from prehension.planner import PlannerParams
from prehension.refine import other_hands, refine_hands


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):  # type: ignore[no-untyped-def]
    return clutter_scenes(10, np.random.default_rng(5), tmp_path_factory.mktemp("meshes"))


def _bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a).tobytes()


def _one_at_a_time(arm, hand, pool, aperture, count):  # type: ignore[no-untyped-def]
    """Hand re-choice as first written: the hierarchy asked about one candidate at a time."""
    spacing = np.radians(10.0)
    fj = list(FINGER_JOINTS)
    out: list[np.ndarray] = []
    refined, converged = refine_hands(arm, pool, aperture)
    for i in np.argsort(hand.constraints[-1].evaluate(pool), kind="stable"):
        q = refined[i]
        if not converged[i] or any(float(np.abs(q[fj] - t[fj]).max()) < spacing for t in out):
            continue
        if hand.acceptable(hand.evaluate_all(q[None, :])[0]):
            out.append(q)
            if len(out) >= count:
                break
    return out


def test_chunked_hand_rechoice_takes_the_hands_of_one_at_a_time(scenes) -> None:  # type: ignore[no-untyped-def]
    """Every scene, every way of taking its object, several apertures, counts and chunk
    sizes: the chunked re-choice returns the one-at-a-time hands bit for bit, and the test
    sees both hands taken and hands refused (so the comparison can fail)."""
    from prehension.collision import CollisionChecker

    p = PlannerParams()
    k = np.asarray(p.expense)
    taken = refused = 0
    for s, scene in enumerate(scenes):
        arm = scene.arm
        checker = CollisionChecker(scene, grip_clearance=p.grip_clearance)
        stored = PostureMemory.seeded(arm.lower, arm.upper, np.random.default_rng(s), 200).array()
        for grasp in grasp_options(scene.target):
            hand = Hierarchy(
                [
                    HandClear(checker, arm, grasp.object_axis, p.goal_clearance, grasp.offset),
                    ApertureMatch(arm, grasp.width, *p.aperture_margin),
                    TravelCost(FINGER_JOINTS, scene.start, k, p.instructed_time),
                ]
            )
            pool = np.repeat(scene.start[None, :], len(stored), axis=0)
            pool[:, FINGER_JOINTS] = stored[:, FINGER_JOINTS]
            for excess, count, chunk in ((0.0025, 6, 16), (0.001, 3, 5), (0.004, 200, 1)):
                width = grasp.width + excess
                plain = _one_at_a_time(arm, hand, pool, width, count)
                fast = other_hands(arm, hand, pool, width, count, chunk=chunk)
                assert [_bits(q) for q in fast] == [_bits(q) for q in plain]
                taken += len(plain)
                refused += count > len(plain)
    assert taken > 0 and refused > 0
