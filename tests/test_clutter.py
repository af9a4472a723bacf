"""The clutter grid: its scene generator, its oracle and the grid script's clutter suite."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from prehension.clutter import OBJECT_REGION, clutter_scenes, oracle, sampled_goals
from prehension.planner import Planner, PlannerParams
from prehension.scene import Box, Cylinder, Mesh, compose

SCRIPT = Path(__file__).resolve().parent.parent / "scripts" / "grasp_grid.py"


def test_generator_draws_every_kind_from_its_seed(tmp_path: Path) -> None:
    scenes = clutter_scenes(16, np.random.default_rng(4), tmp_path)
    again = clutter_scenes(16, np.random.default_rng(4), tmp_path)
    assert [s.spec for s in scenes] == [s.spec for s in again]
    kinds = {type(s.spec.target) for s in scenes}
    assert {Cylinder, Box, Mesh} <= kinds
    (x0, x1), (y0, y1) = OBJECT_REGION
    for s in scenes:
        assert x0 <= s.target.centre[0] <= x1 and y0 <= s.target.centre[1] <= y1
        assert len(s.obstacle_geoms) <= 3
        assert bool(s.arm.in_limits(s.start))
    assert any(len(s.obstacle_geoms) == 0 for s in scenes)
    assert any(len(s.obstacle_geoms) >= 2 for s in scenes)
    assert list(tmp_path.glob("*.stl"))


def test_oracle_tells_a_solvable_scene_from_one_without_a_goal() -> None:
    scene = compose(Cylinder(pos=(0.0, 0.45), diameter=0.05))
    goals = Planner(PlannerParams(), rng=np.random.default_rng(0)).candidate_goals(scene)
    assert goals
    found = oracle(scene, goals, np.random.default_rng(0))
    assert found.solvable and found.reason == ""
    assert sampled_goals(scene, np.random.default_rng(0))
    # Walled in by boxes on every side within the hand's span: no clear grasp at all.
    walls = [
        Box(pos=(0.0, 0.41), size=(0.2, 0.01, 0.09)),
        Box(pos=(0.0, 0.49), size=(0.2, 0.01, 0.09)),
        Box(pos=(-0.04, 0.45), size=(0.01, 0.06, 0.09)),
        Box(pos=(0.04, 0.45), size=(0.01, 0.06, 0.09)),
    ]
    boxed = compose(Cylinder(pos=(0.0, 0.45), diameter=0.05), walls)
    none = Planner(PlannerParams(), rng=np.random.default_rng(0)).candidate_goals(boxed)
    assert none == [] and sampled_goals(boxed, np.random.default_rng(0)) == []
    assert oracle(boxed, none, np.random.default_rng(0)).reason == "no clear goal"


def test_oracle_verdicts_repeat_whatever_ran_before(tmp_path: Path) -> None:
    # The oracle's verdict is bounded by validity checks and seeded from the scene's seed:
    # the same scenes give the same verdicts and the same check counts in reverse order,
    # after other OMPL searches in the process, however loaded the machine is.
    from prehension.baselines.rrtconnect import RRTConnect

    scenes = clutter_scenes(6, np.random.default_rng(1), tmp_path)
    goals = [
        Planner(PlannerParams(), rng=np.random.default_rng(i)).candidate_goals(s, 2)
        for i, s in enumerate(scenes)
    ]

    def verdicts(order: list[int], budget: int) -> dict[int, tuple[bool, int, int]]:
        out = {}
        for i in order:
            found = oracle(scenes[i], goals[i], np.random.default_rng(10 + i), max_checks=budget)
            out[i] = (found.solvable, found.goals, found.validity_checks)
        return out

    first = verdicts(list(range(6)), 3000)
    RRTConnect(np.random.default_rng(99), solve_time=0.05).plan(scenes[0], goals[0][0])
    again = verdicts(list(reversed(range(6))), 3000)
    assert first == again
    assert any(checks > 0 for _, _, checks in first.values())
    # A budget too small to leave the start's neighbourhood finds nothing, and says so.
    tight = oracle(scenes[0], goals[0][:1], np.random.default_rng(0), max_checks=1)
    assert not tight.solvable and tight.reason in ("no path to any goal", "no clear goal")


def test_grid_script_clutter_suite(tmp_path: Path) -> None:
    out_json = tmp_path / "c.json"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    out = subprocess.run(
        [sys.executable, str(SCRIPT), "--suite", "clutter", "--n", "3", "--seed", "5",
         "--json", str(out_json), "--mesh-folder", str(tmp_path / "meshes")],
        capture_output=True, text=True, env=env, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    doc = json.loads(out_json.read_text())
    assert doc["suite"] == "clutter" and doc["n"] == 3 and len(doc["rows"]) == 3
    for row in doc["rows"]:
        assert row["target"]["shape"] in ("cylinder", "box", "mesh")
        assert all("shape" in o for o in row["obstacles"])
        assert row["ok"] or row["reason"]  # every failure names its reason
        assert isinstance(row["solvable"], bool)
    assert "of all 3" in out.stdout
