#!/usr/bin/env python3
"""Plan, replay and judge a seeded grid of grasps (physical criteria); print the rates.

    MUJOCO_GL=egl python scripts/grasp_grid.py [--n 24] [--seed 0] [--json PATH]
    MUJOCO_GL=egl python scripts/grasp_grid.py --suite clutter [--n 200] [--seed 0]

Tasks (``--suite default``): ``prehension.scene.random_grasp_scenes`` (2.5-10 cm objects
10-30 cm ahead of the resting hand, every third with an obstacle part-way there).  A task
counts as a success when the plan is feasible and the replay meets every physical criterion
(``measures.physics_summary(record)["ok"]``).

``--suite clutter``: ``prehension.clutter.clutter_scenes`` (cylinders, boxes, hexagonal and
U-shaped meshes anywhere within reach, 0-3 obstacles of every kind near the path and beside
the object, random clear start postures).  An oracle (OMPL RRTConnect from the start to each
of the hierarchy's best three goals counted from the start and its best three counted from
the resting posture, and to two grasps sampled without the hierarchy, each search ending
after ``prehension.clutter.ORACLE_CHECKS`` validity checks and seeded from the scene's seed,
so the verdicts are the same on any machine under any load) tells solvable scenes from ones
with no clear goal or path; a scene the planner itself grasps in physics counts as solvable
too (its plan is a witness).
Success is reported among the solvable scenes and among all; every failure carries a named
reason.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from prehension import cli  # noqa: E402
from prehension.fileio import write_json  # noqa: E402
from prehension.measures import physics_summary  # noqa: E402
from prehension.planner import Planner, PlannerParams  # noqa: E402
from prehension.scene import random_grasp_scenes  # noqa: E402
from prehension.simulate import replay  # noqa: E402


def run(n: int, seed: int, offset: tuple[float, float] = (0.0, 0.02)) -> dict[str, object]:
    rows = []
    scenes = random_grasp_scenes(n, np.random.default_rng(seed), obstacle_offset=offset)
    for i, scene in enumerate(scenes):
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
        "obstacle_offset_m": list(offset),
        "rows": rows,
    }


def _physics_failure(phys: dict[str, object]) -> str:
    """The first physical criterion a replay missed (``""`` if none)."""
    moved = float(phys["object_moved_before_contact_mm"])  # type: ignore[arg-type]
    if moved >= 2.0:
        return f"physics: object pushed {moved:.1f} mm before both pads touched"
    if not phys["pads_in_contact"]:
        return "physics: pads not both on the object after the transport"
    slip = phys["transport_slip_mm"]
    if slip is None or not float(slip) < 5.0:  # type: ignore[arg-type]
        return f"physics: transport slip {slip} mm"
    if not float(phys["tracking_rms_deg"]) < 1.0:  # type: ignore[arg-type]
        return f"physics: tracking {phys['tracking_rms_deg']:.2f} deg RMS"
    if phys["warnings"]:
        return f"physics: MuJoCo warnings {phys['warnings']}"
    return ""


def _oracle_goals(scene: object, seed: int) -> list[object]:
    """Goals for the oracle: the hierarchy's best three from the scene's start, its best
    three counted from the resting posture (other hand shapes, other arm postures), and two
    grasps sampled without the hierarchy (``prehension.clutter.sampled_goals``)."""
    from prehension.clutter import sampled_goals

    goals = []
    for start in (None, scene.arm.home):  # type: ignore[attr-defined]
        planner = Planner(PlannerParams(), rng=np.random.default_rng(seed))
        goals += planner.candidate_goals(scene, 3, start)  # type: ignore[arg-type]
    goals += sampled_goals(scene, np.random.default_rng(seed))  # type: ignore[arg-type]
    return goals


def run_clutter(
    n: int,
    seed: int,
    mesh_folder: str,
    progress: bool = True,
    only: Sequence[int] | None = None,
) -> dict[str, object]:
    """The clutter suite's ``n`` scenes of ``seed`` (``only``: just these scene indices,
    each in [0, n), planned and judged exactly as in the whole run)."""
    from tqdm import tqdm

    from prehension.clutter import clutter_scenes, oracle

    scenes = clutter_scenes(n, np.random.default_rng(seed), mesh_folder)
    picked = range(n) if only is None else sorted(set(only))
    rows = []
    for i in tqdm(picked, desc="clutter", disable=not progress):
        scene = scenes[i]
        t0 = time.perf_counter()
        plan = Planner(PlannerParams(), rng=np.random.default_rng(seed + i)).plan(scene)
        row: dict[str, object] = {
            "index": i,
            "target": scene.spec.target.describe(),
            "obstacles": [o.describe() for o in scene.spec.obstacles],
            "start_deg": np.degrees(scene.start).round(3).tolist(),
            "feasible": plan.feasible,
            "planning_s": plan.planning_s,
            "segments": max(1, len(plan.segments)),
            "grasp_axis": None if plan.grasp_axis is None else plan.grasp_axis.as_dict(),
            "ok": False,
        }
        reason = f"plan: {plan.reason}" if not plan.feasible else ""
        if plan.feasible:
            phys = physics_summary(replay(scene, plan.trajectory))
            row.update(phys)
            reason = _physics_failure(phys)
            row["ok"] = not reason
        goals = _oracle_goals(scene, seed + i)
        found = oracle(scene, goals, np.random.default_rng(seed + i))
        row["oracle_solvable"] = found.solvable
        row["oracle_reason"] = found.reason
        row["oracle_checks"] = found.validity_checks
        row["solvable"] = found.solvable or bool(row["ok"])
        row["reason"] = reason
        row["wall_s"] = time.perf_counter() - t0
        rows.append(row)
    solvable = [r for r in rows if r["solvable"]]
    ok = [r for r in rows if r["ok"]]
    plan_ms = sorted(1000 * float(r["planning_s"]) for r in rows)  # type: ignore[arg-type]
    return {
        "suite": "clutter",
        "n": n,
        "seed": seed,
        "solvable": len(solvable),
        "oracle_solvable": sum(bool(r["oracle_solvable"]) for r in rows),
        "scenes": len(rows),
        "success_rate": len(ok) / max(1, len(rows)),
        "success_rate_of_solvable": sum(bool(r["ok"]) for r in solvable) / max(1, len(solvable)),
        "median_planning_ms": plan_ms[len(plan_ms) // 2] if plan_ms else None,
        "cascades": sum(int(r["segments"]) > 1 for r in rows),  # type: ignore[call-overload]
        "rows": rows,
    }


def _mm(value: object) -> str:
    return "-" if value is None else f"{float(value):.1f} mm"  # type: ignore[arg-type]


def _clutter_main(args: argparse.Namespace) -> int:
    only = args.scene
    if only is not None and max(only) >= args.n:
        raise cli.BadInput("--scene", f"each index must lie in [0, {args.n - 1}], got {max(only)}")
    out = run_clutter(args.n, args.seed, str(args.mesh_folder), only=only)
    if args.json:
        write_json(args.json, out)
    for r in out["rows"]:  # type: ignore[union-attr]
        if not r["ok"]:
            print(
                f"#{r['index']:<3} {r['target']['shape']:8} obstacles={len(r['obstacles'])} "
                f"solvable={r['solvable']!s:5} oracle={r['oracle_reason'] or 'path'}: "
                f"{r['reason'][:90]}"
            )
    print(
        f"success {out['success_rate_of_solvable']:.1%} of {out['solvable']} solvable "
        f"({out['oracle_solvable']} by the oracle), {out['success_rate']:.1%} of all "
        f"{out['scenes']}; "
        f"median planning {out['median_planning_ms']:.0f} ms; cascades {out['cascades']}"
    )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    ap = cli.Parser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=cli.integer(1, 100_000), default=24, help="number of tasks")
    ap.add_argument(
        "--seed",
        type=cli.integer(0, cli.MAX_SEED),
        default=0,
        help="seed of the task draws and plans, in [0, 2**63 - 1]",
    )
    ap.add_argument(
        "--json", type=cli.output_file(), default=None, help="write every row to this JSON file"
    )
    ap.add_argument(
        "--obstacle-offset",
        nargs=2,
        type=cli.number(0.0, 0.2, unit="m"),
        default=[0.0, 0.02],
        metavar=("MIN", "MAX"),
        help="sideways shift of the obstacles from the hand-object line [m], MIN <= MAX",
    )
    ap.add_argument(
        "--suite",
        choices=("default", "clutter"),
        default="default",
        help="default: the project's grid; clutter: the whole table, clutter, any start",
    )
    ap.add_argument(
        "--mesh-folder",
        type=cli.output_dir,
        default="renders/clutter_meshes",
        help="where the clutter suite writes its mesh files",
    )
    ap.add_argument(
        "--scene",
        type=cli.integer(0, 100_000),
        action="append",
        default=None,
        metavar="INDEX",
        help="clutter suite: run only this scene index of the n drawn, in [0, n) (repeatable)",
    )
    args = ap.parse_args(argv)
    if args.suite == "clutter":
        return _clutter_main(args)
    lo, hi = args.obstacle_offset
    if lo > hi:
        raise cli.BadInput("--obstacle-offset", f"MIN must not exceed MAX, got {lo:g} > {hi:g}")
    with cli.flags({"obstacle_offset": "--obstacle-offset", "n": "--n"}):
        out = run(args.n, args.seed, (lo, hi))
    if args.json:
        write_json(args.json, out)
    for r in out["rows"]:  # type: ignore[union-attr]
        print(
            f"d={r['diameter_cm']:5.2f} cm obstacles={r['obstacles']} feasible={r['feasible']!s:5} "
            f"ok={r.get('ok')!s:5} slip={_mm(r.get('transport_slip_mm'))} pushed="
            f"{_mm(r.get('object_moved_before_contact_mm'))} {cli.one_line(r['reason'])[:60]}"
        )
    print(
        f"feasible {out['feasible_rate']:.0%}, physics ok among feasible "
        f"{out['physics_ok_rate_of_feasible']:.0%}, success {out['success_rate']:.0%} of {args.n}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
