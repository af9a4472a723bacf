"""Table 2: maximum aperture on object size per grain, and the slope on grain."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from prehension.errors import InvalidInputError
from prehension.reproduction.common import (
    ARTICLE_SLOPE_VS_GRAIN,
    ARTICLE_TABLE2,
    HUMAN_SLOPE,
    TABLE2_GRAINS,
    TABLE2_N,
    TABLE2_REGION,
    TABLE2_SIZES,
    RunOptions,
    _sweep,
    code_version,
    save_figure,
    write_json,
)
from prehension.reproduction.feasibility import shoulder_distance_rows, shoulder_distances
from prehension.reproduction.fits import _cmp, _fit, _fmt, _verdict, feasible_fraction, fit_line


def table2_tasks(
    n: int = TABLE2_N,
    seed: int = 0,
    grains: Sequence[float] = TABLE2_GRAINS,
    region: tuple[float, float, float, float] = TABLE2_REGION,
    sizes: tuple[float, float] = TABLE2_SIZES,
    physics: bool = False,
    fields: Mapping[str, Any] | None = None,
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
        fields: further fields of every task (``preset``, ``start``, ``params``; see
            :func:`~prehension.reproduction.tasks.planner_params`).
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
            **dict(fields or {}),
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
        "slope_vs_grain": {intercept, slope, r2, grain_for_human_slope}}``; the fits are
        over feasible grasps; ``all_attempts`` per grain (reference only) also counts the
        best attempts of infeasible plans.
    """
    by_grain: dict[float, list[tuple[float, float]]] = {}
    attempts: dict[float, list[tuple[float, float]]] = {}
    finals: dict[float, list[tuple[float, float]]] = {}
    vias: dict[float, list[float]] = {}
    errors: dict[float, list[tuple[float, float]]] = {}
    infeasible: dict[float, int] = {}
    for row in rows:
        g = float(row["task"]["grain"])
        res = row.get("result") or {}
        if res.get("max_aperture_cm") is not None:
            attempts.setdefault(g, []).append(
                (100.0 * float(row["task"]["diameter"]), float(res["max_aperture_cm"]))
            )
        if res.get("feasible") and res.get("max_aperture_cm") is not None:
            by_grain.setdefault(g, []).append(
                (100.0 * float(row["task"]["diameter"]), float(res["max_aperture_cm"]))
            )
            if res.get("final_aperture_cm") is not None:
                finals.setdefault(g, []).append(
                    (100.0 * float(row["task"]["diameter"]), float(res["final_aperture_cm"]))
                )
                vias.setdefault(g, []).append(float(bool(res.get("has_via"))))
            if res.get("grasp_point_error_cm") is not None:
                errors.setdefault(g, []).append(
                    (float(res["grasp_point_error_cm"]), float(res["aperture_error_cm"]))
                )
        else:
            infeasible[g] = infeasible.get(g, 0) + 1
    reach = shoulder_distances(rows)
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
        fin = np.array(finals.get(g, []), dtype=np.float64).reshape(-1, 2)
        if len(fin) >= 2:
            entry["final_aperture_on_size"] = _fit(fin[:, 0].tolist(), fin[:, 1].tolist())
            entry["fraction_with_via"] = float(np.mean(vias[g]))
            # The mechanism: the overshoot of the maximum over the final aperture, its mean
            # and its slope on size (the via's share of the slope).
            over = pairs[:, 1] - fin[:, 1] if len(fin) == len(pairs) else None
            if over is not None:
                entry["overshoot_cm_mean"] = float(over.mean())
                entry["overshoot_on_size"] = _fit(pairs[:, 0].tolist(), over.tolist())
        err = np.array(errors.get(g, []), dtype=np.float64).reshape(-1, 2)
        if len(err):
            entry["grasp_point_error_cm_median"] = float(np.median(err[:, 0]))
            entry["aperture_error_cm_median"] = float(np.median(np.abs(err[:, 1])))
        every = np.array(attempts.get(g, []), dtype=np.float64).reshape(-1, 2)
        if len(every) >= 2:
            # For reference only: the best attempts of infeasible plans included.
            entry["all_attempts"] = _fit(every[:, 0].tolist(), every[:, 1].tolist())
        if g in reach:  # the mechanism behind the infeasible plans: where their objects lie
            entry["shoulder_distance_cm_median"] = reach[g]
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


