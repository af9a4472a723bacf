"""The replay's closing phase: each pad moves along the pad line until its phalanx touches
the object, then both squeeze (criteria: docs/model.md).

Each control period the untouched digits' targets take one damped least-squares step that
moves the pad by ``close_speed`` times the period along the pad line (towards the other pad),
the pad's planar Jacobian from MuJoCo; a target at a joint limit the step would pass is
frozen and the rest re-solved.  A digit that touches keeps the angles it has then.  Once both
touch (or the closing time is spent) the grip rises to its force over the squeeze time, the
grip controller updating the digits' targets at its rate.

The loop works on plain floats where NumPy's operations are single IEEE operations (a
subtraction, a clip) and keeps NumPy's matrix products (whose sums the BLAS kernels order
their own way), so that the targets are the same bits as the array formulas.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from prehension.grip_control import DIGIT_CHAINS
from prehension.movement import main_fraction
from prehension.record import CLOSE

if TYPE_CHECKING:  # pragma: no cover - typing only
    from prehension.simulate import _Replay


def close(run: _Replay) -> float:
    """Close both pads of ``run`` until each touches the object, then squeeze.

    Returns:
        The simulated time at the end of the squeeze [s].
    """
    p, m, d = run.p, run.m, run.d
    run.phase = CLOSE
    cs = run.control_steps
    dt = cs * p.timestep
    t_end = d.time + p.close_duration
    touched = [False, False]
    hold = run.ctrl.tolist()
    jac = np.zeros((3, m.nv))
    jac2 = jac[:2]
    site_xpos, qpos = d.site_xpos, d.qpos
    i_pad, t_pad = run.pad_sites
    chains = [(list(c), run.qadr[list(c)].tolist(), run.vadr[list(c)]) for c in DIGIT_CHAINS]
    # Per digit joint: its target's index, its range and the range's 1e-9 margins.
    limits = [
        [
            (j, float(run.lower[j]), float(run.upper[j]))
            + (float(run.lower[j]) + 1e-9, float(run.upper[j]) - 1e-9)
            for j in c[0]
        ]
        for c in chains
    ]
    speed = p.close_speed
    damp = run._damp
    # The damping's entries, added to the 2 x 2 product as plain floats (NumPy's bits).
    (d11, d12), (d21, d22) = damp.tolist()
    grip = run.grip
    jac_site = mujoco.mj_jacSite
    view, record, mj_step, ss = run._ctrl_view, run.log.record, mujoco.mj_step, run.sample_steps
    while d.time < t_end - 1e-9 and not (touched[0] and touched[1]):
        touch = grip.touching()
        ctrl = run.ctrl.tolist()
        line = site_xpos[t_pad, :2] - site_xpos[i_pad, :2]
        width = max(math.sqrt(float(line.dot(line))), 1e-9)  # np.linalg.norm's bits
        lx, ly = line.tolist()
        ux, uy = lx / width, ly / width
        for k, (idx, qadr, vadr) in enumerate(chains):
            if touched[k]:
                continue
            if touch[k]:
                touched[k] = True
                for i, a in zip(idx, qadr, strict=True):
                    hold[i] = ctrl[i] = float(qpos[a])
                continue
            jac_site(m, d, jac, None, run.pad_sites[k])
            j = jac2[:, vadr]
            if k == 0:
                x, y = ux * speed * dt, uy * speed * dt
            else:
                x, y = -ux * speed * dt, -uy * speed * dt
            # The damped least-squares step (:func:`limited_step`'s first try), in closed
            # form for the 2 x 2 system.
            (a11, a12), (a21, a22) = (j @ j.T).tolist()
            a11, a12, a21, a22 = a11 + d11, a12 + d12, a21 + d21, a22 + d22
            det = a11 * a22 - a12 * a21
            dq = (j.T @ np.array([(a22 * x - a12 * y) / det, (a11 * y - a21 * x) / det])).tolist()
            lim = limits[k]
            for (i, _, _, low_m, high_m), q in zip(lim, dq, strict=True):
                c = ctrl[i]
                if (c <= low_m and q < 0) or (c >= high_m and q > 0):
                    # A target at a limit the step would pass: freeze it and re-solve.
                    here = np.array([ctrl[i] for i in idx])
                    dq = limited_step(run, j, np.array([x, y]), here, idx).tolist()
                    break
            for (i, low, high, _, _), q in zip(lim, dq, strict=True):
                v = ctrl[i] + q
                v = low if v < low else v  # np.clip's bits (a NaN stays)
                ctrl[i] = high if v > high else v
        now = np.array(ctrl)
        if cs == 1:
            # One physics step a control period (the default rates): run_steps inline.
            run.ctrl = now
            view[:] = now
            if run.step % ss == 0:
                record(now, CLOSE)
            mj_step(m, d)
            run.step += 1
        else:
            run._set_ctrl(now)
            run.run_steps(cs)
    # Squeeze: press each pad along the pad line with the grip force.
    pads = d.site_xpos[list(run.pad_sites), :2]
    line = pads[1] - pads[0]
    u = line / max(float(np.linalg.norm(line)), 1e-9)
    base = run.ctrl.copy()
    for k, chain in enumerate(DIGIT_CHAINS):
        if touched[k]:
            base[list(chain)] = [hold[j] for j in chain]
    grip.base = base
    grip.line = u
    gp = run.grip_periods
    n_sq = max(1, round(p.squeeze_duration / (gp * dt)))
    levels = main_fraction(np.arange(1, n_sq + 1) / n_sq)[0].tolist()
    for level in levels:
        grip.level = level
        run._set_ctrl(grip._targets(base, grip._read()[2]))
        run.run_steps(gp * cs)
    return float(d.time)


def limited_step(
    run: _Replay,
    j: NDArray[np.float64],
    dx: NDArray[np.float64],
    ctrl: NDArray[np.float64],
    idx: list[int],
) -> NDArray[np.float64]:
    """Joint step (damped least squares) moving a pad by ``dx`` [m]; joints whose target
    sits at a limit the step would pass are frozen and the rest re-solved.

    Args:
        run: the replay (its joint ranges and damping).
        j: the pad's planar Jacobian over the digit's joints, shape (2, k).
        dx: the pad's displacement (x, y) [m].
        ctrl: the digit's present targets (k,) [rad].
        idx: the digit's joints (Table 1 indices).
    """
    lower, upper = run.lower[idx], run.upper[idx]
    damp = run._damp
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


__all__ = ["close", "limited_step"]
