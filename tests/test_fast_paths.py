"""The search's fast paths give exactly the answers of the plain ones (real MuJoCo queries).

A selection asks a cheap level only about the candidates still in the running and screens by
travel cost first; a shell is gathered from each joint's angles; the pads of a few rows are
computed alone; the collision checker's model copies are made once per scene; a diffusion
draws all its shells first and judges them in one selection (the via's along the cost); a
batch of shells answers from the table of angles it was gathered from (pads, varying joints,
travel costs); the optimistic walk sorts only what it reaches.  Each must change nothing, bit
for bit.
"""

from __future__ import annotations

import gc

import mujoco
import numpy as np
import pytest

from prehension import lattice
from prehension.collision import CollisionChecker, _prepare
from prehension.constraints import Constraint, Hierarchy, lex_order
from prehension.costs import row_sums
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
from prehension.scene import Box, Cylinder, compose
from prehension.search import (
    SearchOutcome,
    diffuse,
    draw_shells,
    lattice_dims,
    shell,
    shell_offsets,
    step_bounds,
)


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
            x, y = mid[index].tolist()
            return self.inner._distance(postures[index], x, y, float(yaw[index]))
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


def test_shells_drawn_at_once_are_those_drawn_one_by_one(fig11) -> None:
    """:func:`draw_shells`: each shell's rows bit for bit :func:`shell`'s, the tie-breaks
    drawn between the shells as a shell-by-shell search draws them, and the generator left
    in the same state."""
    arm = fig11[0].arm
    rng = np.random.default_rng(8)
    cut = 0
    for t in range(150):
        active = (FINGER_JOINTS, ARM_JOINTS, range(9))[t % 3]
        groups = lattice_dims(active, bool(t % 2))
        centre = rng.uniform(arm.lower, arm.upper)
        if t % 4 == 0:  # on a limit, or one step from it
            j = int(rng.integers(0, 9))
            centre[j] = arm.upper[j] if t % 8 else arm.lower[j]
        deadline = int(rng.integers(0, 16))
        step = rng.choice([0.01, 0.03, 0.1]) * arm.span
        budget = int(rng.choice([64, 1024]))
        in_range = t % 5 == 1
        bounds = step_bounds(centre, groups, step, arm.lower, arm.upper) if in_range else None
        ra, rb = np.random.default_rng(t), np.random.default_rng(t)
        got, sizes, ties = draw_shells(
            centre, deadline, groups, step, arm.lower, arm.upper, budget, ra, in_range, bounds
        )
        want, want_ties = [], []
        for k in range(1, deadline + 1):
            one = shell(centre, k, groups, step, arm.lower, arm.upper, budget, rb, in_range, bounds)
            want.append(one)
            if len(one):
                want_ties.append(rb.random(len(one)))
            cut += (
                len(one) < shell_offsets(k, len(groups), budget, np.random.default_rng(0)).shape[0]
            )
        assert sizes == [len(w) for w in want]
        assert got.flags["C_CONTIGUOUS"] and got.shape == (sum(sizes), 9)
        assert _bits(got) == _bits(np.concatenate(want) if want else np.zeros((0, 9)))
        assert _bits(ties) == _bits(np.concatenate(want_ties) if want_ties else np.zeros(0))
        assert ra.random() == rb.random()
    assert cut > 0  # some shells were cut by the limits


def _diffuse_shell_by_shell(
    hierarchy, start, active, step, lower, upper, deadline, rng, budget, extend_to=0
):
    """The diffusion as first written: each shell drawn and judged in turn."""
    groups = lattice_dims(active, False)
    best, found, evaluated, k = start, 0, 0, 0
    while k < deadline or (k < extend_to and not best.acceptable):
        k += 1
        cands = shell(start.posture, k, groups, step, lower, upper, budget, rng)
        evaluated += len(cands)
        better = hierarchy.select(cands, rng, bound=best.key)
        if better is not None:
            best, found = better, k
    return SearchOutcome(best, found, evaluated, max(deadline, k))


