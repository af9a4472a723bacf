"""The search's fast paths give exactly the answers of the plain ones (real MuJoCo queries).

A selection asks a cheap level only about the candidates still in the running and screens by
travel cost first; a shell is gathered from each joint's angles; the pads of a few rows are
computed alone; the collision checker's model copies are made once per scene.  Each must
change nothing, bit for bit.
"""

from __future__ import annotations

import gc

import mujoco
import numpy as np
import pytest

from prehension.collision import CollisionChecker, _prepare
from prehension.constraints import Constraint, Hierarchy
from prehension.grasp import (
    ApertureMatch,
    BodyClear,
    GraspOnTarget,
    HandClear,
    MovementClear,
    TravelCost,
    ViaCost,
)
from prehension.grasp_axes import grasp_options
from prehension.model import ARM_JOINTS, FINGER_JOINTS, varying_joints
from prehension.movement import Trajectory
from prehension.planner import Planner, PlannerParams
from prehension.scene import Cylinder, compose
from prehension.search import lattice_dims, shell, shell_offsets


@pytest.fixture(scope="module")
def fig11():
    scene = compose(
        Cylinder(pos=(0.0, 0.5), diameter=0.04), [Cylinder(pos=(-0.04, 0.40), diameter=0.024)]
    )
    plan = Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(scene)
    return scene, plan


def _bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a).tobytes()


class Plain(Constraint):
    """A level as the selection saw it before its fast paths: every cheap level over the
    whole batch (no screening, no row evaluation)."""

    def __init__(self, inner: Constraint) -> None:
        self.inner = inner
        self.name, self.kind, self.expensive = inner.name, inner.kind, inner.expensive

    def evaluate(self, postures: np.ndarray) -> np.ndarray:
        return self.inner.evaluate(postures)

    def evaluate_at(self, postures: np.ndarray, index: int) -> float:
        if isinstance(self.inner, HandClear):  # the placements of the whole batch
            mid, yaw = self.inner._placements(postures)
            return self.inner._distance(postures[index], mid[index], float(yaw[index]))
        return self.inner.evaluate_at(postures, index)

    def satisfied(self, values: np.ndarray) -> np.ndarray:
        return self.inner.satisfied(values)


def _reference_shell(centre, k, groups, step, lower, upper, budget, rng):
    """``centre + offsets * step`` within the limits: the shell as first written."""
    offsets = shell_offsets(k, len(groups), budget, rng)
    column = np.full(len(centre), len(groups), dtype=np.int64)
    for dim, group in enumerate(groups):
        column[group] = dim
    padded = np.concatenate((offsets, np.zeros((len(offsets), 1), dtype=np.int64)), axis=1)
    post = centre + padded[:, column] * np.where(column < len(groups), step, 0.0)
    ok = np.all((post >= lower - 1e-12) & (post <= upper + 1e-12), axis=1)
    return post[ok]


def test_shells_are_the_offsets_times_the_steps_bit_for_bit(fig11) -> None:
    arm = fig11[0].arm
    rng = np.random.default_rng(3)
    for t in range(300):
        active = (FINGER_JOINTS, ARM_JOINTS, range(9))[t % 3]
        groups = lattice_dims(active, bool(t % 2))
        # Centres anywhere in range, some on a limit (a via clipped to it).
        centre = rng.uniform(arm.lower, arm.upper)
        if t % 5 == 0:
            centre[t % 9] = arm.upper[t % 9]
        k = int(rng.integers(1, 20))
        step = rng.choice([0.01, 0.03, 0.1]) * arm.span
        budget = int(rng.choice([64, 1024]))
        got = shell(centre, k, groups, step, arm.lower, arm.upper, budget, np.random.default_rng(t))
        want = _reference_shell(
            centre, k, groups, step, arm.lower, arm.upper, budget, np.random.default_rng(t)
        )
        assert got.shape == want.shape
        assert got.flags["C_CONTIGUOUS"]
        assert _bits(got) == _bits(want)


