"""Tests of the reproduction's mechanism rows: the quantities that drive a result that
still differs (Fig. 4's overspread, Fig. 9's instructed time, Fig. 10's low-velocity phase)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from prehension.measures import LOW_VELOCITY_PROMINENCE, kinematics, low_velocity_phase
from prehension.movement import Trajectory
from prehension.planner import Planner
from prehension.reproduction import COMPARE
from prehension.reproduction.common import START_POSTURES_DEG, preset_params
from prehension.reproduction.detour import second_peak_prominence
from prehension.reproduction.fig4 import _digit_via_deg
from prehension.scene import Cylinder, compose


@pytest.mark.parametrize("offset", [0.0, 0.2, 0.4, 0.8])
def test_second_peak_prominence_is_what_the_low_velocity_threshold_reads(offset: float) -> None:
    q0 = np.radians(START_POSTURES_DEG["home"])
    goal = q0.copy()
    goal[0] += 0.3
    goal[1] -= 0.6
    via = q0.copy()
    via[0] -= offset  # a shoulder and elbow back-and-forth against the main movement
    via[1] += offset
    traj = Trajectory(q0, goal, via)
    prom = second_peak_prominence(traj)
    assert 0.0 <= prom <= 1.0
    # The measure finds a low-velocity phase exactly where the prominence passes its threshold.
    assert low_velocity_phase(kinematics(traj)).present is (prom >= LOW_VELOCITY_PROMINENCE)
    if offset == 0.0:
        assert prom == 0.0  # one bell: no second peak
    if offset >= 0.4:
        assert prom > LOW_VELOCITY_PROMINENCE  # the detour slows the wrist between two peaks


def test_digit_via_index_counts_the_digits_only() -> None:
    q0 = np.radians(START_POSTURES_DEG["home"])
    via = q0.copy()
    via[0] += np.radians(30.0)  # the arm's offset does not count
    via[4] += np.radians(2.0)
    via[8] -= np.radians(1.5)
    assert _digit_via_deg(Trajectory(q0, q0, via)) == pytest.approx(3.5)


def test_one_memory_at_every_instructed_time_keeps_the_article_goal() -> None:
    # The mechanism the speed row reports: under the article preset the instructed time
    # enters the goal's choice only through the travel costs, which never decide there.
    scene = compose(Cylinder(pos=(0.05, 0.42), diameter=0.05))
    q0 = np.radians(START_POSTURES_DEG["closed"])
    plans = [
        Planner(preset_params("article", instructed_time=t), rng=np.random.default_rng(3)).plan(
            scene, q0
        )
        for t in (25.0, 200.0)
    ]
    assert all(p.feasible for p in plans)
    assert np.array_equal(plans[0].goal, plans[1].goal)


def test_mechanism_rows_are_reference_rows() -> None:
    fig4: dict[str, Any] = {
        "feasible": True,
        "reason": "",
        "max_aperture_time_pct": 60.0,
        "max_aperture_cm": 6.0,
        "final_aperture_cm": 5.0,
        "wrist_acceleration_shorter_than_deceleration": True,
        "thumb_reverses": False,
        "index_reverses": True,
        "other_seeds": {
            "seeds": [1, 4],
            "feasible": 4,
            "max_aperture_time_pct_median": 60.0,
            "max_aperture_time_pct_range": [55.0, 100.0],
            "max_minus_final_aperture_cm_median": 0.2,
            "fraction_opening_wider_than_final": 0.75,
            "via_moves_digits": 3,
            "fraction_wider_via_moves_digits": 1.0,
            "fraction_wider_via_arm_only": 0.0,
            "fraction_wider_by_start": {
                "closed": {
                    "start_aperture_cm": 0.39,
                    "feasible": 4,
                    "fraction_opening_wider_than_final": 0.5,
                }
            },
        },
    }
    speed: dict[str, Any] = {
        "per_time": {"25": {"mean_overshoot_cm": 0.4}, "200": {"mean_overshoot_cm": 0.3}},
        "paired_fast_minus_slow_overshoot_cm": {"mean": 0.1, "n": 3},
        "same_memory": {
            "objects": 2,
            "feasible_at_every_time": 2,
            "fraction_same_goal": 1.0,
            "fraction_same_via": 0.5,
            "mean_overshoot_cm": {"25": 0.2, "200": 0.1},
        },
    }
    detour: dict[str, Any] = {
        "per_ratio": {
            "4:1": {
                "low_velocity_phase": 0.5,
                "shoulder_or_elbow_reverses": 1.0,
                "mean_max_aperture_minus_low_velocity_onset_pct": 2.0,
                "second_peak_prominence": [0.05, 0.3],
                "low_velocity_phase_by_prominence": {"0.05": 1.0, "0.1": 0.5},
            }
        }
    }
    for name, data, count in (("fig4", fig4, 1), ("speed", speed, 1), ("detour", detour, 1)):
        rows = [r for r in COMPARE[name](data) if "mechanism" in r["quantity"]]
        assert len(rows) == count, name
        # A reference row: never counted among the measurable verdicts.
        assert all(r["verdict"].startswith("not measurable") for r in rows), name
    # The numbers the rows show are the data's.
    (row,) = [r for r in COMPARE["fig4"](fig4) if "mechanism" in r["quantity"]]
    assert row["ours"] == "1 / 0; 0.5 (n=4)"
    (row,) = [r for r in COMPARE["detour"](detour) if "mechanism" in r["quantity"]]
    assert row["ours"] == "1 / 0.5; 17.5"