def test_a_diffusion_over_joined_shells_chooses_as_shell_by_shell(fig11) -> None:
    """Hand, arm and via diffusions around postures near the plan's, some with a deadline
    too short to find a clear movement (the via's walk then hands over to the shells): the
    same outcome (choice, values and key bit for bit, shell, count, deadline) and the same
    draws."""
    scene, plan = fig11
    arm = scene.arm
    rng = np.random.default_rng(9)
    outcomes: dict[tuple[int, bool], int] = {}
    for (levels, active, near), (others, _, _) in zip(
        _hierarchies(scene, plan), _hierarchies(scene, plan)
    ):
        joined, alone = Hierarchy(levels), Hierarchy(others)
        step = (0.03 if len(active) == 9 else 0.01) * arm.span
        budget = 64 if len(active) == 9 else 512
        for t in range(12):
            spread = 0.05 if len(active) < 9 else (0.01, 0.05, 0.15)[t % 3]
            centre = np.clip(near + rng.normal(0.0, spread, 9), arm.lower, arm.upper)
            start = alone.select(centre[None, :], np.random.default_rng(t))
            assert start is not None
            deadline = int(rng.integers(1, 5 if len(active) == 9 else 9))
            extend = 12 if t % 2 else 0
            ra, rb = np.random.default_rng(200 + t), np.random.default_rng(200 + t)
            got = diffuse(
                joined,
                start,
                active,
                step,
                arm.lower,
                arm.upper,
                deadline,
                ra,
                budget,
                extend_to=extend,
            )
            want = _diffuse_shell_by_shell(
                alone, start, active, step, arm.lower, arm.upper, deadline, rb, budget, extend
            )
            assert ra.random() == rb.random()
            assert (got.shell, got.evaluated, got.deadline) == (
                want.shell,
                want.evaluated,
                want.deadline,
            )
            assert got.choice.index == want.choice.index and got.choice.key == want.choice.key
            assert _bits(got.choice.values) == _bits(want.choice.values)
            assert _bits(got.choice.posture) == _bits(want.choice.posture)
            key = (len(active), bool(want.choice.acceptable))
            outcomes[key] = outcomes.get(key, 0) + 1
    # A clear movement found and not (the walk handing over to the shells) both compared.
    assert outcomes.get((9, True), 0) > 0 and outcomes.get((9, False), 0) > 0, outcomes


def test_joinable_batches_value_each_row_as_its_own_batch(fig11) -> None:
    """Where a hierarchy allows joining batches, every cheap level values a row of the
    joined batch as within its own batch, bit for bit."""
    scene, plan = fig11
    arm = scene.arm
    rng = np.random.default_rng(10)
    joins = 0
    for levels, _, near in _hierarchies(scene, plan):
        h = Hierarchy(levels)
        for t in range(20):
            centre = np.clip(near + rng.normal(0.0, 0.05, 9), arm.lower, arm.upper)
            parts = [_random_shell(arm, centre, t, 128, rng) for _ in range(3)]
            parts = [p for p in parts if len(p)]
            if not parts:
                continue
            whole = np.concatenate(parts)
            if not h.joinable(parts, whole):
                continue
            joins += 1
            ends = np.cumsum([len(p) for p in parts])
            for c in levels:
                if c.expensive:
                    continue
                together = c.evaluate(whole.copy())
                for part, e in zip(parts, ends):
                    own = c.evaluate(part.copy())
                    assert _bits(together[e - len(part) : e]) == _bits(own)
    assert joins > 0


