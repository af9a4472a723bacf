"""Movement profiles and trajectories (article equations 11-16).

All joints start and stop together.  Over normalised time ``u`` in [0, 1] (the article's
``t = pi u`` in [0, pi]):

* the main movement (eq. 15) has angular velocity proportional to ``sin^2(t)``; its position
  fraction is ``(t - sin t cos t) / pi``, running from 0 to 1;
* the via back-and-forth (eq. 14) has angular velocity proportional to ``sin(t) sin(2t)``; its
  offset is ``sin^3(t)``: 0 at both ends, 1 at mid-movement, net zero;
* the compound movement (eq. 16) is their sum:
  ``q(u) = start + (goal - start) m(u) + (via - start) o(u)``.

The 1995 profile (eqs. 11-13) is kept for the baseline: ``v = (1 + sin(pi (3/2 + 2t/T))) / 2``,
integrated and scaled to the joint's displacement (the article's extracted text drops the pi).

Derivatives are analytic.  A :class:`Trajectory` maps physical time [s] onto ``u``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from prehension import validation as v

Profile = Literal["2001", "1995"]
PROFILES: tuple[str, ...] = ("2001", "1995")

#: Default physical length of one instructed time unit [s]: Table 1's 100 units last 1 s.
SECONDS_PER_UNIT = 0.01


def main_fraction(
    u: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Main movement (eq. 15): position fraction and its first two derivatives in ``u``."""
    t = math.pi * np.asarray(u, dtype=np.float64)
    s = np.sin(t)
    pos = (t - s * np.cos(t)) / math.pi
    vel = 2.0 * s * s
    acc = 2.0 * math.pi * np.sin(2.0 * t)
    return pos, vel, acc


