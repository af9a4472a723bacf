"""Tests of the reproduction code: the regression, Table 2's analysis, fig4 and table2 runs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from prehension.errors import InvalidInputError
from prehension.model import Arm
from prehension.planner import Planner
from prehension.reproduction import (
    COMPARE,
    FIG4_OBJECT,
    HAND_XY,
    RESULTS,
    TABLE2_REGION,
    RunOptions,
    analyse_table2,
    experiment_targets,
    feasible_fraction,
    fit_line,
    grasp_task,
    reproduce,
    table2_tasks,
)
from prehension.reproduction.common import preset_params
from prehension.scene import Cylinder, compose
from prehension.sweep import run_sweep

ROOT = Path(__file__).resolve().parents[1]


def test_fit_line_recovers_a_known_line() -> None:
    rng = np.random.default_rng(0)
    x = rng.uniform(2.5, 10.0, 400)
    exact = fit_line(x, 0.893 * x + 2.188)
    assert exact.slope == pytest.approx(0.893, abs=1e-12)
    assert exact.intercept == pytest.approx(2.188, abs=1e-12)
    assert exact.r2 == pytest.approx(1.0, abs=1e-12)
    noisy = fit_line(x, 0.8 * x + 1.5 + rng.normal(0.0, 0.3, x.size))
    assert noisy.slope == pytest.approx(0.8, abs=0.03)
    assert noisy.intercept == pytest.approx(1.5, abs=0.2)
    assert 0.9 < noisy.r2 < 1.0
    assert noisy.n == 400


def test_fit_line_bad_input() -> None:
    with pytest.raises(InvalidInputError) as info:
        fit_line([1.0, 1.0, 1.0], [1.0, 2.0, 3.0])
    assert info.value.field == "x"
    with pytest.raises(InvalidInputError):
        fit_line([1.0, 2.0], [1.0])


def test_table2_analysis_recovers_lines_and_slope_on_grain() -> None:
    rng = np.random.default_rng(1)
    rows = []
    for grain in (0.01, 0.05, 0.10):
        slope = 1.0 - 1.2 * grain
        for _ in range(200):
            d = float(rng.uniform(0.025, 0.10))
            rows.append(
                {
                    "task": {"grain": grain, "diameter": d},
                    "result": {
                        "feasible": True,
                        "max_aperture_cm": slope * 100 * d + 0.5 + rng.normal(0, 0.05),
                    },
                }
            )
    rows.append({"task": {"grain": 0.05, "diameter": 0.05}, "result": {"feasible": False}})
    out = analyse_table2(rows)
    assert out["grains"]["0.05"]["n"] == 200
    assert out["grains"]["0.05"]["n_infeasible"] == 1
    assert out["grains"]["0.10"]["slope"] == pytest.approx(0.88, abs=0.01)
    line = out["slope_vs_grain"]
    assert line["slope"] == pytest.approx(-1.2, abs=0.1)
    assert line["intercept"] == pytest.approx(1.0, abs=0.01)
    assert line["r2"] > 0.99


def test_table2_mechanism_rows_locate_the_infeasible_objects() -> None:
    """The infeasible plans' objects: their median distance from the shoulder, beside all
    objects', as a reference row (not a verdict); no row where every plan is feasible."""
    from prehension.model import Arm
    from prehension.reproduction.feasibility import shoulder_distance_rows, shoulder_distances

    sx, sy = Arm.load().shoulder_xy
    rows = [
        {
            "task": {"grain": g, "x": sx, "y": sy + r, "diameter": r / 6.0},
            "result": {"feasible": not (g == 0.05 and r < 0.35), "max_aperture_cm": 100 * r},
        }
        for g in (0.01, 0.05)
        for r in (0.30, 0.32, 0.40, 0.50, 0.60)
    ]
    near = shoulder_distances(rows)
    assert set(near) == {0.05}
    assert near[0.05]["infeasible"] == pytest.approx(31.0)
    assert near[0.05]["all"] == pytest.approx(40.0)
    out = analyse_table2(rows)
    assert "shoulder_distance_cm_median" not in out["grains"]["0.01"]
    (row,) = shoulder_distance_rows("0.05", out["grains"]["0.05"])
    assert row["ours"] == "31 / 40" and row["verdict"].startswith("not measurable")