def test_a_via_diffusion_that_finds_no_clear_movement_ends_as_shell_by_shell(fig11) -> None:
    """Vias near the start (the straight movement collides) and deadlines too short: the
    walk along the cost finds nothing clear and the shells decide, from the movement check's
    state as it was before the walk (its failing values depend on it)."""
    scene, plan = fig11
    arm = scene.arm
    rng = np.random.default_rng(11)
    failed = 0
    for t in range(16):
        (levels, active, _), (others, _, _) = (
            _hierarchies(scene, plan)[2],
            _hierarchies(scene, plan)[2],
        )
        joined, alone = Hierarchy(levels), Hierarchy(others)
        # Both movement checks start from the same moment that failed last.
        others[0].killer = levels[0].killer = int(rng.integers(0, 100))
        centre = np.clip(scene.start + rng.normal(0.0, 0.02, 9), arm.lower, arm.upper)
        start = alone.select(centre[None, :], np.random.default_rng(t))
        joined.select(centre[None, :], np.random.default_rng(t))
        assert start is not None
        step = 0.03 * arm.span
        deadline = int(rng.integers(1, 4))
        ra, rb = np.random.default_rng(300 + t), np.random.default_rng(300 + t)
        got = diffuse(joined, start, active, step, arm.lower, arm.upper, deadline, ra, 16)
        want = _diffuse_shell_by_shell(
            alone, start, active, step, arm.lower, arm.upper, deadline, rb, 16
        )
        assert ra.random() == rb.random()
        assert (got.shell, got.choice.index, got.choice.key) == (
            want.shell,
            want.choice.index,
            want.choice.key,
        )
        if not want.choice.acceptable:  # (a walk that decides leaves its own state)
            assert levels[0].killer == others[0].killer
            failed += 1
    assert failed > 8


def test_a_movement_check_asked_again_answers_as_a_fresh_one(fig11) -> None:
    """The movement check keeps each moment's verdict on a via: asked about vias again (in
    any order, from any moment that failed last), it gives the value and moves the moment
    that failed last as a fresh check does."""
    scene, plan = fig11
    arm = scene.arm
    p = PlannerParams()
    checker = CollisionChecker(scene)

    def fresh() -> MovementClear:
        return MovementClear(checker, arm, scene.start, plan.goal, 100, p.moment_clearance, 3)

    kept = fresh()
    rng = np.random.default_rng(12)
    vias = [
        np.clip(c + rng.normal(0.0, s, 9), arm.lower, arm.upper)
        for c, s in [(scene.start, 0.03), (plan.via, 0.02), (plan.via, 0.1)] * 8
    ]
    again = failed = 0
    for t in range(150):
        via = vias[int(rng.integers(0, len(vias)))]
        kept.killer = int(rng.integers(0, 100)) if t % 3 == 0 else kept.killer
        one = fresh()
        one.killer = kept.killer
        again += via.tobytes() in kept._known
        value = kept.violation(via)
        assert value == one.violation(via) and kept.killer == one.killer
        failed += value > 0.0
    assert again > 50 and failed > 20


def test_a_checker_asked_the_same_posture_again_answers_as_before(fig11) -> None:
    """The last clearance and displacement are answered from memory: the same values as
    MuJoCo's, whatever was asked in between (other postures, other queries)."""
    scene = fig11[0]
    arm = scene.arm
    kept, plain = CollisionChecker(scene), CollisionChecker(scene)
    rng = np.random.default_rng(13)
    qs = [rng.uniform(arm.lower, arm.upper) for _ in range(6)]
    repeats = 0
    for t in range(120):
        a, b = qs[int(rng.integers(0, 6))], qs[int(rng.integers(0, 6))]
        if t % 4 == 0:
            kept.min_distance(b)  # another query on the same scratch data in between
        calls = kept.calls
        assert kept.clearance(a) == plain.clearance(a.copy())
        repeats += kept.calls == calls
        assert kept.displacement(a, b) == plain.displacement(a.copy(), b.copy())
    assert repeats > 10


