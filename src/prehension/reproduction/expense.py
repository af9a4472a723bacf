"""The 1995 expense effect: a dearer joint is used less."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from prehension.reproduction.common import TABLE2_REGION, RunOptions, _base, _finish, _plt, _sweep
from prehension.reproduction.fits import _cmp, _fmt, _mean, _ok, _res, _verdict, feasible_fraction

#: 1995 compensation: targets, and the raised expense of one arm joint (others 1).
EXPENSE_N = 20


EXPENSE_RAISED = 3.0

#: The mechanism rows: targets planned with ONE planner seed (one stored memory) in every
#: condition, and the constraint-5 tolerance [m] swept beside the preset's own.
SAME_MEMORY_N = 4
SAME_MEMORY_TOLERANCE = 0.005


def reproduce_expense(opts: RunOptions) -> dict[str, Any]:
    """The 1995 compensation result: raising one arm joint's expense (to 3, others 1) and the
    displacement ``|goal - start|`` of that joint, over targets drawn as for Table 2 (4 cm)."""
    n = EXPENSE_N if opts.n is None else opts.n
    rng = np.random.default_rng(np.random.SeedSequence(int(opts.seed), spawn_key=(7,)))
    x = rng.uniform(TABLE2_REGION[0], TABLE2_REGION[1], n)
    y = rng.uniform(TABLE2_REGION[2], TABLE2_REGION[3], n)
    conds: dict[str, tuple[float, ...]] = {"baseline": (1.0,) * 9}
    for j, nm in enumerate(("shoulder", "elbow", "wrist")):
        k = [1.0] * 9
        k[j] = EXPENSE_RAISED
        conds[nm] = tuple(k)
    tasks = [
        {
            "task_id": f"expense-{c}-{i:04d}",
            "condition": c,
            "target": i,
            "expense": list(k),
            "x": float(x[i]),
            "y": float(y[i]),
            "diameter": 0.04,
            "physics": opts.physics,
            **opts.task_fields(),
        }
        for c, k in conds.items()
        for i in range(n)
    ]
    report = _sweep("expense", tasks, opts)
    disp: dict[tuple[str, int], NDArray[np.float64]] = {}
    for r in report.rows:
        if _ok(r):
            e = _res(r)
            disp[(r["task"]["condition"], r["task"]["target"])] = np.abs(
                np.array(e["goal_deg"]) - np.array(e["start_deg"])
            )
    per: dict[str, Any] = {}
    for j, nm in enumerate(("shoulder", "elbow", "wrist")):
        pairs = [
            (disp[("baseline", i)], disp[(nm, i)])
            for i in range(n)
            if ("baseline", i) in disp and (nm, i) in disp
        ]
        base = [float(p[0][j]) for p in pairs]
        raised = [float(p[1][j]) for p in pairs]
        per[nm] = {
            "n_pairs": len(pairs),
            "baseline_mean_deg": _mean(base),
            "raised_mean_deg": _mean(raised),
            "fraction_reduced": _mean([float(b < a - 1e-6) for a, b in zip(base, raised)]),
            "fraction_not_increased": _mean([float(b <= a + 1e-6) for a, b in zip(base, raised)]),
            "other_joints_mean_change_deg": {
                o: _mean([float(p[1][jj] - p[0][jj]) for p in pairs])
                for jj, o in enumerate(("shoulder", "elbow", "wrist"))
                if jj != j
            },
        }
    data = _base("expense", opts, n, raised_expense=EXPENSE_RAISED, diameter_m=0.04)
    data.update(
        sweep_elapsed_s=report.elapsed_s,
        feasible_fraction=feasible_fraction(report.rows, lambda r: r["task"]["condition"]),
        measures_on="targets feasible in both conditions",
        per_joint=per,
        same_memory=_same_memory(opts, x[:SAME_MEMORY_N], y[:SAME_MEMORY_N], conds),
    )
    plt = _plt()
    fig, ax = plt.subplots(1, 1, figsize=(6, 4))
    names = list(per)
    xs = np.arange(len(names))
    ax.bar(xs - 0.2, [per[k]["baseline_mean_deg"] or 0 for k in names], 0.4, label="all expenses 1")
    ax.bar(
        xs + 0.2,
        [per[k]["raised_mean_deg"] or 0 for k in names],
        0.4,
        label=f"this joint's expense {EXPENSE_RAISED:g}",
    )
    ax.set(
        xticks=xs,
        xticklabels=names,
        ylabel="mean |goal - start| [deg]",
        title="1995 compensation: a dearer joint moves less",
    )
    ax.legend(fontsize=8)
    return _finish("expense", opts, fig, data)


def _same_memory(
    opts: RunOptions,
    xs: NDArray[np.float64],
    ys: NDArray[np.float64],
    conds: dict[str, tuple[float, ...]],
) -> list[dict[str, Any]]:
    """Per constraint-5 tolerance (the preset's and 5 mm): each target planned in every
    condition by a planner with the same seed (the same stored postures), so that only the
    expense differs; the fraction of (target, joint) pairs whose goal changes when that
    joint is made dearer, and the raised joint's mean change of displacement [deg] over the
    pairs feasible in both."""
    from prehension.planner import Planner
    from prehension.reproduction.common import preset_params
    from prehension.scene import Cylinder, compose

    own = float(preset_params(opts.preset, **opts.params).grasp_tolerance)
    out = []
    for tol in sorted({own, SAME_MEMORY_TOLERANCE}):
        changed, delta = [], []
        for i, (x, y) in enumerate(zip(xs.tolist(), ys.tolist())):
            scene = compose(Cylinder(pos=(x, y), diameter=0.04))
            plans = {
                c: Planner(
                    preset_params(
                        opts.preset, **{**opts.params, "grasp_tolerance": tol}, expense=k
                    ),
                    rng=np.random.default_rng([opts.seed, i]),
                ).plan(scene)
                for c, k in conds.items()
            }
            base = plans["baseline"]
            for j, nm in enumerate(("shoulder", "elbow", "wrist")):
                if base.feasible and plans[nm].feasible:
                    changed.append(float(not np.array_equal(base.goal, plans[nm].goal)))
                    a = abs(base.goal[j] - base.start[j])
                    b = abs(plans[nm].goal[j] - plans[nm].start[j])
                    delta.append(float(np.degrees(b - a)))
        out.append(
            {
                "grasp_tolerance_m": tol,
                "pairs": len(changed),
                "fraction_goal_changed": _mean(changed),
                "raised_joint_mean_change_deg": _mean(delta),
            }
        )
    return out


def _compare_expense(d: dict[str, Any]) -> list[dict[str, Any]]:
    out = []
    for nm, e in d.get("per_joint", {}).items():
        a, b = e.get("baseline_mean_deg"), e.get("raised_mean_deg")
        ok = None if a is None or b is None else b < 0.95 * a
        if ok is False and a is not None and a < 1.0:
            why = "it barely moves even at expense 1 (mean < 1 deg): nothing to reduce"
        elif ok is False and nm == "shoulder":
            why = (
                "with the grasp point pinned to the object the shoulder's angle is nearly "
                "fixed by the target"
            )
        else:
            why = "its mean displacement falls by less than 5 %"
        out.append(
            _cmp(
                f"{nm}: mean displacement, expense 1 / {EXPENSE_RAISED:g} [deg]",
                "less when dearer",
                f"{_fmt(a)} / {_fmt(b)}",
                _verdict(ok, why),
            )
        )
    same = d.get("same_memory") or []
    if same:
        out.append(
            _cmp(
                "mechanism: one memory for all conditions; per constraint-5 tolerance "
                + " / ".join(f"{100 * e['grasp_tolerance_m']:g} cm" for e in same)
                + ": fraction of (target, joint) pairs whose goal changes when the joint is "
                "dearer; the dearer joint's mean change of displacement [deg] (reference)",
                "a dearer joint moves less (1995 model; constraint 6)",
                " / ".join(
                    f"{_fmt(e['fraction_goal_changed'])}, {_fmt(e['raised_joint_mean_change_deg'])}"
                    f" (n={e['pairs']})"
                    for e in same
                ),
                "not measurable: the mechanism behind the rows above, see the notes",
            )
        )
    return out


#: Notes for the reproduction page: our set-up choices, known reasons for differences.
NOTE = (
    "Set-up: 20 targets drawn in Table 2's rectangle (4 cm cylinders); per arm joint, its "
    "expense raised from 1 to 3 with the others at 1; displacement = |goal - start| of "
    "that joint, over targets feasible in both conditions. With the grasp point pinned to "
    "the object the shoulder's angle is nearly fixed by the target, so it has little room "
    "to compensate; the elbow and the wrist trade (a dearer elbow moves less and the "
    "wrist makes up for it, see `other_joints_mean_change_deg` in expense.json), while our "
    "wrist hardly moves at the goal even at expense 1 (see the table), so what it saves "
    "is small in degrees. Each condition's grasps are planned by planners of their own "
    "seeds, so the rows above compare different stored memories as well as different "
    "expenses. The mechanism row plans the first targets with one seed (one memory) in "
    "every condition: under the article preset a dearer joint then changes no goal at "
    "all, because constraint 5 is ranked (the closest grasp point found wins) and "
    "constraint 6, the arm's travel cost, only breaks exact ties of constraint 5, which "
    "the lattice postures never make; a 5 mm tolerance on constraint 5 leaves too few "
    "lattice postures within it to trade either. The physical preset's goal lies on the "
    "family of exact grasps, where the cheapest member (constraint 6) wins, so its "
    "expense moves the goal."
)
