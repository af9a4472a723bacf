"""The replay's grip controller and the resting object's sleep: the one-pass contact reading
agrees with MuJoCo's per-contact answers, the grip rate and sleep keep the grasp physical."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from prehension.errors import InvalidInputError
from prehension.measures import physics_summary
from prehension.model import PAD_BODIES
from prehension.movement import Trajectory
from prehension.planner import Planner, PlannerParams
from prehension.record import CLOSE, REACH, TRANSPORT, Record
from prehension.scene import Cylinder, Scene, compose, default_scene_spec
from prehension.simulate import ReplayParams, _Replay, replay


@pytest.fixture(scope="module")
def case() -> tuple[Scene, Trajectory]:
    scene = compose(default_scene_spec())
    plan = Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(scene)
    assert plan.feasible, plan.reason
    return scene, plan.trajectory


def _pads_one_by_one(run: _Replay) -> tuple[np.ndarray, np.ndarray, list[object]]:
    """The pads on the object read contact by contact through MuJoCo's structs."""
    m, d = run.m, run.d
    touch = np.zeros(2, dtype=bool)
    force = np.zeros(2)
    hits: list[object] = [None, None]
    deepest = [math.inf, math.inf]
    out = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        g1, g2 = int(c.geom1), int(c.geom2)
        if run.obj not in (g1, g2):
            continue
        other = g2 if g1 == run.obj else g1
        for k in range(2):
            if other not in run.pad_geoms[k]:
                continue
            if c.dist <= 0:
                touch[k] = True
                mujoco.mj_contactForce(m, d, i, out)
                force[k] += out[0]
            if c.dist <= 1e-4 and c.dist < deepest[k]:
                deepest[k] = float(c.dist)
                normal = np.array(c.frame[:3]) * (-1.0 if g1 == run.obj else 1.0)
                hits[k] = (np.array(c.pos), normal, int(m.geom_bodyid[other]))
    return touch, force, hits


def test_pad_state_reads_every_contact_as_mujoco_does(case: tuple[Scene, Trajectory]) -> None:
    scene, traj = case
    run = _Replay(scene, traj, ReplayParams())
    run.reach()
    assert run.grip.touching() == _pads_one_by_one(run)[0].tolist() == [False, False]
    run.close()
    checked = touching = 0
    # Step on through the transport's first half, comparing at every step.
    for _ in range(120):
        run.run_steps(1)
        touch, force, hits = run.pad_state()
        ref_touch, ref_force, ref_hits = _pads_one_by_one(run)
        np.testing.assert_array_equal(touch, ref_touch)
        assert run.grip.touching() == touch.tolist()
        np.testing.assert_array_equal(force, ref_force)
        for hit, ref in zip(hits, ref_hits, strict=True):
            assert (hit is None) == (ref is None)
            if hit is not None and ref is not None:
                np.testing.assert_array_equal(hit[0], ref[0])  # type: ignore[index]
                np.testing.assert_array_equal(hit[1], ref[1])  # type: ignore[index]
                assert hit[2] == ref[2]  # type: ignore[index]
        checked += 1
        touching += int(touch.all())
    assert checked == 120 and touching > 100  # the pads held the object while we looked


def test_recorded_pad_forces_are_the_logged_contact_forces(
    case: tuple[Scene, Trajectory],
) -> None:
    # Each pad's recorded force is the sum of the normal forces the contact log holds for
    # that pad's phalanx touching the object at that sample.
    scene, traj = case
    rec = replay(scene, traj)
    m = scene.model
    obj = m.geom(scene.object_geom).name
    pad_geoms = [
        {m.geom(g).name for g in range(m.ngeom) if m.geom_bodyid[g] == m.body(b).id}
        for b in PAD_BODIES
    ]
    assert len(rec.contacts) == len(rec.time)
    for i in np.flatnonzero(rec.phase != REACH):
        forces = [0.0, 0.0]
        touch = [False, False]
        for c in rec.contacts[int(i)]:
            if c.dist > 0 or obj not in (c.geom1, c.geom2):
                continue
            other = c.geom2 if c.geom1 == obj else c.geom1
            for k in range(2):
                if other in pad_geoms[k]:
                    forces[k] += c.force
                    touch[k] = True
        np.testing.assert_array_equal(rec.pad_force[int(i)], forces)
        np.testing.assert_array_equal(rec.pad_contact[int(i)], touch)


