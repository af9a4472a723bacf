"""Physics replay of a planned grasp: reach, close, transport (criteria: docs/model.md).

The planned :class:`~prehension.movement.Trajectory` is a kinematic plan.  :func:`replay`
drives the arm's position actuators with it in MuJoCo, with gravity on and the object a free
body on the table, in three phases:

1. **reach** (``0 .. T``): every control period the targets are the planned angles.  A
   position servo ``kp (ctrl - q) - kv qdot`` lags a moving target by about ``kv/kp qdot``;
   the feed-forward (:attr:`ReplayParams.feedforward`) removes the lag by commanding
   ``q(t) + (kv qdot(t) + tau(t)) / kp``, with ``tau`` the inverse dynamics of the planned
   movement (``"inverse_dynamics"``) or zero (``"lead"``, i.e. the target ``q(t + kv/kp)`` to
   first order).  Gains are read from the model, never assumed.
2. **close**: each digit's pad moves along the pad line towards the other pad at
   :attr:`ReplayParams.close_speed` (the digit's joints follow the damped pseudo-inverse of the
   pad's planar Jacobian) until that digit's distal phalanx touches the object; it then stops.
   When both touch, the targets of each digit are offset by ``J^T f / kp`` so that each pad
   presses with :attr:`ReplayParams.grip_force` along the pad line: a bounded grip (the
   digit actuators' ``forcerange`` bounds it further).  The grip controller reads the
   contacts and recomputes these offsets at :attr:`ReplayParams.grip_rate`.
3. **transport**: the shoulder, elbow and wrist move the grasp point by
   :attr:`ReplayParams.transport_displacement` keeping the hand's orientation, with the
   main-movement profile (eq. 15) over :attr:`ReplayParams.transport_duration`, then hold
   for :attr:`ReplayParams.hold_duration`; the object slides on the table in the grip.

Until the hand touches it the object rests on the table asleep (:attr:`ReplayParams.sleep`).

Everything :class:`~prehension.record.Record` holds is sampled at
:attr:`ReplayParams.sample_rate`; MuJoCo's warning counters are reported at the end.
"""

from __future__ import annotations

import copy
import math
import time as _time

import mujoco
import numpy as np
from numpy.typing import NDArray

from prehension.errors import InvalidInputError
from prehension.grip_control import (
    DIGIT_CHAINS,
    GRIP_LOAD_GAIN,
    GRIP_LOAD_LIMIT,
    GripController,
    PadHit,
)
from prehension.model import (
    ARM_JOINTS,
    FINGER_JOINTS,
)
from prehension.movement import Trajectory, main_fraction
from prehension.record import CLOSE, REACH, TRANSPORT, ContactLog, Record
from prehension.replay_log import ReplayLog, pad_contacts
from prehension.replay_model import replay_model
from prehension.replay_params import FEEDFORWARDS, Feedforward, ReplayParams
from prehension.replay_rollout import drive_free
from prehension.scene import Scene
from prehension.transport_shift import arm_shift