def test_the_walk_along_the_cost_chooses_as_the_selection(fig11) -> None:
    """``select_cheapest`` on the hand and arm hierarchies (no stateful level): where it
    decides, the selection's choice with the same tie-breaks, bit for bit; undecided only
    when no candidate and not the bound meets every requirement."""
    scene, plan = fig11
    arm = scene.arm
    rng = np.random.default_rng(14)
    decided = undecided = 0
    for levels, active, near in _hierarchies(scene, plan)[:2]:
        h = Hierarchy(levels)
        assert h.walks()
        for t in range(30):
            centre = np.clip(near + rng.normal(0.0, 0.03, 9), arm.lower, arm.upper)
            batch = _random_shell(arm, centre, (0, 1)[len(active) == 3] + 3 * t, 512, rng)
            if not len(batch):
                continue
            ties = rng.random(len(batch))
            first = h.select(batch[:1], np.random.default_rng(t))
            bound = None if t % 3 == 0 or first is None else first.key
            done, got = h.select_cheapest(batch, ties, bound=bound)
            want = h.select(batch, np.random.default_rng(0), bound=bound, ties=ties)
            if not done:
                undecided += 1
                assert want is None or not want.acceptable
                continue
            decided += 1
            if want is None:
                assert got is None
                continue
            assert got is not None and (got.index, got.key) == (want.index, want.key)
            assert _bits(got.values) == _bits(want.values)
    assert decided > 10 and undecided > 0


