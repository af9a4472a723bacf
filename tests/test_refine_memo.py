"""The refinements' shortcuts give exactly the answers of the plain scans they replace.

Each shortcut skips work whose answer is already known (a body check asked before, a row
already at its aperture); the plain scans are written out here as first written, and the
tests compare bit for bit on cluttered scenes with boxes and meshes (real MuJoCo queries).
"""

from __future__ import annotations

import numpy as np
import pytest

from prehension.clutter import clutter_scenes
from prehension.collision import CollisionChecker
from prehension.costs import TravelCost
from prehension.goal_requirements import BodyClear, GraspOnTarget
from prehension.grasp_axes import grasp_options
from prehension.grasp_family import Members, arm_family, on_axis
from prehension.memory import PostureMemory
from prehension.model import ARM_JOINTS, FINGER_JOINTS, Arm
from prehension.planner import PlannerParams
from prehension.refine import circle_grasp, refine_arm_widening, refine_hands


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):  # type: ignore[no-untyped-def]
    return clutter_scenes(8, np.random.default_rng(3), tmp_path_factory.mktemp("meshes"))


def _bits(a: np.ndarray | None) -> bytes | None:
    return None if a is None else np.ascontiguousarray(a).tobytes()


def _plain_refine_arm(arm, goal, centre, cost, clear, on_target, span):  # type: ignore[no-untyped-def]
    """The cheapest clear member, every member asked about in cost order."""
    family = on_axis(arm_family(arm, goal, centre, span), on_target)
    if not len(family):
        return None
    for i in np.argsort(cost.evaluate(family), kind="stable"):
        if clear.evaluate(family[i : i + 1])[0] == 0.0:
            return family[i].copy()
    return None


