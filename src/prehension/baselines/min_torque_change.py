"""Uno, Kawato & Suzuki (1989) minimum torque change between a start and a goal posture.

The joint trajectory minimises ``int sum_j (d tau_j / dt)^2 dt`` over the movement time, with
the torques ``tau`` from MuJoCo's inverse dynamics (``mujoco.mj_inverse``) of the scene's
model (constraints disabled: free-space dynamics, as the servo of the replay supplies them).
The start is the scene's, the goal by default the 2001 planner's, the duration the
instructed time (Table 1: 100 units).

Parametrisation: each moving joint follows the straight joint-space line on the
minimum-jerk fraction plus ``n_basis`` bumps ``(u (1 - u))^3 (2u - 1)^k`` (zero position,
velocity and acceleration change at both ends), one coefficient each; the shoulder, elbow
and wrist carry the bumps (the digits' inertia is too small to matter and keeps the straight
line).  The coefficients are found by ``scipy.optimize.minimize`` (L-BFGS-B) from zero, i.e.
from the straight line, with a quadratic penalty outside the joint limits.  Like the
original, the model ignores obstacles.
"""

from __future__ import annotations

import copy
import time

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from prehension import validation as v
from prehension.baselines.base import (
    BaselinePlan,
    BaselinePlanner,
    PathTrajectory,
    min_jerk_fraction,
)
from prehension.baselines.posture2001 import goal_2001
from prehension.model import ARM_JOINTS
from prehension.movement import SECONDS_PER_UNIT, main_fraction
from prehension.scene import Scene


