"""The reach stepped inside MuJoCo records what the step-by-step loop records, bit for bit;
a reach that touches something at a sample falls back to the loop; the lean grip
controller and transport kinematics give the NumPy formulas' bits."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from prehension.grip_control import DIGIT_CHAINS
from prehension.model import FINGER_JOINTS
from prehension.movement import Trajectory
from prehension.planner import Planner, PlannerParams
from prehension.record import Record
from prehension.replay_rollout import available
from prehension.scene import Cylinder, Scene, compose, default_scene_spec
from prehension.simulate import ReplayParams, _Replay, replay

pytestmark = pytest.mark.skipif(not available(), reason="needs mujoco.batch (MuJoCo 4)")

_ARRAYS = (
    "time",
    "phase",
    "qpos",
    "qvel",
    "target",
    "object_pos",
    "object_quat",
    "pad_contact",
    "pad_force",
)


def _same(a: Record, b: Record) -> None:
    for name in _ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), name
    assert a.sites.keys() == b.sites.keys()
    for k in a.sites:
        assert a.sites[k].tobytes() == b.sites[k].tobytes(), k
    assert a.contacts == b.contacts and len(a.contacts) == len(a.time)
    ca, cb = a.contacts, b.contacts
    for name in ("start", "geom", "dist", "force"):
        assert getattr(ca, name).tobytes() == getattr(cb, name).tobytes(), name
    assert (a.close_end, a.transport_end, a.warnings) == (b.close_end, b.transport_end, b.warnings)


def _scenes() -> dict[str, Scene]:
    return {
        "default": compose(default_scene_spec()),
        "fig11": compose(
            Cylinder(pos=(0.0, 0.5), diameter=0.04), [Cylinder(pos=(-0.04, 0.40), diameter=0.024)]
        ),
    }


@pytest.fixture(scope="module")
def plans() -> dict[str, tuple[Scene, Trajectory]]:
    out = {}
    for name, scene in _scenes().items():
        plan = Planner(PlannerParams(), rng=np.random.default_rng(3)).plan(scene)
        assert plan.feasible, plan.reason
        out[name] = (scene, plan.trajectory)
    return out


@pytest.mark.parametrize("name", ["default", "fig11"])
def test_the_reach_inside_mujoco_records_the_loops_samples(plans, name: str) -> None:
    scene, traj = plans[name]
    inside = _Replay(scene, traj, ReplayParams())
    loop = _Replay(scene, traj, ReplayParams(rollout=False))
    inside.reach()
    loop.reach()
    # The batch stepped this reach (a clean one), and left the replay where the loop does.
    assert inside.step == loop.step == round(traj.duration / 0.002)
    n = loop.log.n
    assert inside.log.n == n and inside.log.nc == loop.log.nc == 0
    for field in ("state", "target", "sites", "phase"):
        a, b = getattr(inside.log, field)[:n], getattr(loop.log, field)[:n]
        assert a.tobytes() == b.tobytes(), field
    for field in ("qpos", "qvel", "qacc_warmstart", "tree_asleep", "site_xpos", "ctrl"):
        a, b = getattr(inside.d, field), getattr(loop.d, field)
        assert a.tobytes() == b.tobytes(), field
    assert inside.d.time == loop.d.time and inside.d.ncon == loop.d.ncon
    # And the whole replay after it is the same, bit for bit.
    _same(replay(scene, traj), replay(scene, traj, ReplayParams(rollout=False)))


def test_a_reach_that_touches_at_a_sample_is_stepped_by_the_loop(plans) -> None:
    """Digits flexed past the object's width: the pads press into it before the reach
    ends, so samples hold contacts the batch does not report; the replay steps the reach
    itself and records them."""
    scene, traj = plans["default"]
    goal = np.array(traj.goal)
    goal[list(FINGER_JOINTS)] += 0.35  # each digit flexes (closes) 20 degrees further
    pressing = Trajectory.direct(traj.start, goal, traj.movement_time, traj.seconds_per_unit)
    run = _Replay(scene, pressing, ReplayParams())
    n = round(pressing.duration / 0.002)
    tm = np.arange(n) * 0.002 + 0.001
    targets = run.feedforward(pressing.position(tm), pressing.velocity(tm), None)
    assert not run._drive_inside(targets)
    assert run.log.n == 0 and run.step == 0 and run.d.time == 0.0  # untouched
    a = replay(scene, pressing)
    b = replay(scene, pressing, ReplayParams(rollout=False))
    assert a.contacts.start[np.flatnonzero(a.reach)[-1]] > 0  # the reach did touch
    _same(a, b)


def test_grip_targets_are_the_numpy_formulas_bits(plans) -> None:
    """The controller's plain-float targets equal ``base + (J_x u_x f + J_y u_y f) / kp``
    evaluated with NumPy arrays, bit for bit, with and without contacts."""
    scene, traj = plans["default"]
    run = _Replay(scene, traj, ReplayParams())
    run.reach()
    run.close()
    grip = run.grip
    _, _, hits = grip.pad_state()
    assert hits[0] is not None and hits[1] is not None
    jac = np.zeros((3, run.m.nv))
    for case in (hits, (None, hits[1]), (None, None)):
        want = grip.base.copy()
        f = grip.grip_force * grip.level
        for k, chain in enumerate(DIGIT_CHAINS):
            idx = list(chain)
            hit = case[k]
            if hit is None:
                mujoco.mj_jacSite(run.m, run.d, jac, None, run.pad_sites[k])
                ux, uy = (float(grip.line[0]), float(grip.line[1]))
                if k:
                    ux, uy = -ux, -uy
            else:
                point, normal, body = hit
                ux, uy = float(normal[0]), float(normal[1])
                norm = max(math.sqrt(ux * ux + uy * uy), 1e-9)
                ux, uy = ux / norm, uy / norm
                mujoco.mj_jac(run.m, run.d, jac, None, point, body)
            dofs = run.vadr[idx]
            tau = jac[0, dofs] * (f * ux) + jac[1, dofs] * (f * uy)
            want[idx] = grip.base[idx] + tau / run.kp[idx]
        got = grip.targets(grip.base, case)
        assert got.tobytes() == want.tobytes()


def test_rollout_setting_is_checked() -> None:
    from prehension.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="rollout"):
        ReplayParams(rollout=1)  # type: ignore[arg-type]
