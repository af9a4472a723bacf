"""Reproduce the article's simulations (SPEC section 5) and put our numbers beside theirs.

Every many-grasp job is a list of independent grasp tasks run by :mod:`prehension.sweep`
with :func:`grasp_task`; each result NAME (``fig4``, ``table2``, ...) builds its tasks, runs
the sweep, analyses the rows and writes ``NAME.json`` (numbers, parameters, seed) and
``NAME.png`` under the output folder.  ``scripts/reproduce.py`` is the command line.

Source: Rosenbaum, Meulenbroek, Vaughan & Jansen (2001), Psychological Review 108(4),
709-734; Table 2 and the text around Figs. 4-11.

Our choices where the article is silent (also in ``docs/reproduction.md``):

* Table 2's 38 x 10 cm rectangle "20 cm in front of the body midline": centred on the
  midline (x in [-19, 19] cm) with y in [35, 45] cm, i.e. 15-25 cm beyond the resting hand
  (which is itself 20 cm in front of the body), the middle of the experiment's 20-40 cm.
* Each grasp is an independent task with a fresh planner whose memory is seeded from the
  task's own seed (the article ran its 600 grasps in sequence with a shared memory); the
  sequential effects are studied separately (``practice``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from prehension.errors import InvalidInputError
from prehension.model import FINGER_JOINTS, HOME_POSTURE_DEG

#: The article's Table 2: grain -> (slope, intercept, R^2) of max aperture [cm] on size [cm].
ARTICLE_TABLE2: dict[float, tuple[float, float, float]] = {
    0.01: (0.999, 0.009, 1.000),
    0.05: (0.944, 0.994, 0.902),
    0.10: (0.893, 2.188, 0.809),
}
#: The article's line of slope on grain: slope = 1.0078 - 1.1713 (1/g), R^2 = .993.
ARTICLE_SLOPE_VS_GRAIN = {"intercept": 1.0078, "slope": -1.1713, "r2": 0.993}
#: Human slope of max aperture on object size (Marteniuk et al. 1990) [cm/cm].
HUMAN_SLOPE = 0.77
#: Fig. 4: time of maximum aperture [% of movement time]; human range 65-90 %.
ARTICLE_FIG4_MAX_APERTURE_PCT = 62.0

#: Table 2's object region: x min, x max, y min, y max [m] (see the module docstring).
TABLE2_REGION: tuple[float, float, float, float] = (-0.19, 0.19, 0.35, 0.45)
#: Table 2's object sizes: uniform in [2.5, 10] cm [m].
TABLE2_SIZES: tuple[float, float] = (0.025, 0.10)
TABLE2_GRAINS: tuple[float, ...] = (0.01, 0.05, 0.10)
TABLE2_N = 600
#: The resting hand's reference point: 20 cm in front of the body midline [m].
HAND_XY: tuple[float, float] = (0.0, 0.20)
#: The Fig. 4 grasp: a 5 cm cylinder 30 cm from the hand at 90 degrees [m].
FIG4_OBJECT: tuple[float, float, float] = (0.0, 0.50, 0.05)


# --------------------------------------------------------------------------------------------
# Regression


@dataclass(frozen=True)
class LineFit:
    """An ordinary least-squares line ``y = slope x + intercept``.

    Attributes:
        slope: [units of y per unit of x].
        intercept: [units of y].
        r2: proportion of variance accounted for (1 for a perfect fit; NaN if y is constant).
        n: number of points.
    """

    slope: float
    intercept: float
    r2: float
    n: int

    def as_dict(self) -> dict[str, float | int]:
        return asdict(self)


def fit_line(x: ArrayLike, y: ArrayLike) -> LineFit:
    """Least-squares line of ``y`` on ``x``.

    Args:
        x: shape (n,), n >= 2, not all equal.
        y: shape (n,).

    Raises:
        InvalidInputError: the shapes differ, fewer than 2 finite points, or x is constant.
    """
    xa = np.asarray(x, dtype=np.float64).ravel()
    ya = np.asarray(y, dtype=np.float64).ravel()
    if xa.shape != ya.shape:
        raise InvalidInputError("y", f"must have as many values as x ({xa.size}), got {ya.size}")
    keep = np.isfinite(xa) & np.isfinite(ya)
    xa, ya = xa[keep], ya[keep]
    if xa.size < 2:
        raise InvalidInputError("x", f"needs at least 2 finite points, got {xa.size}")
    dx = xa - xa.mean()
    sxx = float(dx @ dx)
    if sxx <= 0.0:
        raise InvalidInputError("x", "must not be constant")
    slope = float(dx @ (ya - ya.mean())) / sxx
    intercept = float(ya.mean() - slope * xa.mean())
    resid = ya - (slope * xa + intercept)
    syy = float(((ya - ya.mean()) ** 2).sum())
    r2 = 1.0 - float(resid @ resid) / syy if syy > 0 else math.nan
    return LineFit(slope, intercept, r2, int(xa.size))


# --------------------------------------------------------------------------------------------
# The grasp task (run by the sweep in worker processes)


def grasp_task(task: dict[str, Any], seed: int) -> dict[str, Any]:
    """Plan one grasp (and replay it in physics if ``task["physics"]``); its measures.

    Args:
        task: ``x``, ``y`` (object centre [m]), ``diameter`` [m]; optional ``grain``,
            ``deadline``, ``memory``, ``instructed_time``, ``expense`` (9 factors), ``start``
            (posture [rad], 9 values), ``obstacles`` (list of ``{"x", "y", "diameter"}``
            cylinders [m]) and ``physics`` (bool).
        seed: the task's seed (the planner's generator).

    Returns:
        The plan's diagnostics, the kinematic summary of its trajectory
        (:func:`prehension.measures.kinematics_summary`), the via overshoot index [deg] (sum
        of ``|via - start|`` over the digit joints, Fig. 7), and with physics the physical
        criteria of the replay.
    """
    from prehension.planner import Planner, PlannerParams
    from prehension.scene import Cylinder, Shape, compose

    keys = ("grain", "deadline", "memory", "instructed_time", "expense")
    params = {k: task[k] for k in keys if task.get(k) is not None}
    if "expense" in params:
        params["expense"] = tuple(float(e) for e in params["expense"])
    obstacles: list[Shape] = [
        Cylinder(pos=(float(o["x"]), float(o["y"])), diameter=float(o["diameter"]))
        for o in task.get("obstacles") or ()
    ]
    start = task.get("start")
    scene = compose(
        Cylinder(pos=(float(task["x"]), float(task["y"])), diameter=float(task["diameter"])),
        obstacles,
        start=None if start is None else np.asarray(start, dtype=np.float64),
    )
    planner = Planner(PlannerParams(**params), rng=np.random.default_rng(seed))
    plan = planner.plan(scene)
    out: dict[str, Any] = {
        "feasible": bool(plan.feasible),
        "reason": str(plan.reason),
        "postures_evaluated": int(plan.postures_evaluated),
        "deadline_before": int(plan.deadline_before),
        "deadline_after": int(plan.deadline_after),
        "travel_cost": float(plan.travel_cost),
    }
    traj = plan.trajectory
    out["goal_deg"] = np.degrees(traj.goal).tolist()
    out["via_deg"] = np.degrees(traj.via).tolist()
    out["start_deg"] = np.degrees(traj.start).tolist()
    fingers = list(FINGER_JOINTS)
    out["via_overshoot_deg"] = float(np.degrees(np.abs(traj.via - traj.start)[fingers]).sum())
    out["has_via"] = bool(traj.has_via)
    out.update(_kinematics(traj))
    if task.get("physics"):
        out.update(_physics(scene, traj))
    return out


def _kinematics(traj: Any) -> dict[str, Any]:
    """:func:`trajectory_measures`, overridden by ``measures.kinematics_summary`` if present."""
    summary = trajectory_measures(traj)
    try:
        from prehension.measures import kinematics_summary
    except ImportError:
        pass
    else:
        summary.update(dict(kinematics_summary(traj)))
    return {k: _jsonable(v) for k, v in summary.items()}


def _physics(scene: Any, traj: Any) -> dict[str, Any]:
    from prehension import measures
    from prehension.simulate import replay

    record = replay(scene, traj)
    for name in ("physical_summary", "physics_summary", "physical_criteria", "grasp_criteria"):
        fn = getattr(measures, name, None)
        if fn is not None:
            return {f"physics_{k}": _jsonable(v) for k, v in dict(fn(record)).items()}
    raise InvalidInputError("physics", "prehension.measures has no physical summary of a record")


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    return value


# --------------------------------------------------------------------------------------------
# Task lists


def table2_tasks(
    n: int = TABLE2_N,
    seed: int = 0,
    grains: Sequence[float] = TABLE2_GRAINS,
    region: tuple[float, float, float, float] = TABLE2_REGION,
    sizes: tuple[float, float] = TABLE2_SIZES,
    physics: bool = False,
) -> list[dict[str, Any]]:
    """Table 2's grasps: per grain, ``n`` objects of uniform size in a uniform rectangle.

    The same ``n`` objects (drawn from ``seed``) are used at every grain, so the grains differ
    only in the planning.

    Args:
        n: grasps per grain.
        seed: seed of the object draws.
        grains: the grains 1/g.
        region: x min, x max, y min, y max of the object centres [m].
        sizes: smallest and largest diameter [m].
        physics: replay each grasp in physics too.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise InvalidInputError("n", f"must be an integer >= 1, got {n!r}")
    rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(2,)))
    x = rng.uniform(region[0], region[1], n)
    y = rng.uniform(region[2], region[3], n)
    d = rng.uniform(sizes[0], sizes[1], n)
    return [
        {
            "task_id": f"table2-g{grain:.2f}-{i:04d}",
            "grain": float(grain),
            # Table 1's deadline of 15 shells, capped at g (the planner's bound).
            "deadline": min(15, round(1.0 / grain)),
            "x": float(x[i]),
            "y": float(y[i]),
            "diameter": float(d[i]),
            "physics": bool(physics),
        }
        for grain in grains
        for i in range(n)
    ]


