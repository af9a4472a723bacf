"""Travel costs and movement times (article equations 3-6).

Angular displacements ``alpha`` are absolute and in degrees (the article's unit r = 1 deg);
times are in the article's time units (s = 1 unit).  Everything broadcasts over a leading
batch of postures: ``alpha`` has shape (..., n) and the expense factors ``k`` shape (n,).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Units of equation 5: r = 1 degree, s = 1 time unit.
R_DEG = 1.0
S_UNIT = 1.0


def optimal_time(alpha: ArrayLike, k: ArrayLike) -> NDArray[np.float64]:
    """Optimal time of each joint (eq. 4): ``T*_j = k_j ln(alpha_j + 1)`` [time units]."""
    return np.asarray(k, dtype=np.float64) * np.log(np.asarray(alpha, dtype=np.float64) + 1.0)


def common_time(alpha: ArrayLike, k: ArrayLike) -> NDArray[np.float64]:
    """The common movement time minimising the posture's travel cost (eq. 6), shape (...).

    The weighted mean of the joints' optimal times, weights ``k_j alpha_j``; 0 when nothing
    moves.
    """
    a = np.asarray(alpha, dtype=np.float64)
    kk = np.asarray(k, dtype=np.float64)
    w = kk * a
    total = w.sum(axis=-1)
    num = (w * optimal_time(a, kk)).sum(axis=-1)
    return np.asarray(np.divide(num, total, out=np.zeros_like(total), where=total > 0))


def joint_costs(alpha: ArrayLike, k: ArrayLike, time: ArrayLike) -> NDArray[np.float64]:
    """Travel cost of each joint (eq. 5) for a common time ``time`` (shape (...)), (..., n)."""
    a = np.asarray(alpha, dtype=np.float64)
    kk = np.asarray(k, dtype=np.float64)
    t = np.asarray(time, dtype=np.float64)[..., None]
    return np.asarray((kk * a / R_DEG) * (1.0 + (t - optimal_time(a, kk)) ** 2 / S_UNIT**2))


def travel_cost(
    alpha: ArrayLike, k: ArrayLike, instructed_time: float | None = None
) -> NDArray[np.float64]:
    """Posture travel cost (eq. 3), shape (...).

    Args:
        alpha: absolute displacements [deg], shape (..., n).
        k: expense factors, shape (n,).
        instructed_time: the common time [time units]; ``None`` uses the optimal common time
            of eq. 6 for each posture.
    """
    t = (
        common_time(alpha, k)
        if instructed_time is None
        else np.full(np.shape(alpha)[:-1], instructed_time)
    )
    return np.asarray(joint_costs(alpha, k, t).sum(axis=-1))


#: Rows shorter than this NumPy sums one entry after another (:func:`row_sums`).
SEQUENTIAL_ROW = 8


def row_sums(columns: NDArray[np.float64]) -> NDArray[np.float64]:
    """The sums of ``columns.T``'s rows, shape (n,), for columns of shape (m, n) with
    ``m < SEQUENTIAL_ROW``: bit for bit ``np.ascontiguousarray(columns.T).sum(axis=-1)``.

    NumPy adds a row of fewer than 8 entries one entry after another from the first (longer
    rows pairwise, in an order that depends on where the array lies in memory); so do these
    sums, column by column, without the transposition or the reduction's per-row cost.
    """
    if len(columns) >= SEQUENTIAL_ROW:
        raise ValueError(f"row_sums: rows of {len(columns)} entries; at most 7")
    if not len(columns):
        return np.zeros(columns.shape[1])
    total = columns[0].copy()
    for col in columns[1:]:
        total += col
    return total


def displacement_deg(posture: ArrayLike, start: ArrayLike) -> NDArray[np.float64]:
    """Absolute displacement of each joint from ``start`` [deg], shape (..., n)."""
    return np.asarray(np.degrees(np.abs(np.asarray(posture) - np.asarray(start))))
