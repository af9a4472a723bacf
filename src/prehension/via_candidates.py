"""Via candidates beyond the stored ones, judged by the via hierarchy like any stored via.

:func:`approach_vias` makes the hand's final approach a straight, open-handed one, from the
first-order joint steps of :func:`backout_steps` (which the cascade also uses);
:func:`repelled_via` pushes a via away from what the compound movement runs into, along
MuJoCo's clearance gradient at the moment where :class:`~prehension.movement_check.MovementClear`
finds it failing (``PlannerParams.via_approach``, ``PlannerParams.via_repelled``).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from prehension.model import ARM_JOINTS, FINGER_JOINTS, Arm
from prehension.movement_check import MovementClear

#: Near the end of the compound movement the via offset sin^3 and the main movement's
#: remainder (2/3)(pi - t)^3 / pi shrink at the same rate; their ratio tends to 3 pi / 2.
END_RATIO = 1.5 * np.pi


def backout_steps(
    arm: Arm, goal: NDArray[np.float64], heading: NDArray[np.float64], eps: float = 1e-6
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """First-order joint steps at ``goal`` (finite differences of the planar kinematics).

    Args:
        arm: the arm's kinematics.
        goal: the posture [rad], shape (9,).
        heading: unit direction (x, y) in which the hand comes in to the goal.
        eps: finite-difference step [rad].

    Returns:
        The shoulder, elbow and wrist step that backs the grasp point out by 1 m against
        ``heading`` with the hand's orientation kept, shape (3,), and the finger step that
        opens the aperture by 1 m (minimum norm), shape (6,).
    """
    arm_j, fing_j = list(ARM_JOINTS), list(FINGER_JOINTS)
    jac = np.empty((3, 3))
    # (:meth:`Arm.pads` of one posture, from each joint's unit turn, computed once at
    # ``goal`` and once more for the joint each difference turns: the same numbers as
    # asking it for the grasp point and the aperture at every displaced posture.)
    goal = np.asarray(goal, dtype=np.float64)
    turns = [complex(np.exp(1j * x)) for x in goal]
    pads = arm.pads_of_turns

    def displaced(j: int) -> tuple[complex, complex]:
        dq = goal.copy()
        dq[j] += eps
        e = list(turns)
        e[j] = complex(np.exp(1j * dq[j]))
        return pads(e)

    def grasp_point(index: complex, thumb: complex) -> NDArray[np.float64]:
        mid = 0.5 * np.complex128(index + thumb)
        return np.stack((mid.real, mid.imag), axis=-1)

    index, thumb = pads(turns)
    base = grasp_point(index, thumb)
    for c, j in enumerate(arm_j):
        jac[:2, c] = (grasp_point(*displaced(j)) - base) / eps
        jac[2, c] = 1.0
    w_arm = np.linalg.lstsq(jac, np.array([-heading[0], -heading[1], 0.0]), rcond=None)[0]
    grad = np.empty(len(fing_j))
    a0 = float(np.abs(np.complex128(index - thumb)))
    for c, j in enumerate(fing_j):
        i, t = displaced(j)
        grad[c] = (float(np.abs(np.complex128(i - t))) - a0) / eps
    return w_arm, grad / max(float(grad @ grad), 1e-12)


def approach_vias(
    arm: Arm,
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    backoffs: Sequence[float] = (0.02, 0.04, 0.07),
    openings: Sequence[float] = (0.01, 0.02, 0.035),
) -> NDArray[np.float64]:
    """Via postures that make the hand's final approach a straight, open-handed one.

    Near its end the compound movement approaches the goal along
    ``-(goal - start) + (3 pi / 2)(via - start)`` in joint space.  Choosing that direction as
    ``w``, a joint-space motion that backs the grasp point out along the hand's axis by
    ``backoff`` [m] (hand orientation kept) while opening the aperture by ``opening`` [m],
    gives ``via = start + (goal - start + w) / (3 pi / 2)``: the hand comes in along its own
    axis with the fingers wider than the object, the way people grasp.  These are candidates
    for via retrieval, judged by the via hierarchy like any stored via.

    Returns:
        Candidate vias within the joint limits, shape (len(backoffs) * len(openings), 9).
    """
    q = np.asarray(goal, dtype=np.float64)
    # (The hand's absolute angle as :meth:`Arm.planar` sums it, without the rest of the
    # chain; the candidates' rows at once: the same elementwise numbers as one by one.)
    hand = q[..., 0] + q[..., 1] + q[..., 2]
    heading = np.array([np.cos(hand), np.sin(hand)])
    w_arm, w_f = backout_steps(arm, goal, heading)
    w = np.zeros((len(backoffs) * len(openings), 9))
    for r, (b, o) in enumerate(itertools.product(backoffs, openings)):
        w[r, list(ARM_JOINTS)] = b * w_arm
        w[r, list(FINGER_JOINTS)] = o * w_f
    return arm.clip(start + (goal - start + w) / END_RATIO)


def repelled_via(
    clear: MovementClear,
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    iterations: int = 25,
    eps: float = 1e-4,
    via: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """A via posture pushed away from what the compound movement runs into.

    From the start (or ``via``), repeatedly take the moment at which the movement fails,
    ask MuJoCo for the clearance there and at postures one ``eps`` [rad] away along each
    joint (a numerical gradient of the distance), and move the via so that this moment
    clears by its required margin plus 1 mm: the via's influence at moment ``u`` is
    ``sin^3(pi u)`` (eq. 14), so the via moves by the posture change divided by it.  A
    candidate for via retrieval, judged by the via hierarchy like any stored via (and then
    improved by diffusion).
    """
    via = clear.start.copy() if via is None else via.copy()
    for _ in range(iterations):
        if clear.violation(via) == 0.0:
            break
        i = clear.killer
        q = clear.moment(via, i)
        # (The clearance this moment needs first, while MuJoCo's data still holds the
        # moment's kinematics from the check: the same number, one kinematics pass fewer.)
        need = clear.exact_clearance(clear.moment(via, i - 1), q) + 0.001
        if clear.grip:
            distance = clear._distance
            dist = distance(q)
            grad = np.empty(len(q))
            for j in range(len(q)):
                dq = q.copy()
                dq[j] += eps
                grad[j] = (distance(dq) - dist) / eps
        else:  # the same numbers, without the turns that cannot change the distance
            dist, grad = clear.checker.clearance_gradient(q, eps)
        norm2 = float(grad @ grad)
        weight = float(clear.via[i])
        if norm2 < 1e-12 or weight < 1e-3:
            break
        step = (need - dist) * grad / norm2 / weight
        # (np.clip's numbers, from the two elementwise bounds: cheaper for one posture.)
        pushed = np.minimum(np.maximum(via + np.minimum(np.maximum(step, -0.3), 0.3), lower), upper)
        if pushed.tobytes() == via.tobytes():
            # Pushed nowhere: each further round would ask about the same via from the same
            # failing moment and push it nowhere again.
            break
        via = pushed
    return via
