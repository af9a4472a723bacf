"""The measures on synthetic movements and records with known answers."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from prehension import measures as ms
from prehension.errors import InvalidInputError
from prehension.model import JOINT_NAMES, Arm
from prehension.movement import Trajectory
from prehension.record import CLOSE, REACH, TRANSPORT, Record


@pytest.fixture(scope="module")
def arm() -> Arm:
    return Arm.load()


def _shoulder_only(arm: Arm) -> Trajectory:
    goal = arm.home.copy()
    goal[0] -= 0.5
    return Trajectory.direct(arm.home, goal)


def test_sin2_profile_peaks_at_half(arm: Arm) -> None:
    k = ms.kinematics(_shoulder_only(arm), arm=arm)
    speed, pct = ms.wrist_peak_speed(k)
    assert speed > 0
    assert pct == pytest.approx(50.0, abs=0.6)
    acc, dec = ms.acceleration_deceleration(k)
    assert acc == pytest.approx(dec, abs=0.01)
    assert not ms.low_velocity_phase(k).present


def test_via_offset_makes_the_aperture_peak_before_the_end(arm: Arm) -> None:
    start = arm.home
    goal = start.copy()
    goal[3] += 0.3  # open the thumb a little: the final aperture is larger than the start's
    direct = ms.kinematics(Trajectory.direct(start, goal), arm=arm)
    amax, pct = ms.max_aperture(direct)
    assert pct == pytest.approx(100.0)
    assert amax == pytest.approx(ms.final_aperture(direct))
    via = start.copy()
    via[3] += 0.5  # spread the thumb further on the way
    k = ms.kinematics(Trajectory(start, goal, via), arm=arm)
    amax, pct = ms.max_aperture(k)
    assert 50.0 < pct < 95.0
    assert amax > ms.final_aperture(k) + 0.005
    assert ms.final_aperture(k) == pytest.approx(float(arm.aperture(goal)), abs=1e-9)


def test_reversal_detection() -> None:
    t = np.linspace(0.0, 1.0, 201)
    assert ms.reverses(np.sin(2 * math.pi * t))
    assert not ms.reverses(np.sin(math.pi * t) ** 2)
    assert not ms.reverses(-(np.sin(math.pi * t) ** 2))
    # Tiny opposite-sign wiggles (below the threshold) are not reversals.
    wiggle = np.sin(math.pi * t) ** 2 - 0.03 * (t > 0.97)
    assert np.any(wiggle < 0)
    assert not ms.reverses(wiggle)
    assert not ms.reverses(np.full(10, 1e-4) * (-1) ** np.arange(10))


def test_via_joint_reverses_and_main_joint_does_not(arm: Arm) -> None:
    start = arm.home
    goal = start.copy()
    goal[5] += 0.3  # index proximal flexes: one direction
    via = start.copy()
    via[8] -= 0.3  # thumb distal goes out and back: reverses
    k = ms.kinematics(Trajectory(start, goal, via), arm=arm)
    rev = ms.joint_reversals(k)
    assert rev["thumb_distal"] and not rev["index_proximal"]
    assert not rev["shoulder"]  # does not move at all
    s = ms.kinematics_summary(k)
    assert s["thumb_reverses"] is True and s["index_reverses"] is False


def _kin_from_speed(speed: np.ndarray, t: np.ndarray) -> ms.Kinematics:
    x = np.concatenate(([0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))))
    n = t.size
    wrist = np.stack((x, np.zeros(n)), axis=1)
    return ms.Kinematics(
        time=t,
        qpos=np.zeros((n, 9)),
        qvel=np.zeros((n, 9)),
        wrist=wrist,
        index_pad=wrist + [0.1, 0.02],
        thumb_pad=wrist + [0.1, -0.02],
        duration=float(t[-1]),
    )


def test_low_velocity_phase() -> None:
    t = np.linspace(0.0, 1.0, 401)
    two = np.where(
        t < 0.6, np.sin(math.pi * t / 0.6) ** 2, 0.4 * np.sin(math.pi * (t - 0.6) / 0.4) ** 2
    )
    low = ms.low_velocity_phase(_kin_from_speed(two, t))
    assert low.present
    assert low.trough_pct == pytest.approx(60.0, abs=1.0)
    assert 30.0 < low.onset_pct < low.trough_pct
    one = np.sin(math.pi * t) ** 2
    assert not ms.low_velocity_phase(_kin_from_speed(one, t)).present
    assert ms.aperture(_kin_from_speed(one, t)) == pytest.approx(0.04)


def test_joint_path_curvature(arm: Arm) -> None:
    goal = arm.home.copy()
    goal[0] -= 0.6
    goal[1] -= 0.4
    straight = ms.kinematics(Trajectory.direct(arm.home, goal), arm=arm)
    dev, ratio = ms.joint_path_curvature(straight)
    assert dev == pytest.approx(0.0, abs=1e-9)
    assert ratio == pytest.approx(1.0, abs=1e-6)
    via = arm.home.copy()
    via[0] += 0.3
    curved = ms.kinematics(Trajectory(arm.home, goal, via), arm=arm)
    dev, ratio = ms.joint_path_curvature(curved)
    assert dev > 0.2
    assert ratio > 1.05
    still = ms.kinematics(Trajectory.direct(arm.home, arm.home), arm=arm)
    assert all(math.isnan(x) for x in ms.joint_path_curvature(still))


def test_kinematics_summary_is_json(arm: Arm) -> None:
    s = ms.kinematics_summary(_shoulder_only(arm), arm=arm)
    for key in (
        "max_aperture_cm",
        "final_aperture_cm",
        "max_aperture_time_pct",
        "wrist_peak_speed_time_pct",
        "low_velocity_phase",
        "thumb_reverses",
        "index_reverses",
    ):
        assert key in s
    json.dumps(s, allow_nan=False)
    assert s["shoulder_elbow_length_ratio"] == pytest.approx(1.0)


def test_summary_and_reversals_are_the_single_measures(arm: Arm) -> None:
    """:func:`kinematics_summary` (the wrist speed once for its three measures) and
    :func:`joint_reversals` (every joint at once) give the numbers of the single measures,
    on random movements with vias and on joints that keep still."""
    rng = np.random.default_rng(4)
    for i in range(12):
        start, goal = rng.uniform(arm.lower, arm.upper, (2, 9))
        if i % 3 == 0:
            goal[[2, 5]] = start[[2, 5]]  # some joints keep still
        via = rng.uniform(arm.lower, arm.upper) if i % 2 else start
        traj = Trajectory(start, goal, via, float(rng.uniform(50.0, 150.0)))
        k = ms.kinematics(traj, arm=arm)
        s = ms.kinematics_summary(k)
        low = ms.low_velocity_phase(k)
        assert (s["wrist_peak_speed_m_s"], s["wrist_peak_speed_time_pct"]) == (
            ms.wrist_peak_speed(k)
        )
        assert (s["acceleration_s"], s["deceleration_s"]) == ms.acceleration_deceleration(k)
        assert s["low_velocity_phase"] == low.present
        assert s["low_velocity_onset_pct"] == (low.onset_pct if low.present else None)
        want = {name: ms.reverses(k.qvel[:, j]) for j, name in enumerate(JOINT_NAMES)}
        assert ms.joint_reversals(k) == want == s["reverses"]


def test_bad_input() -> None:
    with pytest.raises(InvalidInputError, match="qpos"):
        ms.Kinematics(
            time=np.zeros(5),
            qpos=np.zeros((5, 3)),
            qvel=np.zeros((5, 9)),
            wrist=np.zeros((5, 2)),
            index_pad=np.zeros((5, 2)),
            thumb_pad=np.zeros((5, 2)),
            duration=1.0,
        )
    with pytest.raises(InvalidInputError, match="source"):
        ms.kinematics("not a record")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="n"):
        ms.kinematics(Trajectory.direct(np.zeros(9), np.ones(9)), n=2)


def _record(arm: Arm, slip: float, push: float) -> Record:
    """A synthetic record: reach 1 s, close 0.2 s, transport 0.3 s at 100 Hz.  The object is
    pushed by ``push`` [m] before both pads touch and slips ``slip`` [m] in the hand (along
    the hand's axis) during the transport."""
    t = np.round(np.arange(0, 151) * 0.01, 10)
    n = t.size
    phase = np.where(t <= 1.0, REACH, np.where(t <= 1.2, CLOSE, TRANSPORT)).astype(np.int64)
    traj = Trajectory.direct(arm.home, arm.home)
    q = np.tile(arm.home, (n, 1))
    q[:, 0] += np.radians(0.5)  # a constant 0.5 degree tracking error on one joint
    pts = arm.planar(np.tile(arm.home, (n, 1)))
    centre = 0.5 * (pts.index_pad + pts.thumb_pad)
    axis = pts.index_pad[0] - pts.wrist[0]
    axis = axis / np.linalg.norm(axis)
    obj = np.tile([*centre[0], 0.045], (n, 1))
    obj[(t > 1.0) & (t < 1.1), 0] += push  # pushed, then both pads close at 1.1 s
    obj[t >= 1.1, 0] += push
    trans = phase == TRANSPORT
    shift = np.array([0.0, 0.05]) * ((t[trans] - 1.2) / 0.3)[:, None]
    obj[trans, :2] += shift + slip * ((t[trans] - 1.2) / 0.3)[:, None] * axis
    sites = {
        name: np.concatenate((xy, np.full((n, 1), 0.045)), axis=1)
        for name, xy in (
            ("wrist", pts.wrist.copy()),
            ("index_pad", pts.index_pad.copy()),
            ("thumb_pad", pts.thumb_pad.copy()),
            ("grasp", pts.index_base.copy()),
        )
    }
    for arr in sites.values():
        arr[trans, :2] += shift
        arr[t >= 1.1, 0] += push
    contact = np.zeros((n, 2), dtype=bool)
    contact[t >= 1.05, 0] = True
    contact[t >= 1.1, 1] = True
    return Record(
        time=t,
        phase=phase,
        qpos=q,
        qvel=np.zeros((n, 9)),
        target=q.copy(),
        sites=sites,
        object_pos=obj,
        object_quat=np.tile([1.0, 0, 0, 0], (n, 1)),
        pad_contact=contact,
        pad_force=contact * 3.0,
        contacts=tuple(() for _ in range(n)),
        reach_duration=1.0,
        close_end=1.2,
        transport_end=1.5,
        sample_rate=100.0,
        timestep=0.002,
        warnings=(),
        trajectory=traj,
        object_width=0.04,
    )


def test_physics_measures_on_a_synthetic_record(arm: Arm) -> None:
    rec = _record(arm, slip=0.003, push=0.0015)
    assert ms.both_contact_index(rec) == 110
    assert ms.object_moved_before_contact(rec) == pytest.approx(0.0015)
    assert ms.transport_slip(rec) == pytest.approx(0.003, abs=1e-9)
    assert ms.pads_opposed(rec)
    assert ms.tracking_rms(rec) == pytest.approx(np.radians(0.5) / 3.0)
    per = ms.tracking_rms(rec, per_joint=True)
    assert isinstance(per, np.ndarray) and per[0] == pytest.approx(np.radians(0.5))
    s = ms.summary(rec)
    json.dumps(s, allow_nan=False)
    ph = s["physics"]
    assert ph["object_moved_before_contact_mm"] == pytest.approx(1.5)
    assert ph["transport_slip_mm"] == pytest.approx(3.0)
    assert ph["pads_in_contact"] is True and ph["warnings"] == []
    assert ph["ok"] is True
    bad = ms.physics_summary(_record(arm, slip=0.008, push=0.0))
    assert bad["transport_slip_mm"] == pytest.approx(8.0) and bad["ok"] is False
    assert set(ms.kinematics_summary(rec)["reverses"]) == set(JOINT_NAMES)


def test_pads_on_the_same_side_are_not_opposed(arm: Arm) -> None:
    rec = _record(arm, slip=0.0, push=0.0)
    far = rec.object_pos.copy()
    far[:, :2] += 0.2 * (rec.sites["thumb_pad"][:, :2] - rec.sites["index_pad"][:, :2]) / 0.04
    moved = Record(**{**rec.__dict__, "object_pos": far})
    assert not ms.pads_opposed(moved)
