#!/usr/bin/env python3
"""Speed of the planner, the replay and the renderer, each beside a baseline measured in the
same run.  Prints one JSON line.

    MUJOCO_GL=egl python scripts/benchmark.py [--quick] [--skip-video] [--table2]

Keys: goal_plan_ms_median (hand and arm goal, default task, Table 1 parameters),
grasp_plan_ms_median (goal plus via, an intermediate obstacle; the median over seeds of each
seed's best of three identical runs, since this machine's speed drifts by up to 40% between
runs; grasp_via_ms_median: its via search alone), posture_eval_us (goal planning time per
goal posture ranked; grasp_posture_eval_us: the whole plan's time per posture, via candidates
included), naive_loop_us (a plain Python loop of mj_kinematics + mj_collision on the same
scene model) and their ratio, replay_realtime_factor (the best of five identical replays),
video_fps, raw_render_fps and their ratio, rrtconnect_ms_median (and the median of its best of
three in a row) with both planners' deepest penetration on the dense re-check, the same for a
cluttered scene (the object among three obstacles) under clutter_ (clutter_plan_ms_median,
clutter_via_ms_median, clutter_plan_feasible, clutter_rrtconnect_ms_median, ...; the
*_to_rrtconnect_ratio keys divide the two in the same run; rrtconnect_clear_resolution and
rrtconnect_clear_ms_median: RRTConnect at the coarsest motion-check resolution whose every
run passes the dense re-check at 0.0 mm as the posture planner's plans do, with the
*_to_rrtconnect_clear_ratio keys beside; reference only, the targets are on the former), and with
--table2 table2_full_s (the 1,800-grasp Table 2 sweep on 2 processes).
Targets: grasp_plan_ms_median < rrtconnect_ms_median and
clutter_plan_ms_median < clutter_rrtconnect_ms_median in the same run, goal planning <= 10 ms,
posture evaluation <= 0.5 x the naive loop, replay >= 100 x real time, video >= 0.9 x raw,
Table 2 under 40 s, both posture-planner penetrations 0.0 mm.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from prehension.collision import recheck  # noqa: E402
from prehension.planner import Planner, PlannerParams  # noqa: E402
from prehension.scene import Cylinder, compose, default_scene_spec  # noqa: E402

#: Repeats of each seeded grasp plan in grasp_plan_ms_median (the best of them counts).
BEST_OF = 3


def naive_loop_us(scene, n: int = 5000) -> float:
    m = scene.model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    qs = rng.uniform(scene.arm.lower, scene.arm.upper, size=(n, 9))
    adr = scene.arm.qpos_adr
    t0 = time.perf_counter()
    for q in qs:
        d.qpos[adr] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)
        _ = d.contact.dist.min() if d.ncon else 0.0
    return (time.perf_counter() - t0) / n * 1e6


def table2_full_s(workers: int = 2, n: int = 600) -> float:
    """Wall time [s] of the full Table 2 sweep (3 grains x n grasps) on ``workers`` processes."""
    from prehension.reproduction import grasp_task, table2_tasks
    from prehension.sweep import run_sweep

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run_sweep(
            table2_tasks(n, seed=0),
            grasp_task,
            Path(tmp) / "t2.jsonl",
            seed=0,
            workers=workers,
            progress=False,
        )
        return time.perf_counter() - t0


def clutter_scene():
    """The cluttered benchmark scene: the object among three obstacles (one on the way, one
    beyond each side of the object)."""
    return compose(
        Cylinder(pos=(0.0, 0.5), diameter=0.04),
        [
            Cylinder(pos=(-0.04, 0.40), diameter=0.024),
            Cylinder(pos=(0.08, 0.55), diameter=0.03),
            Cylinder(pos=(-0.09, 0.52), diameter=0.03),
        ],
    )


def grasp_against_rrt(scene, reps: int, prefix: str) -> dict[str, float | int | str]:
    """The posture planner's whole grasp plan (goal and via) and OMPL's RRTConnect to the
    planner's goal in ``scene``, both re-checked densely.

    Keys (``prefix`` before each): ``grasp_plan_ms_median`` (the Fig. 11 scene) or
    ``plan_ms_median`` (others), the via search alone, the feasible count,
    ``rrtconnect_ms_median``, ``rrtconnect_best_of_ms_median`` and both planners' deepest
    penetration on the dense re-check.
    """
    out: dict[str, float | int | str] = {}
    plan_key = "grasp_plan_ms_median" if not prefix else "plan_ms_median"
    via_key = "grasp_via_ms_median" if not prefix else "via_ms_median"
    feasible_key = "grasp_plan_feasible" if not prefix else "plan_feasible"
    grasp_ms, via_ms, feasible = [], [], 0
    for seed in range(reps):
        # The same seed gives the same plan: the best of BEST_OF runs is the plan's time with
        # the least interference from the rest of the machine.
        plans = [
            Planner(PlannerParams(), rng=np.random.default_rng(seed)).plan(scene)
            for _ in range(BEST_OF)
        ]
        best = min(plans, key=lambda p: p.planning_s)
        grasp_ms.append(best.planning_s * 1000)
        via_ms.append((best.planning_s - best.goal_planning_s) * 1000)
        feasible += plans[0].feasible
    out[prefix + plan_key] = statistics.median(grasp_ms)
    # The via part alone (the path to a given goal: what RRTConnect below is timed on).
    out[prefix + via_key] = statistics.median(via_ms)
    out[prefix + feasible_key] = f"{feasible}/{reps}"
    try:
        from prehension.baselines.rrtconnect import RRTConnect
    except ImportError as exc:  # the baselines extra is not installed
        out[prefix + "rrtconnect_ms_median"] = f"not measured: {exc}"
        return out
    goal = Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(scene).goal
    rrt = RRTConnect(np.random.default_rng(0))
    rrt_plans = [rrt.plan(scene, goal=goal) for _ in range(reps * BEST_OF)]
    # OMPL's stream is process-wide, so its runs are not repeats of one another: the median
    # over every run, and beside it the median of the best of each BEST_OF in a row.
    rrt_ms = [r.planning_s * 1000 for r in rrt_plans]
    out[prefix + "rrtconnect_ms_median"] = statistics.median(rrt_ms)
    out[prefix + "rrtconnect_best_of_ms_median"] = statistics.median(
        min(rrt_ms[i : i + BEST_OF]) for i in range(0, len(rrt_ms), BEST_OF)
    )
    # The target as a ratio of the same run (< 1: the whole plan beats the path alone).
    ratio_key = "grasp_plan_to_rrtconnect_ratio" if not prefix else "plan_to_rrtconnect_ratio"
    out[prefix + ratio_key] = out[prefix + plan_key] / out[prefix + "rrtconnect_ms_median"]
    planner = Planner(PlannerParams(), rng=np.random.default_rng(0))
    ours = planner.plan(scene)
    out[prefix + "posture_planner_deepest_penetration_mm"] = (
        planner.recheck(scene, ours).deepest_penetration * 1000
    )
    checker = planner.checker(scene)
    out[prefix + "rrtconnect_deepest_penetration_mm"] = max(
        recheck(checker, r.trajectory, 1000).deepest_penetration * 1000 for r in rrt_plans
    )
    out.update(clear_rrt(scene, goal, checker, rrt_plans, prefix, out[prefix + plan_key]))
    return out


#: Motion-check resolutions tried, coarse to fine, for a RRTConnect path as clear as ours.
CLEAR_RESOLUTIONS = (0.01, 0.005, 0.0025, 0.001, 0.0005)


def clear_rrt(scene, goal, checker, rrt_plans, prefix: str, plan_ms: float) -> dict:
    """RRTConnect at the coarsest motion-check resolution (fraction of the space's extent) at
    which every one of as many runs as ``rrt_plans`` passes the dense re-check at 0.0 mm, as
    the posture planner's plans must: the cost of a path as clear as ours.

    Keys (``prefix`` before each): ``rrtconnect_clear_resolution`` (the resolution, or a note
    that none of :data:`CLEAR_RESOLUTIONS` got there), ``rrtconnect_clear_ms_median`` and
    ``grasp_plan_to_rrtconnect_clear_ratio`` (``plan_to_...`` with a prefix), the posture
    planner's whole plan divided by it.  ``rrt_plans`` are the runs at the first resolution.
    """
    from prehension.baselines.rrtconnect import RRTConnect

    out: dict[str, float | int | str] = {}
    ratio_key = (
        "grasp_plan_to_rrtconnect_clear_ratio" if not prefix else "plan_to_rrtconnect_clear_ratio"
    )
    runs = list(rrt_plans)
    for res in CLEAR_RESOLUTIONS:
        if res != CLEAR_RESOLUTIONS[0]:
            rrt = RRTConnect(np.random.default_rng(0), resolution=res)
            runs = [rrt.plan(scene, goal=goal) for _ in range(len(rrt_plans))]
        deepest = max(recheck(checker, r.trajectory, 1000).deepest_penetration for r in runs)
        if all(r.feasible for r in runs) and deepest <= 0.0:
            ms = statistics.median(r.planning_s * 1000 for r in runs)
            out[prefix + "rrtconnect_clear_resolution"] = res
            out[prefix + "rrtconnect_clear_ms_median"] = ms
            out[prefix + ratio_key] = plan_ms / ms
            return out
    out[prefix + "rrtconnect_clear_resolution"] = (
        f"not reached at {CLEAR_RESOLUTIONS[-1]:g} ({deepest * 1000:.3f} mm)"
    )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    ap.add_argument("--skip-video", action="store_true", help="leave out the render benchmark")
    ap.add_argument(
        "--table2", action="store_true", help="also time the full Table 2 sweep (minutes)"
    )
    args = ap.parse_args()
    reps = 3 if args.quick else 7
    out: dict[str, float | int | str] = {}
    scene = compose(default_scene_spec())
    out["naive_loop_us"] = naive_loop_us(scene)

    goal_ms, goal_only = [], []
    per_posture, per_posture_all = [], []
    for seed in range(reps):
        planner = Planner(PlannerParams(), rng=np.random.default_rng(seed))
        t0 = time.perf_counter()
        plan = planner.plan(scene)
        total = (time.perf_counter() - t0) * 1000
        goal_ms.append(total)
        goal_only.append(plan.goal_planning_s * 1000)
        goal_postures = plan.postures_evaluated - plan.via_postures_evaluated
        per_posture.append(plan.goal_planning_s / max(1, goal_postures) * 1e6)
        per_posture_all.append(plan.planning_s / max(1, plan.postures_evaluated) * 1e6)
    out["goal_plan_ms_median"] = statistics.median(goal_only)
    out["default_grasp_plan_ms_median"] = statistics.median(goal_ms)
    out["posture_eval_us"] = statistics.median(per_posture)
    out["posture_eval_to_naive_ratio"] = out["posture_eval_us"] / out["naive_loop_us"]
    out["grasp_posture_eval_us"] = statistics.median(per_posture_all)

    obstacle = compose(
        Cylinder(pos=(0.0, 0.5), diameter=0.04), [Cylinder(pos=(-0.04, 0.40), diameter=0.024)]
    )
    out.update(grasp_against_rrt(obstacle, reps, ""))
    out.update(grasp_against_rrt(clutter_scene(), reps, "clutter_"))

    from prehension.simulate import realtime_factor, replay

    plan = Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(scene)
    replay(scene, plan.trajectory)
    # The best of five identical replays (the least interference from the rest of the machine).
    out["replay_realtime_factor"] = float(
        max(realtime_factor(scene, plan.trajectory) for _ in range(5))
    )
    if not args.skip_video:
        from prehension.render import RenderSettings, benchmark_video

        record = replay(scene, plan.trajectory)
        with tempfile.TemporaryDirectory() as tmp:
            r = benchmark_video(
                scene, record, Path(tmp), RenderSettings(width=640, height=480), repeats=3
            )
        out["video_fps"] = r["video_fps"]
        out["raw_render_fps"] = r["raw_render_fps"]
        out["video_to_raw_ratio"] = r["ratio"]
    if args.table2:
        out["table2_full_s"] = table2_full_s()
    print(json.dumps({k: (round(v, 3) if isinstance(v, float) else v) for k, v in out.items()}))


if __name__ == "__main__":
    main()