def test_the_grip_delivers_its_force_at_every_grip_rate(case: tuple[Scene, Trajectory]) -> None:
    scene, traj = case
    for rate in (100.0, 250.0, 500.0):
        rec = replay(scene, traj, ReplayParams(grip_rate=rate))
        squeeze = rec.pad_force[np.flatnonzero(rec.phase == CLOSE)[-1]]
        assert (squeeze > 0.95 * 4.0).all() and (squeeze < 1.1 * 4.0).all(), (rate, squeeze)
        trans = np.flatnonzero(rec.phase == TRANSPORT)
        assert rec.pad_contact[trans].all(), rate
        phys = physics_summary(rec)
        assert phys["ok"], (rate, phys)


def test_the_resting_object_sleeps_until_the_hand_touches_it(
    case: tuple[Scene, Trajectory],
) -> None:
    scene, traj = case
    asleep = replay(scene, traj)
    awake = replay(scene, traj, ReplayParams(sleep=False))
    reach = np.flatnonzero(asleep.phase == REACH)

    # Awake, the object rests on the table through contacts from the first step on; asleep
    # (from the first step: it starts asleep where the scene puts it), MuJoCo skips a
    # sleeping body's contacts with the world.
    def on_table(rec: Record) -> list[bool]:
        return [any("table" in (c.geom1, c.geom2) for c in rec.contacts[int(i)]) for i in reach]

    assert all(on_table(awake)[1:])
    first_touch = int(np.flatnonzero(asleep.pad_contact.any(axis=1))[0])
    untouched = reach[reach < first_touch]
    assert not any(on_table(asleep)[: len(untouched)])
    # Until the pads come it stays exactly where the scene put it, asleep; awake, it settles
    # into its soft contact with the table (0.15 mm) in the first 0.1 s and then stays within
    # 0.05 mm.  Either way the grasp holds.
    np.testing.assert_array_equal(
        asleep.object_pos[untouched],
        np.broadcast_to(
            scene.data().qpos[scene.object_qpos_adr : scene.object_qpos_adr + 3],
            (len(untouched), 3),
        ),
    )
    settled = reach[reach >= 25]
    moved = np.abs(awake.object_pos[settled] - awake.object_pos[settled[0]]).max()
    assert moved <= 5e-5
    for rec in (asleep, awake):
        assert physics_summary(rec)["ok"]
    # Once held it is carried: it is awake through the transport.
    trans = np.flatnonzero(asleep.phase == TRANSPORT)
    assert np.linalg.norm(asleep.object_pos[trans[-1]] - asleep.object_pos[trans[0]]) > 0.02


@pytest.mark.parametrize(("pos", "diameter", "seed"), [((0.1, 0.62), 0.041, 7)])
def test_a_grasp_with_the_old_grip_schedule_still_works(
    pos: tuple[float, float], diameter: float, seed: int
) -> None:
    # The grip every control period with the object always awake: what the replay did
    # before the grip rate and sleep existed.
    scene = compose(Cylinder(pos=pos, diameter=diameter))
    plan = Planner(PlannerParams(), rng=np.random.default_rng(seed)).plan(scene)
    assert plan.feasible, plan.reason
    rec = replay(scene, plan.trajectory, ReplayParams(grip_rate=500.0, sleep=False))
    assert physics_summary(rec)["ok"]


def test_bad_grip_rate_and_sleep() -> None:
    with pytest.raises(InvalidInputError, match="grip_rate"):
        ReplayParams(grip_rate=300.0)  # 1/300 s is not a whole number of 2 ms periods
    with pytest.raises(InvalidInputError, match="grip_rate"):
        ReplayParams(grip_rate=1000.0)  # faster than the control rate
    with pytest.raises(InvalidInputError, match="grip_rate"):
        ReplayParams(grip_rate=-1.0)
    with pytest.raises(InvalidInputError, match="sleep"):
        ReplayParams(sleep="yes")  # type: ignore[arg-type]
    assert ReplayParams(grip_rate=125.0).grip_periods == 4


def test_logged_contact_forces_are_mujocos_contact_forces(
    case: tuple[Scene, Trajectory],
) -> None:
    # The log keeps each sample's constraint forces and decodes the normal forces at the
    # end; each must be what mj_contactForce says for that contact at that moment, bit for
    # bit, through the touch, the squeeze and the transport.
    scene, traj = case
    run = _Replay(scene, traj, ReplayParams())
    run.reach()
    close_end = run.close()
    expected: dict[int, list[float]] = {}
    out = np.zeros(6)
    for _ in range(60):
        run.run_steps(1)
        run.record()
        forces = []
        for i in range(run.d.ncon):
            mujoco.mj_contactForce(run.m, run.d, i, out)
            forces.append(float(out[0]))
        expected[run.n - 1] = forces
    rec = run.finish(close_end, float(run.d.time))
    log = rec.contacts
    assert sum(len(f) for f in expected.values()) > 100
    for i, forces in expected.items():
        assert [c.force for c in log[i]] == forces
    assert any(f > 0 for fs in expected.values() for f in fs)
