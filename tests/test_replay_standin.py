"""The replay's capsule twin of an upright cylinder: the arm meets the same surface (same
contacts as with the cylinder, state by state), only where that is exact, and every other
pair of the collision filter is kept."""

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
        assert other in arm or m.geom_bodyid[other] == 0, m.geom(other).name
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
    assert meets(m, obj, m.geom("table").id) and meets(m, obj, scene.obstacle_geoms[0])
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
        assert "object_capsule" not in {
            n for c in rec.contacts[len(rec.time) - 1] for n in (c.geom1, c.geom2)
        }
    assert np.abs(twin.object_pos[-1] - cyl.object_pos[-1]).max() < 5e-4
    assert np.abs(twin.pad_force[-1] - cyl.pad_force[-1]).max() < 0.1
