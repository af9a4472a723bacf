"""The two presets of the one planner: the article's algorithm and the physical extensions."""

from __future__ import annotations

import ast
import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest

from prehension.constraints import Hierarchy
from prehension.errors import InvalidInputError
from prehension.grasp import ApertureMatch, GraspOnTarget
from prehension.memory import PostureMemory
from prehension.model import ARM_JOINTS, FINGER_JOINTS, Arm
from prehension.planner import ARTICLE_SETTINGS, Planner, PlannerParams
from prehension.scene import Cylinder, compose

ROOT = Path(__file__).resolve().parents[1]
FING, ARMJ = list(FINGER_JOINTS), list(ARM_JOINTS)


def _documented() -> dict[str, tuple[object, object]]:
    """The presets table of docs/model.md: parameter -> (physical default, article setting)."""
    text = (ROOT / "docs" / "model.md").read_text()
    section = text.split("## Presets", 1)[1].split("\n## ", 1)[0]
    rows = re.findall(r"^\| `(\w+)` \| `([^`]*)` \| `([^`]*)` \|", section, flags=re.M)
    assert rows, "no presets table in docs/model.md"
    return {
        name: tuple(ast.literal_eval(v) for v in (phys, art))  # type: ignore[misc]
        for name, phys, art in rows
    }


def test_presets_differ_exactly_in_the_documented_fields() -> None:
    documented = _documented()
    assert set(documented) == set(ARTICLE_SETTINGS)
    article, physical = PlannerParams.article(), PlannerParams.physical()
    for f in dataclasses.fields(PlannerParams):
        a, p = getattr(article, f.name), getattr(physical, f.name)
        if f.name in documented:
            phys_doc, art_doc = documented[f.name]
            assert p == phys_doc, f.name
            assert a == art_doc == ARTICLE_SETTINGS[f.name], f.name
            assert a != p, f"{f.name} is listed but the presets agree"
        else:
            assert a == p, f"{f.name} differs between the presets but is not documented"


def test_default_is_the_physical_preset_and_overrides_apply() -> None:
    assert PlannerParams() == PlannerParams.physical()
    one_back = PlannerParams.article(refine=True)
    assert one_back.refine and not one_back.via_approach and one_back.via_grain is None
    assert PlannerParams.physical(grain=0.05).grain == 0.05


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("rank_aperture", "yes"),
        ("via_approach", 1),
        ("via_digits", None),
        ("grip_clearance", 0.02),
        ("grip_clearance", -0.001),
        ("moment_clearance", 0.1),
        ("moment_halvings", -1),
        ("moment_halvings", 2.5),
        ("min_moments", 0),
        ("grasp_tolerance", -0.001),
        ("goal_object_clear", "no"),
        ("coupled", 0),
    ],
)
def test_new_fields_are_validated(field: str, value: object) -> None:
    with pytest.raises(InvalidInputError) as info:
        PlannerParams.article(**{field: value})
    assert info.value.field == field


def test_ranked_constraints_accept_the_closest_miss() -> None:
    arm = Arm.load()
    q = np.zeros((2, 9))
    q[:, FING] = np.radians([20.0, 5.0, 5.0, 5.0, -5.0, -5.0])
    q[1, 5] += np.radians(10.0)  # index proximal flexed: a smaller aperture
    apertures = arm.aperture(q)
    width = float(apertures[0]) - 0.01  # both hands are wider than the object
    strict = ApertureMatch(arm, width, 0.0, 0.0)
    ranked = ApertureMatch(arm, width, 0.0, 0.0, ranked=True)
    values = ranked.evaluate(q)
    assert np.allclose(values, strict.evaluate(q)) and np.all(values > 0)
    assert not strict.satisfied(values).any() and ranked.satisfied(values).all()
    closer = int(np.argmin(np.abs(apertures - width)))
    choice = Hierarchy([ranked]).select(q, np.random.default_rng(0))
    assert choice is not None and choice.index == closer and choice.acceptable
    centre = arm.grasp_point(q[0]) + np.array([0.01, 0.0])
    on = GraspOnTarget(arm, centre, 0.0, ranked=True)
    assert on.evaluate(q[:1])[0] == pytest.approx(0.01, abs=1e-9)
    assert on.satisfied(on.evaluate(q)).all()
    assert not GraspOnTarget(arm, centre, 0.0).satisfied(on.evaluate(q[:1])).any()


def _steps(diff: np.ndarray, step: np.ndarray) -> np.ndarray:
    """How far each difference is from a whole number of lattice steps [steps]."""
    k = diff / step
    return np.abs(k - np.round(k))


def _on_lattice(
    goal: np.ndarray, via: np.ndarray, start: np.ndarray, stored: np.ndarray, params: PlannerParams
) -> tuple[bool, bool, bool]:
    """Whether the goal's digits and arm joints, and the via, lie whole lattice steps from the
    posture they were diffused from (the start or a stored posture; the start for the via)."""
    arm = Arm.load()
    step = params.grain * arm.span
    pool = np.vstack((start[None, :], stored))
    hand = (_steps(goal[FING] - pool[:, FING], step[FING]) < 1e-6).all(axis=1)
    arms = (_steps(goal[ARMJ] - pool[:, ARMJ], step[ARMJ]) < 1e-6).all(axis=1)
    via = bool((_steps(via - start, params.via_lattice * arm.span) < 1e-6).all())
    return bool(hand.any()), bool(arms.any()), via


