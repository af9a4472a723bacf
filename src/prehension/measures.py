"""The article's kinematic measures and the physical criteria of a replay (docs/model.md).

Kinematic measures work on a :class:`Kinematics` view, built by :func:`kinematics` either from
a physics :class:`~prehension.record.Record` (its reach phase) or from a planned
:class:`~prehension.movement.Trajectory` sampled without physics (planar kinematics of the
article's equation 2).  Times are reported as a percentage of the movement time, as in the
article (Rosenbaum et al. 2001, Fig. 4: maximum aperture at 62 % of the movement time).

Physics measures read a :class:`~prehension.record.Record`.  :func:`summary` gathers all of
them into a JSON-ready dictionary (plain Python types, centimetres, millimetres and degrees in
the key names).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from prehension import validation as v
from prehension.errors import InvalidInputError
from prehension.model import INDEX_PAD_SITE, JOINT_NAMES, THUMB_PAD_SITE, WRIST_SITE, Arm
from prehension.movement import Trajectory
from prehension.peaks import prominent_peaks
from prehension.record import CLOSE, REACH, TRANSPORT, Record

#: A joint velocity counts towards a reversal only where ``|v|`` exceeds this fraction of the
#: joint's own peak ``|v|`` ...
REVERSAL_FRACTION = 0.05
#: ... and this absolute floor [rad/s] (0.57 deg/s): smaller velocities are numerical or
#: servo noise, not movement.
REVERSAL_FLOOR = 0.01
#: A wrist-speed peak counts for the low-velocity phase when its prominence is at least this
#: fraction of the peak wrist speed.
LOW_VELOCITY_PROMINENCE = 0.1
#: The joint of each digit whose velocity sign decides a reversal (article Fig. 4D: the index
#: finger's proximal phalanx and the thumb's interphalangeal joint).
INDEX_REVERSAL_JOINT = "index_proximal"
THUMB_REVERSAL_JOINT = "thumb_distal"
#: Sample count used when a planned trajectory is measured without physics.
DEFAULT_SAMPLES = 201


def _reach_mask(record: Record) -> NDArray[np.bool_]:
    """Samples of the planned movement: the reach, and the sample at its end."""
    end = record.reach_duration + 0.5 / record.sample_rate
    return np.asarray((record.phase == REACH) | (record.time <= end))


@dataclass(frozen=True)
class Kinematics:
    """The reach movement as time series, from a record or a planned trajectory.

    Attributes:
        time: sample times [s], shape (n,), from 0 to ``duration``.
        qpos: joint angles [rad], shape (n, 9), Table 1 order.
        qvel: joint angular velocities [rad/s], shape (n, 9).
        wrist: wrist position in the plane [m], shape (n, 2).
        index_pad: index pad point [m], shape (n, 2).
        thumb_pad: thumb pad point [m], shape (n, 2).
        duration: the movement time [s].
    """

    time: NDArray[np.float64]
    qpos: NDArray[np.float64]
    qvel: NDArray[np.float64]
    wrist: NDArray[np.float64]
    index_pad: NDArray[np.float64]
    thumb_pad: NDArray[np.float64]
    duration: float

    def __post_init__(self) -> None:
        n = np.asarray(self.time).shape[0]
        if n < 3:
            raise InvalidInputError("time", f"needs at least 3 samples, got {n}")
        for name in ("qpos", "qvel"):
            if np.asarray(getattr(self, name)).shape != (n, len(JOINT_NAMES)):
                raise InvalidInputError(name, f"must have shape ({n}, 9)")
        for name in ("wrist", "index_pad", "thumb_pad"):
            if np.asarray(getattr(self, name)).shape != (n, 2):
                raise InvalidInputError(name, f"must have shape ({n}, 2)")
        v.positive("duration", self.duration, unit="s")

    def percent(self, t: float) -> float:
        """A time [s] as a percentage of the movement time."""
        return float(100.0 * t / self.duration)


def kinematics(
    source: Record | Trajectory | Kinematics, n: int = DEFAULT_SAMPLES, arm: Arm | None = None
) -> Kinematics:
    """The reach movement of a record (its reach samples) or of a planned trajectory.

    Args:
        source: a replay :class:`Record`, a planned :class:`Trajectory` or a
            :class:`Kinematics` (returned as is).
        n: samples of a trajectory, in [3, 100000] (ignored for a record).
        arm: the arm whose kinematics place the sites of a trajectory (default: the arm of
            ``models/scene.xml``).

    Returns:
        The :class:`Kinematics` view.
    """
    if isinstance(source, Kinematics):
        return source
    if isinstance(source, Record):
        mask = _reach_mask(source)
        t = source.time[mask]
        return Kinematics(
            time=np.asarray(t - t[0]),
            qpos=np.asarray(source.qpos[mask]),
            qvel=np.asarray(source.qvel[mask]),
            wrist=np.asarray(source.sites[WRIST_SITE][mask, :2]),
            index_pad=np.asarray(source.sites[INDEX_PAD_SITE][mask, :2]),
            thumb_pad=np.asarray(source.sites[THUMB_PAD_SITE][mask, :2]),
            duration=float(source.reach_duration),
        )
    if isinstance(source, Trajectory):
        v.integer("n", n, 3, 100_000)
        arm = Arm.load() if arm is None else arm
        t = np.linspace(0.0, source.duration, n)
        q = source.position(t)
        pts = arm.planar(q)
        return Kinematics(
            time=t,
            qpos=q,
            qvel=source.velocity(t),
            wrist=np.asarray(pts.wrist),
            index_pad=np.asarray(pts.index_pad),
            thumb_pad=np.asarray(pts.thumb_pad),
            duration=source.duration,
        )
    raise InvalidInputError(
        "source", f"must be a Record, a Trajectory or Kinematics, got {type(source).__name__}"
    )


# -- aperture ---------------------------------------------------------------------------------
def aperture(k: Kinematics) -> NDArray[np.float64]:
    """Distance between the index and thumb pad points [m], shape (n,)."""
    return np.asarray(np.linalg.norm(k.index_pad - k.thumb_pad, axis=1))


def max_aperture(k: Kinematics) -> tuple[float, float]:
    """The maximum aperture [m] and its time as a percentage of the movement time."""
    a = aperture(k)
    i = int(np.argmax(a))
    return float(a[i]), k.percent(float(k.time[i]))


def final_aperture(k: Kinematics) -> float:
    """Aperture at the end of the movement [m]."""
    return float(aperture(k)[-1])


# -- wrist transport ----------------------------------------------------------------------------
def wrist_speed(k: Kinematics) -> NDArray[np.float64]:
    """Tangential speed of the wrist [m/s], shape (n,) (central differences)."""
    vel = np.gradient(k.wrist, k.time, axis=0)
    return np.asarray(np.linalg.norm(vel, axis=1))


def wrist_peak_speed(
    k: Kinematics, speed: NDArray[np.float64] | None = None
) -> tuple[float, float]:
    """Peak wrist speed [m/s] and its time as a percentage of the movement time.
    ``speed``: ``wrist_speed(k)`` where already computed."""
    s = wrist_speed(k) if speed is None else speed
    i = int(np.argmax(s))
    return float(s[i]), k.percent(float(k.time[i]))


def acceleration_deceleration(
    k: Kinematics, speed: NDArray[np.float64] | None = None
) -> tuple[float, float]:
    """Durations of the wrist's acceleration (start to peak speed) and deceleration (peak speed
    to end) [s].  The article (Fig. 4C) reports the first shorter than the second.
    ``speed``: ``wrist_speed(k)`` where already computed."""
    i = int(np.argmax(wrist_speed(k) if speed is None else speed))
    return float(k.time[i] - k.time[0]), float(k.time[-1] - k.time[i])


@dataclass(frozen=True)
class LowVelocityPhase:
    """A low-velocity phase of the wrist speed.

    Definition: the wrist speed has at least two peaks whose prominence is at least
    :data:`LOW_VELOCITY_PROMINENCE` of the peak speed (a dip between two bursts, article
    Fig. 10).  The phase is the trough between the first two such peaks; its onset is when the
    speed, falling from the first peak, crosses halfway between that peak and the trough.

    Attributes:
        present: whether such a dip exists.
        onset_pct: onset as % of the movement time (``nan`` when absent).
        trough_pct: time of the trough as % of the movement time (``nan`` when absent).
        depth: trough speed over the smaller of the two peaks (``nan`` when absent).
    """

    present: bool
    onset_pct: float = math.nan
    trough_pct: float = math.nan
    depth: float = math.nan


def low_velocity_phase(k: Kinematics, speed: NDArray[np.float64] | None = None) -> LowVelocityPhase:
    """Presence and onset of a low-velocity phase of the wrist speed (see
    :class:`LowVelocityPhase` for the definition).  ``speed``: ``wrist_speed(k)`` where
    already computed."""
    s = wrist_speed(k) if speed is None else speed
    peak = float(s.max())
    if peak <= 0:
        return LowVelocityPhase(False)
    # Pad with zeros so that peaks at the ends have a defined prominence.  (SciPy's
    # ``find_peaks``, in NumPy: :mod:`prehension.peaks`.)
    padded = np.concatenate(([0.0], s, [0.0]))
    peaks = prominent_peaks(padded, LOW_VELOCITY_PROMINENCE * peak) - 1
    if len(peaks) < 2:
        return LowVelocityPhase(False)
    p1, p2 = int(peaks[0]), int(peaks[1])
    trough = p1 + int(np.argmin(s[p1 : p2 + 1]))
    half = 0.5 * (s[p1] + s[trough])
    onset = p1 + int(np.argmax(s[p1 : trough + 1] <= half))
    return LowVelocityPhase(
        True,
        k.percent(float(k.time[onset])),
        k.percent(float(k.time[trough])),
        float(s[trough] / min(s[p1], s[p2])),
    )


# -- joints ----------------------------------------------------------------------------------
def joint_velocities(k: Kinematics) -> NDArray[np.float64]:
    """Joint angular velocities [rad/s], shape (n, 9), Table 1 order."""
    return np.asarray(k.qvel)


def reverses(velocity: NDArray[np.float64]) -> bool:
    """Whether a joint velocity series, shape (n,), changes direction.

    Velocities below ``max(REVERSAL_FRACTION * max|v|, REVERSAL_FLOOR)`` are ignored; the
    joint reverses when what is left holds both signs.
    """
    return bool(_reversing_columns(np.asarray(velocity, dtype=np.float64)[:, None])[0])


def _reversing_columns(vel: NDArray[np.float64]) -> NDArray[np.bool_]:
    """:func:`reverses` of each column of ``vel`` (n, m), every column at once, (m,)."""
    eps = np.maximum(REVERSAL_FRACTION * np.max(np.abs(vel), axis=0, initial=0.0), REVERSAL_FLOOR)
    return np.asarray(np.any(vel > eps, axis=0) & np.any(vel < -eps, axis=0))


def joint_reversals(k: Kinematics) -> dict[str, bool]:
    """For each joint (by name), whether its angular velocity reverses (:func:`reverses`)."""
    rev = _reversing_columns(np.asarray(k.qvel, dtype=np.float64))
    return dict(zip(JOINT_NAMES, rev.tolist()))


def joint_path_curvature(k: Kinematics, joints: tuple[int, int] = (0, 1)) -> tuple[float, float]:
    """Curvature of the path through the joint space of two joints (default shoulder-elbow).

    Returns:
        ``(deviation, ratio)``: the largest distance of the path from the straight chord
        joining its ends, relative to the chord's length, and the path length over the chord
        length (1 for a straight path).  Both are ``nan`` when the chord is shorter than
        1e-9 rad.
    """
    path = k.qpos[:, list(joints)]
    chord = path[-1] - path[0]
    length = float(np.linalg.norm(chord))
    if length < 1e-9:
        return math.nan, math.nan
    u = chord / length
    rel = path - path[0]
    perp = rel[:, 0] * u[1] - rel[:, 1] * u[0]
    travelled = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    return float(np.max(np.abs(perp)) / length), travelled / length


# -- physics ----------------------------------------------------------------------------------
def both_contact_index(record: Record) -> int | None:
    """First sample at which both pads touch the object, or ``None``."""
    both = np.flatnonzero(np.all(record.pad_contact, axis=1))
    return int(both[0]) if both.size else None


def object_moved_before_contact(record: Record) -> float:
    """Largest displacement of the object from its start [m] up to the first sample at which
    both pads touch it (all samples before the transport if they never both touch)."""
    i = both_contact_index(record)
    if i is None:
        i = int(np.flatnonzero(record.phase != TRANSPORT)[-1])
    d = np.linalg.norm(record.object_pos[: i + 1] - record.object_pos[0], axis=1)
    return float(d.max())


def pads_opposed(record: Record, sample: int = -1) -> bool:
    """Whether both pads touch the object on opposite sides of its centre at ``sample``.

    Opposite sides: the object's centre, projected on the line from the index pad to the
    thumb pad, falls strictly between the two pads.
    """
    if not bool(np.all(record.pad_contact[sample])):
        return False
    a = record.sites[INDEX_PAD_SITE][sample, :2]
    b = record.sites[THUMB_PAD_SITE][sample, :2]
    c = record.object_pos[sample, :2]
    line = b - a
    s = float(np.dot(c - a, line) / max(float(np.dot(line, line)), 1e-18))
    return 0.0 < s < 1.0


def _in_hand(record: Record) -> NDArray[np.float64]:
    """Object centre in the hand's frame (planar, from the wrist and grasp sites), plus its
    height: shape (n, 3) [m]."""
    w = record.sites[WRIST_SITE][:, :2]
    g = record.sites["grasp"][:, :2]
    ax = g - w
    ax = ax / np.linalg.norm(ax, axis=1, keepdims=True)
    rel = record.object_pos[:, :2] - w
    x = np.sum(rel * ax, axis=1)
    y = ax[:, 0] * rel[:, 1] - ax[:, 1] * rel[:, 0]
    return np.stack((x, y, record.object_pos[:, 2]), axis=1)


def transport_slip(record: Record) -> float:
    """Largest displacement of the object relative to the hand over the transport [m].

    The object's centre is expressed in the hand's frame (wrist to grasp site axis, with its
    height); the slip is its largest distance from where it was at the last sample before
    the transport.  ``nan`` if the record has no transport samples.
    """
    trans = np.flatnonzero(record.phase == TRANSPORT)
    if trans.size == 0:
        return math.nan
    rel = _in_hand(record)
    ref = rel[max(int(trans[0]) - 1, 0)]
    return float(np.max(np.linalg.norm(rel[trans] - ref, axis=1)))


def tracking_rms(record: Record, per_joint: bool = False) -> float | NDArray[np.float64]:
    """RMS difference between the replayed and the planned joint angles over the reach [rad].

    Args:
        record: the replay.
        per_joint: return one RMS per joint, shape (9,), instead of one over all joints.
    """
    mask = _reach_mask(record)
    err = record.qpos[mask] - record.trajectory.position(record.time[mask])
    if per_joint:
        return np.asarray(np.sqrt(np.mean(err**2, axis=0)))
    return float(np.sqrt(np.mean(err**2)))


def warnings(record: Record) -> list[str]:
    """MuJoCo warnings raised during the replay (``"name: count"``)."""
    return list(record.warnings)


# -- summaries --------------------------------------------------------------------------------
def _num(x: float) -> float | None:
    return None if not math.isfinite(x) else float(x)


def kinematics_summary(
    source: Record | Trajectory | Kinematics, n: int = DEFAULT_SAMPLES, arm: Arm | None = None
) -> dict[str, Any]:
    """The article's kinematic measures of a movement, JSON-ready.

    Keys: ``max_aperture_cm``, ``final_aperture_cm``, ``max_aperture_time_pct``,
    ``wrist_peak_speed_m_s``, ``wrist_peak_speed_time_pct``, ``acceleration_s``,
    ``deceleration_s``, ``low_velocity_phase`` (bool), ``low_velocity_onset_pct`` (or
    ``None``), ``thumb_reverses`` (:data:`THUMB_REVERSAL_JOINT`), ``index_reverses``
    (:data:`INDEX_REVERSAL_JOINT`), ``reverses`` (every joint by name),
    ``shoulder_elbow_deviation`` and ``shoulder_elbow_length_ratio``
    (:func:`joint_path_curvature`; ``None`` for no shoulder-elbow movement),
    ``movement_time_s``.
    """
    k = kinematics(source, n=n, arm=arm)
    amax, amax_pct = max_aperture(k)
    speed = wrist_speed(k)  # (once for its three measures)
    vmax, vmax_pct = wrist_peak_speed(k, speed)
    acc, dec = acceleration_deceleration(k, speed)
    low = low_velocity_phase(k, speed)
    rev = joint_reversals(k)
    dev, ratio = joint_path_curvature(k)
    return {
        "max_aperture_cm": 100.0 * amax,
        "final_aperture_cm": 100.0 * final_aperture(k),
        "max_aperture_time_pct": amax_pct,
        "wrist_peak_speed_m_s": vmax,
        "wrist_peak_speed_time_pct": vmax_pct,
        "acceleration_s": acc,
        "deceleration_s": dec,
        "low_velocity_phase": low.present,
        "low_velocity_onset_pct": _num(low.onset_pct),
        "thumb_reverses": rev[THUMB_REVERSAL_JOINT],
        "index_reverses": rev[INDEX_REVERSAL_JOINT],
        "reverses": rev,
        "shoulder_elbow_deviation": _num(dev),
        "shoulder_elbow_length_ratio": _num(ratio),
        "movement_time_s": float(k.duration),
    }


def physics_summary(record: Record) -> dict[str, Any]:
    """The physical criteria of a replay (docs/model.md), JSON-ready.

    Keys: ``object_moved_before_contact_mm``, ``pads_in_contact`` (both pads on opposite sides
    at the last sample, after the transport), ``pads_in_contact_after_close``,
    ``both_contact_time_s`` (or ``None``), ``transport_slip_mm`` (or ``None``),
    ``tracking_rms_deg``, ``tracking_rms_deg_per_joint``, ``grip_force_n`` (final normal
    force of each pad), ``warnings``, ``ok`` (all criteria met: < 2 mm, both pads, < 5 mm,
    < 1 deg, no warnings).
    """
    i = both_contact_index(record)
    close = np.flatnonzero(record.phase == CLOSE)
    after_close = pads_opposed(record, int(close[-1])) if close.size else False
    moved = 1000.0 * object_moved_before_contact(record)
    slip = 1000.0 * transport_slip(record)
    rms = math.degrees(float(tracking_rms(record)))
    per_joint = np.degrees(np.asarray(tracking_rms(record, per_joint=True)))
    pads = pads_opposed(record)
    warn = warnings(record)
    return {
        "object_moved_before_contact_mm": moved,
        "pads_in_contact": pads,
        "pads_in_contact_after_close": after_close,
        "both_contact_time_s": None if i is None else float(record.time[i]),
        "transport_slip_mm": _num(slip),
        "tracking_rms_deg": rms,
        "tracking_rms_deg_per_joint": {
            n: float(x) for n, x in zip(JOINT_NAMES, per_joint, strict=True)
        },
        "grip_force_n": [float(f) for f in record.pad_force[-1]],
        "warnings": warn,
        "ok": bool(
            moved < 2.0 and pads and math.isfinite(slip) and slip < 5.0 and rms < 1.0 and not warn
        ),
    }


def summary(record: Record) -> dict[str, Any]:
    """All measures of a replay: ``{"kinematics": ..., "physics": ...}`` (see
    :func:`kinematics_summary` and :func:`physics_summary`)."""
    return {"kinematics": kinematics_summary(record), "physics": physics_summary(record)}


__all__ = [
    "DEFAULT_SAMPLES",
    "INDEX_REVERSAL_JOINT",
    "LOW_VELOCITY_PROMINENCE",
    "REVERSAL_FLOOR",
    "REVERSAL_FRACTION",
    "THUMB_REVERSAL_JOINT",
    "Kinematics",
    "LowVelocityPhase",
    "acceleration_deceleration",
    "aperture",
    "both_contact_index",
    "final_aperture",
    "joint_path_curvature",
    "joint_reversals",
    "joint_velocities",
    "kinematics",
    "kinematics_summary",
    "low_velocity_phase",
    "max_aperture",
    "object_moved_before_contact",
    "pads_opposed",
    "physics_summary",
    "reverses",
    "summary",
    "tracking_rms",
    "transport_slip",
    "warnings",
]
