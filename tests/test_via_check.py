"""The movement check's fast path answers as its rule applied to the whole path (real MuJoCo).

The check computes only the moments it examines, each alone; skips the motion bound for a
moment at least the cap away from everything; keeps the last interval's motion; and reads the
chain's points from the scratch data when it already holds that posture's kinematics.  Each
must change nothing: the same values, bit for bit, the same moment that failed last and the
same number of MuJoCo collision queries as the rule written out over :meth:`postures`.
"""

from __future__ import annotations

import numpy as np
import pytest

from prehension.collision import CollisionChecker
from prehension.grasp import MovementClear, repelled_via
from prehension.movement import compound_weights, main_fraction, via_offset
from prehension.planner import Planner, PlannerParams
from prehension.scene import Cylinder, compose


@pytest.fixture(scope="module")
def fig11():
    scene = compose(
        Cylinder(pos=(0.0, 0.5), diameter=0.04), [Cylinder(pos=(-0.04, 0.40), diameter=0.024)]
    )
    plan = Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(scene)
    return scene, plan


def _rule(clear: MovementClear, via: np.ndarray) -> float:
    """The movement rule written out over the whole path (moment that failed last first, then
    coarse to fine), with the check's public steps; moves ``clear.killer`` as the check does."""
    outside = clear._outside(via)
    if outside:
        return outside
    path = clear.postures(via)
    distance = clear._distance
    order = [clear.killer, *[i for i in clear.order.tolist() if i != clear.killer]]
    for i in order:
        q = path[i]
        dist = distance(q)
        if dist >= 0.0:
            prev = path[i - 1] if i else clear.start
            if dist >= clear.bound_clearance(prev, q):
                continue
            need = clear.exact_clearance(prev, q)
            if dist >= need:
                continue
            if clear.refine_depth:
                short = clear.interval_shortfall(
                    via,
                    float(clear.u[i - 1]) if i else 0.0,
                    prev,
                    distance(prev) if i else max(0.0, distance(clear.start)),
                    float(clear.u[i]),
                    q,
                    dist,
                    clear.refine_depth,
                )
                if short <= 0.0:
                    continue
                need = dist + short
        else:
            need = 0.0
        clear.killer = i
        return float(need - dist + 0.001)
    return 0.0


@pytest.mark.parametrize(
    ("cap", "depth", "grip"), [(0.005, 3, False), (0.0, 0, False), (0.005, 1, True)]
)
def test_the_check_answers_as_its_rule_over_the_whole_path(fig11, cap, depth, grip) -> None:
    """Random vias (near the start, near the plan's via, anywhere in the ranges), each checked
    from a random moment that failed last: the fast check and the rule over the whole path
    give the same value bit for bit, move the moment that failed last alike and make the same
    MuJoCo queries (two checkers, each asked the same sequence)."""
    scene, plan = fig11
    arm = scene.arm
    fast_checker, rule_checker = CollisionChecker(scene), CollisionChecker(scene)

    def check(checker: CollisionChecker) -> MovementClear:
        return MovementClear(checker, arm, scene.start, plan.goal, 100, cap, depth, grip)

    rule = check(rule_checker)
    rng = np.random.default_rng(21)
    vias = np.vstack(
        [
            np.clip(scene.start + rng.normal(0.0, 0.05, (60, 9)), arm.lower, arm.upper),
            np.clip(plan.via + rng.normal(0.0, 0.03, (60, 9)), arm.lower, arm.upper),
            rng.uniform(arm.lower, arm.upper, (30, 9)),
            plan.via[None, :],
        ]
    )
    failed = clear = 0
    for via in vias:
        if rng.random() < 0.3:
            rule.killer = int(rng.integers(0, 100))
        fresh = check(fast_checker)  # (a check that knows nothing of this via yet)
        fresh.killer = rule.killer
        calls = fast_checker.calls, rule_checker.calls
        got = fresh.violation(via.copy())
        want = _rule(rule, via.copy())
        assert np.float64(got).tobytes() == np.float64(want).tobytes()
        assert fresh.killer == rule.killer
        assert fast_checker.calls - calls[0] == rule_checker.calls - calls[1]
        failed += got > 0.0
        clear += got == 0.0
    assert failed > 50 and clear > 0