def analyse_table2(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Regression of maximum aperture [cm] on object size [cm] per grain, and slope on grain.

    Args:
        rows: sweep rows of :func:`table2_tasks` (``task`` and ``result`` of each).

    Returns:
        ``{"grains": {"0.01": {slope, intercept, r2, n, n_infeasible, article}, ...},
        "slope_vs_grain": {intercept, slope, r2, grain_for_human_slope}}``.
    """
    by_grain: dict[float, list[tuple[float, float]]] = {}
    infeasible: dict[float, int] = {}
    for row in rows:
        g = float(row["task"]["grain"])
        res = row.get("result") or {}
        if res.get("feasible") and res.get("max_aperture_cm") is not None:
            by_grain.setdefault(g, []).append(
                (100.0 * float(row["task"]["diameter"]), float(res["max_aperture_cm"]))
            )
        else:
            infeasible[g] = infeasible.get(g, 0) + 1
    grains: dict[str, Any] = {}
    pts_g, pts_s = [], []
    for g in sorted(set(by_grain) | set(infeasible)):
        pairs = np.array(by_grain.get(g, []), dtype=np.float64).reshape(-1, 2)
        entry: dict[str, Any] = {"n": int(len(pairs)), "n_infeasible": infeasible.get(g, 0)}
        if len(pairs) >= 2:
            fit = fit_line(pairs[:, 0], pairs[:, 1])
            entry.update(fit.as_dict())
            pts_g.append(g)
            pts_s.append(fit.slope)
        art = ARTICLE_TABLE2.get(round(g, 2))
        if art is not None:
            entry["article"] = {"slope": art[0], "intercept": art[1], "r2": art[2]}
        grains[f"{g:.2f}"] = entry
    out: dict[str, Any] = {"grains": grains, "article_slope_vs_grain": ARTICLE_SLOPE_VS_GRAIN}
    if len(pts_g) >= 2:
        line = fit_line(pts_g, pts_s)
        out["slope_vs_grain"] = {
            "intercept": line.intercept,
            "slope": line.slope,
            "r2": line.r2,
            "grain_for_human_slope": (
                (HUMAN_SLOPE - line.intercept) / line.slope if line.slope != 0 else None
            ),
        }
    return out


# --------------------------------------------------------------------------------------------
# Output


def write_json(path: Path, data: Mapping[str, Any]) -> None:
    """Write ``data`` as indented JSON through a temporary file and ``os.replace``."""
    import json

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(json.dumps(_jsonable(data), indent=2, allow_nan=True) + "\n")
    os.replace(tmp, path)


def save_figure(fig: Any, path: Path) -> None:
    """Save a matplotlib figure as PNG through a temporary file and ``os.replace``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}.png")
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)


