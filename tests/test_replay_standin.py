"""The replay's stand-ins: the capsule twin of an upright cylinder (the arm meets the same
surface: the same contacts as with the cylinder, state by state) and the table's top plane
(the same contacts as the table's box), each only where that is exact, every other pair of
the collision filter kept, their contacts recorded as the geoms they stand in for."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from prehension.measures import physics_summary
from prehension.movement import Trajectory
from prehension.planner import Planner, PlannerParams
from prehension.record import CLOSE, TRANSPORT
from prehension.scene import Box, Cylinder, Scene, compose
from prehension.simulate import ReplayParams, _Replay, replay


@pytest.fixture(scope="module")
def case() -> tuple[Scene, Trajectory]:
    scene = compose(
        Cylinder(pos=(0.0, 0.5), diameter=0.05), [Cylinder(pos=(-0.04, 0.40), diameter=0.024)]
    )
    plan = Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(scene)
    assert plan.feasible, plan.reason
    return scene, plan.trajectory


def _arm_object_contacts(
    m: mujoco.MjModel, d: mujoco.MjData, arm: frozenset[int], obj: int
) -> dict[int, tuple[float, np.ndarray, np.ndarray]]:
    """Each arm geom's contact with ``obj``: distance [m], point [m], normal from the arm."""
    out = {}
    for c in d.contact[: d.ncon]:
        g1, g2 = int(c.geom1), int(c.geom2)
        if obj not in (g1, g2):
            continue
        other = g2 if g1 == obj else g1
        assert other in arm or m.body_weldid[m.geom_bodyid[other]] == 0, m.geom(other).name
        if other in arm:
            normal = np.array(c.frame[:3]) * (1.0 if g1 == other else -1.0)
            out[other] = (float(c.dist), np.array(c.pos), normal)
    return out


def test_the_twin_gives_the_cylinders_contacts(case: tuple[Scene, Trajectory]) -> None:
    scene, traj = case
    twin_run = _Replay(scene, traj, ReplayParams(sleep=False))
    cyl_run = _Replay(scene, traj, ReplayParams(sleep=False, capsule_stand_in=False))
    assert twin_run.obj != scene.object_geom and cyl_run.obj == scene.object_geom
    rec = replay(scene, traj)
    held = np.flatnonzero((rec.phase == CLOSE) | (rec.phase == TRANSPORT))
    rng = np.random.default_rng(4)
    adr = scene.object_qpos_adr
    arm = scene.arm_geoms
    compared = 0
    for i in rng.choice(held, 240):
        # The recorded state, the digits and the object jittered: contacts near and at the
        # grip, the object tilted by up to 3 degrees.
        q = rec.qpos[i] + rng.normal(0.0, 0.01, 9) * (np.arange(9) >= 3)
        pos = rec.object_pos[i] + np.r_[rng.normal(0.0, 0.002, 2), 0.0]
        axis = rng.normal(size=3) * [1, 1, 0]
        tilt = np.radians(rng.uniform(0.0, 3.0)) / 2
        quat = np.r_[np.cos(tilt), np.sin(tilt) * axis / np.linalg.norm(axis)]
        found, tables = [], []
        for run in (twin_run, cyl_run):
            m, d = run.m, run.d
            d.qpos[scene.arm.qpos_adr] = q
            d.qpos[adr : adr + 3] = pos
            d.qpos[adr + 3 : adr + 7] = quat
            mujoco.mj_kinematics(m, d)
            mujoco.mj_collision(m, d)
            found.append(_arm_object_contacts(m, d, arm, run.obj))
            # The object's other contacts (the table) come from the cylinder in both.
            tables.append(
                sorted(
                    float(c.dist)
                    for c in d.contact[: d.ncon]
                    if scene.object_geom in (int(c.geom1), int(c.geom2))
                    and not {int(c.geom1), int(c.geom2)} & arm
                )
            )
        twin, cyl = found
        assert tables[0] == tables[1]
        for g in set(twin) | set(cyl):
            # A contact that only just starts may be found by one test and not the other.
            if g not in twin or g not in cyl:
                dist = (twin.get(g) or cyl[g])[0]
                assert dist > -1e-6, (m.geom(g).name, dist)
                continue
            # Within a grasp's depths (the pads' soft contacts sink well under 1 mm) the
            # general convex solver's answer for the cylinder and the analytic one for the
            # twin agree to its tolerance; deeper overlaps (which a grasp never reaches) have
            # no unique contact point.
            if cyl[g][0] < -0.002:
                continue
            compared += 1
            np.testing.assert_allclose(twin[g][0], cyl[g][0], atol=2e-6)
            np.testing.assert_allclose(twin[g][1], cyl[g][1], atol=1e-4)
            np.testing.assert_allclose(twin[g][2], cyl[g][2], atol=1e-4)
    assert compared > 120, compared


