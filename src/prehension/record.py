"""The physics replay's record: time series of joints, sites, contacts and the object.

A :class:`Record` is what :mod:`prehension.simulate` produces and what
:mod:`prehension.measures` and :mod:`prehension.render` read.  Arrays are sampled at a fixed
rate; angles in radians, positions in metres, forces in newtons.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, overload

import numpy as np
from numpy.typing import NDArray

from prehension.movement import Trajectory

#: Phase labels stored in :attr:`Record.phase`.
REACH, CLOSE, TRANSPORT = 0, 1, 2
PHASE_NAMES = ("reach", "close", "transport")


@dataclass(frozen=True)
class Contact:
    """One contact at one sample.

    Attributes:
        geom1: name of the first geom.
        geom2: name of the second geom.
        dist: signed distance [m] (negative: penetration).
        force: normal force [N].
    """

    geom1: str
    geom2: str
    dist: float
    force: float


class ContactLog(Sequence[tuple[Contact, ...]]):
    """Every contact at every sample, held as flat arrays; sample ``i``'s contacts are
    ``Contact`` tuples built when asked for (a sequence of tuples, like a tuple of tuples).

    Args:
        start: where each sample's contacts begin in the flat arrays, shape (n + 1,).
        geom: the two geoms of each contact, shape (k, 2).
        dist: signed distances [m], shape (k,).
        force: normal forces [N], shape (k,).
        names: geom names by id.
    """

    def __init__(
        self,
        start: NDArray[np.int64],
        geom: NDArray[np.integer[Any]],
        dist: NDArray[np.float64],
        force: NDArray[np.float64],
        names: Sequence[str],
    ) -> None:
        self.start, self.geom, self.dist, self.force = start, geom, dist, force
        self.names = tuple(names)

    def __len__(self) -> int:
        return len(self.start) - 1

    def _sample(self, i: int) -> tuple[Contact, ...]:
        a, b = int(self.start[i]), int(self.start[i + 1])
        names = self.names
        return tuple(
            Contact(names[g1], names[g2], d, f)
            for (g1, g2), d, f in zip(
                self.geom[a:b].tolist(), self.dist[a:b].tolist(), self.force[a:b].tolist()
            )
        )

    @overload
    def __getitem__(self, i: int) -> tuple[Contact, ...]: ...

    @overload
    def __getitem__(self, i: slice) -> tuple[tuple[Contact, ...], ...]: ...

    def __getitem__(self, i: int | slice) -> tuple[Contact, ...] | tuple[tuple[Contact, ...], ...]:
        if isinstance(i, slice):
            return tuple(self._sample(j) for j in range(*i.indices(len(self))))
        n = len(self)
        j = int(i) + n if int(i) < 0 else int(i)
        if not 0 <= j < n:
            raise IndexError(f"sample {i} out of range for {n} samples")
        return self._sample(j)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Sequence):
            return len(self) == len(other) and all(a == b for a, b in zip(self, other))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"ContactLog({len(self)} samples, {len(self.dist)} contacts)"


@dataclass(frozen=True)
class Record:
    """A physics replay sampled at ``sample_rate``.

    Attributes:
        time: sample times [s], shape (n,), 0 at the start of the reach.
        phase: :data:`REACH`, :data:`CLOSE` or :data:`TRANSPORT` per sample, shape (n,).
        qpos: joint angles [rad], shape (n, 9), Table 1 order.
        qvel: joint velocities [rad/s], shape (n, 9).
        target: actuator targets [rad], shape (n, 9).
        sites: site positions [m], name -> shape (n, 3): at least ``wrist``, ``index_pad``,
            ``thumb_pad``.
        object_pos: object position [m], shape (n, 3).
        object_quat: object orientation (w, x, y, z), shape (n, 4).
        pad_contact: whether the index and thumb distal phalanges touch the object, (n, 2).
        pad_force: their normal forces on the object [N], shape (n, 2).
        contacts: every contact at every sample: a sequence of tuples of :class:`Contact`
            (the replay stores a :class:`ContactLog`, arrays that build the tuples on
            demand).
        reach_duration: length of the planned movement [s].
        close_end: end of the closing phase [s].
        transport_end: end of the transport phase [s].
        sample_rate: [Hz].
        timestep: physics time step [s].
        warnings: MuJoCo warnings raised during the replay (name and count).
        trajectory: the planned trajectory that was replayed.
        object_width: the object's grasp width [m].
    """

    time: NDArray[np.float64]
    phase: NDArray[np.int64]
    qpos: NDArray[np.float64]
    qvel: NDArray[np.float64]
    target: NDArray[np.float64]
    sites: dict[str, NDArray[np.float64]]
    object_pos: NDArray[np.float64]
    object_quat: NDArray[np.float64]
    pad_contact: NDArray[np.bool_]
    pad_force: NDArray[np.float64]
    contacts: Sequence[tuple[Contact, ...]]
    reach_duration: float
    close_end: float
    transport_end: float
    sample_rate: float
    timestep: float
    warnings: tuple[str, ...]
    trajectory: Trajectory
    object_width: float

    @property
    def reach(self) -> NDArray[np.bool_]:
        """Mask of the reach samples."""
        return np.asarray(self.phase == REACH)
