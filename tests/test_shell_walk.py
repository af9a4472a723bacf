"""The via search's exact short-cuts: each shell walked directly while the best fails
(:mod:`prehension.shell_walk`), the repelled via's stop at a fixed point, the range verdict
of one via in floats."""

from __future__ import annotations

import numpy as np
import pytest

from prehension.collision import CollisionChecker
from prehension.constraints import Choice, Hierarchy
from prehension.costs import ViaCost, common_time, displacement_deg
from prehension.grasp import MovementClear, repelled_via
from prehension.params import PlannerParams
from prehension.planner import Planner
from prehension.reproduction import table2_tasks
from prehension.reproduction.tasks import cached_scene
from prehension.search import draw_shells, lattice_dims
from prehension.shell_walk import select_in_turn, walks_in_turn


@pytest.fixture(scope="module")
def table2():
    """Three Table 2 grasps (one upright cylinder, no obstacles) and their planned goals."""
    out = []
    for task in table2_tasks(3, seed=0)[:3]:
        scene = cached_scene(task)
        plan = Planner(PlannerParams(), rng=np.random.default_rng(1)).plan(scene)
        out.append((scene, plan.goal))
    return out


def _via_hierarchy(scene, goal):
    p = PlannerParams()
    k = np.asarray(p.expense)
    clear = MovementClear(
        CollisionChecker(scene), scene.arm, scene.start, goal, 100, p.moment_clearance, 3
    )
    T = float(common_time(displacement_deg(goal, scene.start), k))
    return Hierarchy([clear, ViaCost(scene.start, k, T)]), clear


def _in_turn_written_out(h, parts, ties, best, rng):
    """The shells' selections one by one, as the search made them before."""
    found, begin = 0, 0
    for k, part in enumerate(parts, start=1):
        m = len(part)
        if m:
            better = h.select(part, rng, bound=best.key, ties=ties[begin : begin + m])
            if better is not None:
                best, found = better, k
        begin += m
    return best, found


def _same(a: Choice, b: Choice) -> bool:
    return (
        a.index == b.index
        and a.posture.tobytes() == b.posture.tobytes()
        and a.values.tobytes() == b.values.tobytes()
        and a.key == b.key
        and a.acceptable == b.acceptable
    )


def test_shells_walked_in_turn_choose_as_their_selections(table2) -> None:
    """Around failing and clear centres of real via searches: the same best, the same shell,
    the same moment that failed last left behind, bit for bit, as one selection per shell;
    both the all-failing walk and the hand-over to the selections (once a shell holds a clear
    via) are taken."""
    p = PlannerParams()
    failing_runs = cleared_runs = 0
    for scene, goal in table2:
        arm = scene.arm
        step = p.via_lattice * arm.span
        groups = lattice_dims(range(9), False)
        rng = np.random.default_rng(5)
        centres = np.vstack(
            [scene.start, np.clip(scene.start + rng.normal(0, 0.15, (5, 9)), arm.lower, arm.upper)]
        )
        for centre in centres:
            a, clear_a = _via_hierarchy(scene, goal)
            b, clear_b = _via_hierarchy(scene, goal)
            start_a = a.select(centre[None, :], np.random.default_rng(0))
            start_b = b.select(centre[None, :], np.random.default_rng(0))
            assert start_a is not None and start_b is not None
            if start_a.acceptable:
                continue
            draw = np.random.default_rng(int(rng.integers(1 << 30)))
            joined, sizes, ties = draw_shells(
                centre, 6, groups, step, arm.lower, arm.upper, 64, draw
            )
            begin, parts = 0, []
            for m in sizes:
                parts.append(joined[begin : begin + m])
                begin += m
            want, want_found = _in_turn_written_out(
                a, parts, ties, start_a, np.random.default_rng(9)
            )
            got, got_found = select_in_turn(
                b, joined, parts, ties, start_b, np.random.default_rng(9)
            )
            assert _same(got, want) and got_found == want_found
            assert clear_a.killer == clear_b.killer
            failing_runs += not want.acceptable
            cleared_runs += want.acceptable
    assert failing_runs >= 3 and cleared_runs >= 3


