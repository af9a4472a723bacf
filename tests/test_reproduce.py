"""Tests of the reproduction code: the regression, Table 2's analysis, fig4 and table2 runs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from prehension.errors import InvalidInputError
from prehension.reproduction import (
    TABLE2_REGION,
    RunOptions,
    analyse_table2,
    fit_line,
    reproduce,
    table2_tasks,
)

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


def test_fig4_writes_its_files(tmp_path: Path) -> None:
    data = reproduce("fig4", RunOptions(out=tmp_path, seed=0, progress=False))["fig4"]
    saved = json.loads((tmp_path / "fig4.json").read_text())
    for key in (
        "max_aperture_time_pct",
        "max_aperture_cm",
        "final_aperture_cm",
        "thumb_reverses",
        "index_reverses",
        "wrist_acceleration_shorter_than_deceleration",
    ):
        assert key in saved
    assert saved["max_aperture_cm"] == pytest.approx(data["max_aperture_cm"])
    assert 0.0 <= saved["max_aperture_time_pct"] <= 100.0
    assert saved["max_aperture_cm"] >= saved["final_aperture_cm"] - 1e-9
    assert (tmp_path / "fig4.png").stat().st_size > 10_000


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