def _random_shell(arm, centre, t: int, budget: int, rng: np.random.Generator) -> np.ndarray:
    """A shell of a random size around ``centre`` on the 1 % lattice, moving the fingers,
    the arm or all nine joints by turns (``t % 3``)."""
    active = (FINGER_JOINTS, ARM_JOINTS, range(9))[t % 3]
    return shell(
        centre,
        int(rng.integers(1, 12)),
        lattice_dims(active, False),
        0.01 * arm.span,
        arm.lower,
        arm.upper,
        budget,
        rng,
    )


def test_the_pads_of_a_few_rows_are_those_of_the_whole_batch(fig11) -> None:
    arm = fig11[0].arm
    rng = np.random.default_rng(4)
    differ = 0
    for t in range(200):
        batch = _random_shell(arm, rng.uniform(arm.lower, arm.upper), t, 1024, rng)
        if len(batch) < 4:
            continue
        index, thumb = arm.pads(batch)
        for size in (1, 2, len(batch) // 5):
            rows = np.sort(rng.choice(len(batch), size=size, replace=False))
            ri, rt = arm.pads(batch[rows], varying=varying_joints(batch))
            assert _bits(ri) == _bits(index[rows]) and _bits(rt) == _bits(thumb[rows])
            alone = arm.pads(batch[rows])  # the rows' own varying joints
            differ += _bits(alone[0]) != _bits(index[rows])
    # Without the batch's varying joints the last bits do differ (why they are passed).
    assert differ > 0


def _hierarchies(scene, plan):
    """The planner's hand, arm and via hierarchies (a fresh set each call: the via level
    keeps state between evaluations)."""
    p = PlannerParams()
    arm = scene.arm
    checker = CollisionChecker(scene, grip_clearance=p.grip_clearance)
    k = np.asarray(p.expense)
    q0 = scene.start
    grasp = grasp_options(scene.target)[0]
    hand = [
        HandClear(checker, arm, grasp.object_axis, p.goal_clearance, grasp.offset),
        ApertureMatch(arm, grasp.width, *p.aperture_margin),
        TravelCost(FINGER_JOINTS, q0, k, p.instructed_time),
    ]
    body = [
        BodyClear(checker, p.goal_clearance),
        GraspOnTarget(arm, grasp.centre, p.grasp_tolerance),
        TravelCost(ARM_JOINTS, q0, k, p.instructed_time),
    ]
    clear = MovementClear(checker, arm, q0, plan.goal, 100, p.moment_clearance, 3)
    via = [clear, ViaCost(q0, k, plan.movement_time)]
    return (
        (hand, FINGER_JOINTS, plan.goal),
        (body, ARM_JOINTS, plan.goal),
        (via, range(9), plan.via),
    )


def test_selection_with_screens_and_rows_chooses_as_the_whole_batch_ranking(fig11) -> None:
    """Hand, arm and via hierarchies on shells around postures near the plan's: the same
    choice (index, values and key, bit for bit) or the same refusal, and the same draws."""
    scene, plan = fig11
    arm = scene.arm
    rng = np.random.default_rng(5)
    screened = 0
    for (levels, active, near), (others, _, _) in zip(
        _hierarchies(scene, plan), _hierarchies(scene, plan)
    ):
        fast, plain = Hierarchy(levels), Hierarchy([Plain(c) for c in others])
        groups = lattice_dims(active, False)
        step = (0.03 if len(active) == 9 else 0.01) * arm.span
        for t in range(25):
            centre = np.clip(near + rng.normal(0.0, 0.05, 9), arm.lower, arm.upper)
            start = plain.select(centre[None, :], np.random.default_rng(t))
            bound = start.key if start is not None else None
            for k in (1, 3, 6):
                batch = shell(centre, k, groups, step, arm.lower, arm.upper, 256, rng)
                ra, rb = np.random.default_rng(100 + t), np.random.default_rng(100 + t)
                got, want = fast.select(batch, ra, bound), plain.select(batch, rb, bound)
                assert ra.random() == rb.random()  # the same draws were made
                if want is None:
                    assert got is None
                    continue
                assert got is not None and got.index == want.index
                assert _bits(got.values) == _bits(want.values) and got.key == want.key
                screened += bound is not None and bound[0] == 0.0
                bound = want.key
    assert screened > 0  # the screens were used


def test_checkers_share_the_scene_copies_and_answer_as_fresh_ones(fig11) -> None:
    """A checker made from the cached copies answers every query as one made from scratch,
    on a random batch of postures and along every moment of a set of movements; two
    checkers of a scene keep their own scratch data."""
    scene, plan = fig11
    a, b = CollisionChecker(scene), CollisionChecker(scene)
    assert a.model is b.model and a.data is not b.data
    prep = _prepare(scene, a.margin, 0.008, True, False)  # fresh copies, never cached
    fresh, fresh_hand = mujoco.MjData(prep.model), mujoco.MjData(prep.hand_model)
    fresh.qpos[:], fresh_hand.qpos[:] = prep.qpos, prep.hand_qpos
    rng = np.random.default_rng(6)
    arm = scene.arm
    batch = rng.uniform(arm.lower, arm.upper, size=(150, 9))
    vias = [scene.start, plan.via, *rng.uniform(arm.lower, arm.upper, size=(3, 9))]
    moments = [Trajectory(scene.start, plan.goal, v, plan.movement_time).moments(100) for v in vias]
    for q in np.vstack([batch, *moments]):
        fresh.qpos[a.qpos_adr] = q
        mujoco.mj_kinematics(prep.model, fresh)
        mujoco.mj_collision(prep.model, fresh)
        want = float(fresh.contact.dist.min()) if fresh.ncon else a.margin
        b.clearance(rng.uniform(arm.lower, arm.upper))  # the other checker's data moves
        assert a.clearance(q) == want
        assert a.min_distance(q) == b.min_distance(q)
    for q in batch[:30]:
        fresh_hand.qpos[a.qpos_adr] = q
        got = a.hand_min_distance(q, np.array([0.02, 0.47]), 0.4)
        assert got == b.hand_min_distance(q, np.array([0.02, 0.47]), 0.4)
    # A checker that is gone leaves its scratch data to the next one.
    data = b.data
    del b
    gc.collect()
    assert CollisionChecker(scene).data is data


def test_cheap_levels_value_rows_as_within_the_whole_batch(fig11) -> None:
    """``evaluate_rows`` of every cheap level of the grasp: the rows' values of
    ``evaluate`` over the whole batch, bit for bit (and so the bound comparisons too)."""
    scene, plan = fig11
    arm = scene.arm
    p = PlannerParams()
    k = np.asarray(p.expense)
    grasp = grasp_options(scene.target)[0]
    levels = [
        ApertureMatch(arm, grasp.width, *p.aperture_margin),
        GraspOnTarget(arm, grasp.centre, p.grasp_tolerance),
        GraspOnTarget(arm, grasp.centre, p.grasp_tolerance, direction=0.3),
        TravelCost(FINGER_JOINTS, scene.start, k, p.instructed_time),
        TravelCost(ARM_JOINTS, scene.start, k, None),
        ViaCost(scene.start, k, plan.movement_time),
    ]
    rng = np.random.default_rng(7)
    for t in range(120):
        centre = np.clip(plan.goal + rng.normal(0.0, 0.1, 9), arm.lower, arm.upper)
        batch = _random_shell(arm, centre, t, 512, rng)
        if len(batch) < 4:
            continue
        for c in levels:
            whole = c.evaluate(batch)
            for size in (1, 3, len(batch) // 4):
                rows = np.sort(rng.choice(len(batch), size=size, replace=False))
                # (A copy: a batch whose pads are all known already answers from them.)
                assert _bits(c.evaluate_rows(batch.copy(), rows)) == _bits(whole[rows])


def test_plans_made_in_threads_at_once_are_those_made_one_by_one(fig11) -> None:
    """Threads share the scene's checker copies but not their scratch data nor the levels'
    memos: the same plans, bit for bit, as one at a time."""
    from concurrent.futures import ThreadPoolExecutor

    scene = fig11[0]

    def plan(seed: int):
        p = Planner(PlannerParams(), rng=np.random.default_rng(seed)).plan(scene)
        return _bits(p.goal), _bits(p.via), p.postures_evaluated, p.collision_queries

    alone = [plan(s) for s in range(4)]
    with ThreadPoolExecutor(4) as pool:
        together = list(pool.map(plan, [*range(4), *range(4)]))
    assert together == alone + alone
