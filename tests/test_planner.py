"""Costs, elimination by aspects, posture memory, diffusion and the planner on real MuJoCo."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prehension.constraints import Constraint, Hierarchy
from prehension.costs import common_time, optimal_time, travel_cost
from prehension.errors import InvalidInputError, MemoryFileError
from prehension.grasp import ApertureMatch, GraspOnTarget, PointAt
from prehension.memory import PostureMemory
from prehension.model import Arm
from prehension.planner import Planner, PlannerParams
from prehension.scene import Cylinder, compose, default_scene_spec
from prehension.search import (
    COUPLED_PAIRS,
    lattice_dims,
    next_deadline,
    shell,
    shell_offsets,
    shell_size,
)


class Column(Constraint):
    """A synthetic level: the value is one column of the 'posture'."""

    def __init__(self, col: int, kind: str = "requirement", expensive: bool = False) -> None:
        self.col, self.kind, self.expensive = col, kind, expensive  # type: ignore[assignment]
        self.name = f"col{col}"
        self.calls = 0

    def evaluate(self, postures: np.ndarray) -> np.ndarray:
        self.calls += len(postures)
        return postures[:, self.col].copy()


def test_costs_equations() -> None:
    assert optimal_time(0.0, 2.0) == pytest.approx(0.0)
    assert optimal_time(np.e - 1, 1.5) == pytest.approx(1.5)
    alpha, k = np.array([10.0, 0.0, 30.0]), np.array([1.0, 1.0, 0.5])
    t = common_time(alpha, k)
    w = k * alpha
    assert t == pytest.approx((w * k * np.log(alpha + 1)).sum() / w.sum())
    # Eq. 6 minimises eq. 3 over the common time.
    ts = np.linspace(0, 10, 2001)
    costs = [float(travel_cost(alpha, k, float(x))) for x in ts]
    assert ts[int(np.argmin(costs))] == pytest.approx(float(t), abs=0.01)
    assert float(travel_cost(alpha, k, None)) == pytest.approx(min(costs), rel=1e-4)


@pytest.mark.parametrize("lazy", [False, True])
def test_elimination_by_aspects_lower_level_never_overrides(lazy: bool) -> None:
    rng = np.random.default_rng(0)
    h = Hierarchy([Column(0, expensive=lazy), Column(1), Column(2, kind="cost")])
    # Candidate 0 wins level 1 outright even though it is worst on the lower levels.
    cands = np.array([[0.0, 5.0, 9.0], [0.1, 0.0, 0.0], [0.2, 0.0, 0.0]])
    assert h.select(cands, rng).index == 0
    # Among level-1 ties, level 2 decides; then the cost.
    cands = np.array([[0.0, 0.3, 1.0], [0.0, 0.0, 5.0], [0.0, 0.0, 2.0], [1.0, 0.0, 0.0]])
    choice = h.select(cands, rng)
    assert choice.index == 2 and choice.acceptable
    full = h.evaluate_all(cands)
    assert h.rank(full, rng)[0] == 2


def test_lazy_selection_matches_full_ranking_and_saves_work() -> None:
    rng = np.random.default_rng(1)
    cands = rng.random((400, 3))
    cands[:, 0] = np.where(rng.random(400) < 0.7, 0.0, cands[:, 0])
    lazy = Column(0, expensive=True)
    h = Hierarchy([lazy, Column(1, kind="cost")])
    choice = h.select(cands, np.random.default_rng(5))
    order = np.lexsort((cands[:, 1], cands[:, 0]))
    assert choice.index == order[0]
    assert lazy.calls < len(cands) / 4


@pytest.mark.parametrize("seed", range(6))
def test_lazy_selection_with_a_bound_is_the_full_ranking(seed: int) -> None:
    """With ties on every level, lazy levels in two places and a bound from a previous best,
    the selection is the lexicographic minimum of the full keys (values, then the seeded
    tie-break) that beats the bound, or none; it draws the same numbers either way."""
    rng = np.random.default_rng(seed)
    n = 300
    cands = rng.integers(0, 3, size=(n, 4)).astype(float)
    cands[:, 0] *= rng.random(n) < 0.3  # the first lazy level is mostly met
    h = Hierarchy(
        [Column(0, expensive=True), Column(1), Column(2, expensive=True), Column(3, "cost")]
    )
    full = h.evaluate_all(cands)
    for trial in range(8):
        bound = None
        if trial:
            j = int(rng.integers(n))
            bound = (*full[j].tolist(), float(rng.random()))
        tie = np.random.default_rng(100 + trial).random(n)
        keys = [(*full[i].tolist(), float(tie[i])) for i in range(n)]
        best = min(range(n), key=lambda i: keys[i])
        want = None if bound is not None and not keys[best] < bound else best
        choice = h.select(cands, np.random.default_rng(100 + trial), bound=bound)
        assert (choice.index if choice else None) == want
        if choice is not None:
            assert choice.key == keys[want] and np.array_equal(choice.values, full[want])
        after = np.random.default_rng(100 + trial)
        after.random(n)
        used = np.random.default_rng(100 + trial)
        h.select(cands, used, bound=bound)
        assert used.random() == after.random()  # the tie-break draws, whatever happened


def test_ties_broken_by_the_seeded_generator() -> None:
    h = Hierarchy([Column(0)])
    cands = np.zeros((50, 1))
    a = [h.select(cands, np.random.default_rng(s)).index for s in range(20)]
    b = [h.select(cands, np.random.default_rng(s)).index for s in range(20)]
    assert a == b and len(set(a)) > 5


def test_shells_are_chebyshev_and_sampled_when_large() -> None:
    rng = np.random.default_rng(0)
    off = shell_offsets(2, 3, 10_000, rng)
    assert len(off) == shell_size(2, 3) == 98
    assert np.all(np.abs(off).max(axis=1) == 2) and len(np.unique(off, axis=0)) == 98
    big = shell_offsets(7, 9, 256, rng)
    assert big.shape == (256, 9) and np.all(np.abs(big).max(axis=1) == 7)


def test_deadline_rule() -> None:
    assert next_deadline(15, 3, True, 100) == 14
    assert next_deadline(15, 15, True, 100) == 16
    assert next_deadline(15, 2, False, 100) == 16
    assert next_deadline(0, 0, True, 100) == 1
    assert next_deadline(100, 100, True, 100) == 100
    assert next_deadline(1, 0, True, 10) == 0


def test_memory_round_trip_and_bad_files(tmp_path) -> None:
    arm = Arm.load()
    mem = PostureMemory.seeded(arm.lower, arm.upper, np.random.default_rng(0), capacity=5)
    mem.add(arm.home)
    assert len(mem) == 5 and np.array_equal(mem.array()[-1], arm.home)
    path = mem.save(tmp_path / "memory.json")
    back = PostureMemory.load(path)
    assert np.array_equal(back.array(), mem.array()) and back.capacity == 5
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(MemoryFileError, match="corrupt"):
        PostureMemory.load(tmp_path / "bad.json")
    doc = json.loads(path.read_text())
    doc["joint_names"] = doc["joint_names"][:-1]
    (tmp_path / "other.json").write_text(json.dumps(doc))
    with pytest.raises(MemoryFileError, match="joints"):
        PostureMemory.load(tmp_path / "other.json")
    with pytest.raises(MemoryFileError, match="not found"):
        PostureMemory.load(tmp_path / "missing.json")
    assert not list(tmp_path.glob(".memory.json.*"))
    bad = arm.home.copy()
    bad[4] = np.nan
    with pytest.raises(InvalidInputError, match=r"postures\[1, 4\].*finite"):
        PostureMemory(5, [arm.home, bad])
    with pytest.raises(InvalidInputError, match="postures.*rows of 9"):
        PostureMemory(5, [arm.home[:8]])
    with pytest.raises(InvalidInputError, match="postures.*rows of 9"):
        PostureMemory(5, [arm.home, arm.home[:8]])  # ragged
    # The array view follows additions.
    first = mem.array()
    mem.add(arm.lower)
    assert np.array_equal(mem.array()[-1], arm.lower) and not np.array_equal(first, mem.array())


def test_hand_built_constraints() -> None:
    arm = Arm.load()
    q = arm.home[None, :]
    width = float(arm.aperture(q)[0])
    assert ApertureMatch(arm, width - 0.002, 0.001, 0.004).evaluate(q)[0] == 0.0
    assert ApertureMatch(arm, width, 0.001, 0.004).evaluate(q)[0] == pytest.approx(0.001)
    centre = arm.grasp_point(q)[0]
    assert GraspOnTarget(arm, centre, 0.002).evaluate(q)[0] == 0.0
    assert GraspOnTarget(arm, centre + [0.0, 0.01], 0.002).evaluate(q)[0] == pytest.approx(0.008)
    tip = arm.planar(q).index_tip[0]
    assert PointAt(arm, "index_tip", tip).evaluate(q)[0] == 0.0
    with pytest.raises(InvalidInputError, match="index_tip"):
        PointAt(arm, "elbow_tip", tip)


def test_params_validation() -> None:
    with pytest.raises(InvalidInputError, match="grain"):
        PlannerParams(grain=0)
    with pytest.raises(InvalidInputError, match=r"deadline.*\[0, 10\]"):
        PlannerParams(grain=0.1, deadline=15)
    with pytest.raises(InvalidInputError, match=r"deadline.*\[0, 2\].*grain 0.5.*0.0689"):
        PlannerParams(grain=0.5)  # the default deadline needs a finer grain
    with pytest.raises(InvalidInputError, match="shoulder"):
        PlannerParams(expense=(-1,) + (1,) * 8)
    with pytest.raises(InvalidInputError, match=r"via_grain.*\(0, 0.5\]"):
        PlannerParams(via_grain=0.0)
    with pytest.raises(InvalidInputError, match=r"hand_rounds.*\[1, 1000\]"):
        PlannerParams(hand_rounds=0)


def test_via_lattice_is_the_coarser_of_the_two_grains() -> None:
    assert PlannerParams().via_lattice == 0.03
    assert PlannerParams(grain=0.05).via_lattice == 0.05
    assert PlannerParams(via_grain=None).via_lattice == 0.01
    assert PlannerParams(grain=0.1, deadline=10, via_grain=None).via_lattice == 0.1


@pytest.mark.parametrize(
    ("pos", "diameter", "seed"),
    [((-0.056, 0.431), 0.096, 2), ((0.1, 0.45), 0.098, 0), ((-0.12, 0.4), 0.094, 1)],
)
def test_wide_objects_get_a_hand(pos: tuple[float, float], diameter: float, seed: int) -> None:
    """Objects near the hand's widest precision grip: the hand's rounds find the fingers."""
    scene = compose(Cylinder(pos=pos, diameter=diameter))
    plan = Planner(PlannerParams(), rng=np.random.default_rng(seed)).plan(scene)
    assert plan.feasible, plan.reason
    assert 0.001 - 1e-9 <= float(scene.arm.aperture(plan.goal)) - diameter <= 0.004 + 1e-9


@pytest.fixture(scope="module")
def default_plan():
    scene = compose(default_scene_spec())
    planner = Planner(PlannerParams(), rng=np.random.default_rng(0))
    return scene, planner, planner.plan(scene)


def test_default_grasp_is_feasible_clear_and_straddles(default_plan) -> None:
    scene, planner, plan = default_plan
    assert plan.feasible, plan.reason
    arm = scene.arm
    width = scene.target.width
    assert 0.001 - 1e-9 <= float(arm.aperture(plan.goal)) - width <= 0.004 + 1e-9
    assert np.linalg.norm(arm.grasp_point(plan.goal) - scene.target.centre) <= 0.002
    assert planner.checker(scene).min_distance(plan.goal) >= 0.0
    dense = planner.recheck(scene, plan)
    assert dense.samples == 10 * plan.moments_checked
    assert dense.deepest_penetration <= 0.0005
    # The straight movement collides here, so the plan makes a detour.
    assert not np.array_equal(plan.via, plan.start)
    assert plan.trajectory.position(plan.trajectory.duration).tolist() == plan.goal.tolist()


def test_same_seed_same_plan() -> None:
    scene = compose(Cylinder(pos=(0.0, 0.5), diameter=0.04))
    a = Planner(PlannerParams(deadline=6), rng=np.random.default_rng(7)).plan(scene)
    b = Planner(PlannerParams(deadline=6), rng=np.random.default_rng(7)).plan(scene)
    assert np.array_equal(a.goal, b.goal) and np.array_equal(a.via, b.via)
    assert a.levels == b.levels and a.postures_evaluated == b.postures_evaluated
    t = np.linspace(0.0, 1.0, 50)
    np.testing.assert_array_equal(a.trajectory.position(t), b.trajectory.position(t))
    # Two-sided: the generator drives the plan, so other seeds give other plans (a planner
    # that ignored its generator, or seeded one of its own, would give one plan for all).
    others = [
        Planner(PlannerParams(deadline=6), rng=np.random.default_rng(s)).plan(scene)
        for s in (8, 9, 10)
    ]
    assert any(
        not (np.array_equal(o.goal, a.goal) and np.array_equal(o.via, a.via)) for o in others
    )


def test_practice_lowers_the_deadline_and_an_infeasible_task_raises_it() -> None:
    scene = compose(Cylinder(pos=(0.0, 0.5), diameter=0.05))
    planner = Planner(PlannerParams(deadline=8), rng=np.random.default_rng(0))
    plans = [planner.plan(scene) for _ in range(16)]
    deadlines = [p.deadline_after for p in plans]
    # Practice: after the first trials the deadline falls, and so does the travel cost.
    assert deadlines[-1] < 8 and deadlines[-1] < max(deadlines) - 3
    assert plans[-1].travel_cost < 0.8 * plans[0].travel_cost
    # Out of reach: reported infeasible, the deadline rises.
    far = compose(Cylinder(pos=(-0.55, 0.75), diameter=0.05))
    before = planner.deadline
    bad = planner.plan(far)
    assert not bad.feasible and "grasp point" in bad.reason
    assert planner.deadline == before + 1


def test_expense_reduces_that_joints_displacement() -> None:
    """The 1995 compensation result on a grid of tasks: a dearer elbow moves less.

    (With the grasp point pinned to the object the shoulder's displacement is nearly fixed by
    the target, so the elbow and the wrist are the joints that trade.)
    """
    moved: dict[float, list[float]] = {1.0: [], 3.0: []}
    for pos in [(-0.05, 0.45), (0.05, 0.5), (0.1, 0.4), (-0.1, 0.4)]:
        scene = compose(Cylinder(pos=pos, diameter=0.04))
        for k in moved:
            params = PlannerParams(expense=(1.0, k, 1.0, 1, 1, 1, 1, 1, 1), via_rounds=1)
            plan = Planner(params, rng=np.random.default_rng(0)).plan(scene)
            moved[k].append(abs(plan.goal[1] - plan.start[1]))
    assert all(b <= a + 1e-9 for a, b in zip(moved[1.0], moved[3.0]))
    assert np.mean(moved[3.0]) < 0.9 * np.mean(moved[1.0])


def test_intermediate_obstacle_needs_and_gets_a_detour() -> None:
    """The article's Fig. 11 kind: an obstacle between the hand and the object."""
    scene = compose(
        Cylinder(pos=(0.0, 0.5), diameter=0.04), [Cylinder(pos=(-0.04, 0.40), diameter=0.024)]
    )
    planner = Planner(PlannerParams(), rng=np.random.default_rng(0))
    plan = planner.plan(scene)
    assert plan.feasible, plan.reason
    straight = planner.checker(scene)
    from prehension.movement import Trajectory

    direct = Trajectory.direct(plan.start, plan.goal)
    assert min(straight.min_distance(q) for q in direct.moments(100)) < 0  # it was in the way
    assert not np.array_equal(plan.via, plan.start)
    dense = planner.recheck(scene, plan)
    assert dense.deepest_penetration <= 0.0005 and dense.min_distance > -0.0005
    # The compound movement stays within every joint's range (Table 1).
    arm = scene.arm
    moments = plan.trajectory.moments(1000)
    assert np.all(moments >= arm.lower - 1e-9) and np.all(moments <= arm.upper + 1e-9)


