"""Shells within the joint ranges and a via search that goes on until the movement is clear."""

from __future__ import annotations

from typing import Any

import numpy as np

from prehension.constraints import Choice, Cost, Hierarchy, Requirement
from prehension.model import Arm
from prehension.planner import Planner, PlannerParams
from prehension.scene import Cylinder, compose
from prehension.search import diffuse, in_range_offsets, shell, shell_offsets, step_bounds


def test_in_range_shell_is_the_shell_cut_to_the_bounds() -> None:
    rng = np.random.default_rng(0)
    low, high = np.array([-1, 0, -3]), np.array([4, 2, 0])
    for k in range(1, 6):
        every = shell_offsets(k, 3, 10_000, rng)
        inside = every[np.all((every >= low) & (every <= high), axis=1)]
        got = in_range_offsets(k, low, high, 10_000, rng)
        assert {tuple(r) for r in got} == {tuple(r) for r in inside}
    # Beyond every bound the shell is empty.
    assert in_range_offsets(5, low, high, 10_000, rng).shape == (0, 3)


def _in_range_offsets_in_numpy(
    k: int, low: np.ndarray, high: np.ndarray, budget: int, rng: np.random.Generator
) -> np.ndarray:
    """The box's shell as first written, every step an array operation (the reference)."""
    lo, hi = np.maximum(low, -k), np.minimum(high, k)
    n = len(lo)
    if k == 0 or np.any(hi < lo):
        return np.zeros((1 if k == 0 else 0, n), dtype=np.int64)
    faces = np.concatenate((2 * np.flatnonzero(lo == -k), 2 * np.flatnonzero(hi == k) + 1))
    if faces.size == 0:
        return np.zeros((0, n), dtype=np.int64)
    sizes = hi - lo + 1
    inner = np.maximum(0, np.minimum(hi, k - 1) - np.maximum(lo, 1 - k) + 1)
    if float(np.prod(sizes.astype(np.float64)) - np.prod(inner.astype(np.float64))) <= budget:
        axes = [np.arange(a, b + 1) for a, b in zip(lo.tolist(), hi.tolist())]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n)
        return np.asarray(grid[np.abs(grid).max(axis=1) == k], dtype=np.int64)
    out = lo + np.floor(rng.random((budget, n)) * sizes).astype(np.int64)
    face = faces[rng.integers(0, faces.size, size=budget)]
    out[np.arange(budget), face // 2] = np.where(face % 2 == 1, k, -k)
    return np.minimum(np.maximum(out, lo), hi)


def test_in_range_offsets_are_the_array_versions_bit_for_bit() -> None:
    # Boxes of the searches' sizes, shells enumerated and sampled, near and past the bounds,
    # and far shells whose sizes' product exceeds what floats hold exactly: the same offsets
    # and the generator left in the same state.
    draw = np.random.default_rng(7)
    for i in range(400):
        n = int(draw.choice([3, 6, 9]))
        k = int(draw.integers(0, 120 if i % 2 else 6))
        low = draw.integers(-130, 3, n)  # (at times above 0 or above high: an empty box)
        high = draw.integers(-3, 130, n)
        budget = int(draw.choice([64, 1024]))
        seed = int(draw.integers(1 << 30))
        a, b = np.random.default_rng(seed), np.random.default_rng(seed)
        got = in_range_offsets(k, low, high, budget, a)
        want = _in_range_offsets_in_numpy(k, low, high, budget, b)
        assert got.dtype == want.dtype and got.shape == want.shape
        assert got.tobytes() == want.tobytes()
        assert a.bit_generator.state == b.bit_generator.state


def test_a_far_sampled_shell_keeps_its_budget_within_the_ranges() -> None:
    arm = Arm.load()
    rng = np.random.default_rng(1)
    centre = arm.home.copy()
    centre[0] = arm.lower[0]  # the shoulder at its limit: half of every shell lies outside
    groups = [[j] for j in range(9)]
    step = 0.01 * arm.span
    k, budget = 40, 64
    plain = shell(centre, k, groups, step, arm.lower, arm.upper, budget, rng)
    inside = shell(centre, k, groups, step, arm.lower, arm.upper, budget, rng, in_range=True)
    assert len(inside) == budget > len(plain)
    low, high = step_bounds(centre, groups, step, arm.lower, arm.upper)
    steps = np.rint((inside - centre) / step).astype(int)
    assert np.all(np.abs(steps).max(axis=1) == k)
    assert np.all((steps >= low) & (steps <= high))
    assert np.all((inside >= arm.lower - 1e-12) & (inside <= arm.upper + 1e-12))


class FarEnough(Requirement):
    """Met only at least ``k`` lattice steps from the origin along the first joint."""

    name = "far enough"

    def __init__(self, k: int, step: float) -> None:
        self.k, self.step = k, step

    def evaluate(self, postures: np.ndarray) -> np.ndarray:
        return np.maximum(0.0, self.k - np.abs(postures[:, 0]) / self.step - 1e-9)


class Distance(Cost):
    """How far the posture is from the origin (the nearer, the better)."""

    name = "distance"

    def evaluate(self, postures: np.ndarray) -> np.ndarray:
        return np.abs(postures).sum(axis=1)


def _diffuse(
    first: Requirement, deadline: int, bound: float, seed: int, budget: int, **kwargs: Any
) -> tuple[bool, int, int]:
    """One diffusion around the origin over the first two joints (steps of 0.1, the joints
    within +-``bound``); returns (acceptable, shell found, deadline reached)."""
    step = np.full(9, 0.1)
    h = Hierarchy([first, Distance()])
    start = np.zeros(9)
    vals = h.evaluate_all(start[None, :])[0]
    centre = Choice(0, start, vals, (*vals.tolist(), 0.0), False)
    out = diffuse(
        h,
        centre,
        [0, 1],
        step,
        np.full(9, -bound),
        np.full(9, bound),
        deadline,
        np.random.default_rng(seed),
        budget,
        **kwargs,
    )
    return out.choice.acceptable, out.shell, out.deadline


def _search(deadline: int, extend_to: int) -> tuple[bool, int, int]:
    return _diffuse(FarEnough(5, 0.1), deadline, 10.0, 0, 1000, extend_to=extend_to)


def test_diffusion_goes_on_past_its_deadline_only_until_acceptable() -> None:
    assert _search(2, 0) == (False, 2, 2)  # the article's stop at the deadline
    assert _search(2, 20) == (True, 5, 5)  # on, one shell at a time, to the first that meets it
    assert _search(2, 4) == (False, 4, 4)  # never past the bound (g in the planner)
    assert _search(8, 20) == (True, 5, 8)  # met before the deadline: the deadline as it was


def test_article_preset_finds_the_fig4_movement_clear_past_the_deadline() -> None:
    """The Fig. 4 grasp needs via offsets beyond 15 shells of 1 %; the article preset goes on
    until the movement is clear.  The next via deadline follows the shell the via lies in
    once its offsets are cut (``via_descent``: where a full search would have found it):
    one up when that is at or past the deadline, one down when before it."""
    scene = compose(Cylinder(pos=(0.0, 0.5), diameter=0.05))
    stopped = 0
    for seed in range(3):
        plan = Planner(PlannerParams.article(), rng=np.random.default_rng(seed)).plan(scene)
        assert plan.feasible, plan.reason
        found = int(plan.via_source.removeprefix("shell "))
        assert plan.via_deadline_after == plan.via_deadline_before + (
            1 if found >= plan.via_deadline_before else -1
        )
        sampled = Planner(
            PlannerParams.article(via_descent=False), rng=np.random.default_rng(seed)
        ).plan(scene)
        assert sampled.via_cycles > sampled.via_deadline_before  # searched past the deadline
        assert sampled.via_deadline_after == sampled.via_deadline_before + 1
        short = PlannerParams.article(via_until_clear=False)
        stopped += not Planner(short, rng=np.random.default_rng(seed)).plan(scene).feasible
    assert stopped >= 1


class AtPocket(Requirement):
    """Met only at one lattice posture: offsets ``at`` [steps] of the first two joints."""

    name = "at the pocket"

    def __init__(self, at: tuple[int, int], step: float) -> None:
        self.at, self.step = np.array(at), step

    def evaluate(self, postures: np.ndarray) -> np.ndarray:
        off = np.rint(postures[:, :2] / self.step)
        return np.abs(off - self.at).sum(axis=1).astype(np.float64)


def _pocket_search(passes: int, extend_to: int = 5, budget: int = 3) -> tuple[bool, int, int]:
    # Five steps either way: shell 5 is the last with postures.
    return _diffuse(
        AtPocket((3, -2), 0.1), 1, 0.5, 2, budget, extend_to=extend_to, in_range=True, passes=passes
    )


def test_a_sampled_search_that_reaches_the_last_shell_draws_the_shells_again() -> None:
    """Shell 3 holds 24 postures, the budget draws 3 of each shell: one pass out to the last
    shell misses the one acceptable posture; further passes draw the shells again until
    they find it, and what they find counts as found at the deadline reached (the last
    shell).  With the shells enumerated (budget above their size) one pass finds it."""
    ok, _, reached = _pocket_search(1)
    assert not ok and reached == 5
    assert _pocket_search(200) == (True, 5, 5)
    assert _pocket_search(1, budget=100) == (True, 3, 3)
    # Passes act only on a search that goes on past its deadline.
    assert _pocket_search(200, extend_to=0) == _pocket_search(1, extend_to=0)
    assert not _pocket_search(200, extend_to=0)[0]


def test_article_preset_draws_the_via_shells_again_rather_than_withhold_the_movement() -> None:
    """A Table 2 object (grain .10, the digits nearly closed at the start) whose sampled via
    shells out to g hold no clear movement in one pass (the preset's): further passes
    (``via_passes``) find one.  A movement cleared in the first pass is planned as before,
    bit for bit."""
    from prehension.reproduction.common import START_POSTURES_DEG

    start = np.radians(START_POSTURES_DEG["closed"])
    scene = compose(Cylinder(pos=(0.07000245, 0.38308679), diameter=0.05035213), start=start)
    plans = {
        (seed, passes): Planner(
            PlannerParams.article(grain=0.1, deadline=10, via_passes=passes),
            rng=np.random.default_rng(seed),
        ).plan(scene)
        for seed in (0, 2)
        for passes in (1, 16)
    }
    once, again = plans[2, 1], plans[2, 16]
    assert not once.feasible and once.via_cycles == 10  # searched out to g, none clear
    assert again.feasible and again.via_postures_evaluated > once.via_postures_evaluated
    # The next via deadline follows the shell of the via once its offsets are cut (where a
    # full search would have found it; ``via_descent``), as for a via of the first pass.
    found, before = int(again.via_source.removeprefix("shell ")), again.via_deadline_before
    assert again.via_deadline_after == min(10, max(0, before + (1 if found >= before else -1)))
    first, same = plans[0, 1], plans[0, 16]
    assert first.feasible and same.feasible
    for a, b in ((first.goal, same.goal), (first.via, same.via)):
        assert a.tobytes() == b.tobytes()
    assert PlannerParams.article().via_passes == PlannerParams().via_passes == 1
