"""The replay's grip controller: it reads where the pads touch the object, in one pass over
MuJoCo's contacts, and turns a grip force into the digits' position targets.

Each update the digit targets are offset by ``J_c^T f n / kp`` (the torques that press each
pad with the force ``f`` along the contact normal ``n``, asked of position servos of
stiffness ``kp``), and the grip level follows the load (:meth:`GripController.follow_load`).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import NDArray

from prehension.replay_contacts import ContactCache

#: Where a pad's phalanx touches the object: the contact point (3,) [m], the unit normal (3,)
#: from the pad into the object, and the phalanx's body.
PadHit = tuple[NDArray[np.float64], NDArray[np.float64], int]

# A PadHit with its normal as three floats.
_Hit = tuple[NDArray[np.float64], tuple[float, ...], int]

#: The two digit chains (Table 1 indices) that carry the pads: index, then thumb.
DIGIT_CHAINS: tuple[tuple[int, ...], tuple[int, ...]] = ((4, 5, 6), (3, 7, 8))

#: Most the grip-load coupling may raise the squeeze, in multiples of the grip force.
GRIP_LOAD_LIMIT = 3.0

#: Gain of the grip-load coupling [1/s]: the grip level rises by this rate times the relative
#: shortfall of the less loaded pad's force (0.2 a control period at 500 Hz).
GRIP_LOAD_GAIN = 100.0


class GripController:
    """The grip of one replay: its contact reading, its level and its targets.

    Args:
        m: the replay's model.
        d: its data (read at each call).
        obj: the object's geom.
        pad_geoms: each pad phalanx's geoms (index, then thumb).
        pad_sites: the index and thumb pad sites.
        vadr: the nine joints' dof addresses, Table 1 order.
        kp: the nine position servos' stiffness [N m/rad].
        grip_force: normal force each pad is commanded to press with [N].
        grip_rate: the controller's update rate [Hz] (the load coupling's gain is per update).
        base: the targets the grip offsets (9,) [rad].
        contacts: the views of ``d``'s contacts (default: made here at the first contact).

    Attributes:
        base: the targets the grip offsets, (9,) [rad].
        line: the pad line's unit direction (2,), from the index pad to the thumb pad; the
            direction a digit without contact presses along.
        level: the grip level, in multiples of ``grip_force``.
    """

    def __init__(
        self,
        m: mujoco.MjModel,
        d: mujoco.MjData,
        obj: int,
        pad_geoms: tuple[frozenset[int], ...],
        pad_sites: tuple[int, int],
        vadr: NDArray[np.int64],
        kp: NDArray[np.float64],
        grip_force: float,
        grip_rate: float,
        base: NDArray[np.float64],
        contacts: ContactCache | None = None,
    ) -> None:
        self.m, self.d = m, d
        self._contacts = ContactCache(d) if contacts is None else contacts
        self.obj = obj
        self.pad_sites = pad_sites
        self.grip_force, self.grip_rate = grip_force, grip_rate
        # Which pad's phalanx each geom belongs to (-1: neither).
        self.pad_of = np.full(m.ngeom, -1, dtype=np.int64)
        for k, geoms in enumerate(pad_geoms):
            self.pad_of[list(geoms)] = k
        self._pad_of_list: list[int] = self.pad_of.tolist()
        self._body_of: list[int] = m.geom_bodyid.tolist()
        # Per digit chain: its joints, their dofs and their servo gains.
        self._chain_lists = tuple(
            tuple(zip(c, vadr[list(c)].tolist(), kp[list(c)].tolist(), strict=True))
            for c in DIGIT_CHAINS
        )
        self._force = np.zeros(6)
        self._jac = np.zeros((3, m.nv))
        self.base = base
        self.line = np.array([1.0, 0.0])
        self.level = 0.0

    @property
    def base(self) -> NDArray[np.float64]:
        """The targets the grip offsets, (9,) [rad] (a copy of those set)."""
        return self._base

    @base.setter
    def base(self, value: NDArray[np.float64]) -> None:
        self._base = np.array(value, dtype=np.float64)
        self._base_list: list[float] = self._base.tolist()

    def pad_state(
        self,
    ) -> tuple[NDArray[np.bool_], NDArray[np.float64], tuple[PadHit | None, PadHit | None]]:
        """The pads on the object, from the contacts of the last physics step, in one pass.

        Returns:
            Whether each pad's phalanx touches the object (distance <= 0), shape (2,); its
            normal force on the object [N], shape (2,), summed in contact order; and where
            each touches it (:data:`PadHit`: the deepest contact within 0.1 mm; ``None``
            without one).
        """
        touch, force, hits = self._read()
        pad_hits = tuple(None if h is None else (h[0].copy(), np.array(h[1]), h[2]) for h in hits)
        return np.array(touch), np.array(force), (pad_hits[0], pad_hits[1])

    def _read(self) -> tuple[list[bool], list[float], tuple[_Hit | None, _Hit | None]]:
        """:meth:`pad_state` as plain lists, each hit's normal as three floats and its point
        a view of MuJoCo's contact (valid until the next step: a grasp has a handful of
        contacts, where per-element NumPy costs more than the loop)."""
        d = self.d
        n = d.ncon
        if n == 0:
            return [False, False], [0.0, 0.0], (None, None)
        views = self._contacts.views or self._contacts.make()
        geom = views.geom[:n].tolist()
        dist = views.dist[:n].tolist()
        obj, pad_of = self.obj, self._pad_of_list
        touch = [False, False]
        force = [0.0, 0.0]
        deepest = [math.inf, math.inf]
        best = [-1, -1]
        out = self._force
        for i in range(n):
            g1, g2 = geom[i]
            if g1 == obj:
                k = pad_of[g2]
            elif g2 == obj:
                k = pad_of[g1]
            else:
                continue
            if k < 0:
                continue
            di = dist[i]
            if di <= 0:
                touch[k] = True
                mujoco.mj_contactForce(self.m, d, i, out)
                force[k] += float(out[0])
            if di <= 1e-4 and di < deepest[k]:
                deepest[k] = di
                best[k] = i
        if best[0] < 0 and best[1] < 0:
            return touch, force, (None, None)
        hits: list[_Hit | None] = [None, None]
        frame, pos = views.frame, views.pos
        for k, i in enumerate(best):
            if i < 0:
                continue
            g1, g2 = geom[i]
            nx, ny, nz = frame[i, :3].tolist()  # MuJoCo's normal points from geom1 to geom2
            if g1 == obj:
                nx, ny, nz = -nx, -ny, -nz
            other = g2 if g1 == obj else g1
            hits[k] = (pos[i], (nx, ny, nz), self._body_of[other])
        return touch, force, (hits[0], hits[1])

    def follow_load(self, force: NDArray[np.float64]) -> None:
        """Grip-load coupling: raise the squeeze while the less loaded pad presses with less
        than the grip force, relax it back towards the grip force otherwise.

        When the transport drags the object, one pad pushes it and the other unloads; with a
        fixed squeeze the unloaded pad can leave the surface, and an object held by one pad
        pivots on the table.  People raise their grip force with the load (Johansson and
        Westling 1984); here the grip level is integrated from the shortfall of the smaller
        pad force (``force``, the pads' normal forces [N]) at :data:`GRIP_LOAD_GAIN`, within
        [1, :data:`GRIP_LOAD_LIMIT`] times the grip force.
        """
        self._follow(float(force.min()))

    def _follow(self, least: float) -> None:
        """:meth:`follow_load` of the smaller pad force ``least`` [N]."""
        short = (self.grip_force - least) / self.grip_force
        gain = GRIP_LOAD_GAIN / self.grip_rate
        self.level = min(max(self.level + gain * short, 1.0), GRIP_LOAD_LIMIT)

    def targets(
        self, base: NDArray[np.float64], hits: tuple[PadHit | None, PadHit | None]
    ) -> NDArray[np.float64]:
        """Digit targets that press each pad on the object with the grip force (times the
        current grip level), recomputed from the present contacts (``hits``, from
        :meth:`pad_state`).

        The joint torques ``J_c^T f n`` that a force ``f`` along the contact normal ``n`` at
        the contact point needs (``J_c`` the digit's Jacobian at that point, MuJoCo's
        ``mj_jac``) are asked of the position servos as target offsets ``tau / kp``.  Where a
        digit has no contact, its pad site and the pad line stand in.  A Jacobian taken at
        the pad site instead of the contact, and a direction along the pad line instead of the
        normal, leave the pad pressing with the wrong lever arm: up to a third less force
        than commanded when the object touches the phalanx away from the pad site.
        """
        return self._targets(
            base,
            tuple(
                None if h is None else (h[0], tuple(np.asarray(h[1]).tolist()), h[2]) for h in hits
            ),
        )

    def _targets(
        self, base: NDArray[np.float64], hits: tuple[_Hit | None, ...]
    ) -> NDArray[np.float64]:
        """:meth:`targets` of :meth:`_read`'s hits."""
        return np.array(self._target_list(base.tolist(), hits))

    def _target_list(self, out: list[float], hits: tuple[_Hit | None, ...]) -> list[float]:
        """:meth:`_targets` on plain floats: ``out`` (the base targets, nine floats) is
        offset in place and returned."""
        m, d = self.m, self.d
        # Three joints a digit: plain floats (the same IEEE products and sums as NumPy's
        # elementwise ones, without an array per operation).
        jac = self._jac
        nv = m.nv
        f = self.grip_force * self.level
        for k, chain in enumerate(self._chain_lists):
            hit = hits[k]
            if hit is None:
                mujoco.mj_jacSite(m, d, jac, None, self.pad_sites[k])
                ux, uy = float(self.line[0]), float(self.line[1])
                if k:
                    ux, uy = -ux, -uy
            else:
                point, normal, body = hit
                ux, uy = normal[0], normal[1]
                norm = max(math.sqrt(ux * ux + uy * uy), 1e-9)
                ux, uy = ux / norm, uy / norm
                mujoco.mj_jac(m, d, jac, None, point, body)
            # J^T (f u) with u in the table's plane: the Jacobian's x and y rows (their
            # entries read one by one, as the floats a list of them holds).
            item = jac.item
            fx, fy = f * ux, f * uy
            for c, dof, kp in chain:
                out[c] = out[c] + (item(dof) * fx + item(nv + dof) * fy) / kp
        return out

    def touching(self) -> list[bool]:
        """Whether each pad's phalanx touches the object (distance <= 0), from the contacts
        of the last physics step: :meth:`pad_state`'s first answer, without the forces."""
        touch = [False, False]
        d = self.d
        n = d.ncon
        if n == 0:
            return touch
        views = self._contacts.views or self._contacts.make()
        obj, pad_of = self.obj, self._pad_of_list
        for (g1, g2), di in zip(views.geom[:n].tolist(), views.dist[:n].tolist(), strict=True):
            if di > 0:
                continue
            k = pad_of[g2] if g1 == obj else pad_of[g1] if g2 == obj else -1
            if k >= 0:
                touch[k] = True
        return touch

    def update(self, rows: NDArray[np.float64], fingers: list[int] | slice) -> None:
        """From the present contacts: follow the load (:meth:`follow_load`), then
        write the grip's digit targets into ``rows`` (in place), shape (k, 9)."""
        _, force, hits = self._read()
        f0, f1 = force
        # The smaller force as NumPy's min takes it (a NaN wins).
        self._follow(f0 if f0 < f1 or f0 != f0 else f1)
        out = self._target_list(self._base_list.copy(), hits)
        if isinstance(fingers, slice):
            rows[:, fingers] = out[fingers]
        else:
            rows[:, fingers] = [out[i] for i in fingers]


__all__ = ["DIGIT_CHAINS", "GRIP_LOAD_GAIN", "GRIP_LOAD_LIMIT", "GripController", "PadHit"]