def test_free_movement_keeps_the_start_as_via() -> None:
    scene = compose(default_scene_spec())
    goal = Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(scene).goal
    start = goal.copy()
    start[3] += np.radians(10)  # the hand open a little wider, right at the object
    free = compose(default_scene_spec().target, start=scene.arm.clip(start))
    plan = Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(free)
    assert plan.feasible and plan.via_source == "start"
    assert np.array_equal(plan.via, plan.start)


def test_collision_levels_on_hand_built_postures() -> None:
    from prehension.collision import CollisionChecker
    from prehension.grasp import BodyClear

    scene = compose(default_scene_spec())
    clear = BodyClear(CollisionChecker(scene), clearance=0.0)
    home = scene.start[None, :]
    assert clear.evaluate(home)[0] == 0.0
    # Fold the index finger through the thumb: the hand overlaps itself.
    folded = scene.start.copy()
    folded[4:7] = scene.arm.upper[4:7]
    folded[7:9] = scene.arm.lower[7:9]
    folded[3] = scene.arm.lower[3]
    assert clear.evaluate(folded[None, :])[0] > 0.0


def test_a_new_hierarchy_runs_through_the_same_search() -> None:
    """The 1995 pointing task: bring the index tip to a target, cheaply."""
    from prehension.grasp import TravelCost
    from prehension.search import diffuse, retrieve

    arm = Arm.load()
    target = np.array([-0.05, 0.45])
    start = arm.home
    h = Hierarchy(
        [PointAt(arm, "index_tip", target, 0.01), TravelCost(range(9), start, np.ones(9), 100.0)]
    )
    rng = np.random.default_rng(0)
    memory = PostureMemory.seeded(arm.lower, arm.upper, rng, capacity=200)
    cands = np.vstack((start[None, :], memory.array()))
    out = diffuse(
        h, retrieve(h, cands, rng), range(9), 0.01 * arm.span, arm.lower, arm.upper, 15, rng, 512
    )
    assert out.choice.acceptable
    tip = arm.planar(out.choice.posture).index_tip
    assert np.linalg.norm(tip - target) <= 0.01