def home_posture() -> NDArray[np.float64]:
    """The experiment's start posture [rad], shape (9,)."""
    return np.radians(np.array(HOME_POSTURE_DEG))


# --------------------------------------------------------------------------------------------
# Trajectory measures needed by fig4 that a kinematic summary may not hold


def trajectory_measures(traj: Any, n: int = 501) -> dict[str, Any]:
    """Aperture, wrist speed and reversal measures of a planned trajectory (Fig. 4).

    Args:
        traj: a :class:`~prehension.movement.Trajectory`.
        n: samples over the movement.

    Returns:
        ``max_aperture_cm``, ``max_aperture_time_pct`` (% of movement time),
        ``final_aperture_cm``, ``index_reverses`` / ``thumb_reverses`` (the index proximal and
        thumb distal joints' velocity changes sign, each side above 2 % of the joint's peak
        speed), ``wrist_peak_speed_time_pct`` and
        ``wrist_acceleration_shorter_than_deceleration`` (wrist speed peaks before 50 %).
    """
    from prehension.model import Arm

    arm = Arm.load()
    t, q = traj.sample(n)
    pts: Any = arm.planar(q)
    aperture = np.linalg.norm(pts.index_pad - pts.thumb_pad, axis=-1)
    wrist_speed = np.linalg.norm(np.gradient(pts.wrist, t, axis=0), axis=-1)
    qd = traj.velocity(t)
    i_max = int(np.argmax(aperture))
    i_peak = int(np.argmax(wrist_speed))
    return {
        "max_aperture_cm": float(100 * aperture[i_max]),
        "max_aperture_time_pct": float(100 * t[i_max] / t[-1]),
        "final_aperture_cm": float(100 * aperture[-1]),
        "index_reverses": _reverses(qd[:, 5]),
        "thumb_reverses": _reverses(qd[:, 8]),
        "wrist_peak_speed_time_pct": float(100 * t[i_peak] / t[-1]),
        "wrist_acceleration_shorter_than_deceleration": bool(t[i_peak] < 0.5 * t[-1]),
    }