def test_a_moment_computed_alone_is_its_row_of_the_path(fig11) -> None:
    """The posture of a moment computed alone (as the check computes it) and by
    :meth:`MovementClear.moment` equals its row of :meth:`MovementClear.postures`, bit for
    bit; the compound weights at one time equal those of the profiles' vector functions."""
    scene, plan = fig11
    clear = MovementClear(CollisionChecker(scene), scene.arm, scene.start, plan.goal, 100)
    rng = np.random.default_rng(5)
    for via in np.clip(plan.via + rng.normal(0.0, 0.2, (20, 9)), scene.arm.lower, scene.arm.upper):
        path = clear.postures(via)
        offset = via - clear.start
        # (All moments at once, as the check computes them past the moment that failed last.)
        assert (clear._main_part + offset * clear._via_column).tobytes() == path.tobytes()
        for i in range(len(path)):
            alone = clear._main_rows[i] + offset * clear._weights[i]
            assert alone.tobytes() == path[i].tobytes() == clear.moment(via, i).tobytes()
    for u in [*rng.random(200).tolist(), *(np.arange(1, 201) / 200).tolist(), 0.0, 1.0]:
        m, b = compound_weights(u)
        assert m == float(main_fraction(u)[0]) and b == float(via_offset(u)[0])


def test_the_motion_bound_decides_as_numpys_sum(fig11) -> None:
    """A close moment's bound test, decided from the bound summed in Python floats where that
    lies far from the distance, answers as the test against NumPy's bound
    (:meth:`MovementClear.bound_clearance`): at distances on that bound, a rounding either
    side of it, a hair either side and anywhere below the cap."""
    scene, plan = fig11
    arm = scene.arm
    clear = MovementClear(CollisionChecker(scene), arm, scene.start, plan.goal, 100)
    rng = np.random.default_rng(8)
    answers = set()
    for _ in range(400):
        prev = rng.uniform(arm.lower, arm.upper)
        q = prev + rng.normal(0.0, 10.0 ** rng.uniform(-6.0, -1.5), 9)
        bound = 0.5 * float(np.abs(q - prev) @ clear.reach)
        for dist in (
            bound,
            float(np.nextafter(bound, 0.0)),
            float(np.nextafter(bound, 1.0)),
            bound * (1.0 - 1e-13),
            bound * (1.0 + 1e-13),
            float(rng.uniform(0.0, 2.0 * bound)),
        ):
            if dist >= clear.max_clearance:
                continue  # (the check answers there before the bound)
            got = clear._within_bound(dist, q, prev)
            assert got == (dist >= clear.bound_clearance(prev, q))
            answers.add(got)
    assert answers == {True, False}


def test_chain_points_read_after_a_query_are_fresh_kinematics(fig11) -> None:
    """The chain's points read from the scratch data that a clearance query left (no
    kinematics of their own) equal those of a checker that computes them afresh, whatever
    query came before (clearance, the grip distance, a gradient, the closest pair, a posture
    set directly)."""
    scene, plan = fig11
    arm = scene.arm
    used, alone = CollisionChecker(scene), CollisionChecker(scene)
    rng = np.random.default_rng(8)
    postures = np.clip(plan.via + rng.normal(0.0, 0.3, (80, 9)), arm.lower, arm.upper)
    skipped = 0
    for t, q in enumerate(postures):
        other = postures[(t * 7) % len(postures)]
        kind = t % 5
        if kind == 0:
            used.clearance(q)
        elif kind == 1:
            used.min_distance(q)
        elif kind == 2:
            used.clearance_gradient(q, 1e-4)
        elif kind == 3:
            used.closest(q)
        else:
            used.set_posture(other)
        skipped += q.tobytes() == used._held
        got = used.displacement(other, q)
        alone._points.clear()
        alone._last_displacement = (b"", 0.0)
        alone._held = b""
        assert got == alone.displacement(other, q)
    assert skipped > 10


def test_a_repelled_via_is_that_of_a_fresh_check(fig11) -> None:
    """The via pushed along MuJoCo's distance gradient is the same, bit for bit, from a check
    that has been asked about other vias before (its kept verdicts, its last motion, the
    scratch data's state) as from a fresh one."""
    scene, plan = fig11
    arm = scene.arm
    p = PlannerParams()
    used_checker = CollisionChecker(scene)
    used = MovementClear(used_checker, arm, scene.start, plan.goal, 100, p.moment_clearance, 3)
    rng = np.random.default_rng(3)
    for _ in range(6):
        for via in np.clip(scene.start + rng.normal(0.0, 0.1, (20, 9)), arm.lower, arm.upper):
            used.violation(via)
        fresh = MovementClear(
            CollisionChecker(scene), arm, scene.start, plan.goal, 100, p.moment_clearance, 3
        )
        fresh.killer = used.killer
        start = np.clip(scene.start + rng.normal(0.0, 0.05, 9), arm.lower, arm.upper)
        got = repelled_via(used, arm.lower, arm.upper, iterations=10, via=start)
        want = repelled_via(fresh, arm.lower, arm.upper, iterations=10, via=start)
        assert got.tobytes() == want.tobytes()