def _plain_sparse(arm, goal, centre, cost, clear, on_target, members=96):  # type: ignore[no-untyped-def]
    family = on_axis(arm_family(arm, goal, centre, np.pi), on_target)
    if not len(family):
        return None
    stride = max(1, len(family) // members)
    coarse = np.arange(0, len(family), stride)
    costs = cost.evaluate(family)
    for i in coarse[np.argsort(costs[coarse], kind="stable")]:
        if clear.evaluate(family[i : i + 1])[0] != 0.0:
            continue
        near = np.arange(max(0, i - stride + 1), min(len(family), i + stride))
        for j in near[np.argsort(costs[near], kind="stable")]:
            if j == i or clear.evaluate(family[j : j + 1])[0] == 0.0:
                return family[j].copy()
    return None


def _goals(scene, n, seed):  # type: ignore[no-untyped-def]
    """Goal postures to refine, one list per way of taking the object: the planner's lattice
    goal (its hand and arm), then its hand with the arm turned elsewhere at random."""
    from prehension.planner import Planner

    arm = scene.arm
    planner = Planner(PlannerParams(), rng=np.random.default_rng(seed))
    checker = planner.checker(scene)
    stored = planner._ensure_memory(scene).array()
    step = planner.params.grain * arm.span
    rng = np.random.default_rng(seed)
    out = []
    for grasp in grasp_options(scene.target):
        found = planner._goal(scene, checker, scene.start, stored, step, grasp)
        lattice = found.arm_out.choice.posture
        goals = np.repeat(lattice[None, :], n, axis=0)
        goals[1:, ARM_JOINTS] = rng.uniform(arm.lower, arm.upper, (n - 1, 9))[:, ARM_JOINTS]
        out.append((grasp, goals))
    return out


def test_widening_refinement_gives_the_two_plain_scans_answer_with_fewer_queries(scenes) -> None:  # type: ignore[no-untyped-def]
    """refine_arm_widening = refine_arm within a quarter turn, else over the whole circle,
    bit for bit; the circle does not ask again about the quarter turn's sure misses.  The
    test sees goals found within the quarter turn, found only on the circle, and none."""
    p = PlannerParams()
    k = np.asarray(p.expense)
    outcomes = {"quarter": 0, "circle": 0, "none": 0}
    saved = 0
    for s, scene in enumerate(scenes):
        arm = scene.arm
        checker = CollisionChecker(scene, grip_clearance=p.grip_clearance)
        clear = BodyClear(checker, p.goal_clearance, p.goal_object_clear, p.goal_obstacle_clearance)
        cost = TravelCost(ARM_JOINTS, scene.start, k, p.instructed_time)
        for grasp, goals in _goals(scene, 6, s):
            on_target = GraspOnTarget(arm, grasp.centre, p.grasp_tolerance, grasp.direction)
            for goal in goals:
                calls = checker.calls
                quarter = _plain_refine_arm(
                    arm, goal, grasp.centre, cost, clear, on_target, np.radians(90.0)
                )
                plain = quarter
                if quarter is None:
                    plain = _plain_refine_arm(
                        arm, goal, grasp.centre, cost, clear, on_target, np.pi
                    )
                plain_calls, calls = checker.calls - calls, checker.calls
                fast = refine_arm_widening(arm, goal, grasp.centre, cost, clear, on_target)
                fast_calls = checker.calls - calls
                assert _bits(fast) == _bits(plain)
                assert fast_calls <= plain_calls
                saved += plain_calls - fast_calls
                key = (
                    "quarter" if quarter is not None else "circle" if plain is not None else "none"
                )
                outcomes[key] += 1
    assert all(outcomes.values()), outcomes
    assert saved > 0


def test_circle_grasp_gives_the_screen_then_the_whole_circle(scenes) -> None:  # type: ignore[no-untyped-def]
    """circle_grasp = sparse_refine's screen, then refine_arm over the whole circle if the
    screen passes, bit for bit, with fewer MuJoCo queries where the screen passes."""
    p = PlannerParams()
    k = np.asarray(p.expense)
    passed = failed = 0
    for s, scene in enumerate(scenes):
        arm = scene.arm
        checker = CollisionChecker(scene, grip_clearance=p.grip_clearance)
        clear = BodyClear(checker, p.goal_clearance, p.goal_object_clear, p.goal_obstacle_clearance)
        cost = TravelCost(ARM_JOINTS, scene.start, k, p.instructed_time)
        grasp, goals = _goals(scene, 8, 100 + s)[0]
        on_target = GraspOnTarget(arm, grasp.centre, p.grasp_tolerance, grasp.direction)
        for goal in goals:
            calls = checker.calls
            plain = _plain_sparse(arm, goal, grasp.centre, cost, clear, on_target)
            if plain is not None:
                exact = _plain_refine_arm(arm, goal, grasp.centre, cost, clear, on_target, np.pi)
                plain = plain if exact is None else exact
            plain_calls, calls = checker.calls - calls, checker.calls
            fast = circle_grasp(arm, goal, grasp.centre, cost, clear, on_target)
            assert _bits(fast) == _bits(plain)
            assert checker.calls - calls <= plain_calls
            passed += plain is not None
            failed += plain is None
    assert passed and failed


def test_members_ask_about_each_member_once(scenes) -> None:  # type: ignore[no-untyped-def]
    """Two scans of one family's members: the second asks MuJoCo nothing new, and each
    miss is the body check's own value."""
    p = PlannerParams()
    scene = scenes[0]
    arm = scene.arm
    checker = CollisionChecker(scene, grip_clearance=p.grip_clearance)
    clear = BodyClear(checker, p.goal_clearance)
    cost = TravelCost(ARM_JOINTS, scene.start, np.asarray(p.expense), p.instructed_time)
    centre = grasp_options(scene.target)[0].centre
    family = Members(arm, _goals(scene, 2, 7)[0][1][0], centre, cost, clear, None, np.pi)
    assert len(family.postures) == len(family.steps) == len(family.costs) > 0
    first = family.cheapest_clear()
    calls = checker.calls
    assert _bits(family.cheapest_clear()) == _bits(first)
    assert checker.calls == calls
    for i in range(0, len(family.postures), 97):
        assert family.miss(i) == clear.evaluate(family.postures[i : i + 1])[0]
    # The steps name hand angles: the quarter turn's members lie among the circle's.
    quarter = Members(arm, family.postures[0], centre, cost, clear, None)
    circle = Members(arm, family.postures[0], centre, cost, clear, None, np.pi)
    at = {int(s): q for s, q in zip(circle.steps, circle.postures, strict=True)}
    for s, q in zip(quarter.steps, quarter.postures, strict=True):
        np.testing.assert_allclose(at[int(s)], q, atol=1e-9)


def _plain_refine_hands(arm: Arm, postures: np.ndarray, aperture: float):  # type: ignore[no-untyped-def]
    """Batched Newton steps on every row of the batch at every step, as first written."""
    q = np.array(postures, dtype=np.float64, copy=True)
    fj = list(FINGER_JOINTS)
    lo, hi = arm.lower[fj], arm.upper[fj]
    for _ in range(10):
        ap = arm.aperture(q)
        err = aperture - ap
        if not np.any(np.abs(err) >= 1e-6):
            break
        grad = np.empty((len(q), len(fj)))
        for c, j in enumerate(fj):
            dq = q.copy()
            dq[:, j] += 1e-6
            grad[:, c] = (arm.aperture(dq) - ap) / 1e-6
        move = np.abs(err) >= 1e-6
        step = grad * (err / np.maximum((grad * grad).sum(axis=1), 1e-12))[:, None]
        sel = np.ix_(np.flatnonzero(move), np.asarray(fj))
        q[sel] = np.clip(q[sel] + step[move], lo, hi)
    return q, np.abs(aperture - arm.aperture(q)) <= 1e-4


def test_hand_refinement_of_the_moving_rows_alone_matches_the_whole_batch() -> None:
    """refine_hands steps only the rows still off their aperture: the postures and
    verdicts of stepping the whole batch every time, bit for bit (pools with converging
    and failing rows, some with a digit joint that does not vary or a digit whose joints
    are alike in every row)."""
    arm = Arm.load()
    rng = np.random.default_rng(4)
    converged = failed = 0
    for t in range(40):
        stored = PostureMemory.seeded(arm.lower, arm.upper, rng, int(rng.integers(1, 250)))
        pool = np.repeat(rng.uniform(arm.lower, arm.upper)[None, :], len(stored.array()), 0)
        pool[:, FINGER_JOINTS] = stored.array()[:, FINGER_JOINTS]
        if t % 5 == 0:
            pool[:, FINGER_JOINTS[1]] = pool[0, FINGER_JOINTS[1]]
        elif t % 5 in (1, 2):  # one digit's whole chain alike in every row (a pad fixed)
            chain = [4, 5, 6] if t % 5 == 1 else [3, 7, 8]
            pool[:, chain] = pool[0, chain]
        aperture = float(rng.uniform(0.0, 0.12))
        fast, ok = refine_hands(arm, pool, aperture)
        plain, plain_ok = _plain_refine_hands(arm, pool, aperture)
        assert fast.tobytes() == plain.tobytes()
        assert np.array_equal(ok, plain_ok)
        converged += int(ok.sum())
        failed += int((~ok).sum())
    assert converged and failed


def _hand(checker, grasp, origin):  # type: ignore[no-untyped-def]
    """The hand's hierarchy, its finger travel cost counted from ``origin``."""
    from prehension.constraints import Hierarchy
    from prehension.goal_requirements import ApertureMatch, HandClear

    p = PlannerParams()
    arm = checker.scene.arm
    return Hierarchy(
        [
            HandClear(checker, arm, grasp.object_axis, p.goal_clearance, grasp.offset),
            ApertureMatch(arm, grasp.width, *p.aperture_margin),
            TravelCost(FINGER_JOINTS, origin, np.asarray(p.expense), p.instructed_time),
        ]
    )


def test_hand_memo_gives_a_later_round_the_same_hands_without_asking_again(scenes) -> None:  # type: ignore[no-untyped-def]
    """Hand re-choice over one pool twice, the finger travel cost counted from two
    different postures (the start's digits, then the resting posture's): with the memo the
    second round takes the hands it takes without one, bit for bit, and where the first
    round judged the whole pool, asks MuJoCo about almost nothing (only the candidates the
    first round left unjudged, too near a hand it took); every hand taken is one the
    requirements accept alone."""
    from prehension.refine import HandMemo, other_hands

    p = PlannerParams()
    taken = whole = 0
    for s, scene in enumerate(scenes[:4]):
        arm = scene.arm
        checker = CollisionChecker(scene, grip_clearance=p.grip_clearance)
        stored = PostureMemory.seeded(arm.lower, arm.upper, np.random.default_rng(s), 200).array()
        for grasp in grasp_options(scene.target):
            pool = np.repeat(scene.start[None, :], len(stored), axis=0)
            pool[:, FINGER_JOINTS] = stored[:, FINGER_JOINTS]
            width = grasp.width + 0.0025
            for count in (6, 200):
                memo = HandMemo()
                first: list[np.ndarray] = []
                for later, origin in enumerate((scene.start, arm.home)):
                    hand = _hand(checker, grasp, origin)
                    calls = checker.calls
                    plain = other_hands(arm, hand, pool, width, count)
                    plain_calls, calls = checker.calls - calls, checker.calls
                    kept = other_hands(arm, hand, pool, width, count, memo=memo)
                    if later and len(first) < count:  # the first round judged them all
                        # (but for a few it left unjudged, too near a hand it took)
                        assert checker.calls - calls < 0.1 * plain_calls
                        whole += 1
                    assert [_bits(q) for q in kept] == [_bits(q) for q in plain]
                    for q in kept:
                        assert hand.acceptable(hand.evaluate_all(q[None, :])[0])
                    first = kept
                    taken += len(kept)
    assert taken > 0 and whole > 0


def test_family_frame_is_the_goal_s_own_kinematics_bit_for_bit() -> None:
    """The frame an arm family's samplings share (drawn once from the goal's pads) holds
    the values of the goal's planar kinematics and grasp point, bit for bit, and a family
    sampled with another family's frame is the family sampled alone."""
    from prehension.grasp_family import STEP, _Frame, _sampled

    arm = Arm.load()
    rng = np.random.default_rng(7)
    for _ in range(30):
        goal = rng.uniform(arm.lower, arm.upper)
        frame = _Frame(arm, goal)
        pts = arm.planar(goal)
        phi0 = float(pts.hand_angle)
        rel = arm.grasp_point(goal) - pts.wrist
        c, s = np.cos(phi0), np.sin(phi0)
        in_hand = np.array([c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1]])
        index, thumb = arm.pads(goal[None, :])
        assert frame.phi0 == phi0
        assert frame.in_hand.tobytes() == in_hand.tobytes()
        assert frame.l1 == float(np.linalg.norm(pts.elbow - pts.shoulder))
        assert frame.l2 == float(np.linalg.norm(pts.wrist - pts.elbow))
        assert frame.line == float(np.angle(thumb[0] - index[0]))
        centre = arm.grasp_point(goal) + rng.normal(0.0, 0.02, 2)
        alone = _sampled(arm, goal, centre, np.pi, STEP)
        shared = _sampled(arm, goal, centre, np.pi, STEP, frame=frame)
        assert alone[0].tobytes() == shared[0].tobytes()
        assert np.array_equal(alone[1], shared[1])
