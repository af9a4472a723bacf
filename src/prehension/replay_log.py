"""The physics replay's growing record: per sample one MuJoCo state row, the actuator
targets, the sites, the phase and every contact, in preallocated arrays (doubled when full).

Contacts go to flat arrays: per contact its bytes as MuJoCo holds them, copied in one piece
through fixed views of the data's contact array (:mod:`prehension.replay_contacts`), its
geoms, distance, dimension and where its constraint rows begin decoded from them at the end;
per sample its constraint forces, copied in one piece.  The normal forces are decoded from
them once, at the end, as ``mj_contactForce`` does (:func:`normal_forces`).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from prehension.replay_contacts import ContactCache


def normal_forces(
    efc_force: NDArray[np.float64],
    address: NDArray[np.int64],
    dim: NDArray[np.int32],
    pyramidal: bool,
) -> NDArray[np.float64]:
    """Each contact's normal force [N] from its constraint forces, as ``mj_contactForce``
    decodes them (the same sums in the same order, so the same bits).

    Args:
        efc_force: the logged constraint forces, shape (e,).
        address: where each contact's rows begin in ``efc_force`` (-1: no rows), shape (k,).
        dim: each contact's dimension, shape (k,).
        pyramidal: MuJoCo's pyramidal friction cone (else elliptic: the first row is the
            normal force).

    Returns:
        Shape (k,).
    """
    out = np.zeros(len(address))
    has = address >= 0
    if not has.any():
        return out
    adr = address[has]
    if not pyramidal:
        out[has] = efc_force[adr]
        return out
    # A pyramid's normal force is the sum of its 2 (dim - 1) edge forces, from the first
    # (a frictionless contact, dim 1, has one row: the normal force).
    rows = np.where(dim[has] == 1, 1, 2 * (dim[has] - 1))
    acc = np.zeros(len(adr))
    top = int(rows.max())
    if int(rows.min()) == top:
        # Every contact has as many rows (one friction cone): no masks.
        for j in range(top):
            acc += efc_force[adr + j]
    else:
        # Every contact's rows side by side, each padded with zeros past its own (its index
        # clipped there): adding +0.0 to a running sum that began at +0.0 keeps its bits (such
        # a sum is never -0.0), so these are the sums of each contact's own rows, in order.
        cols = np.arange(top)[:, None]
        idx = np.minimum(adr[None, :] + cols, len(efc_force) - 1)
        terms = np.where(cols < rows[None, :], efc_force[idx], 0.0)
        for j in range(top):
            acc += terms[j]
    out[has] = acc
    return out


def _grown(old: NDArray[Any], size: int) -> NDArray[Any]:
    grown = np.zeros((size, *old.shape[1:]), dtype=old.dtype)
    grown[: len(old)] = old
    return grown


def pad_contacts(
    start: NDArray[np.int64],
    geom: NDArray[np.int32],
    dist: NDArray[np.float64],
    force: NDArray[np.float64],
    obj: int,
    pad_of: NDArray[np.int64],
) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """Per sample, whether each pad's phalanx touches the object (distance <= 0) and its
    normal force on the object [N], shapes (n, 2), from the recorded contacts.

    Args:
        start: where each sample's contacts begin, shape (n + 1,).
        geom: the contacts' geoms, shape (k, 2).
        dist: their distances [m], shape (k,).
        force: their normal forces [N], shape (k,).
        obj: the object's geom.
        pad_of: which pad's phalanx each geom belongs to (-1: neither), shape (ngeom,).
    """
    n = len(start) - 1
    touch = np.zeros((n, 2), dtype=bool)
    sample = np.repeat(np.arange(n), np.diff(start))
    first = geom[:, 0] == obj
    other = np.where(first, geom[:, 1], geom[:, 0])
    pad = pad_of[other]
    sel = np.flatnonzero((first | (geom[:, 1] == obj)) & (dist <= 0) & (pad >= 0))
    touch[sample[sel], pad[sel]] = True
    # In contact order, from 0, as a running sum per sample and pad (np.bincount adds its
    # weights in their order, as np.add.at does).
    flat = np.bincount(2 * sample[sel] + pad[sel], weights=force[sel], minlength=2 * n)
    return touch, np.asarray(flat, dtype=np.float64).reshape(n, 2)


class ReplayLog:
    """The samples of one replay, appended by :meth:`record`.

    Args:
        m: the replay's model.
        d: its data (read at each :meth:`record`).
        capacity: samples to allocate for (the arrays double when full).
        contacts: the views of ``d``'s contacts (default: made here at the first contact).
    """

    def __init__(
        self,
        m: mujoco.MjModel,
        d: mujoco.MjData,
        capacity: int,
        contacts: ContactCache | None = None,
    ) -> None:
        self.m, self.d = m, d
        self._contacts = ContactCache(d) if contacts is None else contacts
        self.spec = int(
            mujoco.mjtState.mjSTATE_TIME
            | mujoco.mjtState.mjSTATE_QPOS
            | mujoco.mjtState.mjSTATE_QVEL
        )
        cap = capacity
        self.n = 0
        self.state = np.empty((cap, mujoco.mj_stateSize(m, self.spec)))
        self.target = np.empty((cap, 9))
        self.sites = np.empty((cap, m.nsite, 3))
        self.phase = np.empty(cap, dtype=np.int64)
        self.con_start = np.zeros(cap + 1, dtype=np.int64)
        # Per sample, where its constraint forces begin in their flat log.
        self.efc_start = np.zeros(cap, dtype=np.int64)
        self.nc = 0
        # Every contact's bytes as MuJoCo holds them (its geoms, distance, dimension and
        # where its constraint rows begin among its sample's constraint forces are decoded
        # from them at the end).
        self.con_rows = np.empty((0, 0), dtype=np.uint8)
        self._ccap = 4 * cap
        self.ne = 0
        self.efc = np.empty(64 * cap)
        self._site_xpos = d.site_xpos  # a view of MjData's buffer, fixed for its lifetime
        self._pyramidal = m.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL

    def record(self, ctrl: NDArray[np.float64], phase: int) -> None:
        """Append one sample: the state now, the targets ``ctrl`` (9,) [rad] and ``phase``.
        Contacts and forces are those of the last physics step (at most one time step older
        than the state)."""
        d = self.d
        i = self.n
        if i == len(self.phase):
            self._grow(2 * i)
        mujoco.mj_getState(self.m, d, self.state[i], self.spec)
        self.target[i] = ctrl
        self.sites[i] = self._site_xpos
        self.phase[i] = phase
        self.n = i + 1
        n = d.ncon
        t = self.nc
        if not n:
            self.con_start[i + 1] = t
            return
        end = t + n
        views = self._contacts.views
        if views is None or not len(self.con_rows):
            views = self._contacts.make()
            self.con_rows = np.empty((max(self._ccap, 2 * end), views.itemsize), dtype=np.uint8)
        elif end > len(self.con_rows):
            self.con_rows = _grown(self.con_rows[:t], 2 * end)
        self.con_rows[t:end] = views.rows[:n]
        ne, e = d.nefc, self.ne
        self.efc_start[i] = e
        if ne:
            if e + ne > len(self.efc):
                self.efc = _grown(self.efc, 2 * (e + ne))
            self.efc[e : e + ne] = d.efc_force
            self.ne = e + ne
        self.nc = end
        self.con_start[i + 1] = end

    def _grow(self, size: int) -> None:
        """Room for ``size`` samples."""
        for name in ("state", "target", "sites", "phase", "efc_start"):
            setattr(self, name, _grown(getattr(self, name), size))
        self.con_start = _grown(self.con_start, size + 1)

    def extend(
        self,
        state: NDArray[np.float64],
        target: NDArray[np.float64],
        sites: NDArray[np.float64],
        phase: int,
    ) -> None:
        """Append ``k`` samples without contacts at once: their states (k, nstate) (this
        log's state spec), targets (k, 9) [rad], sites (k, nsite, 3) [m] and ``phase``."""
        k = len(state)
        i = self.n
        if i + k > len(self.phase):
            self._grow(2 * (i + k))
        end = i + k
        self.state[i:end] = state
        self.target[i:end] = target
        self.sites[i:end] = sites
        self.phase[i:end] = phase
        self.con_start[i + 1 : end + 1] = self.nc
        self.n = end

    def contacts(
        self,
    ) -> tuple[NDArray[np.int64], NDArray[np.int32], NDArray[np.float64], NDArray[np.float64]]:
        """Every sample's contacts so far: where each sample's begin (n + 1,), their geoms
        (k, 2), distances [m] (k,) and normal forces [N] (k,), as new arrays."""
        n, nc = self.n, self.nc
        views = self._contacts.views
        if views is None or not nc:
            geom = np.zeros((0, 2), dtype=np.int32)
            dist, efc, dim = np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int32)
        else:
            if not views.still_valid(self.d):
                raise RuntimeError("the replay data's contact array moved")  # never happens
            rows = self.con_rows[:nc]
            geom, dist = views.field(rows, "geom"), views.field(rows, "dist")
            efc = views.field(rows, "efc_address").astype(np.int64)
            dim = views.field(rows, "dim")
        # Each contact's sample's first constraint force in the flat log.
        base = np.repeat(self.efc_start[:n], np.diff(self.con_start[: n + 1]))
        force = normal_forces(
            self.efc[: self.ne], np.where(efc >= 0, efc + base, -1), dim, self._pyramidal
        )
        return self.con_start[: n + 1].copy(), geom, dist, force


__all__ = ["ReplayLog", "normal_forces", "pad_contacts"]
