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

import math
import time as _time

import mujoco
import numpy as np
from numpy.typing import NDArray

from prehension.errors import InvalidInputError
from prehension.grip_control import (
    GRIP_LOAD_GAIN,
    GRIP_LOAD_LIMIT,
    GripController,
    PadHit,
)
from prehension.movement import Trajectory
from prehension.record import REACH, ContactLog, Record
from prehension.replay_close import close, limited_step
from prehension.replay_log import ReplayLog, pad_contacts
from prehension.replay_model import replay_model
from prehension.replay_params import FEEDFORWARDS, Feedforward, ReplayParams
from prehension.replay_reach import drive_inside, feedforward, reach
from prehension.replay_transport import clear_direction, transport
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
            scene,
            params.timestep,
            params.sleep,
            params.capsule_stand_in,
            carry,
            params.prune_pairs,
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
        contacts = prepared.contacts_of(self.d)
        self.log = ReplayLog(m, self.d, cap, contacts)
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
            contacts,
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
        """Drive the planned trajectory, feed-forward as configured
        (:func:`replay_reach.reach`)."""
        reach(self)

    def _drive_inside(self, ctrls: NDArray[np.float64]) -> bool:
        """:func:`replay_reach.drive_inside` of this replay."""
        return drive_inside(self, ctrls)

    def feedforward(
        self,
        q: NDArray[np.float64],
        qd: NDArray[np.float64],
        qdd: NDArray[np.float64] | None,
    ) -> NDArray[np.float64]:
        """Actuator targets, shape (n, 9), for desired angles, velocities, accelerations
        (:func:`replay_reach.feedforward`)."""
        return feedforward(self, q, qd, qdd)

    def close(self) -> float:
        """Close both pads until each touches the object, then squeeze
        (:func:`replay_close.close`).  Returns the end [s]."""
        return close(self)

    def _limited_step(
        self,
        j: NDArray[np.float64],
        dx: NDArray[np.float64],
        ctrl: NDArray[np.float64],
        idx: list[int],
    ) -> NDArray[np.float64]:
        """:func:`replay_close.limited_step` of this replay."""
        return limited_step(self, j, dx, ctrl, idx)

    def _clear_direction(self, disp: NDArray[np.float64]) -> NDArray[np.float64]:
        """The transport displacement, turned and if need be shortened so that nothing hits
        an obstacle (:func:`replay_transport.clear_direction`)."""
        return clear_direction(self, disp)

    def transport(self) -> float:
        """Move the grasp point by the transport displacement, then hold
        (:func:`replay_transport.transport`).  Returns the end [s]."""
        return transport(self)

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


#: The default settings (frozen: one instance serves every replay that asks for them).
_DEFAULT_PARAMS = ReplayParams()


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
    params = _DEFAULT_PARAMS if params is None else params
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
