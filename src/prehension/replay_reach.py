"""The replay's reach: the planned movement's targets, fed forward, driven inside MuJoCo
where that records the same samples (:mod:`prehension.replay_rollout`), step by step
otherwise (criteria: docs/model.md).

A position servo ``kp (ctrl - q) - kv qdot`` lags a moving target by about ``kv/kp qdot``; the
feed-forward (:attr:`ReplayParams.feedforward`) commands ``q(t) + (kv qdot(t) + tau(t)) / kp``,
with ``tau`` the inverse dynamics of the planned movement (``"inverse_dynamics"``) or zero
(``"lead"``).  Targets apply over a control period and are evaluated at its middle.
"""

from __future__ import annotations

import copy
import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from prehension.errors import InvalidInputError
from prehension.replay_rollout import drive_free

if TYPE_CHECKING:  # pragma: no cover - typing only
    from prehension.simulate import _Replay


def reach(run: _Replay) -> None:
    """Drive ``run``'s planned trajectory, feed-forward as configured: inside MuJoCo where
    that records the same samples (:func:`drive_inside`), else step by step."""
    p, traj = run.p, run.traj
    cs = run.control_steps
    n_ctrl = math.ceil(round(traj.duration / p.timestep) / cs)
    t = np.arange(n_ctrl) * cs * p.timestep
    # Targets apply over the control period [t, t + cs dt]: evaluate at its middle.
    tm = t + 0.5 * cs * p.timestep
    # (The accelerations only where the inverse dynamics need them.)
    qdd = traj.acceleration(tm) if p.feedforward == "inverse_dynamics" else None
    targets = feedforward(run, traj.position(tm), traj.velocity(tm), qdd)
    if not (p.rollout and drive_inside(run, targets)):
        run.drive(targets)


def drive_inside(run: _Replay, ctrls: NDArray[np.float64]) -> bool:
    """:meth:`_Replay.drive` of ``ctrls`` from the replay's start inside MuJoCo, where
    that records the same samples (:func:`replay_rollout.drive_free`); False: nothing
    done."""
    d = run.d
    if run.step % run.sample_steps or np.asarray(d.warning.number).any():
        return False
    loop = run._prepared.take_loop()
    if loop is None:
        return False
    cs = run.control_steps
    try:
        if not loop.start(run.m, d, run.qadr, run.traj.start):
            return False
        if not drive_free(loop, run.m, d, run.log, ctrls, cs, run.sample_steps, run.phase):
            return False
    finally:
        run._prepared.spare_loops.append(loop)
    run.step += len(ctrls) * cs
    run.ctrl = ctrls[-1]
    return True


def feedforward(
    run: _Replay,
    q: NDArray[np.float64],
    qd: NDArray[np.float64],
    qdd: NDArray[np.float64] | None,
) -> NDArray[np.float64]:
    """``run``'s actuator targets, shape (n, 9), for desired angles, velocities, accelerations
    (these needed by ``"inverse_dynamics"`` only)."""
    mode = run.p.feedforward
    if mode == "none":
        return np.asarray(q)
    tau = run.kv * qd
    if mode == "inverse_dynamics":
        if qdd is None:
            raise InvalidInputError("qdd", "the inverse dynamics need the accelerations")
        # The servo supplies the free-space torques only: joint limits and contacts are
        # left out of the inverse dynamics (a target at a limit would ask for the limit's
        # constraint force otherwise).
        mi = copy.copy(run.m)
        mi.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        dd = mujoco.MjData(mi)
        dd.qpos[:] = run.d.qpos
        tau = tau + np.array(
            [_inverse(run, mi, dd, qi, qdi, qddi) for qi, qdi, qddi in zip(q, qd, qdd, strict=True)]
        )
    return np.asarray(q + tau / run.kp)


def _inverse(
    run: _Replay,
    mi: mujoco.MjModel,
    dd: mujoco.MjData,
    q: NDArray[np.float64],
    qd: NDArray[np.float64],
    qdd: NDArray[np.float64],
) -> NDArray[np.float64]:
    dd.qpos[run.qadr] = q
    dd.qvel[:] = 0.0
    dd.qvel[run.vadr] = qd
    dd.qacc[:] = 0.0
    dd.qacc[run.vadr] = qdd
    mujoco.mj_inverse(mi, dd)
    return np.array(dd.qfrc_inverse[run.vadr])


__all__ = ["drive_inside", "feedforward", "reach"]
