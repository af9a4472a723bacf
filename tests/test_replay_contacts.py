"""The fixed views of MuJoCo's contact array give ``d.contact``'s fields, bytes for bytes."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from prehension.planner import Planner, PlannerParams
from prehension.replay_contacts import ContactViews, contact_views
from prehension.replay_log import ReplayLog
from prehension.scene import compose, default_scene_spec
from prehension.simulate import ReplayParams, _Replay

_FIELDS = ("dist", "pos", "frame", "dim", "geom", "efc_address")


@pytest.fixture(scope="module")
def grasped() -> _Replay:
    scene = compose(default_scene_spec())
    plan = Planner(PlannerParams(), rng=np.random.default_rng(3)).plan(scene)
    assert plan.feasible, plan.reason
    run = _Replay(scene, plan.trajectory, ReplayParams())
    run.reach()
    run.close()
    return run


def test_views_follow_the_contacts_step_by_step(grasped: _Replay) -> None:
    """Sliced to ``d.ncon``, each view holds ``d.contact``'s field after every step (as the
    contacts come and go), and the byte rows decode to the same fields."""
    run = grasped
    m, d = run.m, mujoco.MjData(run.m)
    mujoco.mj_copyData(d, m, run.d)
    assert d.ncon >= 2
    views = contact_views(d)
    assert isinstance(views, ContactViews)
    counts = set()
    for _ in range(60):
        mujoco.mj_step(m, d)
        n = d.ncon
        counts.add(n)
        for name in _FIELDS:
            want = getattr(d.contact, name)
            assert getattr(views, name)[:n].tobytes() == np.ascontiguousarray(want).tobytes()
            assert views.field(views.rows[:n].copy(), name).tobytes() == want.tobytes()
        assert views.still_valid(d)
    assert len(counts) > 1 or min(counts) > 0


def test_no_views_without_a_contact() -> None:
    m = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><geom type='plane' size='1 1 1'/>"
        "<body pos='0 0 0.5'><freejoint/><geom size='0.1'/></body></worldbody></mujoco>"
    )
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert d.ncon == 0 and contact_views(d) is None
    with pytest.raises(ValueError, match="need a contact"):
        ContactViews(d)


def test_log_contacts_are_the_per_sample_reads(grasped: _Replay) -> None:
    """A log fed sample by sample holds each sample's ``d.contact`` geoms and distances, in
    order, whatever the number of contacts (its byte rows grow past their first size)."""
    run = grasped
    m, d = run.m, mujoco.MjData(run.m)
    mujoco.mj_copyData(d, m, run.d)
    log = ReplayLog(m, d, 2)  # room for 8 contacts at first: it has to grow
    geoms, dists = [], []
    for _ in range(40):
        mujoco.mj_step(m, d)
        log.record(np.zeros(9), 2)
        geoms.append(np.array(d.contact.geom))
        dists.append(np.array(d.contact.dist))
    start, geom, dist, force = log.contacts()
    assert start.tolist() == np.concatenate([[0], np.cumsum([len(g) for g in geoms])]).tolist()
    assert geom.dtype == np.int32 and geom.tobytes() == np.concatenate(geoms).tobytes()
    assert dist.tobytes() == np.concatenate(dists).tobytes()
    assert force.shape == dist.shape and np.all(force >= 0)
