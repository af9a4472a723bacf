"""The collision checker and the movement check, on real MuJoCo queries."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from prehension.collision import CollisionChecker
from prehension.grasp import MovementClear
from prehension.model import FINGER_JOINTS
from prehension.movement import Trajectory
from prehension.planner import Planner, PlannerParams
from prehension.scene import Cylinder, compose, default_scene_spec


@pytest.fixture(scope="module")
def fig11():
    """The Fig. 11 kind of scene and a plan through it."""
    scene = compose(
        Cylinder(pos=(0.0, 0.5), diameter=0.04), [Cylinder(pos=(-0.04, 0.40), diameter=0.024)]
    )
    plan = Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(scene)
    return scene, plan


FINGERS = list(FINGER_JOINTS)


def _near_postures(plan, n: int = 600) -> np.ndarray:
    rng = np.random.default_rng(1)
    base = plan.trajectory.moments(n)
    return base + rng.normal(0.0, 0.03, base.shape)


def test_capsule_stand_ins_give_the_cylinders_distances(fig11) -> None:
    scene, plan = fig11
    exact, fast = CollisionChecker(scene, capsules=False), CollisionChecker(scene)
    assert fast.model.geom_type[scene.object_geom] == mujoco.mjtGeom.mjGEOM_CAPSULE
    assert exact.model.geom_type[scene.object_geom] == mujoco.mjtGeom.mjGEOM_CYLINDER
    qs = _near_postures(plan)
    a = np.array([exact.clearance(q) for q in qs])
    b = np.array([fast.clearance(q) for q in qs])
    near = a < exact.margin - 1e-6
    assert near.sum() > 100 and (a < 0).sum() > 10  # the sample meets the object and obstacle
    assert np.abs(a - b)[near].max() < 1e-5
    ga = np.array([exact.min_distance(q) for q in qs])
    gb = np.array([fast.min_distance(q) for q in qs])
    assert np.abs(ga - gb)[near].max() < 1e-5


def test_only_pairs_with_the_body_count() -> None:
    # Object and obstacle 2 mm apart, the arm far away at rest: nothing is reported.
    scene = compose(
        Cylinder(pos=(0.0, 0.5), diameter=0.04), [Cylinder(pos=(0.042, 0.5), diameter=0.04)]
    )
    checker = CollisionChecker(scene)
    assert checker.clearance(scene.start) > 0.005  # not the object-obstacle gap
    mujoco.mj_kinematics(checker.model, checker.data)
    mujoco.mj_collision(checker.model, checker.data)
    arm = scene.arm_geoms
    for geom in checker.data.contact.geom:
        assert int(geom[0]) in arm or int(geom[1]) in arm
    # The original model does see the object and the obstacle meet within the margin.
    m = scene.model
    fromto = np.zeros(6)
    dist = mujoco.mj_geomDistance(
        m, scene.data(), scene.object_geom, scene.obstacle_geoms[0], 0.01, fromto
    )
    assert dist == pytest.approx(0.002, abs=1e-4)


def test_grip_clearance_only_in_goal_distances(fig11) -> None:
    scene, plan = fig11
    checker = CollisionChecker(scene, grip_clearance=0.008)
    qs = _near_postures(plan, 300)
    geometric = np.array([checker.clearance(q) for q in qs])
    grip = np.array([checker.min_distance(q) for q in qs])
    assert np.all(grip <= geometric + 1e-12)
    gap = geometric - grip
    assert gap.max() == pytest.approx(0.008, abs=1e-9)  # a non-distal part nearest the object
    assert np.any(gap == 0.0)


def test_displacement_is_the_chain_motion_of_equation_2(fig11) -> None:
    scene, plan = fig11
    checker = CollisionChecker(scene)
    arm = scene.arm
    a, b = plan.start, plan.goal
    pa, pb = arm.planar(a), arm.planar(b)
    points_a = np.concatenate((pa.joints, pa.index_pad[None], pa.thumb_pad[None]))
    points_b = np.concatenate((pb.joints, pb.index_pad[None], pb.thumb_pad[None]))
    expected = float(np.linalg.norm(points_b - points_a, axis=1).max())
    assert checker.displacement(a, b) == pytest.approx(expected, abs=1e-9)


def test_interval_check_finds_a_collision_between_clear_moments(fig11) -> None:
    scene, plan = fig11
    checker = CollisionChecker(scene)
    clear = MovementClear(checker, scene.arm, plan.start, plan.goal, 100)
    direct = Trajectory.direct(plan.start, plan.goal)
    u = np.linspace(0.0, 1.0, 801)[1:]
    dists = np.array([checker.clearance(q) for q in direct.moments(800)])
    hit = int(np.argmin(dists))
    assert dists[hit] < 0  # the straight movement runs into something
    # The widest interval around the hit whose two ends are clear.
    lo, hi = hit, hit
    while lo > 0 and dists[lo] < 0:
        lo -= 1
    while hi < len(u) - 1 and dists[hi] < 0:
        hi += 1
    ua, ub = float(u[lo]), float(u[hi])
    qa, qb = clear.at(plan.start, ua), clear.at(plan.start, ub)
    da, db = checker.clearance(qa), checker.clearance(qb)
    assert da >= 0 and db >= 0
    assert clear.interval_shortfall(plan.start, ua, qa, da, ub, qb, db, depth=4) > 0
    # A short stretch of free movement at the start is proven clear.
    q1, q2 = clear.at(plan.start, 0.0), clear.at(plan.start, 0.01)
    d1, d2 = checker.clearance(q1), checker.clearance(q2)
    assert clear.interval_shortfall(plan.start, 0.0, q1, d1, 0.01, q2, d2, depth=4) <= 0


def test_refinement_accepts_what_the_moment_rule_alone_rejects() -> None:
    """Plans whose via the half-motion rule alone rejects are clear on a dense re-check."""
    scene = compose(
        Cylinder(pos=(0.0, 0.5), diameter=0.04), [Cylinder(pos=(-0.04, 0.40), diameter=0.024)]
    )
    rejected = 0
    for seed in range(5):
        plan = Planner(PlannerParams(), rng=np.random.default_rng(seed)).plan(scene)
        checker = CollisionChecker(scene)
        args = (checker, scene.arm, plan.start, plan.goal, 100)
        assert MovementClear(*args).violation(plan.via) == 0.0
        if MovementClear(*args, refine_depth=0).violation(plan.via) > 0.0:
            rejected += 1
            dense = min(checker.clearance(q) for q in plan.trajectory.moments(2000))
            assert dense > -0.0005
    assert rejected >= 1


def test_movement_leaving_a_joint_range_fails(fig11) -> None:
    scene, plan = fig11
    arm = scene.arm
    clear = MovementClear(CollisionChecker(scene), arm, plan.start, plan.goal, 100)
    # A via at the thumb base's upper limit while the goal also sits near it: the
    # compound movement (start + main + via offset) overshoots the range.
    goal = plan.goal.copy()
    goal[3] = arm.upper[3] - 1e-3
    over = MovementClear(CollisionChecker(scene), arm, plan.start, goal, 100)
    via = plan.start.copy()
    via[3] = arm.upper[3]
    path = over.postures(via)
    assert path[:, 3].max() > arm.upper[3]
    assert over.violation(via) > 0.001
    assert clear.violation(plan.via) == 0.0


def _exhaustive_clearance(m: mujoco.MjModel, d: mujoco.MjData, margin: float) -> float:
    """The clearance with no broad phase at all: every geom pair that MuJoCo's collision rules
    let through (collision bits, parent-child filter, excluded body pairs) asked of
    ``mj_geomDistance`` one by one, capped at ``margin``."""
    excluded = set(m.exclude_signature.tolist())
    fromto = np.zeros(6)
    best = margin
    for g1 in range(m.ngeom):
        for g2 in range(g1 + 1, m.ngeom):
            ct1, ca1 = m.geom_contype[g1], m.geom_conaffinity[g1]
            ct2, ca2 = m.geom_contype[g2], m.geom_conaffinity[g2]
            if not ((ct1 & ca2) or (ct2 & ca1)):
                continue
            b1, b2 = int(m.geom_bodyid[g1]), int(m.geom_bodyid[g2])
            w1, w2 = int(m.body_weldid[b1]), int(m.body_weldid[b2])
            if w1 == w2:
                continue
            p1, p2 = (
                int(m.body_weldid[m.body_parentid[w1]]),
                int(m.body_weldid[m.body_parentid[w2]]),
            )
            if w1 and w2 and (p1 == w2 or p2 == w1):
                continue
            lo, hi = min(b1, b2), max(b1, b2)
            if (lo << 16) + hi in excluded:
                continue
            best = min(best, mujoco.mj_geomDistance(m, d, g1, g2, margin, fromto))
    return best


@pytest.mark.parametrize("obstacles", [1, 3])
def test_broad_phase_answers_as_every_pair_would(fig11, obstacles: int) -> None:
    """The checker asks only the pairs that MuJoCo's broad phase passes (bounding spheres and
    boxes, inflated by the margins); asking every pair gives the same clearance, on a random
    batch of postures and along every moment of a set of movements."""
    scene, plan = fig11
    if obstacles == 3:
        scene = compose(
            Cylinder(pos=(0.02, 0.48), diameter=0.05),
            [
                Cylinder(pos=(-0.05, 0.40), diameter=0.024),
                Cylinder(pos=(0.10, 0.44), diameter=0.03),
                Cylinder(pos=(0.04, 0.58), diameter=0.03),
            ],
        )
    checker = CollisionChecker(scene)
    m, d = checker.model, checker.data
    rng = np.random.default_rng(5)
    batch = rng.uniform(scene.arm.lower, scene.arm.upper, size=(40, 9))
    vias = rng.uniform(scene.arm.lower, scene.arm.upper, size=(3, 9))
    moments = [
        Trajectory(scene.start, plan.goal, via, plan.movement_time).moments(20)
        for via in (scene.start, plan.via, *vias)
    ]
    postures = np.vstack([batch, _near_postures(plan, 60), *moments])
    near = 0
    for q in postures:
        # (MuJoCo's second contact of a capsule pair may lie beyond the margin: capped.)
        got = min(checker.clearance(q), checker.margin)
        checker.set_posture(q)  # (a posture asked about before answers from memory)
        mujoco.mj_kinematics(m, d)
        want = _exhaustive_clearance(m, d, checker.margin)
        assert got == pytest.approx(want, abs=1e-12)
        near += want < checker.margin
    assert near > len(postures) // 2  # the batch does come near things
    # The hand's own model copy: the hand against itself and the placed object.
    hm, hd = checker.hand_model, checker.hand_data
    for q in batch[:15]:
        got = checker.hand_min_distance(q, np.array([0.05, 0.45]), 0.3)
        mujoco.mj_kinematics(hm, hd)
        mujoco.mj_collision(hm, hd)
        ref_d = mujoco.MjData(m)
        ref_d.qpos[:] = hd.qpos
        mujoco.mj_kinematics(m, ref_d)
        mujoco.mj_collision(m, ref_d)
        geom = ref_d.contact.geom
        keep = checker.hand_pairs[geom[:, 0], geom[:, 1]]
        dist = ref_d.contact.dist[keep] - checker.extra[geom[keep, 0], geom[keep, 1]]
        assert got == (dist.min() if dist.size else checker.margin)


def test_the_trunk_is_a_body_the_arm_may_not_pass_through() -> None:
    scene = compose(default_scene_spec())
    checker = CollisionChecker(scene)
    # At rest the arm is clear of the trunk (the upper arm 1.8 cm from its corner).
    assert checker.clearance(scene.start) > 0.0
    # Folded back towards the chest, the hand would be inside the trunk: the checker says so.
    q = scene.start.copy()
    q[:2] = np.radians([110.0, 160.0])
    dist, pair = checker.closest(scene.arm.clip(q))
    assert dist < -0.03 and "trunk" in pair
    # And a plan for a target beside the body keeps the whole movement out of it.
    near = compose(Cylinder(pos=(-0.2, 0.15), diameter=0.04))
    plan = Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(near)
    assert plan.feasible, plan.reason
    m, d = near.model, near.data()
    trunk = m.geom("trunk").id
    fromto = np.zeros(6)
    worst = np.inf
    for q in plan.trajectory.position(np.linspace(0.0, plan.trajectory.duration, 200)):
        d.qpos[near.arm.qpos_adr] = q
        mujoco.mj_kinematics(m, d)
        for g in near.arm_geoms:
            worst = min(worst, mujoco.mj_geomDistance(m, d, g, trunk, 0.05, fromto))
    assert worst > -5e-4


def test_arm_goal_check_can_leave_the_object_to_the_hand(fig11) -> None:
    from prehension.grasp import BodyClear
    from prehension.reproduction.common import START_POSTURES_DEG

    scene, plan = fig11
    # The planned grasp with the digits closed: the pads overlap the object.
    q = plan.goal.copy()
    q[FINGERS] = np.radians(START_POSTURES_DEG["closed"])[FINGERS]
    checker = CollisionChecker(scene, grip_clearance=0.0)
    assert checker.min_distance(q) < 0.0
    assert checker.min_distance(q, with_object=False) >= 0.0
    assert BodyClear(checker, 0.0).evaluate(q[None, :])[0] > 0.0
    assert BodyClear(checker, 0.0, with_object=False).evaluate(q[None, :])[0] == 0.0
    # The same cylinder as an obstacle still counts.
    blocked = compose(
        Cylinder(pos=(0.15, 0.55), diameter=0.04), [Cylinder(pos=(0.0, 0.5), diameter=0.04)]
    )
    other = CollisionChecker(blocked, grip_clearance=0.0)
    assert BodyClear(other, 0.0, with_object=False).evaluate(q[None, :])[0] > 0.0


def test_the_clearance_gradient_skips_only_turns_that_cannot_change_it(fig11) -> None:
    """:meth:`CollisionChecker.clearance_gradient` gives the plain forward differences of
    the clearance, bit for bit, on random postures and on postures near the obstacle and
    the object, and leaves some joints unasked (fewer MuJoCo queries)."""
    scene, plan = fig11
    fast, plain = CollisionChecker(scene), CollisionChecker(scene)
    rng = np.random.default_rng(21)
    postures = np.vstack(
        [rng.uniform(scene.arm.lower, scene.arm.upper, size=(30, 9)), _near_postures(plan, 30)]
    )
    skipped = 0
    for eps in (1e-4, 1e-3):
        for q in postures:
            calls = fast.calls
            dist, grad = fast.clearance_gradient(q, eps)
            want = np.empty(9)
            base = plain.clearance(q.copy())
            for j in range(9):
                dq = q.copy()
                dq[j] += eps
                want[j] = (plain.clearance(dq) - base) / eps
            assert dist == base
            assert np.array_equal(grad, want)
            skipped += 10 - (fast.calls - calls)
    assert skipped > len(postures)


def test_the_gradient_reads_the_contacts_left_at_its_posture(fig11) -> None:
    """A gradient asked at the posture of the last collision query reads the contacts the
    scratch data still holds (one MuJoCo query fewer) and gives the same numbers, bit for
    bit, as a checker that asks MuJoCo again; after queries or kinematics at other postures
    (clearance, the grip distance, a displacement, a posture set directly) it asks again."""
    scene, plan = fig11
    used, fresh = CollisionChecker(scene), CollisionChecker(scene)
    postures = _near_postures(plan, 60)
    reused = 0
    for t, q in enumerate(postures):
        other = postures[(t * 7 + 3) % len(postures)]
        kind = t % 5
        if kind == 0:
            used.clearance(q)
        elif kind == 1:
            used.clearance(q)
            used.displacement(other, q)  # (kinematics at ``other``; the contacts stay q's)
        elif kind == 2:
            used.clearance(q)
            used.clearance(other)
        elif kind == 3:
            used.clearance(q)
            used.min_distance(other)
        else:
            used.clearance(q)
            used.set_posture(other)
        calls = used.calls
        dist, grad = used.clearance_gradient(q, 1e-4)
        asked = used.calls - calls
        fresh._memo.clear()
        fresh._contacts = b""
        want_calls = fresh.calls
        want_dist, want_grad = fresh.clearance_gradient(q, 1e-4)
        assert dist == want_dist and grad.tobytes() == want_grad.tobytes()
        fewer = (fresh.calls - want_calls) - asked
        assert fewer == (1 if kind in (0, 1, 4) else 0)
        reused += fewer
    assert reused > 20


def test_pairs_are_reported_exactly_within_the_margin(fig11) -> None:
    """MuJoCo reports a pair within the sum (MuJoCo 4) or the larger (MuJoCo 3) of its two
    geoms' margins; the checker's model reports it exactly when closer than its margin, so
    no clearance exceeds the margin and a wider checker sees the same near pairs."""
    scene, plan = fig11
    checker = CollisionChecker(scene)
    wide = CollisionChecker(scene, margin=2.0 * checker.margin)
    seen_beyond = 0
    for q in _near_postures(plan, 300):
        assert checker.clearance(q) <= checker.margin
        d = checker._collide(q)
        near = sorted(
            (tuple(g), round(float(x), 12))
            for g, x in zip(d.contact.geom, d.contact.dist, strict=True)
        )
        w = wide._collide(q)
        wide_near = sorted(
            (tuple(g), round(float(x), 12))
            for g, x in zip(w.contact.geom, w.contact.dist, strict=True)
            if x < checker.margin
        )
        seen_beyond += int(np.sum(w.contact.dist >= checker.margin))
        assert all(x < checker.margin for _, x in near)
        assert near == wide_near
    assert seen_beyond > 0  # the wider checker did see pairs the narrow one leaves out


def test_the_first_checker_of_a_scene_answers_as_one_with_fresh_data() -> None:
    # The first checker of a scene takes over the scratch data its model copies were made
    # with; a second one (while the first lives) makes its own.
    scene = compose(Cylinder(pos=(0.05, 0.48), diameter=0.04), [Cylinder((-0.06, 0.4), 0.03)])
    first = CollisionChecker(scene)
    second = CollisionChecker(scene)
    assert first.model is second.model and first.data is not second.data
    rng = np.random.default_rng(2)
    arm = scene.arm
    for q in rng.uniform(arm.lower, arm.upper, (40, 9)):
        assert first.min_distance(q) == second.min_distance(q)
        assert first.min_distances(q) == second.min_distances(q)
        assert first.clearance(q) == second.clearance(q)
        assert first.closest(q) == second.closest(q)


def test_clearance_reads_the_contacts_of_its_own_pass(fig11) -> None:
    # The checker keeps its data's contact list, and a float array's bytes as its memory's
    # key: each answer is the least distance of a fresh read of that pass's contacts (the
    # margin with none), whatever another posture left before; the posture as a list or a
    # strided view answers from memory.
    scene, plan = fig11
    checker = CollisionChecker(scene)
    m, d = checker.model, checker.data
    rng = np.random.default_rng(4)
    other = plan.goal
    postures = [*rng.uniform(scene.arm.lower, scene.arm.upper, (30, 9)), *_near_postures(plan, 30)]
    counts = set()
    for q in postures:
        checker.clearance(other)  # (another pass's contacts left in the data)
        got = checker.clearance(q)
        checker.set_posture(q)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)
        counts.add(min(d.ncon, 2))
        assert got == (float(d.contact.dist.min()) if d.ncon else checker.margin)
        calls = checker.calls
        assert checker.clearance(q.tolist()) == got
        assert checker.clearance(np.asfortranarray(np.stack((q, q)))[0]) == got
        assert checker.calls == calls
    assert counts == {0, 1, 2}  # postures with no contact, with one and with several
