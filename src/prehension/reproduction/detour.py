"""Fig. 10: a detour around an obstacle with proximal:distal expense ratios 4:1 and 1:1."""

from __future__ import annotations

from typing import Any

import numpy as np

from prehension.reproduction.common import RunOptions, _base, _finish, _plt, _sweep
from prehension.reproduction.fits import _cmp, _fmt, _mean, _ok, _res, _verdict, feasible_fraction
from prehension.reproduction.tasks import plan_task

#: Figs. 10-11: the object and the intermediate obstacle (cylinders: x, y, diameter [m]).
DETOUR_OBJECT: tuple[float, float, float] = (0.0, 0.50, 0.04)


DETOUR_OBSTACLE: tuple[float, float, float] = (-0.04, 0.40, 0.024)


#: Fig. 10's proximal:distal expense ratios: arm joints vs the six digit joints.
DETOUR_RATIOS: dict[str, tuple[float, float]] = {"4:1": (2.0, 0.5), "1:1": (1.0, 1.0)}


DETOUR_N = 10

#: The mechanism row: thresholds of the low-velocity phase's second wrist-speed peak swept
#: beside the measure's own (``prehension.measures.LOW_VELOCITY_PROMINENCE``), as fractions
#: of the peak wrist speed.
PROMINENCE_SWEEP: tuple[float, ...] = (0.025, 0.05, 0.1, 0.2)


def _replanned(row: dict[str, Any], seed: int) -> Any:
    """The plan of a sweep row's task, planned again (the sweep keeps measures, not plans)."""
    from prehension.sweep import task_seed

    return plan_task(row["task"], task_seed(seed, row["task_id"]))[1]


def second_peak_prominence(traj: Any) -> float:
    """Prominence of the wrist speed's second most prominent peak as a fraction of its peak
    speed (0 for a single peak): the quantity that the low-velocity phase's threshold
    (``LOW_VELOCITY_PROMINENCE``) is compared with, sampled as the measures sample a
    trajectory (:func:`prehension.measures.kinematics`)."""
    from prehension.measures import kinematics, wrist_speed
    from prehension.peaks import local_maxima, prominences

    s = wrist_speed(kinematics(traj))
    peak = float(s.max())
    if peak <= 0:
        return 0.0
    # Zero-padded as the measure pads it, so that peaks at the ends have a prominence.
    padded = np.concatenate(([0.0], s, [0.0]))
    prom = np.sort(prominences(padded, local_maxima(padded)))[::-1]
    return float(prom[1] / peak) if len(prom) > 1 else 0.0


def _detour_task(
    task_id: str, opts: RunOptions, expense: tuple[float, ...] | None
) -> dict[str, Any]:
    x, y, d = DETOUR_OBJECT
    ox, oy, od = DETOUR_OBSTACLE
    return {
        "task_id": task_id,
        "x": x,
        "y": y,
        "diameter": d,
        "obstacles": [{"x": ox, "y": oy, "diameter": od}],
        "expense": None if expense is None else list(expense),
        "physics": opts.physics,
        **opts.task_fields(),
    }


