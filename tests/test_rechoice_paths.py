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
from prehension.planner import Planner, PlannerParams
from prehension.refine import other_hands, refine_hands
from prehension.scene import Cylinder, compose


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


def _choice(clear: float, miss: float):  # type: ignore[no-untyped-def]
    from prehension.constraints import Choice

    values = np.array([clear, miss, 1.0])
    return Choice(0, np.zeros(9), values, (*values.tolist(), 0.5), clear == 0 and miss == 0)


def test_hand_rounds_stop_when_the_aperture_closes_too_slowly() -> None:
    from prehension.planner import _hand_stalls

    # 30 mm short after gaining 4 mm: three more rounds cannot close it.
    assert _hand_stalls(_choice(0.0, 0.034), _choice(0.0, 0.030), 3)
    assert _hand_stalls(_choice(0.0, 0.010), _choice(0.0, 0.010), 3)  # no progress
    # 5 mm short after gaining 10 mm: it may close in the next round.
    assert not _hand_stalls(_choice(0.0, 0.015), _choice(0.0, 0.005), 1)
    # A round that cleared an overlapping hand says nothing about its aperture yet.
    assert not _hand_stalls(_choice(0.002, 0.010), _choice(0.0, 0.030), 3)


def test_stalled_hand_rounds_leave_a_wide_box_to_its_other_axis() -> None:
    """A box too wide along one axis for any clear hand: its rounds there stop before the
    allowed four, and the plan takes it across the other axis."""
    import prehension.planner as planner_module
    from prehension.planner import Planner
    from prehension.scene import Box, compose

    scene = compose(Box(pos=(0.0, 0.4), size=(0.04, 0.11, 0.09), yaw=1.2))
    calls: list[int] = []
    diffuse = planner_module.diffuse

    def counted(hierarchy, *args, **kwargs):  # type: ignore[no-untyped-def]
        if hierarchy.names[0].startswith("hand"):
            calls.append(1)
        return diffuse(hierarchy, *args, **kwargs)

    planner_module.diffuse = counted
    try:
        plan = Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(scene)
    finally:
        planner_module.diffuse = diffuse
    assert plan.feasible and plan.grasp_axis is not None
    assert plan.grasp_axis.width < 0.05
    # One round for the narrow axis, fewer than all for the wide one.
    assert 2 < len(calls) < 1 + PlannerParams().hand_rounds


def test_digits_of_an_odd_start_give_way_to_the_hand_of_a_grasp_from_rest(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """A deep box (3.8 by 7.8 cm) from a start whose digits lead only to hands the arm
    cannot place, nor can any stored hand: hand re-choice ends with the hand a grasp from
    rest would take, and the plan grasps in physics."""
    from prehension.measures import physics_summary
    from prehension.planner import Planner
    from prehension.simulate import replay

    scene = clutter_scenes(9, np.random.default_rng(1), tmp_path)[8]
    assert scene.spec.target.describe()["shape"] == "box"
    probe = Planner(PlannerParams(), rng=np.random.default_rng(9))
    checker = probe.checker(scene)
    stored = probe._ensure_memory(scene).array()
    step = probe.params.grain * scene.arm.span
    for option in grasp_options(scene.target):
        from_start = probe._goal(scene, checker, scene.start, stored, step, option)
        assert from_start.hand_out.choice.acceptable and not from_start.ok
        assert not probe._other_hand(from_start, stored).ok
    plan = Planner(PlannerParams(), rng=np.random.default_rng(9)).plan(scene)
    assert plan.feasible, plan.reason
    assert physics_summary(replay(scene, plan.trajectory))["ok"]


def test_a_start_with_resting_digits_does_not_search_the_resting_hand_again() -> None:
    """The last hand re-choice takes the hand a grasp from rest would take; from a start whose
    digits are the resting posture's that is the search already made, so it is skipped (a
    start with the digits a little off the resting ones does run it)."""
    target = Cylinder(pos=(0.0, 0.72), diameter=0.05)  # the grasp point is out of reach
    at_rest = compose(target)
    nudged = at_rest.arm.home.copy()
    nudged[FINGER_JOINTS[0]] += 0.02
    plans = [
        Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(scene)
        for scene in (at_rest, compose(target, start=nudged))
    ]
    assert not any(p.feasible for p in plans)
    assert plans[0].collision_queries < plans[1].collision_queries
