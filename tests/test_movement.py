"""Movement profiles (eqs. 11-16) and the Trajectory."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from prehension.errors import InvalidInputError
from prehension.movement import Trajectory, fraction_1995, main_fraction, via_offset


def test_main_profile_integral_and_ends() -> None:
    pos, vel, _ = main_fraction(np.array([0.0, 0.5, 1.0]))
    assert pos.tolist() == pytest.approx([0.0, 0.5, 1.0])
    assert vel[0] == pytest.approx(0.0) and vel[2] == pytest.approx(0.0, abs=1e-12)
    area, _ = quad(lambda u: main_fraction(u)[1], 0, 1)
    assert area == pytest.approx(1.0)


def test_via_offset_net_zero_and_peak_at_middle() -> None:
    u = np.linspace(0, 1, 2001)
    pos, vel, _ = via_offset(u)
    assert pos[0] == pytest.approx(0.0) and pos[-1] == pytest.approx(0.0, abs=1e-12)
    assert u[np.argmax(pos)] == pytest.approx(0.5)
    net, _ = quad(lambda x: via_offset(x)[1], 0, 1)
    assert net == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("fn", [main_fraction, via_offset, fraction_1995])
def test_derivatives_are_analytic_and_consistent(fn) -> None:
    u = np.linspace(0.01, 0.99, 50)
    h = 1e-6
    pos_p, vel_p, _ = fn(u + h)
    pos_m, vel_m, _ = fn(u - h)
    _, vel, acc = fn(u)
    assert np.allclose((pos_p - pos_m) / (2 * h), vel, atol=1e-6)
    assert np.allclose((vel_p - vel_m) / (2 * h), acc, atol=1e-4)


def test_1995_profile_runs_zero_to_one_bell_shaped() -> None:
    pos, vel, _ = fraction_1995(np.linspace(0, 1, 101))
    assert pos[0] == pytest.approx(0.0) and pos[-1] == pytest.approx(1.0)
    assert vel[0] == pytest.approx(0.0, abs=1e-12) and np.argmax(vel) == 50


def test_compound_movement_reaches_goal_exactly_and_peaks_via() -> None:
    rng = np.random.default_rng(3)
    start, goal, via = rng.normal(size=(3, 9))
    tr = Trajectory(start, goal, via, movement_time=100, seconds_per_unit=0.01)
    assert tr.duration == pytest.approx(1.0)
    assert np.array_equal(tr.position(1.0), goal)
    assert np.array_equal(tr.position(0.0), start)
    # At mid-movement: half the main movement plus the whole via offset.
    assert np.allclose(tr.position(0.5), start + 0.5 * (goal - start) + (via - start))
    assert np.allclose(tr.velocity([0.0, 1.0]), 0.0, atol=1e-12)
    # Velocity integrates to the displacement.
    t = np.linspace(0, 1, 20001)
    assert np.allclose(np.trapezoid(tr.velocity(t), t, axis=0), goal - start, atol=1e-6)


def test_trajectory_validation() -> None:
    with pytest.raises(InvalidInputError, match="movement_time"):
        Trajectory.direct(np.zeros(9), np.ones(9), movement_time=0)
    with pytest.raises(InvalidInputError, match="profile"):
        Trajectory.direct(np.zeros(9), np.ones(9), profile="1990")  # type: ignore[arg-type]