@pytest.mark.parametrize(("grain", "obj"), [(0.05, (0.0, 0.5, 0.05)), (0.01, (-0.1, 0.45, 0.06))])
def test_article_preset_keeps_goal_and_via_on_the_lattice(
    grain: float, obj: tuple[float, float, float]
) -> None:
    scene = compose(Cylinder(pos=obj[:2], diameter=obj[2]))
    arm = scene.arm
    results = {}
    for name in ("article", "physical"):
        params = getattr(PlannerParams, name)(grain=grain, deadline=min(15, round(1 / grain)))
        memory = PostureMemory.seeded(arm.lower, arm.upper, np.random.default_rng(3), 200)
        stored = memory.array().copy()
        plan = Planner(params, rng=np.random.default_rng(0), memory=memory).plan(scene)
        results[name] = (plan, _on_lattice(plan.goal, plan.via, plan.start, stored, params))
    plan, (hand, arm_ok, via) = results["article"]
    # A real detour searched on the lattice (the best attempt when none is clear).
    assert plan.via_source != "start"
    assert hand and arm_ok and via
    # The plan reports its misses of constraints 2 and 5.
    assert plan.aperture_error == pytest.approx(float(arm.aperture(plan.goal)) - obj[2])
    assert plan.grasp_point_error == pytest.approx(
        float(np.linalg.norm(arm.grasp_point(plan.goal) - np.array(obj[:2])))
    )
    # The physical preset's refinement takes the arm's goal off the lattice, and its
    # aperture and grasp point meet the physical window.
    phys, (_, phys_arm, _) = results["physical"]
    assert phys.feasible and phys.refined and not phys_arm
    assert 0.001 - 1e-6 <= phys.aperture_error <= 0.004 + 1e-6
    assert phys.grasp_point_error <= 0.002


def test_every_reading_runs_and_changes_what_it_names(tmp_path: Path) -> None:
    from prehension.reproduction import RunOptions
    from prehension.reproduction.common import START_POSTURES_DEG
    from prehension.reproduction.readings import READINGS, readings_markdown, run_readings

    opts = RunOptions(out=tmp_path, seed=0, workers=0, progress=False)
    data = run_readings(opts, n=2, seeds=1)
    by_name = {r["name"]: r for r in data["readings"]}
    assert list(by_name) == [r.name for r in READINGS]
    rows = {
        r.name: [json.loads(x) for x in (tmp_path / f"readings-{r.name}.jsonl").open()]
        for r in READINGS
    }
    for reading in READINGS:
        entry = by_name[reading.name]
        assert sum(e["n"] for e in entry["grains"].values()) == 6, reading.name
        assert isinstance(entry["fig4"]["feasible"], bool)
        for row in rows[reading.name]:
            task = row["task"]
            assert task["preset"] == "article" and task["params"] == json.loads(
                json.dumps(dict(reading.params))
            )
            start = np.degrees(task["start"]) if "start" in task else None
            want = None if reading.start == "home" else START_POSTURES_DEG[reading.start]
            assert (start is None) == (want is None)
            if want is not None:
                assert np.allclose(start, want)
    # The arm-only via leaves the digits' via at the start.
    for res in (x for row in rows["via-arm-only"] for x in row["result"]["rows"]):
        assert np.allclose(np.array(res["via_deg"])[FING], np.array(res["start_deg"])[FING])
    # Pass/fail misses: a feasible plan meets the physical window.
    for res in (x for row in rows["misses-pass-fail"] for x in row["result"]["rows"]):
        if res["feasible"]:
            assert 0.1 - 1e-4 <= res["aperture_error_cm"] <= 0.4 + 1e-4
    # One planner per grain (the preset's reading): the deadline carries from one grasp to
    # the next; fresh planners start each grasp at Table 1's deadline.
    for row in rows["preset"]:
        seq = row["result"]["rows"]
        assert len(seq) == 2 and seq[1]["deadline_before"] == seq[0]["deadline_after"]
    # Other planner seeds, the same objects.
    assert {r["seed"] for r in rows["preset-other-seeds"]}.isdisjoint(
        {r["seed"] for r in rows["preset"]}
    )
    assert [r["task"]["objects"] for r in rows["preset-other-seeds"]] == [
        r["task"]["objects"] for r in rows["preset"]
    ]
    assert len(rows["fresh-planners"]) == 6
    assert {r["result"]["deadline_before"] for r in rows["fresh-planners"]} <= {10, 15}
    table = readings_markdown(tmp_path / "readings.json")
    assert table.count("\n| ") >= len(READINGS) + 1
    sweep = data["via_search"]["rows"]
    assert {r["parameter"] for r in sweep} == {
        "via_until_clear",
        "via_descent",
        "via_exchange",
        "shell_in_range",
        "via_shell_budget",
        "via_grain",
    }

    assert all(0.0 <= r["fig4"] <= 1.0 and 0.0 <= r["obstacle"] <= 1.0 for r in sweep)
    for r in sweep:  # the Fig. 4 reversal fractions, over its clear movements
        for joint in ("thumb", "index"):
            frac = r[f"fig4_{joint}_reverses"]
            assert (frac is None) == (r["fig4"] == 0.0)
            assert frac is None or 0.0 <= frac <= 1.0
    for d in data["via_search"]["fig4_digit_only"]:  # the preset's clear Fig. 4 movements
        assert 0 <= d["digit_only_vias_clear"] <= d["samples"]
        assert 0 <= d["moments_no_digit_posture_clears"] <= d["colliding_moments"]
