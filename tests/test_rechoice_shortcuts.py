"""Re-choice's shortcuts across rounds and hand angles give the plain answers, bit for bit.

Hand re-choice's later round (the hand of a grasp from rest, another arm goal) refines the
same stored digits again: the candidates an earlier round saw miss a requirement surely are
not judged again.  The arm postures on a grasp axis are sampled only at the hand angles
near it.  Each is compared with the plain computation on cluttered scenes with boxes and
meshes (real MuJoCo queries).
"""

from __future__ import annotations

import numpy as np
import pytest

from prehension.clutter import clutter_scenes
from prehension.collision import CollisionChecker
from prehension.constraints import Hierarchy
from prehension.costs import TravelCost
from prehension.goal_requirements import ApertureMatch, BodyClear, GraspOnTarget, HandClear
from prehension.grasp_axes import grasp_options
from prehension.grasp_family import STEP, Members, _members, aligned_family, arm_family, on_axis
from prehension.memory import PostureMemory
from prehension.model import ARM_JOINTS, FINGER_JOINTS
from prehension.planner import PlannerParams
from prehension.refine import HandMemo, arm_alternatives, other_hands


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):  # type: ignore[no-untyped-def]
    return clutter_scenes(10, np.random.default_rng(11), tmp_path_factory.mktemp("meshes"))


def _bits(a: np.ndarray | None) -> bytes | None:
    return None if a is None else np.ascontiguousarray(a).tobytes()


def _hand(checker, grasp, origin):  # type: ignore[no-untyped-def]
    p = PlannerParams()
    arm = checker.scene.arm
    return Hierarchy(
        [
            HandClear(
                checker, arm, grasp.object_axis, p.goal_clearance, grasp.offset, grasp.either_way
            ),
            ApertureMatch(arm, grasp.width, *p.aperture_margin),
            TravelCost(FINGER_JOINTS, origin, np.asarray(p.expense), p.instructed_time),
        ]
    )


def test_a_later_round_with_another_arm_skips_the_sure_misses_and_takes_the_same_hands(
    scenes,  # type: ignore[no-untyped-def]
) -> None:
    """Two rounds of hand re-choice over the same stored digits held by two different arms
    (the start's and another), the finger cost counted from the start's digits and then
    from the resting posture's: with the memo the second round takes exactly the hands it
    takes without one and asks MuJoCo less, the first round's sure misses not judged again;
    every hand taken is one the requirements accept alone."""
    rng = np.random.default_rng(5)
    taken = skipped = 0
    for s, scene in enumerate(scenes[:5]):
        arm = scene.arm
        checker = CollisionChecker(scene, grip_clearance=PlannerParams().grip_clearance)
        stored = PostureMemory.seeded(arm.lower, arm.upper, np.random.default_rng(s), 200).array()
        for grasp in grasp_options(scene.target):
            width = grasp.width + 0.0025
            other = scene.start.copy()
            aj = list(ARM_JOINTS)
            other[aj] = rng.uniform(arm.lower, arm.upper)[aj]
            memo = HandMemo()
            for later, (held, origin) in enumerate(((scene.start, scene.start), (other, arm.home))):
                pool = np.repeat(held[None, :], len(stored), axis=0)
                pool[:, FINGER_JOINTS] = stored[:, FINGER_JOINTS]
                hand = _hand(checker, grasp, origin)
                calls = checker.calls
                plain = other_hands(arm, hand, pool, width, 6)
                plain_calls, calls = checker.calls - calls, checker.calls
                kept = other_hands(arm, hand, pool, width, 6, memo=memo)
                assert [_bits(q) for q in kept] == [_bits(q) for q in plain]
                if later:
                    assert checker.calls - calls <= plain_calls
                    skipped += plain_calls - (checker.calls - calls)
                for q in kept:
                    assert hand.acceptable(hand.evaluate_all(q[None, :])[0])
                taken += len(kept)
            assert memo.misses  # the first round saw sure misses
    assert taken > 0 and skipped > 0


def test_a_sure_miss_is_not_reused_for_a_hand_refined_elsewhere(scenes) -> None:  # type: ignore[no-untyped-def]
    """A recorded sure miss whose refined digits lie farther than SAME_HAND from the
    candidate's is not taken for the candidate: a memo that wrongly records every stored
    hand as a sure miss at other digits changes nothing."""
    scene = scenes[0]
    arm = scene.arm
    checker = CollisionChecker(scene, grip_clearance=PlannerParams().grip_clearance)
    stored = PostureMemory.seeded(arm.lower, arm.upper, np.random.default_rng(2), 120).array()
    grasp = grasp_options(scene.target)[0]
    width = grasp.width + 0.0025
    pool = np.repeat(arm.home[None, :], len(stored), axis=0)
    pool[:, FINGER_JOINTS] = stored[:, FINGER_JOINTS]
    hand = _hand(checker, grasp, arm.home)
    plain = other_hands(arm, hand, pool, width, 200)
    assert plain
    memo = HandMemo()
    fj = list(FINGER_JOINTS)
    for row in pool:
        memo.misses[(row[fj].tobytes(), float(width))] = row[fj] + 1e-6
    kept = other_hands(arm, hand, pool, width, 200, memo=memo)
    assert [_bits(q) for q in kept] == [_bits(q) for q in plain]


