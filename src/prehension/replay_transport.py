"""The replay's transport: the grasp point moves by the transport displacement, turned
away from obstacles where need be, with the hand's orientation kept, then holds
(criteria: docs/model.md).

The arm's targets follow the main-movement profile (eq. 15) from the grasp posture to the
arm goal (:func:`prehension.transport_shift.arm_shift`), fed forward as in the reach; every
grip period the grip controller reads the contacts, follows the load and rewrites the
digits' targets for the period's control steps, which then run from one loop that records
every sample period.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from prehension.model import ARM_JOINTS, FINGER_JOINTS
from prehension.movement import main_fraction
from prehension.record import TRANSPORT

if TYPE_CHECKING:  # pragma: no cover - typing only
    from prehension.simulate import _Replay


def clear_direction(run: _Replay, disp: NDArray[np.float64]) -> NDArray[np.float64]:
    """The transport displacement, turned and if need be shortened so that nothing hits
    an obstacle.

    Tries ``disp`` rotated by 0, +-45, +-90, +-135 and 180 degrees, at its full length,
    then at 60 %, 30 % and 15 % of it, and keeps the first whose movement keeps the arm
    and the object 5 mm from every obstacle (or, where the grasp already holds something
    closer, no closer than it is now), asking MuJoCo's collision pass (geom margins
    widened on a copy) at five points along it; a displacement the joint limits keep the
    hand from making (short by more than 5 mm) is skipped; if none does, the one whose
    closest approach is farthest.  Without obstacles: the first the joint limits let the
    hand make (``disp`` itself where none does).
    """
    obstacles = np.asarray(run.scene.obstacle_geoms)
    if not np.any(disp):
        return disp
    if not len(obstacles):
        # Nothing to hit: the first turn and length the joint limits let the hand make.
        for scale in (1.0, 0.6, 0.3, 0.15):
            for turn in np.radians([0, 45, -45, 90, -90, 135, -135, 180]):
                c, s_ = np.cos(turn), np.sin(turn)
                step = scale * np.array([c * disp[0] - s_ * disp[1], s_ * disp[0] + c * disp[1]])
                if run._shift(run.ctrl, step)[1] <= 0.005:
                    return step
        return disp
    prepared = run._prepared
    m = prepared.probe  # geom margins widened, sleep off: shared by the replays of the scene
    probe = prepared.take_probe()
    try:
        return _clear_among(run, disp, obstacles, m, probe)
    finally:
        prepared.spare_probes.append(probe)


def _clear_among(
    run: _Replay,
    disp: NDArray[np.float64],
    obstacles: NDArray[np.int64],
    m: mujoco.MjModel,
    probe: mujoco.MjData,
) -> NDArray[np.float64]:
    """:func:`clear_direction` among ``obstacles``, asking the probe model ``m`` with its
    data ``probe``."""
    adr = run.scene.object_qpos_adr
    here = run.d.qpos[adr : adr + 2].copy()
    arm = list(ARM_JOINTS)
    start = run.ctrl.copy()

    def gap_at(q_arm: NDArray[np.float64], obj: NDArray[np.float64]) -> float:
        probe.qpos[:] = run.d.qpos
        probe.qpos[run.qadr[arm]] = q_arm
        probe.qpos[adr : adr + 2] = obj
        mujoco.mj_kinematics(m, probe)
        mujoco.mj_collision(m, probe)
        g = probe.contact.geom[: probe.ncon]
        near = np.isin(g, obstacles).any(axis=1)
        return float(probe.contact.dist[: probe.ncon][near].min()) if near.any() else np.inf

    need = min(0.005, max(0.0, gap_at(run.d.qpos[run.qadr[arm]], here) - 0.0005))
    best, best_gap = disp, -np.inf
    for scale in (1.0, 0.6, 0.3, 0.15):
        for turn in np.radians([0, 45, -45, 90, -90, 135, -135, 180]):
            c, s_ = np.cos(turn), np.sin(turn)
            step = scale * np.array([c * disp[0] - s_ * disp[1], s_ * disp[0] + c * disp[1]])
            goal = run._arm_shift(start, step)
            q = start.copy()
            q[arm] = goal
            moved = run._grasp_point(q) - run._grasp_point(start)
            if np.linalg.norm(moved - step) > 0.005:
                continue  # the joint limits stop the hand short of this displacement
            gap = min(
                gap_at(start[arm] + min(f, 1.0) * (goal - start[arm]), here + f * step)
                for f in (0.25, 0.5, 0.75, 1.0, 1.2)
            )
            if gap >= need:
                return step
            if gap > best_gap:
                best, best_gap = step, gap
    return best


def transport(run: _Replay) -> float:
    """Move the grasp point of ``run`` by the transport displacement, then hold.

    Returns:
        The simulated time at the end of the hold [s].
    """
    p, m, d = run.p, run.m, run.d
    run.phase = TRANSPORT
    cs = run.control_steps
    dt = cs * p.timestep
    start = run.ctrl.copy()
    goal = start.copy()
    disp = clear_direction(run, np.asarray(p.transport_displacement))
    if np.linalg.norm(disp) > 0:
        goal[list(ARM_JOINTS)] = run._arm_shift(start, disp)
    n_move = max(1, round(p.transport_duration / dt))
    arm = list(ARM_JOINTS)
    delta = goal[arm] - start[arm]
    f, fd, _ = main_fraction((np.arange(n_move) + 0.5) / n_move)
    ctrls = np.tile(start, (n_move, 1))
    ctrls[:, arm] += f[:, None] * delta
    if p.feedforward != "none":
        ctrls[:, arm] += fd[:, None] * (run.kv[arm] * delta / p.transport_duration / run.kp[arm])
    # The digits' targets (a slice where they are contiguous, as in Table 1's order).
    lo_f, hi_f = FINGER_JOINTS[0], FINGER_JOINTS[-1] + 1
    contiguous = list(FINGER_JOINTS) == list(range(lo_f, hi_f))
    fingers: list[int] | slice = slice(lo_f, hi_f) if contiguous else list(FINGER_JOINTS)
    gp, ss = run.grip_periods, run.sample_steps
    update = run.grip.update
    if cs == 1:
        # One physics step a control period (the default rates): the drive loop inline.
        view, record, step, mj_step = run._ctrl_view, run.log.record, run.step, mujoco.mj_step
        for j in range(0, n_move, gp):
            # Every grip period the grip follows the contacts as the object shifts in the
            # hand, and rises with the load (GripController.follow_load); the arm's
            # targets change every control period.
            rows = ctrls[j : j + gp]
            update(rows, fingers)
            for ctrl in rows:
                view[:] = ctrl
                if step % ss == 0:
                    record(ctrl, TRANSPORT)
                mj_step(m, d)
                step += 1
        run.step = step
        run.ctrl = ctrls[-1]
    else:
        for j in range(0, n_move, gp):
            update(ctrls[j : j + gp], fingers)
            run.drive(ctrls[j : j + gp])
    n_hold = round(p.hold_duration / dt)
    for j in range(0, n_hold, gp):
        update(goal[None], fingers)
        run._set_ctrl(goal)
        run.run_steps(min(gp, n_hold - j) * cs)
    return float(d.time)


__all__ = ["clear_direction", "transport"]
