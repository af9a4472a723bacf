"""scripts/grasp_demo.py as a user runs it: flags, outputs, the JSON record, failures."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import imageio.v3 as iio
import pytest

SCRIPT = Path(__file__).resolve().parent.parent / "scripts" / "grasp_demo.py"


def run(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args], capture_output=True, text=True, env=env, timeout=300
    )


def test_default_grasp_writes_every_output(tmp_path: Path) -> None:
    out = run("--out", str(tmp_path), "--width", "160", "--height", "120")
    assert out.returncode == 0, out.stderr
    doc = json.loads((tmp_path / "grasp.json").read_text())
    assert doc["feasible"] is True
    for key in ("joint_names", "start_deg", "goal_deg", "via_deg", "planning_s"):
        assert key in doc["plan"]
    for key in ("postures_evaluated", "deadline_before", "deadline_after"):
        assert key in doc["plan"]
    for key in ("max_aperture_cm", "final_aperture_cm", "max_aperture_time_pct"):
        assert key in doc["kinematics"]
    for key in ("wrist_peak_speed_time_pct", "low_velocity_phase"):
        assert key in doc["kinematics"]
    assert {"thumb_reverses", "index_reverses"} <= set(doc["kinematics"])
    assert doc["collision"]["min_distance_mm"] > -0.5
    phys = doc["physics"]
    assert phys["pads_in_contact"] is True and phys["warnings"] == []
    assert phys["object_moved_before_contact_mm"] < 2 and phys["transport_slip_mm"] < 5
    assert phys["tracking_rms_deg"] < 1
    outputs = doc["outputs"]
    frames = iio.imread(outputs["video"])
    assert frames.shape[1:3] == (120, 160)
    for key in ("still", "plots"):
        assert iio.imread(outputs[key]).ndim == 3
    assert not list(tmp_path.glob(".*"))  # no temporary files left behind


def test_task_flags_and_no_video(tmp_path: Path) -> None:
    record = tmp_path / "r.json"
    out = run(
        "--object-pos",
        "-0.05",
        "0.45",
        "--object-diameter",
        "0.04",
        "--obstacle",
        "-0.07",
        "0.34",
        "0.012",
        "--expense",
        "0.5",
        "0.5",
        "1.5",
        "--seed",
        "3",
        "--json",
        str(record),
        "--out",
        str(tmp_path),
        "--no-video",
        "--duration",
        "1.2",
    )
    assert out.returncode == 0, out.stderr
    doc = json.loads(record.read_text())
    assert doc["task"]["object_diameter_m"] == pytest.approx(0.04)
    assert doc["plan"]["duration_s"] == pytest.approx(1.2)
    assert doc["plan"]["params"]["expense"][:3] == [0.5, 0.5, 1.5]
    assert "video" not in doc["outputs"] and not list(tmp_path.glob("*.mp4"))


def test_infeasible_task_says_why_and_exits_non_zero(tmp_path: Path) -> None:
    out = run("--object-pos", "-0.55", "0.75", "--out", str(tmp_path), "--no-video")
    assert out.returncode == 1
    assert "infeasible" in out.stderr and len(out.stderr.strip().splitlines()) == 1
    doc = json.loads((tmp_path / "grasp.json").read_text())
    assert doc["feasible"] is False and "grasp point" in doc["reason"]


def test_bad_input_names_the_field(tmp_path: Path) -> None:
    out = run("--object-diameter", "-0.01", "--out", str(tmp_path), "--no-video")
    assert out.returncode == 2 and "diameter" in out.stderr
    assert not (tmp_path / "grasp.json").exists()
