#!/usr/bin/env python3
"""Plan, replay and judge a seeded grid of grasps (SPEC section 6 criteria); print the rates.

    MUJOCO_GL=egl python scripts/grasp_grid.py [--n 24] [--seed 0] [--json PATH]

Tasks: object diameter uniform in 2.5-10 cm, centre uniform in x -0.15..0.15 m, y 0.38..0.5 m
(in front of the resting hand), every third task with a cylindrical obstacle (radius 1-1.5 cm)
part-way between the hand and the object.  A task counts as a success when the plan is
feasible and the replay meets every physical criterion (``measures.summary(...)["physics"]
["ok"]``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from prehension.errors import PrehensionError  # noqa: E402
from prehension.measures import physics_summary  # noqa: E402
from prehension.planner import Planner, PlannerParams  # noqa: E402
from prehension.scene import Cylinder, Scene, compose  # noqa: E402
from prehension.simulate import replay  # noqa: E402


def grid_scenes(n: int, seed: int) -> list[Scene]:
    """``n`` composable grasp scenes drawn from ``seed`` (overlapping draws are redrawn)."""
    rng = np.random.default_rng(seed)
    scenes: list[Scene] = []
    while len(scenes) < n:
        d = rng.uniform(0.025, 0.10)
        pos = (rng.uniform(-0.15, 0.15), rng.uniform(0.38, 0.5))
        obstacles = []
        if len(scenes) % 3 == 2:
            f = rng.uniform(0.4, 0.6)
            side = rng.choice([-1.0, 1.0]) * rng.uniform(0.03, 0.06)
            ob = (f * pos[0] + side, 0.2 + f * (pos[1] - 0.2))
            obstacles.append(Cylinder(pos=ob, diameter=2 * rng.uniform(0.01, 0.015)))
        try:
            scenes.append(compose(Cylinder(pos=pos, diameter=d), obstacles))
        except PrehensionError:
            continue
    return scenes


def run(n: int, seed: int) -> dict[str, object]:
    rows = []
    for i, scene in enumerate(grid_scenes(n, seed)):
        t0 = time.perf_counter()
        plan = Planner(PlannerParams(), rng=np.random.default_rng(seed + i)).plan(scene)
        row: dict[str, object] = {
            "diameter_cm": scene.target.width * 100,
            "pos_m": scene.target.centre.tolist(),
            "obstacles": len(scene.obstacle_geoms),
            "feasible": plan.feasible,
            "reason": plan.reason,
            "planning_s": plan.planning_s,
        }
        if plan.feasible:
            row.update(physics_summary(replay(scene, plan.trajectory)))
        row["wall_s"] = time.perf_counter() - t0
        rows.append(row)
    feasible = [r for r in rows if r["feasible"]]
    ok = [r for r in feasible if r.get("ok")]
    return {
        "n": n,
        "seed": seed,
        "feasible_rate": len(feasible) / n,
        "physics_ok_rate_of_feasible": len(ok) / max(1, len(feasible)),
        "success_rate": len(ok) / n,
        "rows": rows,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=24, help="number of tasks")
    ap.add_argument("--seed", type=int, default=0, help="seed of the task draws and plans")
    ap.add_argument("--json", default=None, help="write every row to this JSON file")
    args = ap.parse_args()
    out = run(args.n, args.seed)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2, default=str)
    for r in out["rows"]:  # type: ignore[union-attr]
        print(
            f"d={r['diameter_cm']:5.2f} cm obstacles={r['obstacles']} feasible={r['feasible']!s:5} "
            f"ok={r.get('ok')!s:5} slip={r.get('transport_slip_mm')} pushed="
            f"{r.get('object_moved_before_contact_mm')} {r['reason'][:60]}"
        )
    print(
        f"feasible {out['feasible_rate']:.0%}, physics ok among feasible "
        f"{out['physics_ok_rate_of_feasible']:.0%}, success {out['success_rate']:.0%} of {args.n}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
