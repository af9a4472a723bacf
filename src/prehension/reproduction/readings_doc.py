"""The readings table of ``docs/reproduction.md``, rendered from ``readings.json``
(written by :func:`~prehension.reproduction.readings.run_readings`)."""

from __future__ import annotations

import json
from pathlib import Path

from prehension.reproduction.common import ARTICLE_SLOPE_VS_GRAIN, ARTICLE_TABLE2, TABLE2_GRAINS
from prehension.reproduction.fits import _fmt


def _verdict(slope: float | None, r2: float | None, grain: float) -> str:
    art = ARTICLE_TABLE2[grain]
    if slope is None or r2 is None:
        return "not measurable"
    ok = abs(slope - art[0]) <= 0.05 and abs(r2 - art[2]) <= 0.05
    return "matches" if ok else "differs"


def readings_markdown(path: Path) -> str:
    """The readings section of ``docs/reproduction.md`` from ``readings.json`` ("" if none)."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return ""
    art = " / ".join(
        f"{ARTICLE_TABLE2[g][0]:.3f}, {ARTICLE_TABLE2[g][2]:.3f}" for g in TABLE2_GRAINS
    )
    lines = [
        '<a id="readings"></a>',
        "## Readings of what the article leaves open",
        "",
        f"Each row changes one point from the article preset's reading (first row) and runs "
        f"the same {data['n_per_grain']} Table 2 objects per grain (seed {data['seed']}) and "
        "the Fig. 4 grasp. Table 2 columns: slope, R^2 of maximum aperture on size over the "
        "feasible grasps (feasible of all), and the verdict (slope and R^2 each within .05 "
        f"of the article's: {art} at .01 / .05 / .10; slope on grain "
        f"{ARTICLE_SLOPE_VS_GRAIN['slope']}). Fig. 4: time of maximum aperture [% MT] and "
        "whether the hand opens wider than its final aperture (article: 62 %, yes). "
        "Errors: median aperture error / grasp-point error [cm] at .01 / .10.",
        "",
        "| reading | question | this reading | rests on | .01 | .05 | .10 | slope on grain "
        "| Fig. 4 | errors [cm] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in data["readings"]:
        cells = []
        for g in TABLE2_GRAINS:
            e = r["grains"].get(f"{g:.2f}", {})
            v = _verdict(e.get("slope"), e.get("r2"), g)
            cells.append(
                f"{_fmt(e.get('slope'))}, {_fmt(e.get('r2'))} ({e.get('feasible')}/{e.get('n')}) "
                f"{v}"
            )
        line = r.get("slope_vs_grain") or {}
        f4 = r["fig4"]
        e1, e10 = r["grains"].get("0.01", {}), r["grains"].get("0.10", {})
        errs = (
            f"{_fmt(e1.get('aperture_error_cm_median'), 2)} / "
            f"{_fmt(e1.get('grasp_point_error_cm_median'), 2)} at .01; "
            f"{_fmt(e10.get('aperture_error_cm_median'), 2)} / "
            f"{_fmt(e10.get('grasp_point_error_cm_median'), 2)} at .10"
        )
        lines.append(
            f"| {r['name']} | {r['question']} | {r['choice']} | {r['basis']} | "
            + " | ".join(cells)
            + f" | {_fmt(line.get('slope'))} (R^2 {_fmt(line.get('r2'))}) | "
            f"{_fmt(f4['max_aperture_time_pct'])} %, "
            f"{'wider' if f4['wider_than_final'] else 'not wider'}"
            f"{'' if f4['feasible'] else ' (infeasible)'} | {errs} |"
        )
    lines += [
        "",
        "Why the preset reads it so (from the text, not from the fits above): the start "
        "posture's digits are nearly closed because the article explains the size effect by "
        "the aperture's main movement growing with object size while the via movement stays "
        "the same (Fig. 6), and says the fingers spread apart from the start (Fig. 4C), which "
        "needs a start aperture below the smallest object; the rectangle is placed from the "
        "body midline, as the sentence says; the misses of constraints 2 and 5 are ranked "
        "because the elimination by aspects orders candidates by the constraints they meet "
        "and the search keeps the best found by the deadline; the via moves the digits "
        "because Figs. 3, 4 and 6 draw the digits' back-and-forth; one planner per grain "
        "because Table 2 reports three simulation runs of 600 movements and the learning "
        "rule and dynamic deadline act from trial to trial; the finger joints move "
        "independently because the General Discussion says no linkages were built into the "
        "reported simulations (coupling only made the program faster); constraint 4 keeps "
        "the arm's goal clear of the object too because constraint 5 asks the wrist to be "
        "placed so that the hand can adopt the shape of constraints 1 and 2, which is clear "
        "of the object: a goal whose pads overlap the object does not give the hand that "
        "shape; a movement not clear by the via deadline is withheld and its via search "
        "goes on because the article withholds movements expected to collide (General "
        "Discussion, obstacle avoidance), raises the deadline after no acceptable posture "
        "(the stopping rule) and reports every one of its 1,800 movements, and the shells "
        "it evaluates are of possible postures (within the joint ranges); the search stops "
        "at shell g after one pass over the sampled shells for speed (more passes, the "
        "`via-passes-16` row, clear a few more movements at four times the time at .01); the "
        "clear via's offsets from the start are cut while the movement stays clear "
        "because the article evaluates every posture of a shell and keeps the cheapest "
        "clear back-and-forth, "
        "and the full shells hold those cut postures (the sampled shells miss them). Fig. 4 is one "
        "grasp from the home posture with a fresh planner in every row. "
        "The table's 100 objects per grain are few: the row with other planner seeds shows "
        "how far the fits move with the seeds alone, so only larger differences between "
        "rows say something.",
    ]
    if data.get("via_search"):
        from prehension.reproduction.feasibility import via_lattice_markdown

        lines += ["", via_lattice_markdown(data["via_search"])]
    return "\n".join(lines)
