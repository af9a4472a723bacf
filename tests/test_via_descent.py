"""The article preset's via descent: the cheaper clear vias that full shells would hold."""

from __future__ import annotations

import numpy as np

from prehension.constraints import Hierarchy
from prehension.grasp import MovementClear, ViaCost
from prehension.planner import Plan, Planner, PlannerParams
from prehension.reproduction.common import FIG4_OBJECT
from prehension.scene import Cylinder, Scene, compose
from prehension.via_descent import cheapen_via


def _fig4() -> Scene:
    x, y, d = FIG4_OBJECT
    return compose(Cylinder(pos=(x, y), diameter=d))


def _via_hierarchy(planner: Planner, scene: Scene, plan: Plan) -> Hierarchy:
    """The article preset's via hierarchy for ``plan``'s movement (constraint 7, its cost)."""
    p = planner.params
    clear = MovementClear(
        planner.checker(scene),
        scene.arm,
        plan.start,
        plan.goal,
        p.g,
        max_clearance=p.moment_clearance,
        refine_depth=p.moment_halvings,
    )
    return Hierarchy([clear, ViaCost(plan.start, np.asarray(p.expense), plan.movement_time)])


def test_descent_cuts_the_sampled_via_towards_the_start_and_keeps_it_clear() -> None:
    scene = _fig4()
    sampled = Planner(PlannerParams.article(via_descent=False), rng=np.random.default_rng(0)).plan(
        scene
    )
    planner = Planner(PlannerParams.article(via_exchange=False), rng=np.random.default_rng(0))
    cut = planner.plan(scene)
    assert sampled.feasible and cut.feasible
    # The same search up to the descent (the same goal), then cuts of the sampled via.
    assert np.array_equal(sampled.goal, cut.goal)
    q0 = cut.start
    before, after = sampled.via - q0, cut.via - q0
    assert (np.abs(after) <= np.abs(before) + 1e-12).all()
    moved = after != 0
    assert (np.sign(after[moved]) == np.sign(before[moved])).all()
    assert np.abs(after).sum() < np.abs(before).sum()  # something was cut
    k = after / (planner.params.via_lattice * scene.arm.span)
    assert np.allclose(k, np.round(k), atol=1e-6)  # still on the via lattice
    # Still clear, and cheaper (the via hierarchy's two levels).
    values = _via_hierarchy(planner, scene, cut).evaluate_all(np.vstack((cut.via, sampled.via)))
    assert values[0, 0] == 0.0 and values[1, 0] == 0.0
    assert values[0, 1] < values[1, 1]


def test_the_planners_via_is_a_fixed_point_of_the_descent() -> None:
    scene = _fig4()
    planner = Planner(PlannerParams.article(), rng=np.random.default_rng(0))
    plan = planner.plan(scene)
    h = _via_hierarchy(planner, scene, plan)
    best = h.select(plan.via[None, :], np.random.default_rng(1))
    assert best is not None and best.acceptable
    step = planner.params.via_lattice * scene.arm.span
    exchange = planner.params.via_exchange
    again, n = cheapen_via(
        h, best, plan.start, range(9), step, np.random.default_rng(2), exchange=exchange
    )
    # No cut of the planner's via is clear and cheaper: the descent returns it.
    assert np.array_equal(again.posture, plan.via)
    assert n > 0


def test_trades_reach_a_cheaper_clear_via_than_cuts_alone() -> None:
    """From the via that cuts alone leave (every cut collides or costs more), the trades
    (a cut of one joint with a one-step move of another) find a clear via that is cheaper,
    still on the lattice; where the cuts-only via already is the cheapest the descent keeps
    it.  Over a few seeds the trades must pay at least once and never cost more."""
    scene = _fig4()
    cheaper = 0
    for seed in range(4):
        params = PlannerParams.article(via_exchange=False)
        planner = Planner(params, rng=np.random.default_rng(seed))
        plan = planner.plan(scene)
        if not plan.feasible:
            continue
        h = _via_hierarchy(planner, scene, plan)
        best = h.select(plan.via[None, :], np.random.default_rng(1))
        assert best is not None and best.acceptable
        step = planner.params.via_lattice * scene.arm.span
        cut, _ = cheapen_via(h, best, plan.start, range(9), step, np.random.default_rng(2))
        assert np.array_equal(cut.posture, plan.via)  # cuts alone: already at their end
        traded, n = cheapen_via(
            h, best, plan.start, range(9), step, np.random.default_rng(2), exchange=True
        )
        assert n > 0 and traded.acceptable
        values = h.evaluate_all(np.vstack((traded.posture, plan.via)))
        assert values[0, 0] == 0.0  # clear
        assert values[0, 1] <= values[1, 1]
        k = (traded.posture - plan.start) / step
        off = (plan.via - plan.start) / step
        assert np.allclose(k - off, np.round(k - off), atol=1e-6)  # on the via's lattice
        cheaper += int(values[0, 1] < values[1, 1])
    assert cheaper >= 1


def test_physical_preset_keeps_the_sampled_via() -> None:
    assert not PlannerParams.physical().via_descent
    assert PlannerParams.article().via_descent
    assert not PlannerParams.physical().via_exchange
    assert not PlannerParams.article().via_exchange
    assert PlannerParams.article(via_exchange=True).via_exchange


def test_the_digits_alone_cannot_clear_the_fig4_movement() -> None:
    """The mechanism behind Fig. 4's digit rows under the article preset: the straight
    movement runs into the object late, where eq. 14's via share is small, so no digit-only
    via clears it while the planner's (arm) via does; the digits' via offsets are cut."""
    from prehension.model import ARM_JOINTS, FINGER_JOINTS
    from prehension.reproduction.feasibility import digit_only_clearance

    scene = _fig4()
    planner = Planner(PlannerParams.article(), rng=np.random.default_rng(0))
    plan = planner.plan(scene)
    assert plan.feasible
    checker = planner.checker(scene)
    out = digit_only_clearance(checker, plan, 200, np.random.default_rng(3))
    assert out["colliding_moments"] > 0 and out["samples"] == 200
    first, last = out["colliding_pct"]
    assert 50.0 <= first <= last < 100.0  # the last part of the movement
    assert all(0.0 <= w < 1.0 for w in out["via_weight"])
    assert 0 < out["moments_no_digit_posture_clears"] <= out["colliding_moments"]
    assert out["digit_only_vias_clear"] == 0
    # The planner's via, which moves the arm, does clear it; its digit offsets are cut.
    clear = MovementClear(
        checker, scene.arm, plan.start, plan.goal, plan.moments_checked, 0.0, refine_depth=0
    )
    assert clear.check(plan.via)
    offset = np.abs(plan.via - plan.start)
    assert offset[list(ARM_JOINTS)].max() > np.radians(10.0)
    assert not clear.check(np.where(np.isin(np.arange(9), FINGER_JOINTS), plan.via, plan.start))
