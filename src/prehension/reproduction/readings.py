"""Readings of what the article leaves open, each run on Table 2 and Fig. 4.

The article does not say where its Table 2 and Figs. 5-9 grasps started, where exactly its
38 x 10 cm rectangle lies, how a miss of constraint 2 is ranked, whether its 600 grasps per
grain were planned by one planner in sequence, whether its finger joints were coupled, or
whether constraint 4 checks the arm against the object to grasp.  Each :class:`Reading`
changes one of these from the article preset's choice (:data:`PRESET_READING`) and names
the passage of the article it rests on; :func:`run_readings` runs every reading on the same
Table 2 objects and the Fig. 4 grasp and writes ``readings.json``, which
:mod:`prehension.reproduction.readings_doc` renders as the table of
``docs/reproduction.md``.  A reading rests on the text: none of them is fitted to the
article's numbers.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from prehension.errors import InvalidInputError
from prehension.reproduction.common import (
    FIG4_OBJECT,
    START_POSTURES_DEG,
    TABLE2_GRAINS,
    TABLE2_REGION,
    RunOptions,
    write_json,
)
from prehension.reproduction.fits import fit_line
from prehension.reproduction.readings_doc import readings_markdown
from prehension.reproduction.sequence import flatten, in_sequence, sequence_task

__all__ = [
    "READINGS",
    "PRESET_READING",
    "Reading",
    "analyse_reading",
    "flatten",
    "in_sequence",
    "readings_markdown",
    "run_readings",
    "sequence_task",
]

#: Table 2's rectangle with its near side 20 cm beyond the resting hand [m] (x min, x max,
#: y min, y max): the reading of the dm_control ``grasp`` task.
REGION_BEYOND_HAND: tuple[float, float, float, float] = (-0.19, 0.19, 0.40, 0.50)


@dataclass(frozen=True)
class Reading:
    """One reading of an ambiguous point of the article.

    Attributes:
        name: short key.
        question: what the article leaves open.
        choice: this reading's answer.
        basis: the passage of the article it rests on (paraphrased, with its place).
        start: the start posture, a key of ``START_POSTURES_DEG``.
        region: Table 2's rectangle [m] (x min, x max, y min, y max).
        params: :class:`~prehension.planner.PlannerParams` fields replaced in the article
            preset.
        sequence: one planner (one memory, one deadline) plans the grasps of a grain in
            sequence (the preset's reading), instead of a fresh planner per grasp.
        seed_offset: added to the run's seed for the planners' seeds (the objects stay):
            a row with the preset's reading and other seeds shows the spread of the fits.
    """

    name: str
    question: str
    choice: str
    basis: str
    start: str = "closed"
    region: tuple[float, float, float, float] = TABLE2_REGION
    params: Mapping[str, Any] = field(default_factory=dict)
    sequence: bool = True
    seed_offset: int = 0

    def __post_init__(self) -> None:
        if self.start not in START_POSTURES_DEG:
            raise InvalidInputError(
                "start", f"must be one of {list(START_POSTURES_DEG)}, got {self.start!r}"
            )
        lo_x, hi_x, lo_y, hi_y = self.region
        if not (lo_x < hi_x and lo_y < hi_y):
            raise InvalidInputError(
                "region", f"must be (x min, x max, y min, y max), got {self.region}"
            )


#: The article preset's own reading of every point (the first row of the table).
PRESET_READING = Reading(
    "preset",
    "(the article preset's choices)",
    "digits nearly closed at the start; rectangle centred on the midline, 15-25 cm beyond "
    "the resting hand; misses of constraints 2 and 5 ranked; the via moves the digits; one "
    "planner per grain planning its 600 grasps in sequence; a movement not clear by the via "
    "deadline withheld and its via search continued, a shell at a time, until one is clear; "
    "the clear via's offsets from the start cut while the movement stays clear",
    "see the rows below",
)

#: Every reading run, the preset's first.
READINGS: tuple[Reading, ...] = (
    PRESET_READING,
    Reading(
        "preset-other-seeds",
        "(the spread: the preset's reading with other planner seeds)",
        "the preset's reading; the planners seeded from the run's seed + 1",
        "none: it shows how far 100 objects per grain move the fits with the seeds alone",
        seed_offset=1,
    ),
    Reading(
        "start-home",
        "start posture of the Table 2 and Figs. 5-9 runs",
        "the experiment's resting posture (3.8 cm aperture)",
        "the experiment section gives the participants' start (hand in front of the "
        "midline); the simulation sections give none",
        start="home",
    ),
    Reading(
        "start-quarter",
        "start posture (sweep of the start aperture)",
        "digits a quarter of the way from closed to home (1.4 cm aperture)",
        "between the two readings above: how the start aperture drives the fits",
        start="quarter",
    ),
    Reading(
        "start-half",
        "start posture (sweep of the start aperture)",
        "digits half way from closed to home (2.3 cm aperture)",
        "between the two readings above: how the start aperture drives the fits",
        start="half",
    ),
    Reading(
        "region-beyond-hand",
        "where the 38 x 10 cm rectangle lies",
        "near side 20 cm beyond the resting hand (y 40-50 cm)",
        "Table 2's text: the objects lay in a 38 x 10 cm region 20 cm in front of the "
        "figure's body midline; read from the hand instead of the body",
        region=REGION_BEYOND_HAND,
    ),
    Reading(
        "misses-pass-fail",
        "how misses of constraint 2 (and 5) are ranked",
        "pass/fail: aperture 1-4 mm wider than the object, grasp point within 2 mm",
        "constraint 2 asks that the finger-thumb distance 'equal' the diameter; the "
        "elimination by aspects counts the constraints a posture satisfies",
        params={
            "rank_aperture": False,
            "rank_grasp_point": False,
            "aperture_margin": (0.001, 0.004),
            "grasp_tolerance": 0.002,
        },
    ),
    Reading(
        "via-arm-only",
        "whether the via moves the digits",
        "the via moves shoulder, elbow and wrist only",
        "Figs. 3 and 6 draw the via movement of single joints, Fig. 6 of the aperture; "
        "this reading drops the digits from it",
        params={"via_digits": False},
    ),
    Reading(
        "via-shells-1024",
        "how much of each via shell is evaluated",
        "1024 postures per via shell, the goal searches' budget (the preset: 64)",
        "the via search uses 'the same basic machinery' as the goal's and evaluates the "
        "postures of each shell; both presets sample 64 per via shell for speed",
        params={"via_shell_budget": 1024},
    ),
    Reading(
        "via-sampled",
        "which posture of the via shells is taken",
        "the clear via as sampled, its offsets from the start not cut (the physical preset's)",
        "the article evaluates every posture of each shell and keeps the clear movement with "
        "the cheapest back-and-forth, the via as close to the start as possible (Fig. 1E "
        "and the via constraints); the preset cuts a sampled clear via's offsets towards "
        "the start while the movement stays clear, postures the full shells hold",
        params={"via_descent": False},
    ),
    Reading(
        "via-exchange",
        "which posture of the via shells is taken",
        "the sampled clear via's offsets cut towards the start or traded between joints (a "
        "cut of one joint with a one-step move of another) while clear and cheaper "
        "(`via_exchange`; the preset: cuts alone)",
        "the article keeps the cheapest clear posture of the full shells, which also hold the "
        "postures beside the sampled via that trade one joint's offset for a cheaper one's; "
        "the preset leaves the trades out for speed, as it samples 64 postures a via shell",
        params={"via_exchange": True},
    ),
    Reading(
        "via-stop-at-deadline",
        "what happens when no via makes the movement clear by the deadline",
        "the via search stops at the deadline and the plan is infeasible (shells sampled from "
        "the whole lattice shell, the draws outside the joint ranges dropped)",
        "the stopping rule takes the best posture found by the deadline and raises the "
        "deadline for the next trial; the General Discussion (obstacle avoidance) withholds "
        "a movement expected to collide, and Table 2 reports every movement performed",
        params={"via_until_clear": False, "shell_in_range": False},
    ),
    Reading(
        "via-passes-16",
        "how far the via search goes before a movement is withheld",
        "past shell g: the shells 1 .. g drawn again, up to 16 passes (1024 postures of each "
        "via shell in all; the preset: one pass, 64 of each)",
        "the deadline's maximum allowable value is g (the stopping rule), where the article's "
        "search, which evaluates every posture of each shell, has judged every via posture "
        "of the lattice; 64 sampled postures a shell have not, and 16 passes draw the goal "
        "searches' 1024 a shell ('the same basic machinery')",
        params={"via_passes": 16},
    ),
    Reading(
        "coupled-digits",
        "whether the finger joints move independently",
        "index proximal+distal and thumb proximal+distal coupled (one step each)",
        "General Discussion (independence of joint motions): the program ran faster with "
        "those joints coupled; the same passage says no linkages were built into the "
        "reported simulations",
        params={"coupled": True},
    ),
    Reading(
        "arm-clear-of-obstacles",
        "what constraint 4 checks the arm against",
        "obstacles and the body only; the object at the goal left to constraint 1 and the "
        "movement check",
        "constraint 4's wording names obstacles alone, constraint 1's names the object too; "
        "Fig. 5's discussion has the fingers avoid premature collision with the object",
        params={"goal_object_clear": False},
    ),
    Reading(
        "fresh-planners",
        "fresh planners or one planner over the 600 trials",
        "a fresh planner (random memory, deadline 15) for every grasp",
        "none in the text; it makes the grasps independent (one sweep task each). The "
        "preset's reading rests on Table 2's 'three simulation runs of 600 movements each' "
        "and on the learning rule and dynamic deadline, which act from trial to trial",
        sequence=False,
    ),
)


def _tasks(reading: Reading, n: int, seed: int) -> list[dict[str, Any]]:
    from prehension.reproduction.table2 import table2_tasks

    fields: dict[str, Any] = {"preset": "article", "params": dict(reading.params)}
    if reading.start != "home":
        fields["start"] = np.radians(START_POSTURES_DEG[reading.start]).tolist()
    tasks = table2_tasks(n, seed, region=reading.region, fields=fields)
    for t in tasks:
        t["task_id"] = f"{reading.name}-{t['task_id']}"
    if not reading.sequence:
        return tasks
    return in_sequence(tasks, reading.name)


def _rows(reading: Reading, report_rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """(grain, size [cm], result) of every grasp."""
    out = []
    for r in report_rows:
        g = float(r["task"]["grain"])
        res = r.get("result") or {}
        if reading.sequence:
            out += [{"grain": g, "size_cm": 100 * x["diameter"], **x} for x in res.get("rows", [])]
        else:
            out.append({"grain": g, "size_cm": 100 * float(r["task"]["diameter"]), **res})
    return out


def _fig4(reading: Reading, seed: int) -> dict[str, Any]:
    """The Fig. 4 grasp under the reading (its planner fields; home start, as Fig. 4)."""
    from prehension.planner import Planner, PlannerParams
    from prehension.reproduction.tasks import _kinematics
    from prehension.scene import Cylinder, compose

    x, y, d = FIG4_OBJECT
    plan = Planner(PlannerParams.article(**reading.params), rng=np.random.default_rng(seed)).plan(
        compose(Cylinder(pos=(x, y), diameter=d))
    )
    m = _kinematics(plan.trajectory)
    t = float(m["max_aperture_time_pct"])
    return {
        "feasible": bool(plan.feasible),
        "max_aperture_time_pct": t,
        "wider_than_final": bool(m["max_aperture_cm"] > m["final_aperture_cm"] + 0.05),
        "thumb_reverses": bool(m["thumb_reverses"]),
        "index_reverses": bool(m["index_reverses"]),
        "timing_matches": bool(plan.feasible and abs(t - 62.0) <= 8.0),
    }


def analyse_reading(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Per grain: grasps, feasible ones, the fit of max aperture on size over the feasible
    ones, the median aperture and grasp-point errors [cm]; the slope on grain."""
    grains: dict[str, Any] = {}
    gs, slopes = [], []
    for g in TABLE2_GRAINS:
        mine = [r for r in rows if round(r["grain"], 2) == round(g, 2)]
        ok = [r for r in mine if r.get("feasible") and r.get("max_aperture_cm") is not None]
        e: dict[str, Any] = {"n": len(mine), "feasible": len(ok)}
        errs = [abs(float(r["aperture_error_cm"])) for r in mine if "aperture_error_cm" in r]
        gerr = [float(r["grasp_point_error_cm"]) for r in mine if "grasp_point_error_cm" in r]
        if errs:
            e["aperture_error_cm_median"] = float(np.median(errs))
            e["grasp_point_error_cm_median"] = float(np.median(gerr))
        if len(ok) >= 3:
            f = fit_line([r["size_cm"] for r in ok], [r["max_aperture_cm"] for r in ok])
            e.update(slope=f.slope, intercept=f.intercept, r2=f.r2)
            gs.append(g)
            slopes.append(f.slope)
        grains[f"{g:.2f}"] = e
    out: dict[str, Any] = {"grains": grains}
    if len(gs) >= 2:
        line = fit_line(gs, slopes)
        out["slope_vs_grain"] = {"intercept": line.intercept, "slope": line.slope, "r2": line.r2}
    return out


def run_readings(
    opts: RunOptions, n: int = 100, readings: Sequence[Reading] = READINGS, seeds: int = 10
) -> dict[str, Any]:
    """Run every reading on ``n`` Table 2 objects per grain (the same objects for all) and the
    Fig. 4 grasp, and the via-search sweep over ``seeds`` seeds
    (:func:`~prehension.reproduction.feasibility.run_via_lattice_sweep`); write
    ``opts.out / "readings.json"`` and return its data."""
    from prehension.sweep import run_sweep

    out: dict[str, Any] = {"n_per_grain": n, "seed": opts.seed, "readings": []}
    for reading in readings:
        fn = sequence_task if reading.sequence else "prehension.reproduction.tasks:grasp_task"
        report = run_sweep(
            _tasks(reading, n, opts.seed),
            fn,
            opts.out / f"readings-{reading.name}.jsonl",
            seed=opts.seed + reading.seed_offset,
            workers=opts.workers,
            dask_address=opts.dask,
            progress=opts.progress,
            desc=f"reading {reading.name}",
        )
        entry = {
            "name": reading.name,
            "question": reading.question,
            "choice": reading.choice,
            "basis": reading.basis,
            "wall_s": report.elapsed_s,
            **analyse_reading(_rows(reading, report.rows)),
            "fig4": _fig4(reading, opts.seed),
        }
        out["readings"].append(entry)
    from prehension.reproduction.feasibility import run_via_lattice_sweep

    out["via_search"] = run_via_lattice_sweep(opts, seeds)
    write_json(opts.out / "readings.json", out)
    return out
