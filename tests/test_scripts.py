"""The command-line scripts as a user runs them: every bad input is one line and exit 2, and
the runs that the other tests do not cover (grasp_grid.py, compare.py, policy_success.py,
grasp_demo.py's camera, slow motion and movement-time flags) write what they say."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import imageio.v3 as iio
import numpy as np
import pytest

from prehension import cli

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


def script(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"script_{name}", SCRIPTS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def call(name: str, *argv: str) -> int:
    """Run a script's main as ``__main__`` does (through :func:`cli.run`), in this process."""
    try:
        return cli.run(script(name).main, list(argv))
    except SystemExit as exc:  # argparse's own exit (bad flags, --help)
        return int(exc.code or 0)


@pytest.fixture(scope="module")
def not_a_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("cli") / "a_file"
    path.write_text("")
    return path


BAD: list[tuple[str, list[str], str]] = [
    ("grasp_demo", ["--seed", "-3"], "--seed"),
    ("grasp_demo", ["--no-video", "--width", "0"], "--width"),
    ("grasp_demo", ["--no-video", "--height", "121"], "--height"),
    ("grasp_demo", ["--no-video", "--camera", "nope"], "--camera"),
    ("grasp_demo", ["--no-video", "--slow-motion", "0"], "--slow-motion"),
    ("grasp_demo", ["--grain", "0.7"], "--grain"),
    ("grasp_demo", ["--deadline", "101"], "--deadline"),
    ("grasp_demo", ["--memory", "0"], "--memory"),
    ("grasp_demo", ["--expense", "1", "0", "1"], "--expense"),
    ("grasp_demo", ["--instructed-time", "-5"], "--instructed-time"),
    ("grasp_demo", ["--duration", "nan"], "--duration"),
    ("grasp_demo", ["--object-pos", "5", "0.4"], "--object-pos"),
    ("grasp_demo", ["--object-diameter", "x"], "--object-diameter"),
    ("grasp_demo", ["--obstacle", "0", "0.5", "0.03"], "--obstacle"),
    ("grasp_demo", ["--obstacle", "0.2", "0.5", "-1"], "--obstacle"),
    ("grasp_demo", ["--out", "{file}/sub"], "--out"),
    ("grasp_demo", ["--json", "{file}/r.json"], "--json"),
    ("grasp_demo", ["--bogus"], "unrecognized"),
    ("reproduce", ["nope"], "name"),
    ("reproduce", ["fig4", "--n", "0"], "--n"),
    ("reproduce", ["fig4", "--levels", "1,x"], "--levels"),
    ("reproduce", ["fig4", "--doc", "{file}/r.md"], "--doc"),
    ("reproduce", ["fig4", "--dask", "nowhere"], "--dask"),
    ("compare", ["--seed", "1.5"], "--seed"),
    ("compare", ["--out", "{file}"], "--out"),
    ("grasp_grid", ["--n", "0"], "--n"),
    ("grasp_grid", ["--obstacle-offset", "0.02", "0.01"], "--obstacle-offset"),
    ("grasp_grid", ["--json", "{file}/g.json"], "--json"),
    ("policy_success", ["--episodes", "0"], "--episodes"),
    ("policy_success", ["--attempts", "11"], "--attempts"),
    ("batch_routes", ["--seeds", "0"], "--seeds"),
    ("batch_routes", ["--batches", "8", "0"], "--batches"),
    ("batch_routes", ["--scene", "nope"], "--scene"),
]