def test_object_behind_the_hand_gets_a_detour() -> None:
    """The article's experiment, its 45-degree targets: shoulder or elbow velocity crosses zero."""
    from prehension.measures import reverses

    hand = np.array([0.0, 0.2])
    pos = hand + 0.3 * np.array([np.cos(np.radians(45)), np.sin(np.radians(45))])
    scene = compose(Cylinder(pos=tuple(pos), diameter=0.03))
    plan = Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(scene)
    assert plan.feasible, plan.reason
    assert not np.array_equal(plan.via, plan.start)
    t = np.linspace(0, plan.trajectory.duration, 501)
    vel = plan.trajectory.velocity(t)
    assert reverses(vel[:, 0]) or reverses(vel[:, 1])


# -- PlannerParams over random values (hypothesis) -----------------------------------------

_PARAM_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-5, 10**7),
    st.booleans(),
    st.none(),
    st.text(max_size=3),
    st.lists(st.floats(-1.0, 200.0), max_size=10).map(tuple),
)


@settings(max_examples=60, deadline=None)
@given(
    overrides=st.dictionaries(
        st.sampled_from([f.name for f in dataclasses.fields(PlannerParams)]),
        _PARAM_VALUES,
        max_size=4,
    )
)
def test_planner_params_accept_or_name_the_field(overrides: dict[str, object]) -> None:
    fields = {f.name for f in dataclasses.fields(PlannerParams)}
    try:
        params = PlannerParams(**overrides)  # type: ignore[arg-type]
    except InvalidInputError as exc:
        # The documented error, naming one of the fields given (an element of it, for tuples).
        base = exc.field.split("[")[0].split(" ")[0]
        assert base in fields, exc
        # The deadline's range is [0, g], g from the grain: a coarse grain alone can refuse
        # the default deadline, and the message then names the grain too.
        if base == "deadline" and "deadline" not in overrides:
            assert "grain" in overrides and "grain" in str(exc), exc
        else:
            assert base in overrides, exc
        return
    # Accepted: every number is finite and in range, every flag a bool, the lattice bounded.
    assert 1 <= params.g <= 10_000 and 0 <= params.deadline <= params.g
    assert all(math.isfinite(x) and x > 0 for x in params.expense)
    assert isinstance(params.coupled, (bool, np.bool_))
    assert isinstance(params.refine, (bool, np.bool_))
    for name, value in dataclasses.asdict(params).items():
        if isinstance(value, float):
            assert math.isfinite(value), name


