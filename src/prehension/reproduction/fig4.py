"""Fig. 4: one grasp with Table 1's parameters (aperture timing, wrist speed, reversals)."""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

import numpy as np

from prehension.reproduction.common import (
    ARTICLE_FIG4_MAX_APERTURE_PCT,
    FIG4_OBJECT,
    FIG4_SEEDS,
    RunOptions,
    preset_params,
    save_figure,
    write_json,
)
from prehension.reproduction.fits import _cmp, _fmt, _verdict
from prehension.reproduction.tasks import _kinematics, _physics


def reproduce_fig4(opts: RunOptions) -> dict[str, Any]:
    """Fig. 4: one grasp with Table 1's parameters; aperture timing, wrist speed, reversals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from prehension.model import Arm
    from prehension.planner import Planner
    from prehension.scene import Cylinder, compose

    x, y, d = FIG4_OBJECT
    scene = compose(Cylinder(pos=(x, y), diameter=d))
    params = preset_params(opts.preset, **opts.params)
    plan = Planner(params, rng=np.random.default_rng(opts.seed)).plan(scene)
    traj = plan.trajectory
    measures = _kinematics(traj)
    data: dict[str, Any] = {
        "name": "fig4",
        "seed": opts.seed,
        "preset": opts.preset,
        "params": {"object_xy_m": [x, y], "diameter_m": d, "preset": opts.preset, **asdict(params)},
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
    # The same grasp from other seeds: how much of the one grasp's timing is its seed's.
    n_seeds = FIG4_SEEDS if opts.n is None else max(1, opts.n)
    spread, digit_via = [], []
    for s in range(opts.seed + 1, opts.seed + 1 + n_seeds):
        other = Planner(params, rng=np.random.default_rng(s)).plan(scene)
        if other.feasible:
            m = _kinematics(other.trajectory)
            spread.append(
                (m["max_aperture_time_pct"], m["max_aperture_cm"] - m["final_aperture_cm"])
            )
            digit_via.append(_digit_via_deg(other.trajectory))
    if spread:
        times, excess = np.array(spread).T
        moved = np.array(digit_via) > DIGIT_VIA_DEG
        data["other_seeds"] = {
            "seeds": [opts.seed + 1, opts.seed + n_seeds],
            "feasible": len(spread),
            "max_aperture_time_pct_median": float(np.median(times)),
            "max_aperture_time_pct_range": [float(times.min()), float(times.max())],
            "max_minus_final_aperture_cm_median": float(np.median(excess)),
            "fraction_opening_wider_than_final": float(np.mean(excess > 0.05)),
            # The mechanism: whether the via moves the digits, and the start aperture.
            "via_moves_digits": int(moved.sum()),
            "fraction_wider_via_moves_digits": _frac(excess[moved] > 0.05),
            "fraction_wider_via_arm_only": _frac(excess[~moved] > 0.05),
            "fraction_wider_by_start": _wider_by_start(params, scene, opts, n_seeds),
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
    save_figure(fig, opts.out / "fig4.png", opts.doc_images)
    plt.close(fig)
    write_json(opts.out / "fig4.json", data)
    return data


def _compare_fig4(d: dict[str, Any]) -> list[dict[str, Any]]:
    t = d.get("max_aperture_time_pct")
    return [
        _cmp(
            "feasible",
            True,
            d.get("feasible"),
            _verdict(bool(d.get("feasible")), str(d.get("reason"))),
        ),
        _cmp(
            "time of max aperture [% MT]",
            "62 (humans 65-90)",
            t,
            _verdict(None if t is None else abs(t - 62.0) <= 8.0, "the peak is elsewhere in time"),
        ),
        _cmp(
            "max aperture > final aperture [cm]",
            "yes",
            f"{_fmt(d.get('max_aperture_cm'))} > {_fmt(d.get('final_aperture_cm'))}",
            _verdict(d.get("max_aperture_cm", 0) > d.get("final_aperture_cm", 0) + 0.05),
        ),
        *_compare_fig4_seeds(d.get("other_seeds")),
        _cmp(
            "wrist acceleration shorter than deceleration",
            "yes",
            d.get("wrist_acceleration_shorter_than_deceleration"),
            _verdict(
                bool(d.get("wrist_acceleration_shorter_than_deceleration")),
                "in the kinematic model the wrist's speed profile follows the joint profile",
            ),
        ),
        _cmp(
            "thumb reverses",
            "no",
            d.get("thumb_reverses"),
            _verdict(d.get("thumb_reverses") is False),
        ),
        _cmp(
            "index finger reverses",
            "yes",
            d.get("index_reverses"),
            _verdict(d.get("index_reverses") is True),
        ),
    ]


#: A via moves the digits when its digit offsets from the start sum to more than this [deg]
#: (the via overshoot index of Fig. 7 over the six digit joints; a lattice step is 0.35 deg
#: at the finest).
DIGIT_VIA_DEG = 0.1

#: Start postures of the mechanism row's other seeds, beside Fig. 4's home posture
#: (:data:`~prehension.reproduction.common.START_POSTURES_DEG`).
FIG4_MECHANISM_STARTS: tuple[str, ...] = ("closed",)


def _digit_via_deg(traj: Any) -> float:
    """The via's digit offsets from the start, summed [deg] (Fig. 7's overshoot index over
    the six digit joints)."""
    from prehension.model import FINGER_JOINTS

    off = np.abs(np.asarray(traj.via) - np.asarray(traj.start))[list(FINGER_JOINTS)]
    return float(np.degrees(off).sum())


def _frac(flags: Any) -> float | None:
    return float(np.mean(flags)) if len(flags) else None


def _wider_by_start(params: Any, scene: Any, opts: RunOptions, n_seeds: int) -> dict[str, Any]:
    """Per start posture of :data:`FIG4_MECHANISM_STARTS`: the other seeds' fraction whose
    maximum aperture exceeds the final by > 0.5 mm, and its start aperture [cm]."""
    from prehension.model import Arm
    from prehension.planner import Planner
    from prehension.reproduction.common import START_POSTURES_DEG

    arm = Arm.load()
    out: dict[str, Any] = {}
    for name in FIG4_MECHANISM_STARTS:
        q0 = np.radians(START_POSTURES_DEG[name])
        wider = []
        for s in range(opts.seed + 1, opts.seed + 1 + n_seeds):
            other = Planner(params, rng=np.random.default_rng(s)).plan(scene, q0)
            if other.feasible:
                m = _kinematics(other.trajectory)
                wider.append(m["max_aperture_cm"] - m["final_aperture_cm"] > 0.05)
        out[name] = {
            "start_aperture_cm": float(100 * arm.aperture(q0[None, :])[0]),
            "feasible": len(wider),
            "fraction_opening_wider_than_final": _frac(np.array(wider)),
        }
    return out


def _compare_fig4_seeds(o: dict[str, Any] | None) -> list[dict[str, Any]]:
    if not o:
        return []
    seeds = f"seeds {o['seeds'][0]}-{o['seeds'][1]}, {o['feasible']} feasible"
    t, (lo, hi) = o["max_aperture_time_pct_median"], o["max_aperture_time_pct_range"]
    frac = o["fraction_opening_wider_than_final"]
    return [
        _cmp(
            f"time of max aperture, other seeds: median (range) [% MT] ({seeds})",
            "62",
            f"{_fmt(t)} ({_fmt(lo)}-{_fmt(hi)})",
            _verdict(abs(t - 62.0) <= 8.0, "the median peak is elsewhere in time"),
        ),
        _cmp(
            "other seeds: fraction whose max aperture exceeds the final by > 0.5 mm",
            "1 (the hand opens wider, then closes)",
            _fmt(frac),
            _verdict(
                frac >= 0.8,
                "the other grasps' clear vias leave the digits at the start (see the "
                "mechanism row)",
            ),
        ),
        *_compare_fig4_mechanism(o),
    ]


def _compare_fig4_mechanism(o: dict[str, Any]) -> list[dict[str, Any]]:
    if "via_moves_digits" not in o:
        return []
    starts = o.get("fraction_wider_by_start") or {}
    return [
        _cmp(
            "other seeds: mechanism: fraction opening wider than the final among the grasps "
            f"whose via moves the digits ({o['via_moves_digits']} of {o['feasible']}) / whose "
            "via is the arm's alone; the fraction from the "
            + ", ".join(f"{k} start ({_fmt(v['start_aperture_cm'])} cm)" for k, v in starts.items())
            + " (reference)",
            "1 (the fingers overspread to avoid the object)",
            _fmt(o["fraction_wider_via_moves_digits"])
            + " / "
            + _fmt(o["fraction_wider_via_arm_only"])
            + "".join(
                f"; {_fmt(v['fraction_opening_wider_than_final'])} (n={v['feasible']})"
                for v in starts.values()
            ),
            "not measurable: the mechanism behind the row above, see the notes",
        )
    ]


#: Notes for the reproduction page: our set-up choices, known reasons for differences.
NOTE = (
    "Set-up: a 5 cm cylinder 30 cm straight ahead of the resting hand, home start posture, "
    "Table 1 parameters, one seeded planner. Measures on the planned trajectory (201 "
    "samples); a joint reverses when its velocity holds both signs above 5 % of its peak "
    "and 0.01 rad/s (`prehension.measures`). A digit joint reverses when its part of the "
    "via back-and-forth (eq. 14, net zero) is larger than its net displacement. Under the "
    "article preset the clear via's offsets are cut towards the start while the movement "
    "stays clear (`via_descent`): what remains is what the detour needs, mostly the arm's "
    "and the thumb base's offsets (the thumb base is the hand's longest lever, so opening "
    "it is the cheapest way to open the hand), so neither the thumb's interphalangeal joint"
    " nor the index finger's proximal joint reverses; with the sampled via either reverses "
    "when its random offset happens to exceed its net displacement (the via-search "
    "mechanism table counts both over seeds). The one grasp's timing is its seed's: the "
    "'other seeds' rows plan the same grasp with the next 20 seeds (different random "
    "memories and shell samples). Whether the hand opens wider than the object depends on "
    "whether the cheapest clear via moves the digits: the via is as close to the start as "
    "the movement allows (constraint 7b). The mechanism row splits the other seeds by the "
    "via's digit offsets (summed over the six digit joints, more than 0.1 deg): those whose"
    " via moves the digits open wider than the final aperture, those whose via is the arm's"
    " alone do not, and planning the same seeds from the closed start (0.39 cm, the Table 2"
    " reading) gives a like fraction, so it is not the home posture's 3.8 cm opening that "
    "leaves the hand unopened. The digits alone cannot make this movement clear (the "
    "via-search mechanism section counts it): the straight movement runs into the object in"
    " its last third, where the via term's share of its offset (eq. 14) is small, and at "
    "some of those moments the arm's path puts the hand into the object whatever the digits"
    " do, so the clear via is an arm detour and the index needs no back-and-forth, unlike "
    "the article's, whose fingers move more than the thumb to avoid the object."
)
