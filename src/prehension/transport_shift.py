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

import cmath
import math

import numpy as np
from numpy.typing import NDArray

from prehension.model import ARM_JOINTS, Arm

#: Largest joint change of one Newton step [rad].
STEP_LIMIT = 0.1

#: Damping of the Newton steps' least squares (in the features' units, m and rad).
DAMPING = 1e-3

#: Newton steps at most.
ITERATIONS = 60


def _features(
    offsets: tuple[complex, ...], shoulder: complex, q: list[float]
) -> tuple[float, float, float]:
    """The grasp point (x, y) [m] (the pads' midpoint) and the hand's angle [rad] of one
    posture ``q`` (nine floats): :meth:`Arm.planar`'s equation 2 along the two pads' chains
    only, in Python's complex arithmetic (each product rounded once; NumPy's vectorised
    complex product may fuse a multiply and an add, so the last bit can differ)."""
    upper, fore, palm, i1, i2, ipad, thumb0, t1, t2, tpad = offsets
    a_upper = q[0]
    a_fore = a_upper + q[1]
    a_hand = a_fore + q[2]
    a_i1 = a_hand + q[4]
    a_i2 = a_i1 + q[5]
    a_t1 = a_hand + q[3]
    a_t2 = a_t1 + q[7]
    exp = cmath.exp
    wrist = (shoulder + upper * exp(1j * a_upper)) + fore * exp(1j * a_fore)
    e_hand = exp(1j * a_hand)
    i3 = ((wrist + palm * e_hand) + i1 * exp(1j * a_i1)) + i2 * exp(1j * a_i2)
    t3 = ((wrist + thumb0 * e_hand) + t1 * exp(1j * a_t1)) + t2 * exp(1j * a_t2)
    index_pad = i3 + ipad * exp(1j * (a_i2 + q[6]))
    thumb_pad = t3 + tpad * exp(1j * (a_t2 + q[8]))
    return (
        0.5 * (index_pad.real + thumb_pad.real),
        0.5 * (index_pad.imag + thumb_pad.imag),
        a_hand,
    )


def _solve3(a: list[list[float]], b: list[float]) -> list[float]:
    """The solution of the 3 x 3 system ``a x = b`` (Gaussian elimination, partial
    pivoting); ``a`` and ``b`` are overwritten."""
    for c in range(3):
        p = max(range(c, 3), key=lambda r: abs(a[r][c]))
        if p != c:
            a[c], a[p] = a[p], a[c]
            b[c], b[p] = b[p], b[c]
        piv = a[c][c]
        for r in range(c + 1, 3):
            f = a[r][c] / piv
            if f:
                row, top = a[r], a[c]
                for k in range(c, 3):
                    row[k] -= f * top[k]
                b[r] -= f * b[c]
    x = [0.0, 0.0, 0.0]
    for r in (2, 1, 0):
        acc = b[r]
        for k in range(r + 1, 3):
            acc -= a[r][k] * x[k]
        x[r] = acc / a[r][r]
    return x


def arm_shift(
    arm: Arm, posture: NDArray[np.float64], disp: NDArray[np.float64]
) -> tuple[NDArray[np.float64], float]:
    """Shoulder, elbow, wrist angles that move the grasp point by ``disp`` [m] with the same
    hand orientation, the solution nearest ``posture`` within the joint limits.

    The Newton steps work on plain floats (three joints, three features: Python's arithmetic
    costs less than NumPy's per-call overhead on arrays this small).

    Args:
        arm: the arm's kinematics and joint ranges.
        posture: the grasp posture (9,) [rad], Table 1 order.
        disp: the grasp point's displacement (x, y) [m].

    Returns:
        The three arm angles [rad] and the distance [m] by which the grasp point they give
        misses the displaced one (the joint limits or the reach may stop it short).
    """
    idx = list(ARM_JOINTS)
    lower, upper = arm.lower[idx].tolist(), arm.upper[idx].tolist()
    o = arm._complex_offsets
    offsets = tuple(o[name] for name in _SEGMENTS)
    shoulder = complex(*arm.shoulder_xy)
    q = np.asarray(posture, dtype=np.float64).tolist()
    f0 = _features(offsets, shoulder, q)
    dx, dy = float(disp[0]), float(disp[1])
    want = (f0[0] + dx, f0[1] + dy, f0[2] + 0.0)
    damp = DAMPING**2
    h = 1e-6
    err = [0.0, 0.0, 0.0]
    for _ in range(ITERATIONS):
        # The posture and its three forward-difference neighbours.
        f0 = _features(offsets, shoulder, q)
        err = [want[0] - f0[0], want[1] - f0[1], want[2] - f0[2]]
        if math.sqrt(err[0] * err[0] + err[1] * err[1] + err[2] * err[2]) < 1e-9:
            break
        cols = []  # the Jacobian's columns: d features / d joint
        for j in idx:
            qj = q.copy()
            qj[j] += h
            fj = _features(offsets, shoulder, qj)
            cols.append(((fj[0] - f0[0]) / h, (fj[1] - f0[1]) / h, (fj[2] - f0[2]) / h))
        # dq = J^T (J J^T + damp I)^-1 err, J = features x joints.
        jjt = [
            [
                sum(cols[k][r] * cols[k][c] for k in range(3)) + (damp if r == c else 0.0)
                for c in range(3)
            ]
            for r in range(3)
        ]
        y = _solve3(jjt, list(err))
        dq = [cols[k][0] * y[0] + cols[k][1] * y[1] + cols[k][2] * y[2] for k in range(3)]
        big = max(abs(v) for v in dq)
        if big > STEP_LIMIT:
            dq = [v * (STEP_LIMIT / big) for v in dq]
        for k, j in enumerate(idx):
            v = q[j] + dq[k]
            q[j] = min(max(v, lower[k]), upper[k])
    else:
        f0 = _features(offsets, shoulder, q)
        err = [want[0] - f0[0], want[1] - f0[1], want[2] - f0[2]]
    return np.array([q[j] for j in idx]), float(math.hypot(err[0], err[1]))


#: The segments (offset names) from the shoulder along the index and from the wrist along
#: the thumb, as :func:`_features` takes them.
_SEGMENTS = ("upper", "fore", "palm", "i1", "i2", "ipad", "thumb0", "t1", "t2", "tpad")


__all__ = ["DAMPING", "ITERATIONS", "STEP_LIMIT", "arm_shift"]
