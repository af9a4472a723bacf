"""The physics replay's record: time series of joints, sites, contacts and the object.

A :class:`Record` is what :mod:`prehension.simulate` produces and what
:mod:`prehension.measures` and :mod:`prehension.render` read.  Arrays are sampled at a fixed
rate; angles in radians, positions in metres, forces in newtons.
"""

from __future__ import annotations

from dataclasses import dataclass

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
        contacts: every contact at every sample.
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
    contacts: tuple[tuple[Contact, ...], ...]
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
