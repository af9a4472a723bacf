"""The replay's contact-free open-loop stretch (the reach) stepped inside MuJoCo.

Through the reach the targets are known beforehand (the planned angles, fed forward), so
MuJoCo can step the whole stretch in one call: a persistent one-simulation
:class:`mujoco.batch.Batch` rolls it out from the replay's start and records, after each
step, the state, the sites and the number of contacts.  The samples it gives are the ones
the step-by-step loop records, bit for bit, as long as no sample sees a contact (the record
keeps every contact, which the batch does not report): where one does, or MuJoCo warns, or
the batch's start is not the replay's own, nothing is kept and the replay steps the stretch
itself.  Where ``mujoco.batch`` is missing (MuJoCo before 4) the replay always does.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from prehension.replay_log import ReplayLog

try:  # MuJoCo 4's batch of simulations; older versions step in Python
    from mujoco import batch as _mjbatch
except ImportError:  # pragma: no cover - depends on the installed MuJoCo
    _mjbatch = None

_INTEGRATION = int(mujoco.mjtState.mjSTATE_INTEGRATION)
_NO_STAGE = int(mujoco.mjtStage.mjSTAGE_NONE)


class OpenLoop:
    """A one-simulation batch of a replay model, reused by the replays that take it.

    Args:
        m: the replay's model (the batch steps a copy of it).
    """

    def __init__(self, m: mujoco.MjModel) -> None:
        assert _mjbatch is not None
        self.batch: Any = _mjbatch.Batch(m, 1, nthread=1, persistent=True)
        self._qpos = self.batch.bind("qpos")
        self._ctrl = self.batch.bind("ctrl")
        self._asleep = self.batch.bind("tree_asleep")
        self._mine = np.empty(mujoco.mj_stateSize(m, _INTEGRATION))

    def start(
        self,
        m: mujoco.MjModel,
        d: mujoco.MjData,
        qadr: NDArray[np.int64],
        posture: NDArray[np.float64],
    ) -> bool:
        """Put the batch's simulation where the replay starts (keyframe 0, the arm at
        ``posture`` and its targets there, forward) and check that it is ``d``'s state,
        sleep included.  Returns whether it is."""
        b = self.batch
        b.reset(keyframe=0, stage=_NO_STAGE)
        self._qpos[0, qadr] = posture
        self._ctrl[0, : len(posture)] = posture
        b.forward()
        mujoco.mj_getState(m, d, self._mine, _INTEGRATION)
        return bool(
            np.array_equal(b.state[0], self._mine)
            and np.array_equal(self._asleep[0], d.tree_asleep)
            and not b.warning[..., 1].any()
        )


def available() -> bool:
    """Whether this MuJoCo has ``mujoco.batch``."""
    return _mjbatch is not None


def drive_free(
    loop: OpenLoop,
    m: mujoco.MjModel,
    d: mujoco.MjData,
    log: ReplayLog,
    ctrls: NDArray[np.float64],
    control_steps: int,
    sample_steps: int,
    phase: int,
) -> bool:
    """Step ``ctrls`` (one row of targets (9,) [rad] a control period) inside MuJoCo from
    the batch's present simulation (:meth:`OpenLoop.start`: ``d``'s state), recording every
    sample period into ``log`` as the replay's own loop does; then ``d`` takes the batch's
    data.

    The replay's step count must be a whole number of sample periods (the first sample is
    recorded here, before the first step).  Returns False, with ``d`` and ``log`` untouched,
    where a sample would hold a contact or MuJoCo warned: step the stretch in Python then.
    """
    b = loop.batch
    cs, ss = control_steps, sample_steps
    n = len(ctrls) * cs
    if n == 0:
        return False
    control = np.repeat(ctrls, cs, axis=0) if cs > 1 else ctrls
    if m.nu != ctrls.shape[1]:
        full = np.tile(np.asarray(d.ctrl), (n, 1))
        full[:, : ctrls.shape[1]] = control
        control = full
    spec = log.spec
    out = b.rollout(n, control[None], record=(spec, "site_xpos", "ncon"))
    if b.warning[..., 1].any():
        return False
    # The samples after the first: at steps ss, 2 ss, ... before the stretch's end (the one
    # at its end is the next stretch's first), each the state after that many steps, with
    # the sites and contacts of the step's forward pass, and the targets about to apply.
    at = np.arange(ss, n, ss) - 1
    if out["ncon"][0, at].any():
        return False
    log.record(ctrls[0], phase)
    log.extend(out[spec][0, at], ctrls[(at + 1) // cs], out["site_xpos"][0, at], phase)
    b.get_data(0, d)
    return True


__all__ = ["OpenLoop", "available", "drive_free"]