def reproduce_detour(opts: RunOptions) -> dict[str, Any]:
    """Fig. 10: a detour around an intermediate obstacle with proximal:distal expense ratios
    4:1 (arm 2.0, digits 0.5) and 1:1 (all 1.0); the wrist's low-velocity phase."""
    from prehension.model import Arm
    from prehension.sweep import task_seed

    n = DETOUR_N if opts.n is None else opts.n
    tasks = [
        _detour_task(f"detour-{label}-{i:03d}", opts, (arm,) * 3 + (dig,) * 6) | {"ratio": label}
        for label, (arm, dig) in DETOUR_RATIOS.items()
        for i in range(n)
    ]
    report = _sweep("detour", tasks, opts)
    per: dict[str, Any] = {}
    for label in DETOUR_RATIOS:
        rows = [r for r in report.rows if r["task"]["ratio"] == label and _ok(r)]
        res = [_res(r) for r in rows]
        # The mechanism: each feasible grasp's second-peak prominence (its plan again).
        prom = [second_peak_prominence(_replanned(r, opts.seed).trajectory) for r in rows]
        lag = [
            e["max_aperture_time_pct"] - e["low_velocity_onset_pct"]
            for e in res
            if e.get("low_velocity_onset_pct") is not None
        ]
        per[label] = {
            "n_feasible": len(res),
            "with_via": _mean([float(e["has_via"]) for e in res]),
            "low_velocity_phase": _mean([float(e["low_velocity_phase"]) for e in res]),
            "shoulder_or_elbow_reverses": _mean(
                [float(e["reverses"]["shoulder"] or e["reverses"]["elbow"]) for e in res]
            ),
            "mean_max_aperture_minus_low_velocity_onset_pct": _mean(lag),
            "mean_max_aperture_time_pct": _mean([e["max_aperture_time_pct"] for e in res]),
            "second_peak_prominence": prom,
            "low_velocity_phase_by_prominence": {
                f"{t:g}": _mean([float(x >= t) for x in prom]) for t in PROMINENCE_SWEEP
            },
        }
    data = _base(
        "detour",
        opts,
        n,
        object=list(DETOUR_OBJECT),
        obstacle=list(DETOUR_OBSTACLE),
        ratios={k: {"arm": a, "digits": b} for k, (a, b) in DETOUR_RATIOS.items()},
    )
    data.update(
        sweep_elapsed_s=report.elapsed_s,
        feasible_fraction=feasible_fraction(report.rows, lambda r: r["task"]["ratio"]),
        measures_on="feasible grasps only",
        per_ratio=per,
    )
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    arm = Arm.load()
    for col, label in enumerate(DETOUR_RATIOS):
        row = next((r for r in report.rows if r["task"]["ratio"] == label and _ok(r)), None)
        if row is None:
            continue
        _, plan = plan_task(row["task"], task_seed(opts.seed, row["task_id"]))
        t, q = plan.trajectory.sample(301)
        pts: Any = arm.planar(q)
        pct = 100 * t / t[-1]
        sp = 100 * np.linalg.norm(np.gradient(pts.wrist, t, axis=0), axis=-1)
        ap = 100 * np.linalg.norm(pts.index_pad - pts.thumb_pad, axis=-1)
        axes[0, col].plot(pct, sp, label="wrist speed [cm/s]")
        axes[0, col].plot(pct, ap * 5, label="aperture [0.2 cm]")
        axes[0, col].set(title=f"Fig. 10, ratio {label}")
        axes[0, col].legend(fontsize=7)
        qd = np.degrees(plan.trajectory.velocity(t))
        for j, nm in enumerate(("shoulder", "elbow", "wrist")):
            axes[1, col].plot(pct, qd[:, j], label=nm)
        axes[1, col].axhline(0, c="grey", lw=0.6)
        axes[1, col].set(xlabel="time [% MT]", ylabel="deg/s")
        axes[1, col].legend(fontsize=7)
    return _finish("detour", opts, fig, data)


def _compare_detour(d: dict[str, Any]) -> list[dict[str, Any]]:
    out = []
    for label, e in d.get("per_ratio", {}).items():
        lv, rv = e.get("low_velocity_phase"), e.get("shoulder_or_elbow_reverses")
        out.append(
            _cmp(
                f"{label}: fraction with a wrist low-velocity phase",
                "present",
                lv,
                _verdict(None if lv is None else lv >= 0.5),
            )
        )
        out.append(
            _cmp(
                f"{label}: fraction where shoulder or elbow reverses",
                "they cross zero",
                rv,
                _verdict(None if rv is None else rv >= 0.5),
            )
        )
        lag = e.get("mean_max_aperture_minus_low_velocity_onset_pct")
        out.append(
            _cmp(
                f"{label}: max aperture time - low-velocity onset [% MT]",
                "near 0 (max aperture near the onset)",
                lag,
                _verdict(None, "no low-velocity phase found")
                if lag is None
                else _verdict(abs(lag) < 15.0, "the maximum aperture is not near the onset"),
            )
        )
        by = e.get("low_velocity_phase_by_prominence")
        prom = e.get("second_peak_prominence")
        if by and prom:
            out.append(
                _cmp(
                    f"{label}: mechanism: fraction with a low-velocity phase at a second-peak "
                    "prominence threshold of "
                    + " / ".join(f"{100 * float(t):g}" for t in by)
                    + " % of the peak; median second-peak prominence [%] (reference)",
                    "present",
                    " / ".join(_fmt(v) for v in by.values())
                    + f"; {_fmt(100 * float(np.median(prom)))}",
                    "not measurable: the mechanism behind the low-velocity rows, see the notes",
                )
            )
    return out


#: Notes for the reproduction page: our set-up choices, known reasons for differences.
NOTE = (
    "Set-up: the obstacle of Fig. 11 (a 2.4 cm post between the hand and a 4 cm object); "
    "ratio 4:1 = arm joints' expense 2.0 and the six digit joints' 0.5; 1:1 = all 1.0. "
    "Low-velocity phase: two wrist-speed peaks each of prominence >= 10 % of the peak "
    "(`prehension.measures.low_velocity_phase`); the article's Fig. 10 task is a detour "
    "around an obstacle, its exact geometry is not given. Where ours finds none, the wrist "
    "speed shows a shoulder (a slowing with a small second bump, see the plot) whose "
    "prominence is under the 10 % threshold: the mechanism row sweeps the threshold over "
    "the same plans and gives the median prominence of the second peak (a detour whose "
    "shoulder and elbow cross zero but slow the wrist only a little has a low one)."
)
