"""The trunk pairs the replay leaves out: proved apart over the joint ranges, the collision
bits re-encoded to exactly the other pairs, and every replay the same bit for bit."""

from __future__ import annotations

import mujoco
import numpy as np

from prehension import replay_pairs
from prehension.planner import Planner, PlannerParams
from prehension.replay_model import replay_model
from prehension.scene import compose, default_scene_spec
from prehension.simulate import ReplayParams, replay


def _meets(m: mujoco.MjModel) -> np.ndarray:
    ct = m.geom_contype.astype(np.int64)
    ca = m.geom_conaffinity.astype(np.int64)
    meets = ((ct[:, None] & ca[None, :]) | (ca[:, None] & ct[None, :])) != 0
    np.fill_diagonal(meets, False)  # (a geom is never tested against itself)
    return meets


def test_only_the_pairs_the_shoulder_keeps_apart_are_left_out() -> None:
    scene = compose(default_scene_spec())
    m = replay_model(scene, 0.002, True, True, 0.05, prune=False).model
    pruned = replay_model(scene, 0.002, True, True, 0.05).model
    trunk = m.geom("trunk").id
    upper, fore, palm = (m.geom(f"{n}_collision").id for n in ("upper_arm", "forearm", "palm"))
    pairs = replay_pairs.never_touching(m, scene)
    assert sorted(pairs) == [(trunk, upper), (trunk, fore)]
    # The palm reaches into the trunk within the ranges (shoulder and elbow at their upper
    # limits), so its pair stays, as do the hand's and the digits'.
    d = mujoco.MjData(m)
    d.qpos[scene.arm.qpos_adr[:3]] = m.jnt_range[:3, 1] * [1.0, 1.0, 0.0]
    mujoco.mj_kinematics(m, d)
    assert mujoco.mj_geomDistance(m, d, trunk, palm, 1.0, None) < 0
    # The re-encoded bits admit every old pair but the two, on the geoms and the bodies.
    want = _meets(m)
    for a, b in pairs:
        want[a, b] = want[b, a] = False
    np.testing.assert_array_equal(_meets(pruned), want)
    for b in range(m.nbody):
        geoms = np.flatnonzero(m.geom_bodyid == b)
        assert pruned.body_contype[b] == np.bitwise_or.reduce(pruned.geom_contype[geoms], initial=0)
    # Nowhere within the ranges do the two come near: random postures, MuJoCo's distance.
    rng = np.random.default_rng(0)
    lo, hi = m.jnt_range[:2, 0], m.jnt_range[:2, 1]
    for q in lo + rng.random((300, 2)) * (hi - lo):
        d.qpos[scene.arm.qpos_adr[:2]] = q
        mujoco.mj_kinematics(m, d)
        for g in (upper, fore):
            assert mujoco.mj_geomDistance(m, d, trunk, g, 1.0, None) > replay_pairs.CLEARANCE


def test_a_budget_too_small_leaves_every_pair_in(monkeypatch) -> None:
    scene = compose(default_scene_spec())
    m = replay_model(scene, 0.002, True, True, 0.05, prune=False).model
    monkeypatch.setattr(replay_pairs, "BUDGET", 1)
    monkeypatch.setattr(replay_pairs, "_PROVED", {})
    assert replay_pairs.never_touching(m, scene) == []
    assert replay_pairs.without_pairs(m, []) is None


def test_the_pruned_replay_is_the_full_ones_bit_for_bit() -> None:
    scene = compose(default_scene_spec())
    plan = Planner(PlannerParams(), rng=np.random.default_rng(3)).plan(scene)
    assert plan.feasible, plan.reason
    a = replay(scene, plan.trajectory)
    b = replay(scene, plan.trajectory, ReplayParams(prune_pairs=False))
    for name in ("time", "qpos", "qvel", "target", "object_pos", "object_quat", "pad_force"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
    for name in ("start", "geom", "dist", "force"):
        assert getattr(a.contacts, name).tobytes() == getattr(b.contacts, name).tobytes(), name
    assert (a.close_end, a.transport_end, a.warnings) == (b.close_end, b.transport_end, b.warnings)