def test_the_filter_keeps_every_other_pair(case: tuple[Scene, Trajectory]) -> None:
    scene, traj = case
    base = _Replay(scene, traj, ReplayParams(capsule_stand_in=False)).m
    run = _Replay(scene, traj, ReplayParams())
    m, twin, obj = run.m, run.obj, scene.object_geom

    def meets(model: mujoco.MjModel, a: int, b: int) -> bool:
        ct, ca = model.geom_contype, model.geom_conaffinity
        return bool(ct[a] & ca[b] or ct[b] & ca[a])

    for g in range(m.ngeom):
        if g in (obj, twin):
            continue
        if g in scene.arm_geoms:
            assert meets(m, g, twin) and not meets(m, g, obj), m.geom(g).name
        else:
            assert not meets(m, g, twin), m.geom(g).name
            assert meets(m, g, obj) == meets(base, g, obj), m.geom(g).name
        for h in range(g + 1, m.ngeom):
            if h not in (obj, twin):
                assert meets(m, g, h) == meets(base, g, h), (m.geom(g).name, m.geom(h).name)
    assert meets(m, obj, m.geom("table_top").id) and meets(m, obj, scene.obstacle_geoms[0])
    assert meets(m, obj, m.geom("trunk").id)
    # The scene's own model is untouched: the twin collides with nothing there.
    sm = scene.model
    assert sm.geom_contype[twin] == 0 and sm.geom_conaffinity[twin] == 0


@pytest.mark.parametrize(
    "target",
    [
        Cylinder(pos=(0.0, 0.5), diameter=0.05, height=0.06),  # below the upper arm's top
        Box(pos=(0.0, 0.5), size=(0.05, 0.05, 0.09)),
    ],
)
def test_no_twin_where_it_would_not_be_exact(target: Cylinder | Box) -> None:
    scene = compose(target)
    traj = Trajectory.direct(scene.start, scene.start)
    assert _Replay(scene, traj, ReplayParams()).obj == scene.object_geom


def test_the_grasp_is_the_same_through_the_twin(case: tuple[Scene, Trajectory]) -> None:
    scene, traj = case
    twin = replay(scene, traj)
    cyl = replay(scene, traj, ReplayParams(capsule_stand_in=False))
    for rec in (twin, cyl):
        assert physics_summary(rec)["ok"]
    assert np.abs(twin.object_pos[-1] - cyl.object_pos[-1]).max() < 5e-4
    assert np.abs(twin.pad_force[-1] - cyl.pad_force[-1]).max() < 0.1


def _table_contacts(run: _Replay, scene: Scene, qpos: np.ndarray) -> list[tuple[float, ...]]:
    m, d = run.m, run.d
    d.qpos[:] = qpos
    mujoco.mj_kinematics(m, d)
    mujoco.mj_collision(m, d)
    table = {m.geom("table").id, m.geom("table_top").id}
    return sorted(
        (round(float(c.dist), 9), *np.round(c.pos, 7), *np.round(np.abs(c.frame[:3]), 7))
        for c in d.contact[: d.ncon]
        if table & {int(c.geom1), int(c.geom2)}
    )


