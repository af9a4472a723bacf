"""Settings of the physics replay (:func:`prehension.simulate.replay`) and their checks."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from prehension import validation as v
from prehension.errors import InvalidInputError

Feedforward = Literal["none", "lead", "inverse_dynamics"]
FEEDFORWARDS: tuple[str, ...] = ("none", "lead", "inverse_dynamics")


def _multiple(field: str, rate: float, timestep: float, period: str = "time step") -> int:
    """Periods ``timestep`` per period of ``rate``; the period must be a whole number of them."""
    steps = 1.0 / (rate * timestep)
    n = round(steps)
    if n < 1 or abs(steps - n) > 1e-6 * max(1.0, steps):
        raise InvalidInputError(
            field,
            f"1/{field} must be a whole multiple of the {period} {timestep:g} s "
            f"(rates 1/(k*{timestep:g} s) for k >= 1, at most {1.0 / timestep:g} Hz); "
            f"got {rate:g} Hz",
        )
    return n


@dataclass(frozen=True)
class ReplayParams:
    """How the physics replay runs.

    Attributes:
        timestep: physics time step [s], in [0.0001, 0.005].  1 ms keeps the stiff pad
            contacts (``solref`` 4 ms) stable with the implicit-fast integrator.
        control_rate: rate at which actuator targets are updated [Hz]; ``1 / control_rate``
            must be a whole number of time steps.
        grip_rate: rate at which the grip controller reads the pads' contacts and recomputes
            the digits' targets during the squeeze, the transport and the hold [Hz];
            ``1 / grip_rate`` must be a whole number of control periods.  100 Hz is within
            the rate at which people adjust their grip force (Johansson and Westling 1984:
            the grip follows the load within about 100 ms); ``grip_rate = control_rate``
            recomputes it every control period.
        sample_rate: rate of the record [Hz]; ``1 / sample_rate`` must be a whole number of
            time steps.
        feedforward: ``"none"`` (targets are the planned angles), ``"lead"`` (targets lead by
            ``kv/kp`` times the planned velocity) or ``"inverse_dynamics"`` (also adds the
            planned movement's joint torques divided by ``kp``).
        close_speed: speed at which each pad closes along the pad line before it touches the
            object [m/s], in (0, 0.5].
        close_duration: longest closing phase [s], in (0, 5]; the grip force is ramped up
            over ``squeeze_duration`` once both pads touch, and the phase ends then.
        squeeze_duration: time over which the grip force rises to ``grip_force`` [s].
        grip_force: normal force each pad is commanded to press with [N], in (0, 20].
        transport_displacement: displacement of the grasp point during transport (x, y) [m],
            at most 0.15 m long; zero skips the movement (the hold remains).
        transport_duration: length of the transport movement [s], in (0, 5].
        hold_duration: hold at the end of the transport [s], in [0, 5].
        sleep: let the object sleep while it rests untouched (MuJoCo's island sleeping,
            ``mjENBL_SLEEP``): a resting object is frozen and its table contacts are neither
            computed nor recorded until the hand touches it (the arm is actuated and never
            sleeps; a contact with it wakes the object).  False: the object is simulated
            at rest too.
        capsule_stand_in: let the hand touch an upright cylinder object through its capsule
            twin (:mod:`prehension.replay_standin`): the same surface within the slab the
            arm's capsules occupy, so the same contacts, tested analytically rather than by
            MuJoCo's general convex solver.  Used only where it is exact at the start (the
            object upright and spanning the arm's slab); False: the cylinder itself.
        table_plane: rest the object on the plane through the table's top face instead of
            the table's box (:func:`prehension.replay_standin.table_plane`): the same face,
            tested analytically with every object shape.  Used only where the object starts
            farther from the face's edges than the transport carries it, with a margin;
            False: the box itself.
        rollout: step the reach inside MuJoCo, in one call (a ``mujoco.batch`` rollout of
            the fed-forward targets, :mod:`prehension.replay_rollout`), where that records
            the same samples bit for bit (no contact at any sample, no warning); the
            replay steps it itself otherwise.  False: always step by step from Python.
        prune_pairs: leave out of the replay's model the pairs of the trunk and an arm geom
            that no posture within the joint ranges brings into contact, proved with
            MuJoCo's distance query (:mod:`prehension.replay_pairs`): the same contacts,
            without a capsule-box test at every step.  False: every pair the scene has.
    """

    timestep: float = 0.002
    control_rate: float = 500.0
    grip_rate: float = 100.0
    sample_rate: float = 250.0
    feedforward: Feedforward = "lead"
    close_speed: float = 0.05
    close_duration: float = 0.6
    squeeze_duration: float = 0.15
    grip_force: float = 4.0
    transport_displacement: tuple[float, float] = (0.0, -0.05)
    transport_duration: float = 0.5
    hold_duration: float = 0.1
    sleep: bool = True
    capsule_stand_in: bool = True
    table_plane: bool = True
    rollout: bool = True
    prune_pairs: bool = True

    def __post_init__(self) -> None:
        v.in_range("timestep", self.timestep, 1e-4, 5e-3, unit="s")
        _multiple("control_rate", v.positive("control_rate", self.control_rate), self.timestep)
        _multiple("sample_rate", v.positive("sample_rate", self.sample_rate), self.timestep)
        _multiple(
            "grip_rate",
            v.positive("grip_rate", self.grip_rate),
            self.control_steps * self.timestep,
            "control period",
        )
        if not isinstance(self.sleep, bool):
            raise InvalidInputError("sleep", f"must be True or False, got {self.sleep!r}")
        for name in ("capsule_stand_in", "table_plane", "rollout", "prune_pairs"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidInputError(name, f"must be True or False, got {getattr(self, name)!r}")
        if self.feedforward not in FEEDFORWARDS:
            raise InvalidInputError(
                "feedforward", f"must be one of {list(FEEDFORWARDS)}, got {self.feedforward!r}"
            )
        v.in_range("close_speed", self.close_speed, 0.0, 0.5, unit="m/s", low_open=True)
        v.in_range("close_duration", self.close_duration, 0.0, 5.0, unit="s", low_open=True)
        v.in_range("squeeze_duration", self.squeeze_duration, 0.0, 2.0, unit="s", low_open=True)
        v.in_range("grip_force", self.grip_force, 0.0, 20.0, unit="N", low_open=True)
        disp = v.vector("transport_displacement", self.transport_displacement, 2)
        v.in_range("|transport_displacement|", float(np.linalg.norm(disp)), 0.0, 0.15, unit="m")
        object.__setattr__(self, "transport_displacement", (float(disp[0]), float(disp[1])))
        v.in_range("transport_duration", self.transport_duration, 0.0, 5.0, unit="s", low_open=True)
        v.in_range("hold_duration", self.hold_duration, 0.0, 5.0, unit="s")

    @property
    def control_steps(self) -> int:
        """Physics steps per control period."""
        return _multiple("control_rate", self.control_rate, self.timestep)

    @property
    def grip_periods(self) -> int:
        """Control periods per grip controller period."""
        return _multiple(
            "grip_rate", self.grip_rate, self.control_steps * self.timestep, "control period"
        )

    @property
    def sample_steps(self) -> int:
        """Physics steps per record sample."""
        return _multiple("sample_rate", self.sample_rate, self.timestep)


__all__ = ["FEEDFORWARDS", "Feedforward", "ReplayParams"]