def test_members_near_the_grasp_axis_are_the_whole_familys_on_axis_members(scenes) -> None:  # type: ignore[no-untyped-def]
    """Members, aligned_family and arm_alternatives sample only the hand angles near a box's
    or a mesh's grasp axis: the members, their steps and their costs are those of the whole
    family filtered by on_axis, bit for bit, for goals whose family has many members on the
    axis, one, or none (hands of the clutter scenes, their arms turned at random)."""
    p = PlannerParams()
    k = np.asarray(p.expense)
    rng = np.random.default_rng(9)
    sizes: set[str] = set()
    for scene in scenes:
        arm = scene.arm
        checker = CollisionChecker(scene, grip_clearance=p.grip_clearance)
        clear = BodyClear(checker, p.goal_clearance, p.goal_object_clear, p.goal_obstacle_clearance)
        cost = TravelCost(ARM_JOINTS, scene.start, k, p.instructed_time)
        for grasp in grasp_options(scene.target):
            if grasp.direction is None:
                continue
            on_target = GraspOnTarget(arm, grasp.centre, p.grasp_tolerance, grasp.direction)
            for _ in range(12):
                goal = rng.uniform(arm.lower, arm.upper)
                for span in (np.radians(90.0), np.pi):
                    whole = arm_family(arm, goal, grasp.centre, span)
                    plain = on_axis(whole, on_target)
                    members = Members(arm, goal, grasp.centre, cost, clear, on_target, span)
                    assert _bits(members.postures) == _bits(plain)
                    assert _bits(members.costs) == _bits(
                        cost.evaluate(plain) if len(plain) else np.zeros(0)
                    )
                    fam, steps = _members(arm, goal, grasp.centre, span, STEP, on_target)
                    assert _bits(fam) == _bits(plain)
                    assert _bits(aligned_family(arm, goal, grasp.centre, on_target, span)) == _bits(
                        plain
                    )
                    angles = np.degrees(fam[:, :3].sum(axis=1) - goal[:3].sum())
                    wrapped = (angles - np.degrees(STEP) * steps + 180.0) % 360.0 - 180.0
                    assert np.all(np.abs(wrapped) < 1e-6)
                    sizes.add("none" if not len(plain) else "one" if len(plain) == 1 else "many")
                alts = arm_alternatives(arm, goal, grasp.centre, cost, clear, 4, on_target)
                plain_alts = _plain_alternatives(arm, goal, grasp.centre, cost, clear, 4, on_target)
                assert [_bits(q) for q in alts] == [_bits(q) for q in plain_alts]
    assert {"none", "many"} <= sizes, sizes


def _plain_alternatives(arm, goal, centre, cost, clear, count, on_target):  # type: ignore[no-untyped-def]
    """arm_alternatives over the whole family filtered by on_axis, as first written."""
    family = on_axis(arm_family(arm, goal, centre), on_target)
    taken = [float(goal[:3].sum())]
    out: list[np.ndarray] = []
    for i in np.argsort(cost.evaluate(family), kind="stable") if len(family) else []:
        angle = float(family[i, :3].sum())
        if min(abs(angle - t) for t in taken) < np.radians(15.0):
            continue
        if clear.evaluate(family[i : i + 1])[0] == 0.0:
            out.append(family[i].copy())
            taken.append(angle)
            if len(out) >= count:
                break
    return out


def test_a_round_through_the_whole_pool_leaves_a_later_round_no_new_hand(scenes) -> None:  # type: ignore[no-untyped-def]
    """A re-choice round that goes through its whole pool and takes fewer hands than it
    asks for marks the memo exhausted (and one that takes all it asks for does not); a later
    round over the same stored digits, held by another arm and its finger cost counted from
    the resting posture, then takes only hands within the spacing of one the first took
    (the planner's from-rest round skips its re-choice on that ground)."""
    rng = np.random.default_rng(7)
    spacing = np.radians(10.0)
    fj, aj = list(FINGER_JOINTS), list(ARM_JOINTS)
    full = 0
    for s, scene in enumerate(scenes[:3]):
        arm = scene.arm
        checker = CollisionChecker(scene, grip_clearance=PlannerParams().grip_clearance)
        stored = PostureMemory.seeded(arm.lower, arm.upper, np.random.default_rng(s), 200).array()
        for grasp in grasp_options(scene.target):
            width = grasp.width + 0.0025
            pool = np.repeat(scene.start[None, :], len(stored), axis=0)
            pool[:, fj] = stored[:, fj]
            hand = _hand(checker, grasp, scene.start)
            memo = HandMemo()
            first = other_hands(arm, hand, pool, width, 100, memo=memo)
            assert len(first) < 100 and memo.exhausted
            if first:
                few = HandMemo()
                assert len(other_hands(arm, hand, pool, width, 1, memo=few)) == 1
                assert not few.exhausted
                full += 1
            held = scene.start.copy()
            held[aj] = rng.uniform(arm.lower, arm.upper)[aj]
            later_pool = np.repeat(held[None, :], len(stored), axis=0)
            later_pool[:, fj] = stored[:, fj]
            later = other_hands(arm, _hand(checker, grasp, arm.home), later_pool, width, 100)
            tried = np.array([q[fj] for q in first]).reshape(-1, len(fj))
            for q in later:
                assert len(tried) and float(np.abs(tried - q[fj]).max(axis=1).min()) < spacing
    assert full
