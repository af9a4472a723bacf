"""The replay's phases in their own modules: the grip update writes the targets the array
formula gives, the pads' hits handed out survive the next step, the grip's base is its own
copy, and the phase functions are what the replay's methods run."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from prehension.model import FINGER_JOINTS
from prehension.movement import Trajectory
from prehension.planner import Planner, PlannerParams
from prehension.record import CLOSE, TRANSPORT
from prehension.replay_close import close
from prehension.replay_log import normal_forces, pad_contacts
from prehension.replay_transport import transport
from prehension.scene import Scene, compose, default_scene_spec
from prehension.simulate import ReplayParams, _Replay, replay


@pytest.fixture(scope="module")
def case() -> tuple[Scene, Trajectory]:
    scene = compose(default_scene_spec())
    plan = Planner(PlannerParams(), rng=np.random.default_rng(3)).plan(scene)
    assert plan.feasible, plan.reason
    return scene, plan.trajectory


def _grasped(case: tuple[Scene, Trajectory]) -> _Replay:
    run = _Replay(*case, ReplayParams())
    run.reach()
    run.close()
    return run


def test_update_writes_the_digit_targets_of_the_array_formula(case) -> None:
    """:meth:`GripController.update` follows the load and writes the digits' targets into
    every row, the bits :meth:`GripController.targets` gives from :meth:`pad_state` (the
    arm's columns untouched)."""
    run = _grasped(case)
    grip = run.grip
    touch, force, hits = grip.pad_state()
    assert touch.all() and hits[0] is not None and hits[1] is not None
    level = grip.level
    rows = np.tile(np.arange(9, dtype=np.float64), (5, 1))
    arm_before = rows[:, :3].copy()
    grip.update(rows, slice(FINGER_JOINTS[0], FINGER_JOINTS[-1] + 1))
    followed = grip.level
    grip.level = level
    grip.follow_load(force)
    assert grip.level == followed  # the same load step as the array path
    want = grip.targets(grip.base, hits)
    fingers = list(FINGER_JOINTS)
    for row in rows:
        assert row[fingers].tobytes() == want[fingers].tobytes()
    assert rows[:, :3].tobytes() == arm_before.tobytes()
    # A list of digit columns writes the same.
    grip.level = level
    other = np.tile(np.arange(9, dtype=np.float64), (2, 1))
    grip.update(other, fingers)
    assert other[:, fingers].tobytes() == rows[:2, fingers].tobytes()


def test_pad_hits_are_copies_that_outlive_the_step(case) -> None:
    run = _grasped(case)
    _, _, hits = run.grip.pad_state()
    assert hits[0] is not None
    point = hits[0][0]
    kept = point.copy()
    for _ in range(5):
        mujoco.mj_step(run.m, run.d)
    assert point.tobytes() == kept.tobytes()
    assert not np.shares_memory(point, run.d.contact.pos)


def test_grip_base_is_a_copy(case) -> None:
    run = _grasped(case)
    grip = run.grip
    base = grip.base.copy()
    given = base.copy()
    grip.base = given
    given[:] = 0.0
    assert grip.base.tobytes() == base.tobytes()
    hits = grip.pad_state()[2]
    assert grip.targets(grip.base, hits).tobytes() == grip._targets(base, hits).tobytes()


def test_phase_functions_are_the_replays_phases(case) -> None:
    """Running :func:`replay_close.close` and :func:`replay_transport.transport` on a
    replay records what :func:`replay` records, phase by phase."""
    scene, traj = case
    run = _Replay(scene, traj, ReplayParams())
    run.reach()
    close_end = close(run)
    assert run.phase == CLOSE
    transport_end = transport(run)
    assert run.phase == TRANSPORT
    mine = run.finish(close_end, transport_end)
    ref = replay(scene, traj)
    for name in ("time", "phase", "qpos", "qvel", "target", "object_pos", "pad_force"):
        assert getattr(mine, name).tobytes() == getattr(ref, name).tobytes(), name
    assert mine.contacts == ref.contacts
    assert (mine.close_end, mine.transport_end) == (ref.close_end, ref.transport_end)


def test_slower_control_rate_runs_the_general_transport_loop(case) -> None:
    """Two physics steps a control period: the transport drives through
    :meth:`_Replay.drive` (not the one-step loop) and still records every sample."""
    scene, traj = case
    rec = replay(scene, traj, ReplayParams(control_rate=250.0, grip_rate=50.0))
    assert (np.diff(rec.time) > 0).all()
    assert np.allclose(np.diff(rec.time), 1.0 / rec.sample_rate)
    assert (rec.phase == TRANSPORT).sum() >= round(0.6 * rec.sample_rate) - 1


def test_normal_forces_decode_as_mj_contact_force(case) -> None:
    """The logged constraint forces decode into each contact's normal force with
    ``mj_contactForce``'s bits, for a log of one cone size and of mixed sizes."""
    run = _grasped(case)
    m, d = run.m, run.d
    n = d.ncon
    assert n >= 2
    out = np.zeros(6)
    want = []
    for i in range(n):
        mujoco.mj_contactForce(m, d, i, out)
        want.append(out[0])
    efc = np.array(d.efc_force)
    adr = np.array(d.contact.efc_address, dtype=np.int64)
    dim = np.array(d.contact.dim, dtype=np.int32)
    pyramidal = m.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
    got = normal_forces(efc, adr, dim, pyramidal)
    assert got.tobytes() == np.array(want).tobytes()
    # One contact without rows and one frictionless (one row) among the rest: the padded sum.
    adr2 = adr.copy()
    adr2[0] = -1
    dim2 = dim.copy()
    dim2[1] = 1
    mixed = normal_forces(efc, adr2, dim2, pyramidal)
    assert mixed[0] == 0.0 and mixed[1] == efc[adr[1]]
    assert mixed[2:].tobytes() == got[2:].tobytes()


def test_pad_contacts_sum_in_contact_order(case) -> None:
    """Per sample and pad: touching where a phalanx contact with the object has distance
    <= 0, the force the sum of those contacts' forces from 0 in contact order."""
    scene, traj = case
    rec = replay(scene, traj)
    log = rec.contacts
    run = _grasped(case)
    obj = scene.object_geom
    pad_of = run.grip.pad_of
    touch, force = pad_contacts(log.start, log.geom, log.dist, log.force, obj, pad_of)
    want_t = np.zeros_like(touch)
    want_f = np.zeros_like(force)
    for s in range(len(log.start) - 1):
        for c in range(int(log.start[s]), int(log.start[s + 1])):
            g1, g2 = (int(g) for g in log.geom[c])
            other = g2 if g1 == obj else g1 if g2 == obj else -1
            k = pad_of[other] if other >= 0 else -1
            if k >= 0 and log.dist[c] <= 0:
                want_t[s, k] = True
                want_f[s, k] = want_f[s, k] + log.force[c]
    assert touch.any() and (touch == want_t).all()
    assert force.tobytes() == want_f.tobytes()
    assert rec.pad_force.tobytes() == force.tobytes()