def test_table2_tasks_cover_the_region_and_share_objects_across_grains() -> None:
    tasks = table2_tasks(50, seed=3)
    assert len(tasks) == 150 and len({t["task_id"] for t in tasks}) == 150
    x0, x1, y0, y1 = TABLE2_REGION
    assert all(x0 <= t["x"] <= x1 and y0 <= t["y"] <= y1 for t in tasks)
    assert all(0.025 <= t["diameter"] <= 0.10 for t in tasks)
    assert [t["diameter"] for t in tasks[:50]] == [t["diameter"] for t in tasks[100:]]
    assert tasks[0]["diameter"] != table2_tasks(50, seed=4)[0]["diameter"]


def test_unknown_name() -> None:
    with pytest.raises(InvalidInputError) as info:
        reproduce("fig99", RunOptions())
    assert info.value.field == "name"


@pytest.fixture(scope="module")
def everything(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    """``all`` at the smallest sizes: one grasp per condition, a 3-target 1-combination grid."""
    out = tmp_path_factory.mktemp("reproduction")
    opts = RunOptions(
        out=out,
        n=1,
        seed=0,
        workers=0,
        progress=False,
        levels=(1.0,),
        distances=(0.30,),
        doc=out / "doc" / "reproduction.md",
    )
    return out, reproduce("all", opts)


def test_every_name_writes_its_plot_and_numbers(everything: tuple[Path, dict]) -> None:
    out, results = everything
    assert set(results) == set(RESULTS)
    for name in RESULTS:
        saved = json.loads((out / f"{name}.json").read_text())
        assert saved["name"] == name and saved["seed"] == 0 and "params" in saved
        assert saved["comparison"], name
        for row in saved["comparison"]:
            assert row["verdict"].split(":")[0] in ("matches", "differs", "not measurable")
        # The saved verdicts are what the comparison logic gives for the saved numbers.
        assert COMPARE[name](saved) == saved["comparison"], name
        assert (out / f"{name}.png").stat().st_size > 10_000
        small = out / "doc" / "img" / "reproduction" / f"{name}.png"
        assert 5_000 < small.stat().st_size < 150_000


def test_fig4_numbers_are_those_of_the_planned_grasp(everything: tuple[Path, dict]) -> None:
    out, _ = everything
    saved = json.loads((out / "fig4.json").read_text())
    # The same grasp planned here, measured here from the planar kinematics (eq. 2).
    x, y, d = FIG4_OBJECT
    scene = compose(Cylinder(pos=(x, y), diameter=d))
    params = preset_params(saved["params"]["preset"])  # the run's preset (default: article)
    plan = Planner(params, rng=np.random.default_rng(0)).plan(scene)
    assert saved["feasible"] is plan.feasible
    t, q = plan.trajectory.sample(4001)
    pts = Arm(scene.model).planar(q)
    aperture = 100 * np.linalg.norm(pts.index_pad - pts.thumb_pad, axis=-1)
    assert saved["max_aperture_cm"] == pytest.approx(aperture.max(), abs=0.01)
    assert saved["final_aperture_cm"] == pytest.approx(aperture[-1], abs=0.01)
    peak_pct = 100 * t[int(np.argmax(aperture))] / t[-1]
    assert saved["max_aperture_time_pct"] == pytest.approx(peak_pct, abs=0.5)


def test_fig4_verdicts_follow_the_numbers() -> None:
    good: dict[str, Any] = {
        "feasible": True,
        "reason": "",
        "max_aperture_time_pct": 60.0,
        "max_aperture_cm": 6.0,
        "final_aperture_cm": 5.0,
        "wrist_acceleration_shorter_than_deceleration": True,
        "thumb_reverses": False,
        "index_reverses": True,
    }
    verdicts = [r["verdict"] for r in COMPARE["fig4"](good)]
    assert verdicts and all(v == "matches" for v in verdicts), verdicts
    bad = {
        **good,
        "feasible": False,
        "reason": "no goal",
        "max_aperture_time_pct": 95.0,
        "final_aperture_cm": 6.0,
        "thumb_reverses": True,
    }
    rows = {r["quantity"]: r["verdict"] for r in COMPARE["fig4"](bad)}
    assert rows["feasible"].startswith("differs") and "no goal" in rows["feasible"]
    assert rows["time of max aperture [% MT]"].startswith("differs")
    assert rows["max aperture > final aperture [cm]"].startswith("differs")
    assert rows["thumb reverses"].startswith("differs")
    assert rows["index finger reverses"] == "matches"
    # A missing number is "not measurable", never a match.
    missing = {k: v for k, v in good.items() if k != "max_aperture_time_pct"}
    rows = {r["quantity"]: r["verdict"] for r in COMPARE["fig4"](missing)}
    assert rows["time of max aperture [% MT]"].startswith("not measurable")


def test_grasp_sweeps_on_two_workers_equal_one_and_the_physics_path(tmp_path: Path) -> None:
    tasks = [
        {"task_id": f"g{i}", "x": x, "y": 0.45, "diameter": 0.04, "physics": physics}
        for i, (x, physics) in enumerate(((0.0, False), (0.1, True), (-0.1, True)))
    ]
    one = run_sweep(tasks, grasp_task, tmp_path / "one.jsonl", seed=5, workers=1, progress=False)
    two = run_sweep(tasks, grasp_task, tmp_path / "two.jsonl", seed=5, workers=2, progress=False)
    assert one.complete and two.complete

    def timeless(r: dict[str, Any] | None) -> dict[str, Any]:
        assert r is not None
        return {k: v for k, v in r.items() if not k.endswith("_s")}

    # The same plans and measures, bit for bit, on one process or two.
    assert [timeless(r) for r in one.results] == [timeless(r) for r in two.results]
    free, *replayed = one.results
    assert free is not None and not any(k.startswith("physics_") for k in free)
    for r in replayed:
        assert r is not None and r["feasible"]
        # The physics path replays the plan: its criteria are there, and they hold.
        assert {"physics_ok", "physics_transport_slip_mm", "physics_pads_in_contact"} <= set(r)
        assert r["physics_ok"] is True, r


def test_sweeps_record_every_task_and_the_feasible_fraction(
    everything: tuple[Path, dict],
) -> None:
    out, results = everything
    # speed: 4 instructed times x 1 object; distance: 5 distances; experiment: 3 targets x
    # (1 combination + the Figs. 14/17 one).
    for name, count in (("speed", 4), ("distance", 5), ("experiment", 6), ("detour", 2)):
        rows = [json.loads(line) for line in (out / f"{name}.jsonl").read_text().splitlines()]
        assert len(rows) == count and len({r["task_id"] for r in rows}) == count
        ff = results[name]["feasible_fraction"]
        assert sum(e["n"] for e in ff.values()) == count
        assert sum(e["feasible"] for e in ff.values()) == sum(
            bool(r["result"]["feasible"]) for r in rows
        )
        for r in rows:
            assert isinstance(r["result"]["feasible"], bool) and "reason" in r["result"]
    paths = [r for r in results["experiment"]["curvature_per_angle"].values()]
    assert len(paths) == 3
    trials = results["practice"]["trials"]
    assert len(trials) == 1 and trials[0]["deadline_before"] == 15


def test_all_writes_the_document(everything: tuple[Path, dict]) -> None:
    out, _ = everything
    doc = (out / "doc" / "reproduction.md").read_text()
    for name in RESULTS:
        assert f"![{name}](img/reproduction/{name}.png)" in doc
        assert f'<a id="{name}"></a>' in doc
    assert "feasible grasps only" in doc
    assert "| quantity | article | ours (article) | verdict | ours (physical) | verdict |" in doc


def test_feasible_fraction_counts_infeasible_rows() -> None:
    rows: list[dict[str, Any]] = [
        {"task": {"c": "a"}, "result": {"feasible": True}},
        {"task": {"c": "a"}, "result": {"feasible": False, "reason": "hand: aperture (x)"}},
        {"task": {"c": "b"}, "result": None, "error": "boom"},
    ]
    ff = feasible_fraction(rows, lambda r: r["task"]["c"])
    assert ff["a"] == {"n": 2, "feasible": 1, "fraction": 0.5, "reasons": {"hand: aperture": 1}}
    assert ff["b"]["fraction"] == 0.0 and ff["b"]["reasons"] == {"boom": 1}


def test_experiment_targets() -> None:
    targets = experiment_targets()
    assert len(targets) == 9
    for r, a, x, y in targets:
        assert np.hypot(x - HAND_XY[0], y - HAND_XY[1]) == pytest.approx(r)
        assert np.degrees(np.arctan2(y - HAND_XY[1], x - HAND_XY[0])) == pytest.approx(a)
    assert sorted({t[0] for t in targets}) == [0.2, 0.3, 0.4]


def test_table2_cli_writes_its_files(tmp_path: Path) -> None:
    cmd = [
        sys.executable,
        str(ROOT / "scripts" / "reproduce.py"),
        "table2",
        "--n",
        "1",
        "--workers",
        "0",
        "--no-progress",
        "--out",
        str(tmp_path),
    ]
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    subprocess.run(cmd, check=True, env=env, timeout=300)
    data = json.loads((tmp_path / "table2.json").read_text())
    assert set(data["grains"]) == {"0.01", "0.05", "0.10"}
    assert sum(g["n"] + g["n_infeasible"] for g in data["grains"].values()) == 3
    assert len((tmp_path / "table2.jsonl").read_text().splitlines()) == 3
    assert (tmp_path / "table2.png").stat().st_size > 10_000


def test_cli_preset_and_docs_flags(tmp_path: Path) -> None:
    doc = ROOT / "docs" / "reproduction.md"
    before = doc.read_bytes()
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    base = [sys.executable, str(ROOT / "scripts" / "reproduce.py")]
    cmd = [*base, "fig4", "--n", "1", "--workers", "0", "--no-progress", "--out", str(tmp_path)]
    subprocess.run([*cmd, "--preset", "physical"], check=True, env=env, timeout=300)
    assert json.loads((tmp_path / "fig4.json").read_text())["preset"] == "physical"
    subprocess.run(cmd, check=True, env=env, timeout=300)  # the article preset by default
    saved = json.loads((tmp_path / "fig4.json").read_text())
    assert saved["preset"] == "article" and saved["params"]["rank_aperture"] is True
    assert doc.read_bytes() == before  # a run never edits the repository's docs
    subprocess.run([*cmd, "--param", "refine=True"], check=True, env=env, timeout=300)
    saved = json.loads((tmp_path / "fig4.json").read_text())
    assert saved["params"]["refine"] is True and saved["params"]["via_approach"] is False
    bad_runs = (
        ([*cmd, "--write-docs"], "--write-docs"),
        ([*cmd, "--n", "0"], "--n"),
        ([*cmd, "--param", "grain=2"], "grain"),
        ([*cmd, "--param", "bogus=1"], "bogus"),
    )
    for bad, flag in bad_runs:
        run = subprocess.run(bad, env=env, timeout=300, capture_output=True, text=True)
        assert run.returncode == 2 and flag in run.stderr and "Traceback" not in run.stderr


def test_a_kept_scene_plans_as_a_freshly_composed_one() -> None:
    from prehension.reproduction.tasks import (
        _scene_of,
        cached_scene,
        plan_measures,
        planner_params,
    )

    base = {"x": 0.04, "y": 0.47, "diameter": 0.045}
    tasks = [
        {**base, "task_id": f"k{g}", "grain": g, "deadline": min(15, round(1 / g))}
        for g in (0.05, 0.1, 0.05)
    ]
    kept = [cached_scene(t) for t in tasks]
    assert kept[0] is kept[1] is kept[2]  # the tasks of one table share its scene
    assert cached_scene({**base, "diameter": 0.05}) is not kept[0]

    def planned(task: dict[str, Any], scene: Any) -> tuple[bytes, dict[str, Any]]:
        plan = Planner(planner_params(task), rng=np.random.default_rng(7)).plan(scene)
        measures = {k: v for k, v in plan_measures(plan).items() if k != "planning_s"}
        traj = plan.trajectory
        return traj.goal.tobytes() + traj.via.tobytes() + traj.start.tobytes(), measures

    for task in tasks:
        # The kept scene (planned in before, its checker's data reused) and a fresh one.
        assert planned(task, kept[0]) == planned(task, _scene_of(task))
    # The sweep's task function plans in the kept scene: the measures of a fresh one.
    fresh = Planner(planner_params(tasks[1]), rng=np.random.default_rng(3)).plan(
        _scene_of(tasks[1])
    )
    got, want = grasp_task(dict(tasks[1]), 3), plan_measures(fresh)
    got.pop("planning_s"), want.pop("planning_s")
    assert got == want


def test_grasp_kinematics_are_the_trajectory_measures_overridden_by_the_summary() -> None:
    from prehension.measures import kinematics_summary
    from prehension.reproduction.fits import _jsonable
    from prehension.reproduction.tasks import _kinematics, plan_task, trajectory_measures

    for i, (x, d) in enumerate(((0.0, 0.03), (0.15, 0.06), (-0.12, 0.08))):
        task = {"task_id": f"k{i}", "x": x, "y": 0.5, "diameter": d, "grain": 0.1, "deadline": 10}
        traj = plan_task(task, i)[1].trajectory
        full = {**trajectory_measures(traj), **kinematics_summary(traj)}
        want = [(k, _jsonable(v)) for k, v in full.items()]
        assert list(_kinematics(traj).items()) == want  # the same keys, in order, and values