def _reverses(vel: NDArray[np.float64], frac: float = 0.02) -> bool:
    peak = float(np.max(np.abs(vel)))
    if peak <= 0:
        return False
    big = vel[np.abs(vel) > frac * peak]
    return bool(np.any(big > 0) and np.any(big < 0))


# --------------------------------------------------------------------------------------------
# The results


@dataclass(frozen=True)
class RunOptions:
    """Options shared by every result.

    Attributes:
        out: output folder.
        n: grasps per condition (``None``: the article's).
        seed: the seed of task draws and of the sweep.
        workers: local worker processes (``None``: all cores; 0: in this process).
        dask: a Dask scheduler address, or ``None``.
        physics: replay each grasp in physics too.
        progress: show progress bars.
    """

    out: Path = Path("renders/reproduction")
    n: int | None = None
    seed: int = 0
    workers: int | None = None
    dask: str | None = None
    physics: bool = False
    progress: bool = True


def reproduce_fig4(opts: RunOptions) -> dict[str, Any]:
    """Fig. 4: one grasp with Table 1's parameters; aperture timing, wrist speed, reversals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from prehension.model import Arm
    from prehension.planner import Planner, PlannerParams
    from prehension.scene import Cylinder, compose

    x, y, d = FIG4_OBJECT
    scene = compose(Cylinder(pos=(x, y), diameter=d))
    plan = Planner(PlannerParams(), rng=np.random.default_rng(opts.seed)).plan(scene)
    traj = plan.trajectory
    measures = _kinematics(traj)
    data: dict[str, Any] = {
        "name": "fig4",
        "seed": opts.seed,
        "params": {"object_xy_m": [x, y], "diameter_m": d, **asdict(PlannerParams())},
        "feasible": bool(plan.feasible),
        "reason": plan.reason,
        "has_via": bool(traj.has_via),
        **measures,
        "article": {
            "max_aperture_time_pct": ARTICLE_FIG4_MAX_APERTURE_PCT,
            "human_max_aperture_time_pct": [65.0, 90.0],
            "max_aperture_larger_than_final": True,
            "wrist_acceleration_shorter_than_deceleration": True,
            "thumb_reverses": False,
            "index_reverses": True,
        },
    }
    if opts.physics:
        data.update(_physics(scene, traj))
    t, q = traj.sample(301)
    qd = np.degrees(traj.velocity(t))
    pts: Any = Arm(scene.model).planar(q)
    aperture = 100 * np.linalg.norm(pts.index_pad - pts.thumb_pad, axis=-1)
    wrist_speed = 100 * np.linalg.norm(np.gradient(pts.wrist, t, axis=0), axis=-1)
    pct = 100 * t / t[-1]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for j, name in enumerate(("shoulder", "elbow", "wrist")):
        axes[0].plot(pct, qd[:, j], label=name)
    axes[0].set(xlabel="time [% MT]", ylabel="angular velocity [deg/s]", title="B: arm joints")
    axes[0].legend()
    axes[1].plot(pct, aperture, label="aperture [cm]")
    axes[1].plot(pct, wrist_speed / 10, label="wrist speed [10 cm/s]")
    axes[1].axvline(measures["max_aperture_time_pct"], ls="--", c="grey")
    axes[1].set(xlabel="time [% MT]", title="C: aperture and wrist speed")
    axes[1].legend()
    axes[2].plot(pct, qd[:, 5], label="index proximal")
    axes[2].plot(pct, qd[:, 8], label="thumb distal")
    axes[2].set(xlabel="time [% MT]", ylabel="angular velocity [deg/s]", title="D: digits")
    axes[2].legend()
    fig.suptitle(f"Fig. 4 reproduction (seed {opts.seed}, feasible={plan.feasible})")
    fig.tight_layout()
    save_figure(fig, opts.out / "fig4.png")
    plt.close(fig)
    write_json(opts.out / "fig4.json", data)
    return data


def reproduce_table2(opts: RunOptions) -> dict[str, Any]:
    """Table 2: max aperture on object size at grains .01, .05, .10; slope on grain."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from prehension.sweep import run_sweep

    n = TABLE2_N if opts.n is None else opts.n
    tasks = table2_tasks(n, opts.seed, physics=opts.physics)
    report = run_sweep(
        tasks,
        grasp_task,
        opts.out / "table2.jsonl",
        seed=opts.seed,
        workers=opts.workers,
        dask_address=opts.dask,
        progress=opts.progress,
        desc="table2",
    )
    analysis = analyse_table2(report.rows)
    data: dict[str, Any] = {
        "name": "table2",
        "seed": opts.seed,
        "params": {
            "n_per_grain": n,
            "grains": list(TABLE2_GRAINS),
            "region_m": list(TABLE2_REGION),
            "sizes_m": list(TABLE2_SIZES),
            "physics": opts.physics,
        },
        "sweep_elapsed_s": report.elapsed_s,
        "sweep_tasks_run": report.n_ran,
        **analysis,
    }
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for g in TABLE2_GRAINS:
        xs = [
            100 * r["task"]["diameter"]
            for r in report.rows
            if r["task"]["grain"] == g and (r["result"] or {}).get("feasible")
        ]
        ys = [
            r["result"]["max_aperture_cm"]
            for r in report.rows
            if r["task"]["grain"] == g and (r["result"] or {}).get("feasible")
        ]
        axes[0].scatter(xs, ys, s=8, label=f"1/g = {g:.2f}")
        entry = analysis["grains"].get(f"{g:.2f}", {})
        if "slope" in entry:
            xx = np.array([2.5, 10.0])
            axes[0].plot(xx, entry["slope"] * xx + entry["intercept"])
    axes[0].set(xlabel="object size [cm]", ylabel="maximum aperture [cm]", title="Table 2")
    axes[0].legend()
    ours = [(float(k), e["slope"]) for k, e in analysis["grains"].items() if "slope" in e]
    if ours:
        axes[1].plot([o[0] for o in ours], [o[1] for o in ours], "o", label="ours")
    gg = np.linspace(0.0, 0.21, 2)
    art = ARTICLE_SLOPE_VS_GRAIN
    axes[1].plot(gg, art["intercept"] + art["slope"] * gg, "--", label="article")
    axes[1].axhline(HUMAN_SLOPE, c="grey", lw=0.8, label="human (0.77)")
    axes[1].set(xlabel="grain 1/g", ylabel="slope [cm/cm]", title="slope on grain")
    axes[1].legend()
    fig.tight_layout()
    save_figure(fig, opts.out / "table2.png")
    plt.close(fig)
    write_json(opts.out / "table2.json", data)
    return data


#: Each result NAME and its runner, in order of importance.
RESULTS = {"fig4": reproduce_fig4, "table2": reproduce_table2}
#: Names the issue asks for that have no runner yet.
PENDING = ("size", "distance", "speed", "detour", "obstacle", "practice", "expense", "experiment")


def reproduce(name: str, opts: RunOptions) -> dict[str, dict[str, Any]]:
    """Run one result (or ``"all"``) and return its JSON data by name.

    Raises:
        InvalidInputError: an unknown name, or one not implemented yet.
    """
    if name == "all":
        return {n: fn(opts) for n, fn in RESULTS.items()}
    if name in PENDING:
        raise InvalidInputError(
            "name", f"{name!r} is not implemented yet; available: {list(RESULTS)}"
        )
    if name not in RESULTS:
        raise InvalidInputError(
            "name", f"must be one of {[*RESULTS, *PENDING, 'all']}, got {name!r}"
        )
    return {name: RESULTS[name](opts)}