def test_the_table_plane_gives_the_boxs_contacts() -> None:
    # A box on the table touches it with its bottom face: the plane through the table's top
    # gives the same contacts as the table's box, state by state, the object tipped a little
    # and sunk into the table.
    scene = compose(Box(pos=(0.05, 0.45), size=(0.04, 0.06, 0.08), yaw=0.3))
    traj = Trajectory.direct(scene.start, scene.start)
    plane = _Replay(scene, traj, ReplayParams(sleep=False))
    box = _Replay(scene, traj, ReplayParams(sleep=False, table_plane=False))
    assert plane.m.geom_contype[plane.m.geom("table").id] == 0
    rng = np.random.default_rng(2)
    adr = scene.object_qpos_adr
    q0 = plane.d.qpos.copy()
    found = 0
    for _ in range(50):
        q = q0.copy()
        q[adr : adr + 3] += (*rng.normal(0.0, 0.02, 2), -rng.uniform(0.0, 5e-4))
        tilt = np.radians(rng.uniform(0.0, 2.0)) / 2
        axis = rng.normal(size=3) * [1, 1, 0]
        turn = np.r_[np.cos(tilt), np.sin(tilt) * axis / np.linalg.norm(axis)]
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, turn, q0[adr + 3 : adr + 7])
        q[adr + 3 : adr + 7] = quat
        a, b = _table_contacts(plane, scene, q), _table_contacts(box, scene, q)
        np.testing.assert_allclose(np.array(a), np.array(b), atol=1e-6)
        found += len(a)
    assert found >= 50


def test_the_table_plane_only_away_from_the_edge() -> None:
    # Where the transport (and a margin) could carry the object off the top face, the box
    # stays: 10 cm from the far edge never, 20 cm from it for the 5 cm transport only.
    near = compose(Cylinder(pos=(0.0, 0.5), diameter=0.05))
    middle = compose(Cylinder(pos=(0.0, 0.6), diameter=0.05))
    edge = compose(Cylinder(pos=(0.5, 0.7), diameter=0.05))
    short, long = ReplayParams(), ReplayParams(transport_displacement=(0.0, -0.15))
    for scene, params, used in (
        (near, long, True),
        (middle, short, True),
        (middle, long, False),
        (edge, short, False),
    ):
        run = _Replay(scene, Trajectory.direct(scene.start, scene.start), params)
        m = run.m
        plane, table = m.geom("table_top").id, m.geom("table").id
        assert (plane in run._recorded_as) == used
        assert bool(m.geom_contype[plane]) == used and bool(m.geom_contype[table]) != used


def test_contacts_with_the_plane_are_recorded_as_the_tables(
    case: tuple[Scene, Trajectory],
) -> None:
    scene, traj = case
    rec = replay(scene, traj)
    names = {n for i in range(len(rec.time)) for c in rec.contacts[i] for n in (c.geom1, c.geom2)}
    assert "table" in names and "table_top" not in names and "object_capsule" not in names


def test_the_plane_meets_what_the_box_met(case: tuple[Scene, Trajectory]) -> None:
    scene, traj = case
    m = _Replay(scene, traj, ReplayParams()).m
    base = _Replay(scene, traj, ReplayParams(table_plane=False)).m
    plane, table = m.geom("table_top").id, m.geom("table").id

    def meets(model: mujoco.MjModel, a: int, b: int) -> bool:
        ct, ca = model.geom_contype, model.geom_conaffinity
        return bool(ct[a] & ca[b] or ct[b] & ca[a])

    for g in range(m.ngeom):
        if g not in (plane, table):
            assert meets(m, g, plane) == meets(base, g, table), m.geom(g).name
            assert not meets(m, g, table)
    for field in ("geom_friction", "geom_priority", "geom_solref", "geom_solimp", "geom_condim"):
        np.testing.assert_array_equal(getattr(m, field)[plane], getattr(base, field)[table])