@pytest.mark.parametrize(("name", "argv", "flag"), BAD, ids=[f"{n}{a}" for n, a, _ in BAD])
def test_every_bad_input_is_one_line_naming_the_flag(
    name: str,
    argv: list[str],
    flag: str,
    not_a_folder: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    args = [a.replace("{file}", str(not_a_folder)) for a in argv]
    if name == "grasp_demo" and "--out" not in args:
        args += ["--out", str(tmp_path)]
    assert call(name, *args) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    # "PROG: --flag: what is allowed, got what" (PROG is this process's name here).
    assert f": {flag}" in err[0] and "Traceback" not in err[0], err
    assert not list(tmp_path.iterdir())  # nothing was written: checked before any work


def test_no_traceback_as_a_user_runs_it(not_a_folder: Path) -> None:
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    for args in (["--seed", "-3"], ["--out", f"{not_a_folder}/x", "--no-video"]):
        out = subprocess.run(
            [sys.executable, str(SCRIPTS / "grasp_demo.py"), *args],
            capture_output=True,
            text=True,
            env=env,
            timeout=120,
        )
        assert out.returncode == 2 and "Traceback" not in out.stderr
        assert out.stderr.startswith(f"grasp_demo.py: {args[0]}: ")
        assert len(out.stderr.strip().splitlines()) == 1


def test_help_says_how_time_and_exit_codes_work(capsys: pytest.CaptureFixture[str]) -> None:
    assert call("grasp_demo", "--help") == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "seconds_per_unit" in text and "--duration" in text
    assert "0 success, 1 no feasible plan" in text and "2 bad input" in text


def test_grasp_demo_camera_slow_motion_and_instructed_time(tmp_path: Path) -> None:
    args = ["--width", "96", "--height", "72", "--camera", "side", "--slow-motion", "2"]
    assert call("grasp_demo", *args, "--instructed-time", "150", "--out", str(tmp_path)) == 0
    doc = json.loads((tmp_path / "grasp.json").read_text())
    # The instructed time sets the duration at 0.01 s a time unit: 150 units, 1.5 s.
    assert doc["plan"]["movement_time_units"] == pytest.approx(150.0)
    assert doc["plan"]["duration_s"] == pytest.approx(1.5)
    frames = iio.imread(doc["outputs"]["video"])
    record_s = doc["plan"]["duration_s"]
    assert frames.shape[1:3] == (72, 96)
    # Twice slower than real time at 30 frames/s: at least 2 x 30 frames a second of record.
    assert len(frames) >= 2 * 30 * record_s
    # 0: the optimal time of eq. 6, which is not the default 100 units.
    out = tmp_path / "optimal"
    assert call("grasp_demo", "--instructed-time", "0", "--no-video", "--out", str(out)) == 0
    opt = json.loads((out / "grasp.json").read_text())["plan"]
    assert opt["movement_time_units"] != pytest.approx(100.0)
    assert opt["duration_s"] == pytest.approx(0.01 * opt["movement_time_units"])
    # --duration wins over the instructed time.
    out = tmp_path / "fixed"
    fixed = ["--instructed-time", "150", "--duration", "0.8", "--no-video", "--out", str(out)]
    assert call("grasp_demo", *fixed) == 0
    assert json.loads((out / "grasp.json").read_text())["plan"]["duration_s"] == pytest.approx(0.8)


def test_grasp_grid_writes_rates_that_match_its_rows(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "grid.json"
    assert call("grasp_grid", "--n", "3", "--seed", "1", "--json", str(path)) == 0
    doc = json.loads(path.read_text())
    rows = doc["rows"]
    assert doc["n"] == 3 == len(rows)
    feasible = [r for r in rows if r["feasible"]]
    assert doc["feasible_rate"] == pytest.approx(len(feasible) / 3)
    assert doc["success_rate"] == pytest.approx(sum(bool(r.get("ok")) for r in feasible) / 3)
    for r in feasible:
        assert {"transport_slip_mm", "pads_in_contact", "ok"} <= set(r)
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.endswith("of 3") and f"success {doc['success_rate']:.0%}" in last


def test_compare_quick_writes_the_table_and_the_figure(tmp_path: Path) -> None:
    pytest.importorskip("ompl")
    path = tmp_path / "c.json"
    assert call("compare", "--quick", "--out", str(tmp_path), "--json", str(path)) == 0
    doc: dict[str, Any] = json.loads(path.read_text())
    assert doc["quick"] is True and len(doc["tasks"]) == 3
    md = (tmp_path / "comparison.md").read_text()
    assert (tmp_path / "img" / "comparison_paths.png").stat().st_size > 5_000
    for model, per in doc["per_task"].items():
        assert set(per) == set(doc["tasks"])
        rate = np.mean([r["success"] for r in per.values()])
        assert doc["models"][model]["success_rate"] == pytest.approx(rate)
        assert f"`{model}`" in md
    # The article's model grasps the default task (the README's) and says so in the table.
    assert doc["per_task"]["posture2001"]["default grasp, behind the hand's back"]["success"]
    for task in doc["tasks"]:
        assert f"| {task} |" in md


def test_policy_success_writes_the_rates(tmp_path: Path) -> None:
    path = tmp_path / "rates.json"
    args = ["--episodes", "1", "--tasks", "grasp", "--seed", "2", "--out", str(path)]
    assert call("policy_success", *args) == 0
    rates = json.loads(path.read_text())["grasp"]
    assert rates["episodes"] == 1 and rates["success_rate"] in (0.0, 1.0)
    assert 0.0 <= rates["feasible_rate"] <= 1.0 and rates["seconds_per_episode"] > 0


def test_the_summary_line_is_readable_and_says_what_failed() -> None:
    from prehension.planner import Planner
    from prehension.scene import compose, default_scene_spec

    demo = script("grasp_demo")
    plan = Planner(rng=np.random.default_rng(0)).plan(compose(default_scene_spec()))
    good = {
        "pads_in_contact": True,
        "object_moved_before_contact_mm": 0.16302831946324603,
        "transport_slip_mm": 1.7892890600425682,
        "tracking_rms_deg": 0.026992499512752902,
        "warnings": [],
        "ok": True,
    }
    line = demo.summary_line(plan, 1.0, good)
    assert "slip 1.8 mm" in line and "tracking 0.027 deg RMS" in line
    assert "pushed 0.2 mm" in line and "= 1.00 s" in line and "criteria met" in line
    assert "1.78928" not in line  # sensible digits, not every float digit
    bad = {**good, "transport_slip_mm": 7.25, "ok": False}
    line = demo.summary_line(plan, 1.0, bad)
    assert "NOT met" in line and "slips 5 mm or more" in line and "slip 7.2 mm" in line
