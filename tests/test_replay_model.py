"""The replay's model copy per scene and setting: shared, the scene's model untouched, and a
data given back and reset replays bit for bit as a new one does."""

from __future__ import annotations

import gc

import mujoco
import numpy as np

from prehension.planner import Planner, PlannerParams
from prehension.replay_model import replay_model
from prehension.scene import compose, default_scene_spec
from prehension.simulate import ReplayParams, _Replay, replay


def test_a_given_back_data_replays_bit_for_bit() -> None:
    scene = compose(default_scene_spec())
    before = (scene.model.opt.enableflags, scene.model.tree_sleep_policy.copy())
    plan = Planner(PlannerParams(), rng=np.random.default_rng(0)).plan(scene)
    assert plan.feasible, plan.reason
    prepared = replay_model(scene, 0.002, True, True, 0.05)
    first = replay(scene, plan.trajectory)
    gc.collect()
    assert len(prepared.spare) == 1  # the first replay gave its data back
    spare = prepared.spare[0]
    second = replay(scene, plan.trajectory)
    # The second replay ran on the first one's data (reset), with the same results.
    assert prepared.spare == [spare]
    for name in ("time", "qpos", "qvel", "target", "object_pos", "object_quat", "pad_force"):
        np.testing.assert_array_equal(getattr(first, name), getattr(second, name), err_msg=name)
    np.testing.assert_array_equal(first.contacts.force, second.contacts.force)
    assert first.warnings == second.warnings
    # One copy per setting; the scene's own model is as it was.
    assert replay_model(scene, 0.002, True, True, 0.05) is prepared
    assert replay_model(scene, 0.002, False, True, 0.05) is not prepared
    assert scene.model.opt.enableflags == before[0]
    np.testing.assert_array_equal(scene.model.tree_sleep_policy, before[1])
    two = [_Replay(scene, plan.trajectory, ReplayParams()) for _ in range(2)]
    assert two[0].d is not two[1].d and two[0].m is two[1].m is prepared.model
    assert isinstance(two[0].d, mujoco.MjData)