class TorqueChangeCost:
    """The torque-change cost of joint trajectories in one scene's free-space dynamics.

    Args:
        scene: the task scene (its model is copied).
        samples: time samples of the cost integral, in [5, 5000].
    """

    def __init__(self, scene: Scene, samples: int = 81) -> None:
        m = copy.copy(scene.model)
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        self.model = m
        self.data = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, self.data, 0)
        self.qadr = scene.arm.qpos_adr
        self.vadr = scene.arm.dof_adr
        self.samples = v.integer("samples", samples, 5, 5000)

    def torques(
        self, q: NDArray[np.float64], qd: NDArray[np.float64], qdd: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Joint torques [N m] (n, 9) for angles [rad], velocities [rad/s] and accelerations
        [rad/s^2], each (n, 9)."""
        d, m = self.data, self.model
        out = np.empty_like(q)
        for i in range(len(q)):
            d.qpos[self.qadr] = q[i]
            d.qvel[:] = 0.0
            d.qvel[self.vadr] = qd[i]
            d.qacc[:] = 0.0
            d.qacc[self.vadr] = qdd[i]
            mujoco.mj_inverse(m, d)
            out[i] = d.qfrc_inverse[self.vadr]
        return out

    def of_samples(
        self,
        t: NDArray[np.float64],
        q: NDArray[np.float64],
        qd: NDArray[np.float64],
        qdd: NDArray[np.float64],
    ) -> float:
        """``int sum_j (d tau_j/dt)^2 dt`` [N^2 m^2 / s] from samples at times ``t`` [s] (n,)."""
        tau = self.torques(q, qd, qdd)
        rate = np.gradient(tau, t, axis=0)
        return float(np.trapezoid(np.sum(rate**2, axis=1), t))

    def of_trajectory(self, trajectory: object) -> float:
        """The cost of any trajectory with ``duration``, ``position``, ``velocity`` and
        ``acceleration`` (a :class:`~prehension.movement.Trajectory`)."""
        T = float(trajectory.duration)  # type: ignore[attr-defined]
        t = np.linspace(0.0, T, self.samples)
        return self.of_samples(
            t,
            trajectory.position(t),  # type: ignore[attr-defined]
            trajectory.velocity(t),  # type: ignore[attr-defined]
            trajectory.acceleration(t),  # type: ignore[attr-defined]
        )


def _basis(u: NDArray[np.float64], n: int) -> tuple[NDArray[np.float64], ...]:
    """Bumps ``b_k = (u(1-u))^3 (2u-1)^k`` and their first two derivatives in u, (len(u), n)."""
    w = u * (1.0 - u)
    dw = 1.0 - 2.0 * u
    ddw = -2.0
    x = 2.0 * u - 1.0
    b, db, ddb = [], [], []
    for k in range(n):
        xk = x**k
        dxk = 2.0 * k * x ** max(k - 1, 0) if k else np.zeros_like(u)
        ddxk = 4.0 * k * (k - 1) * x ** max(k - 2, 0) if k > 1 else np.zeros_like(u)
        w3, dw3 = w**3, 3.0 * w**2 * dw
        ddw3 = 6.0 * w * dw**2 + 3.0 * w**2 * ddw
        b.append(w3 * xk)
        db.append(dw3 * xk + w3 * dxk)
        ddb.append(ddw3 * xk + 2.0 * dw3 * dxk + w3 * ddxk)
    return np.stack(b, 1) * 64.0, np.stack(db, 1) * 64.0, np.stack(ddb, 1) * 64.0


class MinTorqueChange(BaselinePlanner):
    """Minimum torque change (Uno, Kawato & Suzuki 1989) from the start to a goal posture.

    Args:
        rng: seeded generator (used only to find a 2001 goal when none is given).
        n_basis: bumps per arm joint, in [1, 10].
        samples: time samples of the cost and knots of the trajectory, in [11, 2000].
        movement_time: duration [time units].
        seconds_per_unit: [s] per time unit.
        max_iterations: L-BFGS-B iterations, in [1, 10000].
    """

    name = "min_torque_change"

    def __init__(
        self,
        rng: np.random.Generator,
        n_basis: int = 4,
        samples: int = 61,
        movement_time: float = 100.0,
        seconds_per_unit: float = SECONDS_PER_UNIT,
        max_iterations: int = 200,
    ) -> None:
        self.rng = rng
        self.n_basis = v.integer("n_basis", n_basis, 1, 10)
        self.samples = v.integer("samples", samples, 11, 2000)
        self.movement_time = v.positive("movement_time", movement_time, unit="time units")
        self.seconds_per_unit = v.positive("seconds_per_unit", seconds_per_unit, unit="s")
        self.max_iterations = v.integer("max_iterations", max_iterations, 1, 10_000)

    def straight_line(
        self, scene: Scene, goal: NDArray[np.float64], profile: str = "min_jerk"
    ) -> PathTrajectory:
        """The straight joint-space line start -> goal on the minimum-jerk fraction
        (``profile="min_jerk"``) or the article's eq. 15 (``"2001"``), same knots."""
        u = np.linspace(0.0, 1.0, self.samples)
        f = min_jerk_fraction(u)[0] if profile == "min_jerk" else main_fraction(u)[0]
        q0 = scene.start
        w = q0 + f[:, None] * (np.asarray(goal) - q0)
        return PathTrajectory.through(w, u, self.movement_time, self.seconds_per_unit)

    def plan(self, scene: Scene, goal: NDArray[np.float64] | None = None) -> BaselinePlan:
        """Optimise the torque change from the scene's start to ``goal`` [rad], (9,)
        (default: the 2001 planner's goal, timed in ``diagnostics["goal_s"]``)."""
        goal_s = 0.0
        if goal is None:
            goal, goal_s, _ = goal_2001(scene, self.rng)
        goal = v.vector("goal", goal, 9)
        t0 = time.perf_counter()
        arm = scene.arm
        q0 = scene.start.copy()
        T = self.movement_time * self.seconds_per_unit
        cost = TorqueChangeCost(scene, self.samples)
        u = np.linspace(0.0, 1.0, self.samples)
        t = u * T
        f, df, ddf = min_jerk_fraction(u)
        b, db, ddb = _basis(u, self.n_basis)
        delta = goal - q0
        aj = list(ARM_JOINTS)
        # The penalty keeps 0.1 deg inside the limits (the spline between knots must not
        # overshoot them), except where the start or the goal itself lies closer.
        margin = np.radians(0.1)
        lo = np.minimum(arm.lower + margin, np.minimum(q0, goal))
        hi = np.maximum(arm.upper - margin, np.maximum(q0, goal))

        def rollout(c: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
            cc = c.reshape(len(aj), self.n_basis)
            q = q0 + f[:, None] * delta
            qd = df[:, None] * delta / T
            qdd = ddf[:, None] * delta / T**2
            q[:, aj] += b @ cc.T
            qd[:, aj] += db @ cc.T / T
            qdd[:, aj] += ddb @ cc.T / T**2
            return q, qd, qdd

        base = cost.of_samples(t, *rollout(np.zeros(len(aj) * self.n_basis)))
        scale = max(base, 1e-12)

        def objective(c: NDArray[np.float64]) -> float:
            q, qd, qdd = rollout(c)
            j = cost.of_samples(t, q, qd, qdd) / scale
            out = np.maximum(q - hi, 0.0) + np.maximum(lo - q, 0.0)
            return j + 1e8 * float(np.sum(out**2))

        c0 = np.zeros(len(aj) * self.n_basis)
        res = minimize(
            objective,
            c0,
            method="L-BFGS-B",
            options={"maxiter": self.max_iterations, "eps": 1e-6},
        )
        c = res.x if objective(res.x) <= objective(c0) else c0
        q, _, _ = rollout(c)
        q = np.clip(q, arm.lower, arm.upper)
        q[0], q[-1] = q0, goal
        traj = PathTrajectory.through(q, u, self.movement_time, self.seconds_per_unit)
        final = cost.of_trajectory(traj)
        return BaselinePlan(
            model=self.name,
            feasible=True,
            reason="",
            start=q0,
            goal=goal.copy(),
            via=q0.copy(),
            trajectory=traj,
            planning_s=time.perf_counter() - t0,
            diagnostics={
                "goal_s": goal_s,
                "torque_change_cost": final,
                "straight_line_cost": cost.of_trajectory(self.straight_line(scene, goal)),
                "optimiser_iterations": float(res.nit),
                "optimiser_evaluations": float(res.nfev),
            },
        )