def test_coupled_joints_move_together_in_the_search() -> None:
    arm = Arm.load()
    step = (arm.upper - arm.lower) / 100
    centre = 0.5 * (arm.lower + arm.upper)
    active = list(range(3, 9))
    for coupled in (False, True):
        groups = lattice_dims(active, coupled)
        post = shell(centre, 2, groups, step, arm.lower, arm.upper, 4096, np.random.default_rng(0))
        lattice = np.round((post - centre) / step).astype(int)
        together = all(np.array_equal(lattice[:, a], lattice[:, b]) for a, b in COUPLED_PAIRS)
        # Coupled: the proximal and distal joints of each digit take the same lattice steps;
        # uncoupled they move independently (a shell of 2 holds postures where they differ).
        assert together == coupled
        assert len(groups) == len(active) - (2 if coupled else 0)
    plans = [
        Planner(PlannerParams(coupled=c), rng=np.random.default_rng(1)).plan(
            compose(Cylinder(pos=(0.0, 0.5), diameter=0.05))
        )
        for c in (False, True)
    ]
    assert all(p.feasible for p in plans)
    assert not np.array_equal(plans[0].goal, plans[1].goal)  # the parameter reaches the plan


def test_no_instructed_time_uses_the_optimal_time_of_equation_6() -> None:
    scene = compose(Cylinder(pos=(0.0, 0.5), diameter=0.05))
    timed = Planner(PlannerParams(), rng=np.random.default_rng(1)).plan(scene)
    free = Planner(PlannerParams(instructed_time=None), rng=np.random.default_rng(1)).plan(scene)
    assert timed.movement_time == pytest.approx(100.0)
    assert free.feasible and free.movement_time != pytest.approx(100.0)
    # Eq. 6: the common time of the goal's joint displacements [deg] with Table 1's expense.
    alpha = np.degrees(np.abs(free.goal - free.start))
    expected = float(common_time(alpha, np.asarray(PlannerParams().expense)))
    assert free.movement_time == pytest.approx(expected, rel=1e-9)
    assert free.trajectory.duration == pytest.approx(free.movement_time * 0.01)