def _ranges_written_out(clear: MovementClear, via: np.ndarray) -> float:
    """The joint-range part of the movement rule over every moment of :meth:`postures`, with
    no bound: 0 when all lie within the ranges (to 1e-9 rad), else 1 mm plus how far past a
    limit the body would be carried [m]."""
    path = clear.postures(via)
    outside = np.maximum(path - clear.upper, clear.lower - path).max(axis=0)
    return clear.ranges.carried(outside) if outside.max() > 1e-9 else 0.0


def test_the_blockwise_range_bound_answers_as_every_moment_would(fig11) -> None:
    """Vias about a start and a goal near the joint limits (where the bound over all moments
    at once is unsure): the range verdict of a single via and of a batch (blockwise bound,
    then the moments of the vias it leaves unsure) equals the rule over every moment, bit for
    bit; the blockwise bound settles some vias that the bound over all moments leaves unsure
    (the new path is taken) and never one that a moment shows outside."""
    scene, plan = fig11
    arm = scene.arm
    rng = np.random.default_rng(13)
    # The start and goal a little inside some limits (as the plan's thumb and index are).
    start, goal = scene.start.copy(), plan.goal.copy()
    for j in (3, 5, 7):
        goal[j] = arm.upper[j] - 0.05
        start[j] = arm.lower[j] + 0.04
    settled = outside = computed = 0
    for moments in (100, 37, 3):
        clear = MovementClear(CollisionChecker(scene), arm, start, goal, moments)
        vias = np.clip(
            np.vstack(
                [
                    start + rng.normal(0.0, 0.05, (150, 9)),
                    goal + rng.normal(0.0, 0.1, (150, 9)),
                    rng.uniform(arm.lower, arm.upper, (50, 9)),
                ]
            ),
            arm.lower,
            arm.upper,
        )
        offset = vias - clear.start
        loose = np.maximum(
            (
                clear.ranges.main_high
                + np.maximum(offset, 0.0) * clear.ranges.bump_high
                - clear.upper
            ).max(1),
            (
                clear.lower
                - (clear.ranges.main_low + np.minimum(offset, 0.0) * clear.ranges.bump_high)
            ).max(1),
        )
        blockwise = clear.ranges.blockwise_inside(offset)
        inside, rows, beyond = clear._batch_ranges(vias)
        # How far each joint passes its limits: exact wherever it may pass, else <= 0.
        every = np.stack([clear.postures(via) for via in vias])
        full = np.maximum(every - clear.upper, clear.lower - every).max(axis=1)
        some = clear.ranges.beyond(offset)
        assert np.array_equal(np.maximum(some, 0.0), np.maximum(full, 0.0))
        assert np.array_equal(some[some > 0.0], full[some > 0.0]) and (full[some <= 0.0] <= 0).all()
        computed += int((some > 0.0).sum())
        for v, via in enumerate(vias):
            want = _ranges_written_out(clear, via)
            assert np.float64(clear._outside(via)).tobytes() == np.float64(want).tobytes()
            if inside[v]:
                got = 0.0
            else:
                far = beyond[rows[v]]
                got = clear.ranges.carried(far) if far.max() > 1e-9 else 0.0
            assert np.float64(got).tobytes() == np.float64(want).tobytes()
            assert not (blockwise[v] and want)  # (the bound never settles one outside)
            settled += bool(blockwise[v] and loose[v] > 1e-9 - 1e-12)
            outside += want > 0.0
    assert settled > 50 and outside > 50 and computed > 50


def test_a_posture_at_a_time_is_the_same_asked_again(fig11) -> None:
    """:meth:`MovementClear.at` (whose compound weights are kept by time) gives, the first
    time and every time after, the posture computed from the weights of that time, bit for
    bit."""
    scene, plan = fig11
    clear = MovementClear(CollisionChecker(scene), scene.arm, scene.start, plan.goal, 100)
    rng = np.random.default_rng(17)
    times = [*(np.arange(1, 801) / 800).tolist(), *rng.random(50).tolist()]
    vias = np.clip(plan.via + rng.normal(0.0, 0.2, (3, 9)), scene.arm.lower, scene.arm.upper)
    for _ in range(2):
        for via in vias:
            for u in times:
                m, b = compound_weights(u)
                want = clear.start + clear.span * m + (via - clear.start) * b
                assert clear.at(via, u).tobytes() == want.tobytes()