class _Replay:
    """One replay's mutable state: the model copy, the data and the growing record."""

    def __init__(self, scene: Scene, trajectory: Trajectory, params: ReplayParams) -> None:
        if trajectory.start.size != 9:
            raise InvalidInputError("trajectory", "must move the nine joints of Table 1")
        self.scene = scene
        self.traj = trajectory
        self.p = params
        # The replay's model (shared by the replays of this scene and setting, never
        # changed) and data of its own, reset here.
        carry = math.hypot(*params.transport_displacement) if params.table_plane else None
        prepared = replay_model(
            scene, params.timestep, params.sleep, params.capsule_stand_in, carry
        )
        self._recorded_as = prepared.recorded_as
        self._prepared = prepared
        m = prepared.model
        self.m = m
        self.d = prepared.take_data(self)
        mujoco.mj_resetDataKeyframe(m, self.d, 0)
        self.d.qpos[scene.arm.qpos_adr] = trajectory.start
        self.d.ctrl[:9] = trajectory.start
        # The geom the pads touch on the object: its cylinder, or the cylinder's capsule twin.
        self.obj = prepared.pad_target
        arm = scene.arm
        self.qadr = arm.qpos_adr
        self.vadr = arm.dof_adr
        self.lower, self.upper = arm.lower, arm.upper
        self.kp = np.array(m.actuator_gainprm[:9, 0], dtype=np.float64)
        self.kv = np.array(-m.actuator_biasprm[:9, 2], dtype=np.float64)
        if np.any(self.kp <= 0):
            raise InvalidInputError("scene", "every actuator must be a position servo (kp > 0)")
        names = prepared.names
        self.site_names = names.sites
        self.geom_names = names.geoms
        self.pad_sites = names.pad_sites
        self.pad_geoms = names.pad_geoms
        # The rates in steps (ReplayParams computes them on each ask).
        self.sample_steps = params.sample_steps
        self.control_steps = params.control_steps
        self.grip_periods = params.grip_periods
        self.ctrl = np.array(trajectory.start, dtype=np.float64)
        self.phase = REACH
        self.step = 0
        cap = 16 + int(
            (
                trajectory.duration
                + params.close_duration
                + params.squeeze_duration
                + params.transport_duration
                + params.hold_duration
            )
            * params.sample_rate
            * 1.1
        )
        self.log = ReplayLog(m, self.d, cap)
        self.grip = GripController(
            m,
            self.d,
            self.obj,
            self.pad_geoms,
            self.pad_sites,
            self.vadr,
            self.kp,
            params.grip_force,
            params.grip_rate,
            self.ctrl,
        )
        self._pad_of = self.grip.pad_of
        self._damp = 1e-6 * np.eye(2)  # the damping of the closing steps' least squares
        self._ctrl_view = self.d.ctrl[:9]
        self._shifts: dict[tuple[bytes, bytes], tuple[NDArray[np.float64], float]] = {}

        mujoco.mj_forward(m, self.d)

    # -- stepping and recording -----------------------------------------------------------
    def _set_ctrl(self, ctrl: NDArray[np.float64]) -> None:
        self.ctrl = ctrl
        self.d.ctrl[:9] = ctrl

    def run_steps(self, n: int) -> None:
        """Advance ``n`` physics steps, recording every sample period."""
        ss = self.sample_steps
        m, d, step = self.m, self.d, self.step
        while n > 0:
            r = step % ss
            if r == 0:
                self.log.record(self.ctrl, self.phase)
            k = min(n, ss - r)
            mujoco.mj_step(m, d, k)
            step += k
            n -= k
        self.step = step

    def drive(self, ctrls: NDArray[np.float64]) -> None:
        """Open-loop control: each row of ``ctrls`` (shape (n, 9)) for one control period,
        recording every sample period (:meth:`run_steps` for a whole sequence, in one loop)."""
        if not len(ctrls):
            return
        m, d = self.m, self.d
        cs, ss = self.control_steps, self.sample_steps
        view = self._ctrl_view
        step = self.step
        record, phase, mj_step = self.log.record, self.phase, mujoco.mj_step
        if cs == 1:
            # One physics step per control period (the default rates): the leanest loop.
            for ctrl in ctrls:
                view[:] = ctrl
                if step % ss == 0:
                    record(ctrl, phase)
                mj_step(m, d)
                step += 1
        else:
            for ctrl in ctrls:
                view[:] = ctrl
                n = cs
                while n > 0:
                    r = step % ss
                    if r == 0:
                        record(ctrl, phase)
                    k = min(n, ss - r)
                    mj_step(m, d, k)
                    step += k
                    n -= k
        self.step = step
        self.ctrl = ctrls[-1]

    @property
    def n(self) -> int:
        """Samples recorded so far."""
        return self.log.n

    def record(self) -> None:
        """Append one sample (:meth:`ReplayLog.record`): the state, the present targets and
        phase, the contacts of the last physics step."""
        self.log.record(self.ctrl, self.phase)

    def pad_state(
        self,
    ) -> tuple[NDArray[np.bool_], NDArray[np.float64], tuple[PadHit | None, PadHit | None]]:
        """The pads on the object now (:meth:`GripController.pad_state`)."""
        return self.grip.pad_state()

    # -- phases -----------------------------------------------------------------------------
    def reach(self) -> None:
        """Drive the planned trajectory, feed-forward as configured."""
        p, traj = self.p, self.traj
        cs = self.control_steps
        n_ctrl = math.ceil(round(traj.duration / p.timestep) / cs)
        t = np.arange(n_ctrl) * cs * p.timestep
        # Targets apply over the control period [t, t + cs dt]: evaluate at its middle.
        tm = t + 0.5 * cs * p.timestep
        # (The accelerations only where the inverse dynamics need them.)
        qdd = traj.acceleration(tm) if p.feedforward == "inverse_dynamics" else None
        targets = self.feedforward(traj.position(tm), traj.velocity(tm), qdd)
        if not (p.rollout and self._drive_inside(targets)):
            self.drive(targets)

    def _drive_inside(self, ctrls: NDArray[np.float64]) -> bool:
        """:meth:`drive` from the replay's start inside MuJoCo, where that records the
        same samples (:func:`replay_rollout.drive_free`); False: nothing done."""
        d = self.d
        if self.step % self.sample_steps or np.asarray(d.warning.number).any():
            return False
        loop = self._prepared.take_loop()
        if loop is None:
            return False
        cs = self.control_steps
        try:
            if not loop.start(self.m, d, self.qadr, self.traj.start):
                return False
            if not drive_free(loop, self.m, d, self.log, ctrls, cs, self.sample_steps, self.phase):
                return False
        finally:
            self._prepared.spare_loops.append(loop)
        self.step += len(ctrls) * cs
        self.ctrl = ctrls[-1]
        return True

    def feedforward(
        self,
        q: NDArray[np.float64],
        qd: NDArray[np.float64],
        qdd: NDArray[np.float64] | None,
    ) -> NDArray[np.float64]:
        """Actuator targets, shape (n, 9), for desired angles, velocities, accelerations
        (these needed by ``"inverse_dynamics"`` only)."""
        mode = self.p.feedforward
        if mode == "none":
            return np.asarray(q)
        tau = self.kv * qd
        if mode == "inverse_dynamics":
            if qdd is None:
                raise InvalidInputError("qdd", "the inverse dynamics need the accelerations")
            # The servo supplies the free-space torques only: joint limits and contacts are
            # left out of the inverse dynamics (a target at a limit would ask for the limit's
            # constraint force otherwise).
            mi = copy.copy(self.m)
            mi.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
            dd = mujoco.MjData(mi)
            dd.qpos[:] = self.d.qpos
            tau = tau + np.array(
                [
                    self._inverse(mi, dd, qi, qdi, qddi)
                    for qi, qdi, qddi in zip(q, qd, qdd, strict=True)
                ]
            )
        return np.asarray(q + tau / self.kp)

    def _inverse(
        self,
        mi: mujoco.MjModel,
        dd: mujoco.MjData,
        q: NDArray[np.float64],
        qd: NDArray[np.float64],
        qdd: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        dd.qpos[self.qadr] = q
        dd.qvel[:] = 0.0
        dd.qvel[self.vadr] = qd
        dd.qacc[:] = 0.0
        dd.qacc[self.vadr] = qdd
        mujoco.mj_inverse(mi, dd)
        return np.array(dd.qfrc_inverse[self.vadr])

    def close(self) -> float:
        """Close both pads until each touches the object, then squeeze.  Returns the end [s]."""
        p, m, d = self.p, self.m, self.d
        self.phase = CLOSE
        cs = self.control_steps
        dt = cs * p.timestep
        t_end = d.time + p.close_duration
        touched = [False, False]
        hold = self.ctrl.tolist()
        jac = np.zeros((3, m.nv))
        site_xpos, qpos = d.site_xpos, d.qpos
        i_pad, t_pad = self.pad_sites
        chains = [(list(c), self.qadr[list(c)].tolist(), self.vadr[list(c)]) for c in DIGIT_CHAINS]
        # Per digit joint: its target's index, its range and the range's 1e-9 margins.
        limits = [
            [
                (j, float(self.lower[j]), float(self.upper[j]))
                + (float(self.lower[j]) + 1e-9, float(self.upper[j]) - 1e-9)
                for j in c[0]
            ]
            for c in chains
        ]
        speed = p.close_speed
        damp = self._damp
        grip = self.grip
        while d.time < t_end - 1e-9 and not (touched[0] and touched[1]):
            touch = grip.touching()
            ctrl = self.ctrl.tolist()
            line = site_xpos[t_pad, :2] - site_xpos[i_pad, :2]
            width = max(math.sqrt(float(line.dot(line))), 1e-9)  # np.linalg.norm's bits
            ux, uy = float(line[0]) / width, float(line[1]) / width
            for k, (idx, qadr, vadr) in enumerate(chains):
                if touched[k]:
                    continue
                if touch[k]:
                    touched[k] = True
                    for i, a in zip(idx, qadr, strict=True):
                        hold[i] = ctrl[i] = float(qpos[a])
                    continue
                mujoco.mj_jacSite(m, d, jac, None, self.pad_sites[k])
                j = jac[:2][:, vadr]
                x, y = (
                    (ux * speed * dt, uy * speed * dt)
                    if k == 0
                    else (-ux * speed * dt, -uy * speed * dt)
                )
                # The damped least-squares step (:meth:`_limited_step`'s first try), in
                # closed form for the 2 x 2 system.
                (a11, a12), (a21, a22) = (j @ j.T + damp).tolist()
                det = a11 * a22 - a12 * a21
                dq = (
                    j.T @ np.array([(a22 * x - a12 * y) / det, (a11 * y - a21 * x) / det])
                ).tolist()
                lim = limits[k]
                if any(
                    (ctrl[i] <= low_m and q < 0) or (ctrl[i] >= high_m and q > 0)
                    for (i, _, _, low_m, high_m), q in zip(lim, dq, strict=True)
                ):
                    # A target at a limit the step would pass: freeze it and re-solve.
                    here = np.array([ctrl[i] for i in idx])
                    dq = self._limited_step(j, np.array([x, y]), here, idx).tolist()
                for (i, low, high, _, _), q in zip(lim, dq, strict=True):
                    v = ctrl[i] + q
                    v = low if v < low else v  # np.clip's bits (a NaN stays)
                    ctrl[i] = high if v > high else v
            self._set_ctrl(np.array(ctrl))
            self.run_steps(cs)
        # Squeeze: press each pad along the pad line with the grip force.
        pads = d.site_xpos[list(self.pad_sites), :2]
        line = pads[1] - pads[0]
        u = line / max(float(np.linalg.norm(line)), 1e-9)
        base = self.ctrl.copy()
        for k, chain in enumerate(DIGIT_CHAINS):
            if touched[k]:
                base[list(chain)] = [hold[j] for j in chain]
        grip.base = base
        grip.line = u
        gp = self.grip_periods
        n_sq = max(1, round(p.squeeze_duration / (gp * dt)))
        levels = main_fraction(np.arange(1, n_sq + 1) / n_sq)[0].tolist()
        for level in levels:
            grip.level = level
            self._set_ctrl(grip._targets(base, grip._read()[2]))
            self.run_steps(gp * cs)
        return float(d.time)

    def _limited_step(
        self,
        j: NDArray[np.float64],
        dx: NDArray[np.float64],
        ctrl: NDArray[np.float64],
        idx: list[int],
    ) -> NDArray[np.float64]:
        """Joint step (damped least squares) moving a pad by ``dx`` [m]; joints whose target
        sits at a limit the step would pass are frozen and the rest re-solved."""
        lower, upper = self.lower[idx], self.upper[idx]
        damp = self._damp
        # The first try moves every joint; most steps pass no limit and end there (the 2 x 2
        # system solved in closed form).
        (a, b), (c, e) = (j @ j.T + damp).tolist()
        x, y = float(dx[0]), float(dx[1])
        det = a * e - b * c
        dq = j.T @ np.array([(e * x - b * y) / det, (a * y - c * x) / det])
        at_low, at_high = ctrl <= lower + 1e-9, ctrl >= upper - 1e-9
        if not ((at_low & (dq < 0)) | (at_high & (dq > 0))).any():
            return dq
        free = np.ones(len(idx), dtype=bool)
        for _ in range(len(idx)):
            jf = j[:, free]
            dq = np.zeros(len(idx))
            dq[free] = jf.T @ np.linalg.solve(jf @ jf.T + damp, dx)
            lo = at_low & (dq < 0)
            hi = at_high & (dq > 0)
            blocked = (lo | hi) & free
            if not blocked.any():
                break
            free &= ~blocked
            if not free.any():
                return np.zeros(len(idx))
        return dq

    def _clear_direction(self, disp: NDArray[np.float64]) -> NDArray[np.float64]:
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
        obstacles = np.asarray(self.scene.obstacle_geoms)
        if not np.any(disp):
            return disp
        if not len(obstacles):
            # Nothing to hit: the first turn and length the joint limits let the hand make.
            for scale in (1.0, 0.6, 0.3, 0.15):
                for turn in np.radians([0, 45, -45, 90, -90, 135, -135, 180]):
                    c, s_ = np.cos(turn), np.sin(turn)
                    step = scale * np.array(
                        [c * disp[0] - s_ * disp[1], s_ * disp[0] + c * disp[1]]
                    )
                    if self._shift(self.ctrl, step)[1] <= 0.005:
                        return step
            return disp
        m = copy.copy(self.m)
        m.geom_margin[:] = 0.01
        m.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)  # a probe: all awake
        probe = mujoco.MjData(m)
        adr = self.scene.object_qpos_adr
        here = self.d.qpos[adr : adr + 2].copy()
        arm = list(ARM_JOINTS)
        start = self.ctrl.copy()

        def gap_at(q_arm: NDArray[np.float64], obj: NDArray[np.float64]) -> float:
            probe.qpos[:] = self.d.qpos
            probe.qpos[self.qadr[arm]] = q_arm
            probe.qpos[adr : adr + 2] = obj
            mujoco.mj_kinematics(m, probe)
            mujoco.mj_collision(m, probe)
            g = probe.contact.geom[: probe.ncon]
            near = np.isin(g, obstacles).any(axis=1)
            return float(probe.contact.dist[: probe.ncon][near].min()) if near.any() else np.inf

        need = min(0.005, max(0.0, gap_at(self.d.qpos[self.qadr[arm]], here) - 0.0005))
        best, best_gap = disp, -np.inf
        for scale in (1.0, 0.6, 0.3, 0.15):
            for turn in np.radians([0, 45, -45, 90, -90, 135, -135, 180]):
                c, s_ = np.cos(turn), np.sin(turn)
                step = scale * np.array([c * disp[0] - s_ * disp[1], s_ * disp[0] + c * disp[1]])
                goal = self._arm_shift(start, step)
                q = start.copy()
                q[arm] = goal
                moved = self._grasp_point(q) - self._grasp_point(start)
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

    def transport(self) -> float:
        """Move the grasp point by the transport displacement, then hold.  Returns the end."""
        p, d = self.p, self.d
        self.phase = TRANSPORT
        cs = self.control_steps
        dt = cs * p.timestep
        start = self.ctrl.copy()
        goal = start.copy()
        disp = self._clear_direction(np.asarray(p.transport_displacement))
        if np.linalg.norm(disp) > 0:
            goal[list(ARM_JOINTS)] = self._arm_shift(start, disp)
        n_move = max(1, round(p.transport_duration / dt))
        arm = list(ARM_JOINTS)
        delta = goal[arm] - start[arm]
        f, fd, _ = main_fraction((np.arange(n_move) + 0.5) / n_move)
        ctrls = np.tile(start, (n_move, 1))
        ctrls[:, arm] += f[:, None] * delta
        if p.feedforward != "none":
            ctrls[:, arm] += fd[:, None] * (
                self.kv[arm] * delta / p.transport_duration / self.kp[arm]
            )
        # The digits' targets (a slice where they are contiguous, as in Table 1's order).
        lo_f, hi_f = FINGER_JOINTS[0], FINGER_JOINTS[-1] + 1
        contiguous = list(FINGER_JOINTS) == list(range(lo_f, hi_f))
        fingers: list[int] | slice = slice(lo_f, hi_f) if contiguous else list(FINGER_JOINTS)
        gp = self.grip_periods
        for j in range(0, n_move, gp):
            # Every grip period the grip follows the contacts as the object shifts in the
            # hand, and rises with the load (GripController.follow_load); the arm's
            # targets change every control period.
            self.grip.update(ctrls[j : j + gp], fingers)
            self.drive(ctrls[j : j + gp])
        n_hold = round(p.hold_duration / dt)
        for j in range(0, n_hold, gp):
            self.grip.update(goal[None], fingers)
            self._set_ctrl(goal)
            self.run_steps(min(gp, n_hold - j) * cs)
        return float(d.time)

    def _grasp_point(self, posture: NDArray[np.float64]) -> NDArray[np.float64]:
        """The pads' midpoint (x, y) [m] at ``posture`` (planar kinematics)."""
        pts = self.scene.arm.planar(posture)
        return np.asarray(0.5 * (pts.index_pad + pts.thumb_pad))

    def _arm_shift(
        self, posture: NDArray[np.float64], disp: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Shoulder, elbow, wrist angles that move the grasp point by ``disp`` [m], same hand
        orientation, the solution next to ``posture`` (:func:`transport_shift.arm_shift`)."""
        return self._shift(posture, disp)[0].copy()

    def _shift(
        self, posture: NDArray[np.float64], disp: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], float]:
        """:func:`transport_shift.arm_shift` of ``posture`` and ``disp``, each answer kept:
        the transport asks again for the displacement its clear direction chose."""
        key = (np.asarray(posture, dtype=np.float64).tobytes(), np.asarray(disp).tobytes())
        found = self._shifts.get(key)
        if found is None:
            found = arm_shift(self.scene.arm, posture, disp)
            self._shifts[key] = found
        return found

    def finish(self, close_end: float, transport_end: float) -> Record:
        self.log.record(self.ctrl, self.phase)
        log, m = self.log, self.m
        n = log.n
        state = log.state[:n]
        qpos = state[:, 1 : 1 + m.nq]
        qvel = state[:, 1 + m.nq : 1 + m.nq + m.nv]
        adr = self.scene.object_qpos_adr
        sites_all = log.sites[:n]
        counts = np.asarray(self.d.warning.number).tolist()
        warnings = tuple(
            f"{name}: {counts[int(w)]}"
            for name, w in mujoco.mjtWarning.__members__.items()
            if name != "mjNWARNING" and counts[int(w)] > 0
        )
        start, geom, dist, force = log.contacts()
        obj = self.scene.object_geom
        for stand_in, real in self._recorded_as.items():
            geom[geom == stand_in] = real  # the twin's contacts are the object's, ...
        touch, pad_force = pad_contacts(start, geom, dist, force, obj, self._pad_of)
        contacts = ContactLog(start, geom, dist, force, self.geom_names)
        return Record(
            time=state[:, 0].copy(),
            phase=log.phase[:n].copy(),
            qpos=qpos[:, self.qadr],
            qvel=qvel[:, self.vadr],
            target=log.target[:n].copy(),
            sites={name: sites_all[:, i, :].copy() for i, name in enumerate(self.site_names)},
            object_pos=qpos[:, adr : adr + 3].copy(),
            object_quat=qpos[:, adr + 3 : adr + 7].copy(),
            pad_contact=touch,
            pad_force=pad_force,
            contacts=contacts,
            reach_duration=self.traj.duration,
            close_end=close_end,
            transport_end=transport_end,
            sample_rate=self.p.sample_rate,
            timestep=self.p.timestep,
            warnings=warnings,
            trajectory=self.traj,
            object_width=float(self.scene.target.width),
        )


def replay(scene: Scene, trajectory: Trajectory, params: ReplayParams | None = None) -> Record:
    """Replay a planned grasp in physics: reach, close the pads, transport the object.

    Args:
        scene: the composed task scene (its model is copied, never changed).
        trajectory: the planned movement; its start should be the scene's start posture.
        params: replay settings (default :class:`ReplayParams`).

    Returns:
        The :class:`~prehension.record.Record` sampled at ``params.sample_rate``, time 0 at the
        start of the reach, with the last sample at the end of the transport hold.

    Raises:
        InvalidInputError: the trajectory does not move the nine joints, or the scene's
            actuators are not position servos.
    """
    params = ReplayParams() if params is None else params
    run = _Replay(scene, trajectory, params)
    run.reach()
    close_end = run.close()
    transport_end = run.transport()
    return run.finish(close_end, transport_end)


def realtime_factor(
    scene: Scene, trajectory: Trajectory, params: ReplayParams | None = None
) -> float:
    """Simulated seconds per wall-clock second of one whole :func:`replay` (the benchmark's
    target: at least 100).

    Args:
        scene: the task scene.
        trajectory: the planned movement.
        params: replay settings (default :class:`ReplayParams`).

    Returns:
        ``(record.transport_end) / wall time`` of the replay, recording included.
    """
    t0 = _time.perf_counter()
    rec = replay(scene, trajectory, params)
    wall = _time.perf_counter() - t0
    return float(rec.transport_end / max(wall, 1e-9))


__all__ = [
    "FEEDFORWARDS",
    "GRIP_LOAD_GAIN",
    "GRIP_LOAD_LIMIT",
    "Feedforward",
    "PadHit",
    "ReplayParams",
    "realtime_factor",
    "replay",
]