def test_a_drawn_batch_answers_from_its_table_as_from_its_rows(fig11) -> None:
    """The table a batch of shells was gathered from (:mod:`prehension.lattice`): the pads,
    the joints that vary and the levels' batch contexts of the batch and of its row slices
    are those of an unregistered copy, bit for bit; other arrays are not mistaken for it."""
    arm = fig11[0].arm
    rng = np.random.default_rng(21)
    level = HandClear(CollisionChecker(fig11[0]), arm)
    for t in range(40):
        active = (FINGER_JOINTS, ARM_JOINTS, range(9))[t % 3]
        groups = lattice_dims(active, bool(t % 2))
        centre = rng.uniform(arm.lower, arm.upper)
        step = rng.choice([0.01, 0.03]) * arm.span
        joined, sizes, _ = draw_shells(
            centre, int(rng.integers(1, 16)), groups, step, arm.lower, arm.upper, 1024, rng
        )
        if not len(joined):
            continue
        ends = np.cumsum(sizes).tolist()
        parts = [joined[e - m : e] for m, e in zip(sizes, ends) if m]
        for batch in [joined, *parts, joined[3:40], joined[len(joined) // 2 :], joined[-1:]]:
            plain = batch.copy()  # the same numbers, not the registered batch
            assert not lattice.holds(plain) and lattice.turns(plain, np.ones(9, bool)) is None
            assert lattice.holds(batch)
            want_varying = (plain != plain[0]).any(axis=0)
            assert np.array_equal(varying_joints(batch), want_varying)
            assert level.batch_context(batch) == tuple(want_varying.tolist())
            assert _bits(lattice.turns(batch, want_varying)) == _bits(
                np.exp(1j * plain[:, want_varying]).T
            )
            for got, want in zip(arm.pads(batch), arm.pads(plain)):
                assert _bits(got) == _bits(want)
        # Not the batch: a copy of its rows, its columns, a strided view, a 1-D row.
        for other in (joined[[0, 1]], joined[:, :5], joined[::2], joined[0]):
            assert not lattice.holds(other)


def test_row_sums_add_as_numpy_sums_a_row() -> None:
    """:func:`row_sums` over columns: NumPy's sum of each row, bit for bit, for every row
    length it takes (fewer than 8 entries), wherever the rows lie in memory; longer rows
    are refused."""
    rng = np.random.default_rng(4)
    for m in range(8):
        for shift in range(4):  # rows at several offsets from an allocation's start
            block = np.exp(rng.normal(0.0, 8.0, 20_000 * m + shift))
            block *= rng.choice([-1.0, 1.0], block.shape)
            rows = block[shift:].reshape(20_000, m)
            assert _bits(row_sums(np.ascontiguousarray(rows.T))) == _bits(rows.sum(axis=-1))
    with pytest.raises(ValueError, match="row_sums"):
        row_sums(np.zeros((8, 3)))


def test_travel_costs_of_drawn_shells_are_those_of_their_rows(fig11) -> None:
    """A travel cost level over a batch of shells, valued once per angle of the table and
    gathered, and over rows of it: the values of an unregistered copy, bit for bit (with an
    instructed time; without one every posture's own common time)."""
    arm, start = fig11[0].arm, fig11[0].start
    rng = np.random.default_rng(5)
    expense = np.asarray(PlannerParams().expense)
    for t in range(24):
        active = (FINGER_JOINTS, ARM_JOINTS, range(9))[t % 3]
        centre = rng.uniform(arm.lower, arm.upper)
        joined, _, _ = draw_shells(
            centre,
            int(rng.integers(1, 16)),
            lattice_dims(active, False),
            rng.choice([0.01, 0.03]) * arm.span,
            arm.lower,
            arm.upper,
            1024,
            rng,
        )
        if not len(joined):
            continue
        rows = np.sort(rng.choice(len(joined), len(joined) // 3 + 1, replace=False))
        for time in (100.0, float(rng.uniform(1.0, 300.0)), None):
            level = TravelCost(active, start, expense, time)
            for batch in (joined, joined[len(joined) // 4 :]):
                plain = batch.copy()
                assert _bits(level.evaluate(batch)) == _bits(level.evaluate(plain))
                some = rows[rows < len(batch)]
                assert _bits(level.evaluate_rows(batch, some)) == _bits(
                    level.evaluate_rows(plain, some)
                )


def test_the_lazy_order_is_the_lexicographic_sort() -> None:
    """:func:`lex_order`, split by each column's least and sorted as asked: NumPy's stable
    lexicographic order, whole, for keys with many ties, few candidates and many."""
    rng = np.random.default_rng(6)
    for _ in range(200):
        n = int(rng.choice([1, 2, 5, 64, 65, 300, 513, 5000]))
        cols = []
        for _ in range(int(rng.integers(1, 5))):
            kind = int(rng.integers(0, 3))
            if kind == 0:
                col = np.zeros(n)  # an optimistic lazy level: every candidate ties
            elif kind == 1:
                col = rng.integers(0, 3, n).astype(np.float64)  # a few values
            else:
                col = rng.random(n)
            cols.append(col)
        want = np.lexsort(cols[::-1]).tolist()
        assert list(lex_order(cols)) == want
        walk = lex_order(cols)  # a walk that stops early gets the same first entries
        assert [next(walk) for _ in range(min(n, 70))] == want[:70]


def test_a_batch_of_vias_is_checked_against_the_ranges_as_each_alone(fig11) -> None:
    """``MovementClear.evaluate_at`` checks the joint ranges of its whole batch at once: the
    same value as a fresh check of each via alone, bit for bit, for vias whose movements stay
    within the ranges, pass them or come within rounding of them; a row changed after the
    batch was seen is checked alone.  (The posture at the moment that failed last, computed
    for every row of the batch at once, is each row's own: the same values as each alone.)"""
    scene, plan = fig11
    arm = scene.arm
    p = PlannerParams()
    checker = CollisionChecker(scene)

    def fresh() -> MovementClear:
        return MovementClear(checker, arm, scene.start, plan.goal, 100, p.moment_clearance, 3)

    rng = np.random.default_rng(4)
    vias = np.vstack(
        [
            np.clip(plan.via + rng.normal(0.0, 0.05, (40, 9)), arm.lower, arm.upper),
            rng.uniform(arm.lower, arm.upper, (40, 9)),  # many of them pass a limit
            np.repeat(plan.via[None, :], 9, axis=0),
        ]
    )
    vias[-9:][np.arange(9), np.arange(9)] = arm.upper  # at a limit exactly
    kept, outside = fresh(), 0
    for t, i in enumerate(rng.permutation(len(vias)).tolist()):
        if t == 60:
            vias[i] = plan.via  # changed after the batch was seen
        one = fresh()
        one.killer = kept.killer
        value = kept.evaluate_at(vias, i)
        want = one.violation(vias[i].copy())
        assert np.float64(value).tobytes() == np.float64(want).tobytes()
        assert kept.killer == one.killer
        outside += one._outside(vias[i]) > 0.0
    assert 10 < outside < len(vias) - 10


class _Column(Constraint):
    """A level whose value of a candidate is a fixed table's entry (the candidate's number in
    its first joint), recording which candidates a lazy selection asks about."""

    def __init__(self, table: np.ndarray, kind: str, expensive: bool) -> None:
        self.table, self.kind, self.expensive = table, kind, expensive  # type: ignore[assignment]
        self.name = f"{kind} {'lazy' if expensive else 'cheap'}"
        self.asked: list[int] = []

    def evaluate(self, postures: np.ndarray) -> np.ndarray:
        return self.table[postures[:, 0].astype(np.int64)]

    def evaluate_at(self, postures: np.ndarray, index: int) -> float:
        self.asked.append(int(postures[index, 0]))
        return float(self.table[int(postures[index, 0])])


def _columns(
    lazy: np.ndarray, cheap: np.ndarray, cost: np.ndarray, top: int, extra: bool
) -> tuple[Hierarchy, _Column]:
    """A lazy requirement (first, or below a cheap one when ``top``), a cheap requirement
    and a cost; ``extra``: a second lazy requirement that every candidate meets, above the
    cost (the general walk)."""
    a = _Column(lazy, "requirement", True)
    b = _Column(cheap, "requirement", False)
    ranked: list[Constraint] = [a, b] if top == 0 else [b, a]
    if extra:
        ranked.append(_Column(np.zeros(len(lazy)), "requirement", True))
    return Hierarchy([*ranked, _Column(cost, "cost", False)]), a


def test_the_walk_of_one_lazy_level_asks_and_chooses_as_the_general_walk() -> None:
    """A selection whose only lazy level fails its first candidate walks without the general
    walk's bookkeeping: the same candidates asked in the same order, the same choice (index,
    values, key) or refusal, against the general walk (the same levels and a second lazy
    level that every candidate meets), for tables with many ties, with and without a bound,
    and against the whole lexicographic sort."""
    rng = np.random.default_rng(21)
    walks = 0
    for t in range(300):
        n = int(rng.choice([2, 9, 80, 700, 3000]))
        lazy = rng.choice([0.0, 0.25, 0.5, 1.0], n, p=[0.05, 0.35, 0.3, 0.3])
        if t % 5 == 0:
            lazy = rng.choice([0.25, 0.5], n)  # every candidate fails it
        cheap = rng.integers(0, 3, n).astype(np.float64)
        cost = rng.integers(0, 4, n).astype(np.float64) if t % 2 else rng.random(n)
        postures = np.zeros((n, 9))
        postures[:, 0] = np.arange(n)
        ties = rng.random(n)
        top = int(rng.integers(0, 2))  # the lazy level first, or below the cheap one

        order = np.lexsort((ties, cost, lazy, cheap) if top else (ties, cost, cheap, lazy))
        for bound in (None, "first", "middle"):
            b = None
            if bound is not None:
                r = int(order[0 if bound == "first" else len(order) // 2])
                vals = (lazy[r], cheap[r]) if top == 0 else (cheap[r], lazy[r])
                b = (*map(float, vals), float(cost[r]), float(ties[r]))
            fast, fa = _columns(lazy, cheap, cost, top, False)
            general, ga = _columns(lazy, cheap, cost, top, True)
            got = fast.select(postures, np.random.default_rng(0), bound=b, ties=ties)
            gb = None if b is None else (*b[:2], 0.0, *b[2:])
            want = general.select(postures, np.random.default_rng(0), bound=gb, ties=ties)
            assert fa.asked == ga.asked
            walks += len(fa.asked) > 1
            if want is None:
                assert got is None
                if b is None:
                    raise AssertionError("a selection without a bound chooses")
                continue
            assert got is not None and got.index == want.index
            assert _bits(got.values) == _bits(want.values[[0, 1, 3]])
            assert got.key == (*want.key[:2], *want.key[3:])
            if b is None:
                assert got.index == int(order[0])  # the least of the whole sort
    assert walks > 100


def test_the_hands_least_distance_is_numpys_least_over_its_contacts() -> None:
    """``hand_min_distance`` takes the least of its contacts' distances (less the grip
    clearance of each pair) in Python floats: bit for bit NumPy's least over the same
    arrays, for hands of random digits around objects placed between their pads (many
    contacts each)."""
    scene = compose(Cylinder(pos=(0.0, 0.5), diameter=0.089))
    checker = CollisionChecker(scene, grip_clearance=0.008)
    level = HandClear(checker, scene.arm)
    rng = np.random.default_rng(8)
    postures = np.repeat(scene.start[None, :], 300, axis=0)
    fingers = list(FINGER_JOINTS)
    lo, hi = scene.arm.lower[fingers], scene.arm.upper[fingers]
    postures[:, fingers] = rng.uniform(lo, hi, (300, len(fingers)))
    mid, yaw = level._placements(postures)
    many = 0
    for q, xy, a in zip(postures, mid, yaw.tolist()):
        got = checker.hand_min_distance(q, xy, a)
        d = checker.hand_data
        if not d.ncon:
            assert got == checker.margin
            continue
        geom = d.contact.geom
        want = (d.contact.dist - checker.extra[geom[:, 0], geom[:, 1]]).min()
        assert type(got) is float and got == float(want)
        many += d.ncon >= 4
    assert many > 100


def test_the_bodys_least_distances_are_numpys_least_over_its_contacts() -> None:
    """``min_distance`` (with and without the object) and ``min_distances`` take their
    least in Python floats: bit for bit NumPy's least over the contact arrays, the grip
    clearance taken off each pair, the object's pairs or all but the obstacles' left out,
    for random postures among an object and obstacles (many contacts each)."""
    scene = compose(
        Cylinder(pos=(0.0, 0.5), diameter=0.05),
        [Cylinder(pos=(-0.04, 0.40), diameter=0.03), Box(pos=(0.09, 0.5), size=(0.04, 0.04, 0.1))],
    )
    checker = CollisionChecker(scene, grip_clearance=0.008)
    m = checker.model
    body = m.geom_bodyid
    obj = body == body[scene.object_geom]
    obstacle = np.zeros(m.ngeom, dtype=bool)
    obstacle[list(scene.obstacle_geoms)] = True
    rng = np.random.default_rng(3)
    lo, hi = scene.arm.lower, scene.arm.upper
    goal = Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(scene).goal
    centres = np.repeat(np.stack([scene.start, goal]), 300, axis=0)
    postures = np.clip(centres + rng.normal(0.0, 0.2, centres.shape), lo, hi)
    with_obstacle = with_object = 0
    for q in postures:
        alone = checker.min_distance(q, with_object=False)
        both, near = checker.min_distances(q)
        got = checker.min_distance(q)
        d = checker.data
        if not d.ncon:
            assert got == alone == both == near == checker.margin
            continue
        a, b = d.contact.geom[:, 0], d.contact.geom[:, 1]
        dist = d.contact.dist - checker.extra[a, b]
        keep = ~(obj[a] | obj[b])
        hit = obstacle[a] | obstacle[b]
        assert type(got) is float and got == both == float(dist.min())
        assert alone == (float(dist[keep].min()) if keep.any() else checker.margin)
        assert near == (float(dist[hit].min()) if hit.any() else checker.margin)
        with_obstacle += d.ncon >= 3 and hit.any()
        with_object += d.ncon >= 3 and not keep.all()
    assert with_obstacle > 20 and with_object > 20
