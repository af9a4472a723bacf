"""Travel costs and movement times (article equations 3-6).

Angular displacements ``alpha`` are absolute and in degrees (the article's unit r = 1 deg);
times are in the article's time units (s = 1 unit).  Everything broadcasts over a leading
batch of postures: ``alpha`` has shape (..., n) and the expense factors ``k`` shape (n,).

The hierarchies' cost levels apply them to candidate postures: :class:`TravelCost` (the
hand's and the arm's goal, constraints 3 and 6) and :class:`ViaCost` (the via's
back-and-forth, via level (b)).
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from prehension import lattice
from prehension.constraints import Cost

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


class TravelCost(Cost):
    """Constraints 3 and 6: travel cost (eqs. 3-6) of some joints from the start posture.

    Args:
        joints: Table 1 indices of the joints that count.
        start: start posture [rad], shape (9,).
        expense: expense factors of all nine joints, shape (9,).
        instructed_time: the common time [time units], or ``None`` for eq. 6's optimum.
        name: shown in reports.
    """

    def __init__(
        self,
        joints: Sequence[int],
        start: NDArray[np.float64],
        expense: NDArray[np.float64],
        instructed_time: float | None,
        name: str = "travel cost",
    ) -> None:
        self.joints = np.asarray(joints)
        self.start = np.asarray(start)[self.joints]
        self.k = np.asarray(expense)[self.joints]
        self.time = instructed_time
        self.name = name

    screens = True

    def evaluate(self, postures: NDArray[np.float64]) -> NDArray[np.float64]:
        costs = self._from_table(postures)
        if costs is not None:
            return costs
        alpha = displacement_deg(postures[:, self.joints], self.start)
        return travel_cost(alpha, self.k, self.time)

    def evaluate_rows(
        self, postures: NDArray[np.float64], rows: NDArray[np.int64]
    ) -> NDArray[np.float64]:
        costs = self._from_table(postures, rows)
        if costs is not None:
            return costs
        return self.evaluate(postures[rows])  # each row's value is its own

    def _from_table(
        self, postures: NDArray[np.float64], rows: NDArray[np.int64] | None = None
    ) -> NDArray[np.float64] | None:
        """With an instructed time each joint's cost is a function of its angle alone: for
        a batch of shells, computed once per angle (:func:`prehension.lattice.per_angle`)
        and summed over the joints as :func:`~prehension.costs.travel_cost` sums them
        (:func:`~prehension.costs.row_sums`);
        ``None`` for any other batch, without an instructed time or for 8 joints or more."""
        if self.time is None or len(self.joints) >= SEQUENTIAL_ROW:
            return None
        time = self.time

        def joint_cost(angles: NDArray[np.float64]) -> NDArray[np.float64]:
            alpha = displacement_deg(angles, self.start)
            return joint_costs(alpha, self.k, np.full(len(angles), time))

        costs = lattice.per_angle(postures, self.joints, joint_cost, rows)
        return None if costs is None else row_sums(costs)

    def batch_context(self, postures: NDArray[np.float64]) -> Hashable:
        return ()


class ViaCost(Cost):
    """Via level (b): the back-and-forth as cheap as possible (eqs. 3-5, there and back).

    Args:
        start: start posture [rad], shape (9,).
        expense: expense factors, shape (9,).
        time: the common movement time of the main movement [time units].
    """

    name = "via travel cost"

    def __init__(
        self, start: NDArray[np.float64], expense: NDArray[np.float64], time: float
    ) -> None:
        self.start, self.k, self.time = np.asarray(start), np.asarray(expense), time

    screens = True

    def evaluate(self, postures: NDArray[np.float64]) -> NDArray[np.float64]:
        alpha = displacement_deg(postures, self.start)
        return np.asarray(2.0 * travel_cost(alpha, self.k, self.time))

    def evaluate_rows(
        self, postures: NDArray[np.float64], rows: NDArray[np.int64]
    ) -> NDArray[np.float64]:
        return self.evaluate(postures[rows])  # each row's value is its own

    def batch_context(self, postures: NDArray[np.float64]) -> Hashable:
        return ()
