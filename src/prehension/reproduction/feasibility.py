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
them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from prehension.reproduction.common import FIG4_OBJECT, RunOptions, write_json
from prehension.reproduction.fits import _fmt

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
    data = {"seeds": [opts.seed, opts.seed + seeds - 1], "rows": rows}
    write_json(opts.out / "via_lattice.json", data)
    return data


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
    return "\n".join(lines)
