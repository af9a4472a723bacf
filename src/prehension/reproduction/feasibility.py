"""Why the article preset's movements are often not clear: sweeps of the via search.

Under the article preset the via search steps on the goal's lattice (1 % of each joint's
range at grain .01), from the deadline's 15 shells on until a movement is clear
(``via_until_clear``).  The article evaluates every posture of a shell; a 9-joint shell holds
up to 31^9 postures, so both presets sample ``via_shell_budget`` (64) of them, the article
preset among the shell's postures within the joint ranges (``shell_in_range``).  A detour
around the object behind the hand, or around an obstacle, needs via offsets of 10-40 % of a
joint's range.  :func:`run_via_lattice_sweep`
plans the Fig. 4 grasp and the Figs. 10-11 obstacle grasp with fresh planners over several
seeds, one via-search parameter at a time changed from the article preset, and records the
fraction with a clear movement, and for the Fig. 4 grasp the fractions of its clear movements
in which the thumb's and the index finger's reversal joints reverse (the article: the index
does, the thumb does not), which the sampled via offsets decide unless ``via_descent`` cuts
them.  :func:`digit_only_clearance` asks of one such movement whether the digits alone could
have cleared it: the article's reason for the index finger's reversal and the hand's
overspreading (Fig. 4: the fingers move more than the thumb to avoid the object).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from prehension.reproduction.common import FIG4_OBJECT, RunOptions, write_json
from prehension.reproduction.fits import _cmp, _fmt, _verdict

#: The via-search parameters swept and their values (the article preset's first).
SWEEPS: dict[str, tuple[Any, ...]] = {
    "via_until_clear": (True, False),
    "via_descent": (True, False),
    "via_exchange": (False, True),
    "shell_in_range": (True, False),
    "via_shell_budget": (64, 256, 1024),
    "via_grain": (None, 0.03, 0.05),
}
#: Seeds per task and lattice.
SEEDS = 10
#: Digit postures drawn per colliding moment, and digit-only vias, in
#: :func:`digit_only_clearance`.
DIGIT_SAMPLES = 300


def run_via_lattice_sweep(opts: RunOptions, seeds: int = SEEDS) -> dict[str, Any]:
    """Feasible fraction of the Fig. 4 and the obstacle grasp per via lattice (article preset
    otherwise); writes ``opts.out / "via_lattice.json"``."""
    from prehension.planner import Planner, PlannerParams
    from prehension.reproduction.detour import DETOUR_OBJECT, DETOUR_OBSTACLE
    from prehension.scene import Cylinder, compose

    x, y, d = FIG4_OBJECT
    bx, by, bd = DETOUR_OBJECT
    ox, oy, od = DETOUR_OBSTACLE
    scenes = {
        "fig4": compose(Cylinder(pos=(x, y), diameter=d)),
        "obstacle": compose(
            Cylinder(pos=(bx, by), diameter=bd), [Cylinder(pos=(ox, oy), diameter=od)]
        ),
    }
    from prehension.reproduction.tasks import _kinematics

    rows = []
    for field, values in SWEEPS.items():
        for value in values:
            row: dict[str, Any] = {"parameter": field, "value": value}
            for name, scene in scenes.items():
                plans = [
                    Planner(
                        PlannerParams.article(**{field: value}), rng=np.random.default_rng(s)
                    ).plan(scene)
                    for s in range(opts.seed, opts.seed + seeds)
                ]
                ok = [p for p in plans if p.feasible]
                row[name] = len(ok) / seeds
                if name == "fig4":
                    m = [_kinematics(p.trajectory) for p in ok]
                    for joint in ("thumb", "index"):
                        rev = [bool(x[f"{joint}_reverses"]) for x in m]
                        row[f"fig4_{joint}_reverses"] = float(np.mean(rev)) if rev else None
            rows.append(row)
    # The preset's Fig. 4 movements: could the digits alone have cleared them?
    rng = np.random.default_rng(opts.seed)
    digits = []
    for s in range(opts.seed, opts.seed + seeds):
        planner = Planner(PlannerParams.article(), rng=np.random.default_rng(s))
        plan = planner.plan(scenes["fig4"])
        if plan.feasible:
            digits.append(
                digit_only_clearance(planner.checker(scenes["fig4"]), plan, DIGIT_SAMPLES, rng)
            )
    data = {
        "seeds": [opts.seed, opts.seed + seeds - 1],
        "rows": rows,
        "fig4_digit_only": digits,
    }
    write_json(opts.out / "via_lattice.json", data)
    return data


def digit_only_clearance(
    checker: Any, plan: Any, samples: int, rng: np.random.Generator
) -> dict[str, Any]:
    """Whether the digits alone could clear the straight movement of ``plan``.

    The straight movement (no via, eq. 15) is checked at the planner's g moments for overlap
    (the article's test).  Of its colliding moments: those at which none of ``samples`` digit
    postures (drawn uniformly within the digits' ranges, the arm on its straight path) is
    clear, and of ``samples`` digit-only vias (the arm's via angles at the start, eq. 14)
    how many make the whole movement clear.

    Args:
        checker: the scene's :class:`~prehension.collision.CollisionChecker`.
        plan: a :class:`~prehension.planner.Plan` of an article-preset planner.
        samples: digit postures drawn per colliding moment, and digit-only vias drawn.
        rng: draws the digit postures.

    Returns:
        ``colliding_pct`` (first and last colliding moment [% MT], or ``None``),
        ``via_weight`` (eq. 14's offset fraction ``sin^3(pi u)`` at those two moments),
        ``moments_no_digit_posture_clears`` and ``colliding_moments`` (counts) and
        ``digit_only_vias_clear`` (of ``samples``).
    """
    from prehension.model import FINGER_JOINTS
    from prehension.movement import via_offset
    from prehension.movement_check import MovementClear

    arm = checker.scene.arm
    fingers = list(FINGER_JOINTS)
    lo, hi = arm.lower[fingers], arm.upper[fingers]
    clear = MovementClear(
        checker, arm, plan.start, plan.goal, int(plan.moments_checked), 0.0, refine_depth=0
    )
    path = clear.postures(plan.start)
    hit = [i for i in range(len(path)) if checker.clearance(path[i]) < 0.0]
    blocked = 0
    for i in hit:
        q = np.repeat(path[i][None, :], samples, axis=0)
        q[:, fingers] = rng.uniform(lo, hi, (samples, len(fingers)))
        blocked += not any(checker.clearance(x) >= 0.0 for x in q)
    vias = np.repeat(plan.start[None, :], samples, axis=0)
    vias[:, fingers] = rng.uniform(lo, hi, (samples, len(fingers)))
    ends = [float(clear.u[hit[0]]), float(clear.u[hit[-1]])] if hit else None
    return {
        "colliding_pct": None if ends is None else [100.0 * u for u in ends],
        "via_weight": None if ends is None else via_offset(np.array(ends))[0].tolist(),
        "colliding_moments": len(hit),
        "moments_no_digit_posture_clears": blocked,
        "digit_only_vias_clear": int(sum(clear.check(v) for v in vias)),
        "samples": samples,
    }


def shoulder_distances(rows: Sequence[Mapping[str, Any]]) -> dict[float, dict[str, float]]:
    """Per grain with infeasible plans, the median distance from the shoulder [cm] of the
    objects with no clear movement (``infeasible``) and of all objects (``all``), from sweep
    rows of Table 2 (``task`` with ``grain``, ``x``, ``y``; ``result`` with ``feasible``)."""
    from prehension.model import Arm

    shoulder = Arm.load().shoulder_xy
    by_grain: dict[float, list[tuple[float, bool]]] = {}
    for row in rows:
        task, res = row["task"], row.get("result") or {}
        if "x" in task and "y" in task:
            xy = np.array([float(task["x"]), float(task["y"])]) - shoulder
            by_grain.setdefault(float(task["grain"]), []).append(
                (100.0 * float(np.hypot(*xy)), bool(res.get("feasible")))
            )
    out = {}
    for g, pairs in by_grain.items():
        dist = np.array([d for d, _ in pairs])
        bad = np.array([not ok for _, ok in pairs])
        if bad.any():
            out[g] = {"infeasible": float(np.median(dist[bad])), "all": float(np.median(dist))}
    return out


def shoulder_distance_rows(grain: str, entry: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The comparison row of :func:`shoulder_distances` for one grain's Table 2 entry."""
    near = entry.get("shoulder_distance_cm_median")
    if not near:
        return []
    return [
        _cmp(
            f"1/g = {grain}: mechanism: median distance from the shoulder of the objects "
            "with no clear movement / of all objects [cm] (reference)",
            "not reported",
            f"{_fmt(near['infeasible'])} / {_fmt(near['all'])}",
            _verdict(None, "the mechanism behind the infeasible plans, see the notes"),
        )
    ]


def via_lattice_markdown(data: dict[str, Any]) -> str:
    """The sweep as a Markdown section."""
    lines = [
        '<a id="via-lattice"></a>',
        "## Mechanism: the via search and clear movements (article preset)",
        "",
        "Fraction of seeds "
        f"{data['seeds'][0]}-{data['seeds'][1]} whose movement is clear, for the Fig. 4 grasp "
        "(object behind the back of the resting hand) and the Figs. 10-11 obstacle grasp: "
        "the article preset with one via-search parameter changed (first row of each: the "
        "preset). `via_until_clear`: a movement not clear by the via deadline is withheld and "
        "the search goes on a shell at a time up to g (no: it stops at the deadline, the plan "
        "infeasible). `shell_in_range`: a sampled shell draws among its postures within the "
        "joint ranges (no: from the whole lattice shell, the draws outside dropped, so far "
        "shells get few candidates). `via_shell_budget`: postures sampled per via shell (the "
        "article evaluates every posture of a shell; both presets sample 64 for speed). "
        "`via_grain`: the via lattice (none: the goal's 1 %). The Fig. 4 grasp needs via "
        "offsets beyond the 15 shells of 1 % that the deadline allows, and far shells are "
        "mostly outside the joint ranges: stopping at the deadline, or sampling the whole "
        "shell, leaves most of these movements not clear. `via_descent`: a clear via's offsets "
        "from the start cut while the movement stays clear and gets cheaper (no: the sampled "
        "via as found). `via_exchange`: the descent also trades a cut of one joint's offset "
        "for a one-step move of another while clear and cheaper (no, the preset: cuts alone). The "
        "reversal columns give, over the clear Fig. 4 movements, the "
        "fraction in which the thumb's interphalangeal joint and the index finger's proximal "
        "joint reverse (the article: the index does, the thumb does not): with the sampled "
        "via either one reverses when its random via offset exceeds its net displacement; "
        "the cut via keeps only the offsets the detour needs, mostly the arm's and the thumb "
        "base's (the longest lever of the hand), and then neither digit joint reverses.",
        "",
        "| parameter | value | Fig. 4 grasp clear | thumb reverses | index reverses "
        "| obstacle grasp clear |",
        "|---|---|---|---|---|---|",
    ]
    for r in data["rows"]:
        val = "none" if r["value"] is None else _fmt(r["value"])
        lines.append(
            f"| `{r['parameter']}` | {val} | {_fmt(r['fig4'])} | "
            f"{_fmt(r.get('fig4_thumb_reverses'))} | {_fmt(r.get('fig4_index_reverses'))} | "
            f"{_fmt(r['obstacle'])} |"
        )
    digits = data.get("fig4_digit_only") or []
    hit = [d for d in digits if d["colliding_pct"] is not None]
    if hit:
        first = min(d["colliding_pct"][0] for d in hit)
        last = max(d["colliding_pct"][1] for d in hit)
        weights = [w for d in hit for w in d["via_weight"]]
        lines += [
            "",
            "Why the digits' via offsets are cut to nothing in Fig. 4 (the preset's clear "
            f"movements, {len(hit)} seeds): the straight movement collides with the object "
            f"from {_fmt(first)} to {_fmt(last)} % of the movement time (the index finger's "
            "segments and the palm sweeping into it as the hand arrives), where the via "
            f"term's share of its offset (eq. 14, sin^3) is only {_fmt(min(weights))}-"
            f"{_fmt(max(weights))}. At {sum(d['moments_no_digit_posture_clears'] for d in hit)}"
            f" of those {sum(d['colliding_moments'] for d in hit)} colliding moments none of "
            f"{hit[0]['samples']} digit postures drawn within the joint ranges is clear (the "
            "arm's straight path carries the hand into the object whatever the digits do), "
            f"and {sum(d['digit_only_vias_clear'] for d in hit)} of "
            f"{len(hit) * hit[0]['samples']} digit-only vias (the arm's via at the start) "
            "make a movement clear. The clear via is the arm's detour, and with it the "
            "digits need no back-and-forth: in the article the fingers move more than the "
            "thumb to avoid the object; here the arm does.",
        ]
    return "\n".join(lines)
