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
fraction with a clear movement.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from prehension.reproduction.common import FIG4_OBJECT, RunOptions, write_json
from prehension.reproduction.fits import _fmt

#: The via-search parameters swept and their values (the article preset's first).
SWEEPS: dict[str, tuple[Any, ...]] = {
    "via_until_clear": (True, False),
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
    rows = []
    for field, values in SWEEPS.items():
        for value in values:
            row: dict[str, Any] = {"parameter": field, "value": value}
            for name, scene in scenes.items():
                ok = 0
                for s in range(opts.seed, opts.seed + seeds):
                    params = PlannerParams.article(**{field: value})
                    ok += Planner(params, rng=np.random.default_rng(s)).plan(scene).feasible
                row[name] = ok / seeds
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
        "shell, leaves most of these movements not clear.",
        "",
        "| parameter | value | Fig. 4 grasp clear | obstacle grasp clear |",
        "|---|---|---|---|",
    ]
    for r in data["rows"]:
        val = "none" if r["value"] is None else _fmt(r["value"])
        lines.append(f"| `{r['parameter']}` | {val} | {_fmt(r['fig4'])} | {_fmt(r['obstacle'])} |")
    return "\n".join(lines)