def reproduce_table2(opts: RunOptions) -> dict[str, Any]:
    """Table 2: max aperture on object size at grains .01, .05, .10; slope on grain."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = TABLE2_N if opts.n is None else opts.n
    tasks = table2_tasks(n, opts.seed, physics=opts.physics, fields=opts.task_fields(start=True))
    if opts.in_sequence:
        # One planner per grain plans its grasps in sequence (see RunOptions.sequence).
        from prehension.reproduction.sequence import flatten, in_sequence, sequence_task

        report = _sweep("table2", in_sequence(tasks, "table2"), opts, sequence_task)
        rows = flatten(report.rows)
    else:
        report = _sweep("table2", tasks, opts)
        rows = report.rows
    analysis = analyse_table2(rows)
    # The wall time of a sweep that ran every task (kept when a later call only resumed it).
    full: dict[str, Any] | None = None
    if report.n_ran == report.n_tasks:
        full = {
            "wall_s": report.elapsed_s,
            "workers": opts.workers,
            "n_tasks": len(tasks),
            "code": code_version(),
        }
    else:
        import json

        try:
            old = json.loads((opts.out / "table2.json").read_text())
        except (OSError, ValueError):
            old = {}
        if old.get("full_sweep") and old["full_sweep"].get("n_tasks") == len(tasks):
            full = old["full_sweep"]
        elif old.get("sweep_tasks_run") == len(tasks):
            full = {"wall_s": old.get("sweep_elapsed_s"), "workers": None, "n_tasks": len(tasks)}
    data: dict[str, Any] = {
        "name": "table2",
        "seed": opts.seed,
        "preset": opts.preset,
        "params": {
            "n_per_grain": n,
            "preset": opts.preset,
            "start": opts.start_reading,
            "one_planner_per_grain": opts.in_sequence,
            "grains": list(TABLE2_GRAINS),
            "region_m": list(TABLE2_REGION),
            "sizes_m": list(TABLE2_SIZES),
            "physics": opts.physics,
        },
        "sweep_elapsed_s": report.elapsed_s,
        "sweep_tasks_run": report.n_ran,
        "full_sweep": full,
        "feasible_fraction": feasible_fraction(rows, lambda r: f"1/g = {r['task']['grain']:.2f}"),
        "regressions_on": "feasible grasps only",
        **analysis,
    }
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for g in TABLE2_GRAINS:
        xs = [
            100 * r["task"]["diameter"]
            for r in rows
            if r["task"]["grain"] == g and (r["result"] or {}).get("feasible")
        ]
        ys = [
            r["result"]["max_aperture_cm"]
            for r in rows
            if r["task"]["grain"] == g and (r["result"] or {}).get("feasible")
        ]
        bad = [
            (100 * r["task"]["diameter"], r["result"]["max_aperture_cm"])
            for r in rows
            if r["task"]["grain"] == g
            and not (r["result"] or {}).get("feasible")
            and (r["result"] or {}).get("max_aperture_cm") is not None
        ]
        if bad:
            axes[0].scatter(
                *zip(*bad), s=6, marker="x", alpha=0.35, label=f"1/g = {g:.2f}, infeasible"
            )
        axes[0].scatter(xs, ys, s=8, label=f"1/g = {g:.2f}, feasible")
        entry = analysis["grains"].get(f"{g:.2f}", {})
        if "slope" in entry:
            xx = np.array([2.5, 10.0])
            axes[0].plot(xx, entry["slope"] * xx + entry["intercept"])
    axes[0].set(xlabel="object size [cm]", ylabel="maximum aperture [cm]", title="Table 2")
    axes[0].legend(fontsize=7)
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
    save_figure(fig, opts.out / "table2.png", opts.doc_images)
    plt.close(fig)
    write_json(opts.out / "table2.json", data)
    return data


def _compare_table2(d: dict[str, Any]) -> list[dict[str, Any]]:
    out = []
    for g, e in d.get("grains", {}).items():
        art = e.get("article", {})
        n_all = e.get("n", 0) + e.get("n_infeasible", 0)
        out.append(
            _cmp(
                f"1/g = {g}: feasible",
                "600 of 600 (not reported)",
                f"{e.get('n')} of {n_all}",
                _verdict(
                    None if not n_all else e.get("n", 0) == n_all,
                    "some plans are infeasible; they are left out of the fit",
                ),
            )
        )
        out += shoulder_distance_rows(g, e)
        fa = e.get("final_aperture_on_size")
        if fa:
            out.append(
                _cmp(
                    f"1/g = {g}: FINAL aperture on size, slope / intercept / R^2 (reference)",
                    "(max aperture) "
                    + " / ".join(_fmt(art.get(k)) for k in ("slope", "intercept", "r2")),
                    f"{_fmt(fa['slope'])} / {_fmt(fa['intercept'])} / {_fmt(fa['r2'])}",
                    _verdict(None, "a different measure; see the notes"),
                )
            )
        if "overshoot_cm_mean" in e:
            oo = e.get("overshoot_on_size") or {}
            out.append(
                _cmp(
                    f"1/g = {g}: mechanism: overshoot (max - final aperture) mean [cm], its "
                    "slope on size; median grasp-point / aperture error [cm] (reference)",
                    "overshoot larger for small objects (Fig. 6); errors not reported",
                    f"{_fmt(e['overshoot_cm_mean'])}, {_fmt(oo.get('slope'))}; "
                    f"{_fmt(e.get('grasp_point_error_cm_median'))} / "
                    f"{_fmt(e.get('aperture_error_cm_median'))}",
                    _verdict(None, "the mechanism behind the slope, see the notes"),
                )
            )
        aa = e.get("all_attempts")
        if aa:
            out.append(
                _cmp(
                    f"1/g = {g}: slope / intercept / R^2 incl. infeasible best attempts "
                    "(reference only)",
                    " / ".join(_fmt(art.get(k)) for k in ("slope", "intercept", "r2")),
                    f"{_fmt(aa['slope'])} / {_fmt(aa['intercept'])} / {_fmt(aa['r2'])}",
                    _verdict(None, "not a feasible-only fit"),
                )
            )
        if "slope" in e:
            ok = abs(e["slope"] - art.get("slope", math.nan)) <= 0.05
            out.append(
                _cmp(
                    f"1/g = {g}: slope / intercept / R^2",
                    " / ".join(_fmt(art.get(k)) for k in ("slope", "intercept", "r2")),
                    f"{_fmt(e['slope'])} / {_fmt(e['intercept'])} / {_fmt(e['r2'])}",
                    _verdict(ok, "see the notes"),
                )
            )
    full = d.get("full_sweep") or {}
    if full.get("wall_s") is not None:
        w = full.get("workers")
        out.append(
            _cmp(
                f"wall time of the whole sweep ({full['n_tasks']} grasps, "
                f"{'all cores' if w is None else w} workers) [s]",
                "target: < 120 on the 2-core machine",
                float(full["wall_s"]),
                _verdict(float(full["wall_s"]) < 120.0, "slower than the target"),
            )
        )
    line = d.get("slope_vs_grain")
    art = ARTICLE_SLOPE_VS_GRAIN
    if line is not None:
        ok = abs(line["slope"] - art["slope"]) <= 0.3
        out.append(
            _cmp(
                "slope on grain: intercept / slope / R^2",
                f"{art['intercept']} / {art['slope']} / {art['r2']}",
                f"{_fmt(line['intercept'])} / {_fmt(line['slope'])} / {_fmt(line['r2'])}",
                _verdict(ok, "see the notes"),
            )
        )
        out.append(
            _cmp(
                "grain giving the human slope 0.77",
                0.202,
                line.get("grain_for_human_slope"),
                _verdict(
                    None
                    if line.get("grain_for_human_slope") is None
                    else abs(line["grain_for_human_slope"] - 0.202) < 0.05
                ),
            )
        )
    return out


#: Notes for the reproduction page: our set-up choices, known reasons for differences.
NOTE = (
    "Set-up: the 38 x 10 cm rectangle centred on the body midline, 15-25 cm beyond the resting "
    "hand; the same 600 objects at every grain; deadline min(15, g); fits over feasible grasps "
    "only (the 'reference only' rows include the best attempts). Article preset: the digits "
    "start nearly closed (0.39 cm) and one planner per grain plans its 600 grasps in sequence "
    "(see the readings table for both choices and their alternatives). Physical preset: the home "
    "posture (3.8 cm) and a fresh planner per grasp. Why the article preset's slopes do not fall "
    "with the grain: the FINAL aperture follows size with a slope of 0.99 at every grain "
    "(constraint 2 ranked: the five finger joints reach an aperture within about 1 mm of any "
    "width even on the 10 % lattice), so the slope of the maximum aperture below 1 comes only "
    "from the overshoot of the maximum over the final aperture, which the mechanism rows "
    "measure. At .01 the overshoot falls with size (Fig. 6's mechanism): from the closed start "
    "the via opens the hand ahead of the object, beyond the deadline's 15 shells for many "
    "objects, where the search goes on until the movement is clear (`via_until_clear`; the "
    "`via-stop-at-deadline` reading stops there). Nearly every movement has a via, the "
    "shoulder's offset about 30 degrees at every grain (the fingers point medially, the objects "
    "lie behind the back of the hand); its offsets are cut towards the start while clear "
    "(`via_descent`; `via-sampled` keeps the random digit offsets, R^2 0.84 at seed 0), so the "
    "overshoot left at .01 is the opening the detour needs (thumb and index bases, under 2 "
    "degrees each). At .05 the overshoot is smaller, and at .10 nearly zero, because on the "
    "coarse arm lattice the best clear arm goal leaves the grasp point 2-4 cm from the object's "
    "centre (constraint 5's miss, median in the mechanism rows): the pads end beside the object "
    "rather than around it, and the straight opening of the hand clears it without a via "
    "overshoot. The miss is constraint 4's doing: the lattice arm postures nearer the centre put "
    "a pad into the object, and the arm's goal is kept clear of it (the `arm-clear-of-obstacles` "
    "reading checks the arm against the obstacles only: the median miss shrinks, but the pads "
    "then overlap the object at the goal and most movements to it are not clear; coupling the "
    "digits does not loosen the fit either). In the article the coarse grain made the fit "
    "looser; in ours it moves the hand off the object instead. The physical preset's goal is off "
    "the lattice (`refine`): the grain hardly changes its fits. The plans with no clear "
    "movement tend to be of objects nearer the shoulder (the distance rows, clearest at .01 "
    "and .05): their goal is clear (the pads 0.01-3 mm from the object), but the arm, bent "
    "there, carries the palm and the index finger across the object in the movement's "
    "second half, and the best sampled via still runs a phalanx or the palm into it. Clear "
    "vias exist for most of those probed, far from the start (at .01 offsets of 20-80 % of a "
    "joint's range, the wrist at its limit), which the sampled via shells (64 postures each, "
    "one pass out to shell g) seldom draw; drawing the shells again (`via_passes`, the "
    "`via-passes-16` reading) clears more of them at four times the time at .01, with wider "
    "openings that move the .01 fit away from the article's (see docs/model.md)."
)
