"""The transport's arm goal: shoulder, elbow and wrist angles that move the grasp point by a
displacement while the hand keeps its orientation.

The planar kinematics are inverted by damped, step-limited Newton steps from the grasp
posture, so that the answer is the solution next to it.  Plain Newton steps (the least-squares
solution of the linearised kinematics) blow up near the stretched elbow, where the Jacobian
loses rank: from an elbow of 0.06 rad a 5 cm move towards the body asked for a step of
several radians, and the clipped iterate ended on the joint limits with the hand 65 cm away,
swinging the object through the trunk.  Damping bounds each step where the Jacobian is nearly
singular and the cap keeps every step inside the region where the linearisation holds.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from prehension.model import ARM_JOINTS, Arm

#: Largest joint change of one Newton step [rad].
STEP_LIMIT = 0.1

#: Damping of the Newton steps' least squares (in the features' units, m and rad).
DAMPING = 1e-3

#: Newton steps at most.
ITERATIONS = 60


def grasp_features(arm: Arm, postures: NDArray[np.float64]) -> NDArray[np.float64]:
    """The grasp point (x, y) [m] (the pads' midpoint) and the hand angle [rad] of each
    posture, shape (k, 3), for postures of shape (k, 9).

    :meth:`Arm.planar`'s equation 2 along the two pads' chains only, operation for operation
    (the same bits), without the other points.
    """
    q = np.asarray(postures, dtype=np.float64)
    o = arm._complex_offsets
    a_upper = q[..., 0]
    a_fore = a_upper + q[..., 1]
    a_hand = a_fore + q[..., 2]
    a_i1 = a_hand + q[..., 4]
    a_i2 = a_i1 + q[..., 5]
    a_i3 = a_i2 + q[..., 6]
    a_t1 = a_hand + q[..., 3]
    a_t2 = a_t1 + q[..., 7]
    a_t3 = a_t2 + q[..., 8]
    turn = np.exp(1j * np.stack((a_upper, a_fore, a_hand, a_i1, a_i2, a_i3, a_t1, a_t2, a_t3)))
    shoulder = np.broadcast_to(complex(*arm.shoulder_xy), q.shape[:-1])
    wrist = (shoulder + o["upper"] * turn[0]) + o["fore"] * turn[1]
    i3 = ((wrist + o["palm"] * turn[2]) + o["i1"] * turn[3]) + o["i2"] * turn[4]
    t3 = ((wrist + o["thumb0"] * turn[2]) + o["t1"] * turn[6]) + o["t2"] * turn[7]
    index_pad = i3 + o["ipad"] * turn[5]
    thumb_pad = t3 + o["tpad"] * turn[8]
    x = 0.5 * (index_pad.real + thumb_pad.real)
    y = 0.5 * (index_pad.imag + thumb_pad.imag)
    return np.stack((x, y, a_hand), axis=-1)


def arm_shift(
    arm: Arm, posture: NDArray[np.float64], disp: NDArray[np.float64]
) -> tuple[NDArray[np.float64], float]:
    """Shoulder, elbow, wrist angles that move the grasp point by ``disp`` [m] with the same
    hand orientation, the solution nearest ``posture`` within the joint limits.

    Args:
        arm: the arm's kinematics and joint ranges.
        posture: the grasp posture (9,) [rad], Table 1 order.
        disp: the grasp point's displacement (x, y) [m].

    Returns:
        The three arm angles [rad] and the distance [m] by which the grasp point they give
        misses the displaced one (the joint limits or the reach may stop it short).
    """
    idx = list(ARM_JOINTS)
    lower, upper = arm.lower[idx], arm.upper[idx]
    want = grasp_features(arm, posture[None])[0] + np.array([disp[0], disp[1], 0.0])
    q = np.array(posture, dtype=np.float64)
    steps = np.zeros((4, 9))
    steps[[1, 2, 3], idx] = 1e-6
    damp = DAMPING**2 * np.eye(3)
    err = np.zeros(3)
    for _ in range(ITERATIONS):
        # The posture and its three forward-difference neighbours, in one batch.
        f = grasp_features(arm, q + steps)
        err = want - f[0]
        if np.linalg.norm(err) < 1e-9:
            break
        jac = (f[1:] - f[0]) / 1e-6  # (3 neighbours, 3 features): the Jacobian's transpose
        j = jac.T
        dq = j.T @ np.linalg.solve(j @ j.T + damp, err)
        big = float(np.abs(dq).max())
        if big > STEP_LIMIT:
            dq *= STEP_LIMIT / big
        q[idx] = np.clip(q[idx] + dq, lower, upper)
    else:
        err = want - grasp_features(arm, q[None])[0]
    return np.asarray(q[idx]), float(np.hypot(err[0], err[1]))


__all__ = ["DAMPING", "ITERATIONS", "STEP_LIMIT", "arm_shift", "grasp_features"]
