"""Fig. 9: instructed movement time and the maximum aperture."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from prehension.reproduction.common import (
    TABLE2_REGION,
    TABLE2_SIZES,
    RunOptions,
    _base,
    _finish,
    _plt,
    _size_cm,
    _sweep,
)
from prehension.reproduction.fits import _cmp, _fmt, _mean, _ok, _res, _verdict, feasible_fraction

#: Fig. 9: instructed movement times [time units] and objects per time (paired).
SPEED_TIMES: tuple[float, ...] = (25.0, 50.0, 100.0, 200.0)


SPEED_N = 50

#: The mechanism row: objects planned at every instructed time by planners of one seed (one
#: stored memory, the same shell samples), so that only the instructed time differs.
SAME_MEMORY_N = 10


def _same_memory(opts: RunOptions, tasks: list[dict[str, Any]]) -> dict[str, Any]:
    """The first :data:`SAME_MEMORY_N` objects planned at every instructed time with one
    planner seed per object: how many of those feasible at every time keep the same goal
    and the same via at every time, and their mean overshoot per time [cm]."""
    from prehension.reproduction.tasks import plan_measures, plan_task
    from prehension.sweep import task_seed

    per_object: dict[int, dict[float, Any]] = {}
    width_cm: dict[int, float] = {}
    for task in tasks:
        i = int(task["object"])
        if i >= SAME_MEMORY_N:
            continue
        _, plan = plan_task(task, task_seed(opts.seed, f"speed-same-memory-{i:04d}"))
        per_object.setdefault(i, {})[float(task["instructed_time"])] = plan
        width_cm[i] = 100.0 * float(task["diameter"])
    kept_ids = [i for i, p in per_object.items() if all(p[t].feasible for t in SPEED_TIMES)]
    kept = [per_object[i] for i in kept_ids]
    same_goal = [all(np.array_equal(p[t].goal, p[SPEED_TIMES[0]].goal) for t in p) for p in kept]
    same_via = [
        all(np.array_equal(p[t].trajectory.via, p[SPEED_TIMES[0]].trajectory.via) for t in p)
        for p in kept
    ]
    over: dict[str, float | None] = {}
    for t in SPEED_TIMES:
        over[f"{t:g}"] = _mean(
            [plan_measures(per_object[i][t])["max_aperture_cm"] - width_cm[i] for i in kept_ids]
        )
    return {
        "objects": len(per_object),
        "feasible_at_every_time": len(kept),
        "fraction_same_goal": _mean([float(x) for x in same_goal]),
        "fraction_same_via": _mean([float(x) for x in same_via]),
        "mean_overshoot_cm": over,
    }


def reproduce_speed(opts: RunOptions) -> dict[str, Any]:
    """Fig. 9: instructed movement time against maximum aperture (the same objects, drawn
    as for Table 2, at every instructed time)."""
    n = SPEED_N if opts.n is None else opts.n
    rng = np.random.default_rng(np.random.SeedSequence(int(opts.seed), spawn_key=(4,)))
    x = rng.uniform(TABLE2_REGION[0], TABLE2_REGION[1], n)
    y = rng.uniform(TABLE2_REGION[2], TABLE2_REGION[3], n)
    d = rng.uniform(TABLE2_SIZES[0], TABLE2_SIZES[1], n)
    tasks = [
        {
            "task_id": f"speed-t{t:g}-{i:04d}",
            "instructed_time": t,
            "object": i,
            "x": float(x[i]),
            "y": float(y[i]),
            "diameter": float(d[i]),
            "physics": opts.physics,
            **opts.task_fields(start=True),
        }
        for t in SPEED_TIMES
        for i in range(n)
    ]
    report = _sweep("speed", tasks, opts)
    per: dict[str, Any] = {}
    by: dict[tuple[float, int], float] = {}
    for t in SPEED_TIMES:
        rows = [r for r in report.rows if r["task"]["instructed_time"] == t and _ok(r)]
        for r in rows:
            by[(t, r["task"]["object"])] = _res(r)["max_aperture_cm"] - _size_cm(r)
        per[f"{t:g}"] = {
            "mean_max_aperture_cm": _mean([_res(r)["max_aperture_cm"] for r in rows]),
            "mean_overshoot_cm": _mean([_res(r)["max_aperture_cm"] - _size_cm(r) for r in rows]),
            "mean_max_aperture_time_pct": _mean([_res(r)["max_aperture_time_pct"] for r in rows]),
        }
    fast, slow = SPEED_TIMES[0], SPEED_TIMES[-1]
    paired = [
        by[(fast, i)] - by[(slow, i)] for i in range(n) if (fast, i) in by and (slow, i) in by
    ]
    data = _base("speed", opts, n, instructed_times=list(SPEED_TIMES))
    data.update(
        sweep_elapsed_s=report.elapsed_s,
        feasible_fraction=feasible_fraction(
            report.rows, lambda r: f"{r['task']['instructed_time']:g}"
        ),
        regressions_on="feasible grasps only",
        per_time=per,
        paired_fast_minus_slow_overshoot_cm={"mean": _mean(paired), "n": len(paired)},
        same_memory=_same_memory(opts, tasks),
    )
    plt = _plt()
    fig, ax = plt.subplots(1, 1, figsize=(6, 4))
    ts = [float(k) for k in per]
    ax.plot(ts, [per[k]["mean_overshoot_cm"] or math.nan for k in per], "o-")
    ax.set(
        xscale="log",
        xlabel="instructed movement time [time units]",
        ylabel="mean max aperture - size [cm]",
        title="Fig. 9",
    )
    return _finish("speed", opts, fig, data)


def _compare_speed(d: dict[str, Any]) -> list[dict[str, Any]]:
    p = d.get("paired_fast_minus_slow_overshoot_cm", {})
    m = p.get("mean")
    per = d.get("per_time", {})
    means = [per[k].get("mean_overshoot_cm") for k in per]
    mono = all(a is not None and b is not None and a >= b for a, b in zip(means, means[1:]))
    return [
        _cmp(
            f"max aperture at time {SPEED_TIMES[0]:g} minus at {SPEED_TIMES[-1]:g} "
            f"(same objects, n={p.get('n')}) [cm]",
            "> 0 (faster is wider)",
            m,
            _verdict(None if m is None else m > 0.05, "no wider aperture when faster"),
        ),
        _cmp(
            "mean overshoot (max aperture - size) per instructed time " + "/".join(per) + " [cm]",
            "falls as the time grows",
            " / ".join(_fmt(x) for x in means),
            _verdict(mono, "not monotonic in the instructed time"),
        ),
        *_compare_same_memory(d.get("same_memory")),
    ]


def _compare_same_memory(e: dict[str, Any] | None) -> list[dict[str, Any]]:
    if not e:
        return []
    over = e.get("mean_overshoot_cm", {})
    return [
        _cmp(
            "mechanism: one memory per object at every instructed time "
            f"({e['feasible_at_every_time']} of {e['objects']} objects feasible at all): "
            "fraction with the same goal / the same via at every time; mean overshoot per "
            "time " + "/".join(over) + " [cm] (reference)",
            "faster is wider (finger joints preferred when fast)",
            f"{_fmt(e['fraction_same_goal'])} / {_fmt(e['fraction_same_via'])}; "
            + " / ".join(_fmt(x) for x in over.values()),
            "not measurable: the mechanism behind the rows above, see the notes",
        )
    ]


#: Notes for the reproduction page: our set-up choices, known reasons for differences.
NOTE = (
    "Set-up: the same objects (drawn as for Table 2) at every instructed time, compared "
    "pairwise over objects feasible at both extreme times. In our planner the instructed "
    "time T enters only the travel costs (eq. 6), scaling the costs of the candidates "
    "alike at a given T, so any effect on the aperture comes through which goal and via "
    "postures win; look at the per-time row for whether the effect is monotonic. The rows "
    "above plan each (object, time) with a planner of its own seed, so they compare "
    "different stored memories as well as different times; the mechanism row plans the "
    "first objects with one seed per object at every time (only the time differs). Under "
    "the article preset the goal then stays the same at every time: constraints 2 and 5 "
    "are ranked by their misses, which the lattice postures never tie, so the travel "
    "costs (constraints 3 and 6), the only place the time enters the goal, never decide. "
    "The via's back-and-forth cost (constraint 7b) does take the time, but T* = k ln(a + 1) "
    "is a few time units against T = 25-200, so (T - T*)^2 scales every candidate's cost "
    "nearly alike and the same via wins (the row's fraction with the same via); the "
    "differences between the per-time rows above come from the planners' different "
    "memories."
)