def via_offset(
    u: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Via back-and-forth (eq. 14): offset ``sin^3(pi u)`` and its first two derivatives."""
    t = math.pi * np.asarray(u, dtype=np.float64)
    s, c = np.sin(t), np.cos(t)
    pos = s**3
    vel = 3.0 * math.pi * s * s * c
    acc = 3.0 * math.pi**2 * s * (2.0 * c * c - s * s)
    return pos, vel, acc


def compound_weights(u: float) -> tuple[float, float]:
    """The main movement's position fraction and the via offset at one normalised time
    ``u``: ``main_fraction(u)[0]`` and ``via_offset(u)[0]``, bit for bit (the same
    operations), without their derivatives."""
    t = math.pi * np.asarray(u, dtype=np.float64)
    s = np.sin(t)
    return float((t - s * np.cos(t)) / math.pi), float(s**3)


def fraction_1995(
    u: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The 1995 profile (eqs. 11-13) normalised to run from 0 to 1 over ``u`` in [0, 1].

    ``v(u) = (1 + sin(pi (3/2 + 2u))) / 2``, integrated; the integral over [0, 1] is 1/2, so
    the position is ``2 * int_0^u v`` and the velocity ``2 v``.
    """
    uu = np.asarray(u, dtype=np.float64)
    phase = math.pi * (1.5 + 2.0 * uu)
    vel = 1.0 + np.sin(phase)
    pos = uu - (np.cos(phase) - math.cos(1.5 * math.pi)) / (2.0 * math.pi)
    acc = 2.0 * math.pi * np.cos(phase)
    return pos, vel, acc


@dataclass(frozen=True)
class Trajectory:
    """A joint trajectory from ``start`` to ``goal`` with a back-and-forth to ``via``.

    Attributes:
        start: start posture [rad], shape (9,).
        goal: goal posture [rad], shape (9,).
        via: via posture [rad], shape (9,); equal to ``start`` for no detour.
        movement_time: the common movement time in the article's time units (eq. 6 or the
            instructed time).
        seconds_per_unit: physical length of one time unit [s].
        profile: ``"2001"`` (eqs. 14-16) or ``"1995"`` (eqs. 11-13, no via).
    """

    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    via: NDArray[np.float64]
    movement_time: float = 100.0
    seconds_per_unit: float = SECONDS_PER_UNIT
    profile: Profile = "2001"

    def __post_init__(self) -> None:
        n = np.asarray(self.start).size
        for name in ("start", "goal", "via"):
            arr = v.vector(name, getattr(self, name), n)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        v.positive("movement_time", self.movement_time, unit="time units")
        v.positive("seconds_per_unit", self.seconds_per_unit, unit="s")
        if self.profile not in PROFILES:
            raise v.InvalidInputError(
                "profile", f"must be one of {list(PROFILES)}, got {self.profile!r}"
            )
        if self.profile == "1995" and not np.array_equal(self.via, self.start):
            raise v.InvalidInputError("via", "the 1995 profile has no via movement; pass via=start")

    @classmethod
    def direct(
        cls,
        start: ArrayLike,
        goal: ArrayLike,
        movement_time: float = 100.0,
        seconds_per_unit: float = SECONDS_PER_UNIT,
        profile: Profile = "2001",
    ) -> Trajectory:
        """A movement with no detour (the via is the start)."""
        s = np.asarray(start, dtype=np.float64)
        return cls(
            s,
            np.asarray(goal, dtype=np.float64),
            s.copy(),
            movement_time,
            seconds_per_unit,
            profile,
        )

    @property
    def duration(self) -> float:
        """Physical duration [s]."""
        return float(self.movement_time * self.seconds_per_unit)

    @property
    def has_via(self) -> bool:
        return bool(np.any(self.via != self.start))

    def _fractions(self, u: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        if self.profile == "1995":
            m = fraction_1995(u)
            zero = np.zeros_like(u)
            return (*m, zero, zero, zero)
        return (*main_fraction(u), *via_offset(u))

    def at_fraction(self, u: ArrayLike, order: int = 0) -> NDArray[np.float64]:
        """Joint angles (``order`` 0), or their derivatives in ``u`` (1, 2), at fractions ``u``.

        Args:
            u: normalised times in [0, 1] (clipped), any shape ``S``.
            order: 0 position [rad], 1 velocity [rad per unit u], 2 acceleration.

        Returns:
            Array of shape ``S + (9,)``.
        """
        uu = np.clip(np.asarray(u, dtype=np.float64), 0.0, 1.0)
        fr = self._fractions(uu)
        main, via = fr[order], fr[3 + order]
        out = (self.goal - self.start) * main[..., None] + (self.via - self.start) * via[..., None]
        if order == 0:
            out = out + self.start
            # The ends exactly: the movement starts at the start and reaches the goal.
            out = np.where((uu >= 1.0)[..., None], self.goal, out)
            out = np.where((uu <= 0.0)[..., None], self.start, out)
        return np.asarray(out)

    def position(self, t: ArrayLike) -> NDArray[np.float64]:
        """Joint angles [rad] at physical times ``t`` [s]; held at the ends outside [0, T]."""
        return self.at_fraction(np.asarray(t, dtype=np.float64) / self.duration, 0)

    def velocity(self, t: ArrayLike) -> NDArray[np.float64]:
        """Joint angular velocities [rad/s] at times ``t`` [s] (zero outside [0, T])."""
        tt = np.asarray(t, dtype=np.float64)
        inside = ((tt >= 0) & (tt <= self.duration))[..., None]
        return np.where(inside, self.at_fraction(tt / self.duration, 1) / self.duration, 0.0)

    def acceleration(self, t: ArrayLike) -> NDArray[np.float64]:
        """Joint angular accelerations [rad/s^2] at times ``t`` [s] (zero outside [0, T])."""
        tt = np.asarray(t, dtype=np.float64)
        inside = ((tt >= 0) & (tt <= self.duration))[..., None]
        return np.where(inside, self.at_fraction(tt / self.duration, 2) / self.duration**2, 0.0)

    def sample(self, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``n`` evenly spaced samples including both ends: times [s] (n,), angles (n, 9)."""
        v.integer("n", n, 2, 10_000_000)
        t = np.linspace(0.0, self.duration, n)
        return t, self.position(t)

    def moments(self, g: int) -> NDArray[np.float64]:
        """Postures at ``g`` evenly spaced moments after the start, the last the goal, (g, 9)."""
        v.integer("g", g, 1, 10_000_000)
        return self.at_fraction(np.arange(1, g + 1) / g)