def test_only_one_lazy_requirement_above_a_cost_walks_in_turn(table2) -> None:
    """The via hierarchy walks in turn; a hierarchy of another shape is refused."""
    scene, goal = table2[0]
    h, _ = _via_hierarchy(scene, goal)
    assert walks_in_turn(h)
    cost_only = Hierarchy([h.constraints[1]])
    assert not walks_in_turn(cost_only)
    with pytest.raises(ValueError, match="lazy requirement"):
        select_in_turn(cost_only, scene.start[None, :], [], np.zeros(0), None, None)  # type: ignore[arg-type]


def _repelled_written_out(clear, lower, upper, iterations, via, eps=1e-4):
    """The push as written before: every iteration taken, even once the via stays put."""
    via = via.copy()
    stayed = 0
    for _ in range(iterations):
        if clear.violation(via) == 0.0:
            break
        i = clear.killer
        q = clear.moment(via, i)
        dist, grad = clear.checker.clearance_gradient(q, eps)
        norm2 = float(grad @ grad)
        weight = float(clear.via[i])
        if norm2 < 1e-12 or weight < 1e-3:
            break
        need = clear.exact_clearance(clear.moment(via, i - 1), q) + 0.001
        step = (need - dist) * grad / norm2 / weight
        new = np.minimum(np.maximum(via + np.minimum(np.maximum(step, -0.3), 0.3), lower), upper)
        stayed += new.tobytes() == via.tobytes()
        via = new
    return via, stayed


def test_a_repelled_via_stopped_where_it_stays_is_the_full_push(table2) -> None:
    """The push stops once a round leaves the via where it was: the via, and the moment that
    failed last, are those of every round taken, bit for bit (vias near the joint limits,
    where the clipped push stays put, included)."""
    stayed = 0
    for scene, goal in table2:
        arm = scene.arm
        rng = np.random.default_rng(21)
        vias = np.vstack(
            [
                scene.start,
                np.clip(scene.start + rng.normal(0, 0.1, (4, 9)), arm.lower, arm.upper),
                np.where(rng.random((4, 9)) < 0.5, arm.lower, arm.upper),
            ]
        )
        for via in vias:
            # (The arm's ranges, and ranges that hold some joints at the via's angle, where
            # the clipped push stays put.)
            held = rng.random(9) < 0.7
            limits = [
                (arm.lower, arm.upper),
                (np.where(held, via, arm.lower), np.where(held, via, arm.upper)),
            ]
            for (lower, upper), iterations in zip(limits * 2, (25, 25, 60, 60)):
                _, a = _via_hierarchy(scene, goal)
                _, b = _via_hierarchy(scene, goal)
                want, n = _repelled_written_out(a, lower, upper, iterations, via)
                got = repelled_via(b, lower, upper, iterations=iterations, via=via)
                assert got.tobytes() == want.tobytes() and a.killer == b.killer
                stayed += n
    assert stayed > 0


def test_the_range_verdict_of_one_via_is_that_of_the_arrays(table2) -> None:
    """The verdict of one via joint by joint in floats equals the array bounds' and the
    moments', bit for bit, near the limits and past them, and for a via that is not a
    number."""
    scene, goal = table2[0]
    arm = scene.arm
    _, clear = _via_hierarchy(scene, goal)
    ranges = clear.ranges
    rng = np.random.default_rng(2)
    outside = 0
    for scale in (0.01, 0.3, 1.5):
        for offset in rng.normal(0.0, scale, (300, 9)):
            got = ranges.outside(offset)
            want = ranges._outside_arrays(offset)
            assert np.float64(got).tobytes() == np.float64(want).tobytes()
            outside += got > 0.0
    nan = np.zeros(9)
    nan[4] = np.nan
    assert np.float64(ranges.outside(nan)).tobytes() == (
        np.float64(ranges._outside_arrays(nan)).tobytes()
    )
    assert outside > 100 and arm.lower.shape == (9,)
