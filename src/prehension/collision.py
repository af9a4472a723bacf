"""Collision and clearance queries through MuJoCo's own contact detection.

Every check sets a posture in a scratch ``MjData``, runs ``mj_kinematics`` and
``mj_collision`` and reads the contacts' signed distances.  The checker works on a copy of the
scene's model whose geoms carry a margin, so that MuJoCo also reports pairs that are close but
not yet touching (positive distances up to the margin), and whose collision bits let only pairs
with a part of the body in them through (the object and the obstacles never meet each other,
the table is left out).  No geometry is computed here: only the selection of which contact
pairs count.

Two kinds of distance: :meth:`CollisionChecker.clearance` is the plain geometric one (movements
are judged by it), :meth:`CollisionChecker.min_distance` adds the precision grip's clearance
for the hand's non-distal parts at the object (goal postures are judged by it).
"""

from __future__ import annotations

import copy
import functools
import math
import weakref
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from prehension.model import HAND_BODIES, INDEX_PAD_SITE, PAD_BODIES, THUMB_PAD_SITE
from prehension.movement import Trajectory
from prehension.scene import Scene

#: Sites that, with the arm's body origins (its joints), make up the chain's moving points.
_CHAIN_SITES = ("index_tip", "thumb_tip", INDEX_PAD_SITE, THUMB_PAD_SITE)

#: Margin on every geom of the checker's model [m]: pairs closer than this are reported.
DEFAULT_MARGIN = 0.012

#: Two spheres, each with a margin of 1 cm, 1.5 cm apart: which way MuJoCo combines the two
#: geoms' margins of a pair (see :func:`_margin_share`).
_MARGIN_PROBE = """<mujoco><worldbody>
<geom type="sphere" size="0.1" margin="0.01"/>
<body pos="0.215 0 0"><freejoint/><geom type="sphere" size="0.1" margin="0.01"/></body>
</worldbody></mujoco>"""

#: MuJoCo's kinematics and collision pass, looked up once.
_kinematics, _collision = mujoco.mj_kinematics, mujoco.mj_collision
_add_reduce = np.add.reduce
_FLOAT = np.dtype(np.float64)


def posture_key(posture: NDArray[np.float64]) -> bytes:
    """The bytes a posture's answers are remembered by: its float64 values' own bytes (a
    NumPy float array's without a conversion's call; anything else converted first)."""
    if type(posture) is np.ndarray and posture.dtype is _FLOAT:
        return posture.tobytes()
    return np.asarray(posture, dtype=np.float64).tobytes()


#: Most postures whose clearance a checker remembers (then it forgets them all and starts
#: again): a whole via search asks about fewer.
_MEMO_SIZE = 8192


@dataclass(frozen=True)
class Clearance:
    """The result of a dense re-check of a movement.

    Attributes:
        min_distance: smallest signed distance between the body and anything (including
            itself) before the final moment [m]; capped at the checker's margin.
        deepest_penetration: largest penetration over all samples (>= 0) [m].
        worst_time: normalised time of the smallest distance, in [0, 1].
        pair: names of the two geoms at the smallest distance.
        samples: how many moments were checked.
    """

    min_distance: float
    deepest_penetration: float
    worst_time: float
    pair: tuple[str, str]
    samples: int


class CollisionChecker:
    """MuJoCo contact queries for one scene.

    Args:
        scene: the composed task scene.
        margin: distance within which the checker's model copy reports a pair [m] (each geom
            carries its share, :func:`_margin_share`).
        grip_clearance: extra distance that every part of the hand but the distal
            phalanges keeps from the object to grasp [m] (a precision grip), < ``margin``.
        capsules: represent each upright cylinder (object or obstacle) that spans the arm's
            plane by an upright capsule of the same radius centred on that plane
            (:func:`_cylinders_as_capsules`): the same distances to the planar arm, from
            MuJoCo's analytic capsule test instead of its general convex solver.
        midphase: keep MuJoCo's midphase (bounding-volume trees within a body pair) on; off
            by default: it missed pairs within the margin among several world-body obstacles,
            and is slower here.

    The model copies are made once per scene and setting and shared, read-only, by every
    checker of that scene and setting (each has its own ``MjData``): a planner made for each
    trial does not copy the scene's model again.
    """

    def __init__(
        self,
        scene: Scene,
        margin: float = DEFAULT_MARGIN,
        grip_clearance: float = 0.008,
        capsules: bool = True,
        midphase: bool = False,
    ) -> None:
        self.scene = scene
        self.margin = float(margin)
        prep = _prepared(scene, self.margin, float(grip_clearance), bool(capsules), bool(midphase))
        self.model, self.hand_model = prep.model, prep.hand_model
        # Scratch data: a pair left by a checker of the same setting that is gone, or new
        # (MuJoCo's allocation costs more than a whole goal search's retrieval).
        try:
            pair = prep.spare.pop()  # (atomic: threads never share a pair)
        except IndexError:
            pair = (mujoco.MjData(prep.model), mujoco.MjData(prep.hand_model))
        self.data, self.hand_data = pair
        weakref.finalize(self, prep.spare.append, pair)
        self.data.qpos[:] = prep.qpos
        mujoco.mj_kinematics(prep.model, self.data)
        self.hand_data.qpos[:] = prep.hand_qpos
        self.qpos_adr = scene.arm.qpos_adr
        self.obj_adr = scene.object_qpos_adr
        self.home_object = self.data.qpos[self.obj_adr : self.obj_adr + 7].copy()
        self.hand_pairs = prep.hand_pairs
        self.extra = prep.extra
        self._extra_rows = prep.extra_rows
        self._object_rows = prep.object_rows
        self._obstacle_rows = prep.obstacle_rows
        self._arm_bodies = prep.arm_bodies
        self._arm_sites = prep.arm_sites
        self._moved = prep.moved
        # (Each geom's joints whose turn moves it, as the bits of one integer.)
        self._moved_bits = [
            sum(1 << j for j in np.flatnonzero(col).tolist()) for col in prep.moved.T
        ]
        # (The joints of each set of those bits asked about, by the bits.)
        self._moving: dict[int, list[int]] = {}
        self._reach = scene.arm.distal_reach
        self.calls = 0
        # The answers of clearance by their postures' bytes (MuJoCo's answer for a posture
        # never changes: the object stays at its place), the last one of displacement.
        self._memo: dict[bytes, float] = {}
        self._last_displacement: tuple[bytes, float] = (b"", 0.0)
        # How far each joint's turn by a gradient's step may move any point, by step.
        self._turn_reach: dict[float, list[float]] = {}
        # The chain's points (joints, tips, pads) at postures asked about by displacement.
        self._points: dict[bytes, NDArray[np.float64]] = {}
        # (Views of the scratch data's arrays, made once.)
        self._qpos, self._xpos = self.data.qpos, self.data.xpos
        self._hand_qpos = self.hand_data.qpos
        # The bytes of the posture whose kinematics the scratch data holds (b"": unknown),
        # and of the one whose contacts it holds (mj_kinematics alone leaves them).
        self._held = b""
        self._contacts = b""
        self._site_xpos = self.data.site_xpos
        # (The scratch data's contact list: the bindings hand out one object per data, whose
        # fields always show the contacts of the last collision pass; read without the
        # property's cost.)
        self._contact = self.data.contact
        self._hand_contact = self.hand_data.contact
        # The chain's points as slices of MuJoCo's arrays where they are runs of ids (their
        # order does not matter: displacement takes the largest over them).
        self._body_run = _run(prep.arm_bodies)
        self._site_run = _run(prep.arm_sites)

    def set_posture(self, posture: NDArray[np.float64]) -> None:
        """Put the arm at ``posture`` (the object stays at its place on the table)."""
        self._held = b""
        self._qpos[self.qpos_adr] = posture

    def _collide(self, posture: NDArray[np.float64]) -> mujoco.MjData:
        """:meth:`set_posture`, then MuJoCo's kinematics and collision pass; the scratch data."""
        self._held = self._contacts = b""
        self._qpos[self.qpos_adr] = posture
        d = self.data
        _kinematics(self.model, d)
        _collision(self.model, d)
        self.calls += 1
        return d

    def min_distance(self, posture: NDArray[np.float64], with_object: bool = True) -> float:
        """Smallest distance of the body to anything at ``posture`` [m] (<= margin), with the
        grip clearance taken off the distances of the hand's non-distal parts to the object;
        ``with_object=False`` leaves the object to grasp out (obstacles and the body only)."""
        self._collide(posture)
        # (The few contacts one by one in Python floats: the same differences and the same
        # least as NumPy's over the strided contact fields, at half the cost; no contacts,
        # an empty list.)
        contact = self._contact
        near = contact.dist.tolist()
        if not near:
            return self.margin
        extra = self._extra_rows
        pairs = zip(near, contact.geom.tolist())
        if with_object:
            return min([x - extra[a][b] for x, (a, b) in pairs])
        drop = self._object_rows  # (the collision bits already drop pairs without the body)
        dist = [x - extra[a][b] for x, (a, b) in pairs if not drop[a][b]]
        return min(dist) if dist else self.margin

    def min_distances(self, posture: NDArray[np.float64]) -> tuple[float, float]:
        """:meth:`min_distance`, and the smallest distance of the body to the obstacles alone,
        from one collision pass [m] (each <= margin)."""
        self._collide(posture)
        contact = self._contact
        near = contact.dist.tolist()
        if not near:
            return self.margin, self.margin
        extra, obstacle = self._extra_rows, self._obstacle_rows
        geom = contact.geom.tolist()
        dist = [x - extra[a][b] for x, (a, b) in zip(near, geom)]
        apart = [v for v, (a, b) in zip(dist, geom) if obstacle[a][b]]
        return min(dist), min(apart) if apart else self.margin

    def clearance(self, posture: NDArray[np.float64]) -> float:
        """Smallest signed geometric distance of the body to anything, itself included, at
        ``posture`` [m] (<= margin; negative: penetration).

        The fast path of the movement checks: the model's collision bits already drop the
        pairs that do not count, so the value is the smallest contact distance.
        """
        # A posture asked about before answers from memory (the via search asks about the
        # moment that failed again, to push the via away from it, and the movement's moments
        # once more for its smallest distance).
        key = posture_key(posture)
        memo = self._memo
        value = memo.get(key)
        if value is not None:
            return value
        # (:meth:`_collide` written out: this is the movement checks' inner loop.)
        self._qpos[self.qpos_adr] = posture
        d, m = self.data, self.model
        _kinematics(m, d)
        _collision(m, d)
        self.calls += 1
        self._held = self._contacts = key
        # (A Python min over the few distances: a NumPy reduction costs more than MuJoCo's
        # kinematics here; no contacts, an empty list.)
        near = self._contact.dist.tolist()
        value = min(near) if near else self.margin
        if len(memo) >= _MEMO_SIZE:
            memo.clear()
        memo[key] = value
        return value

    def clearance_gradient(
        self, posture: NDArray[np.float64], eps: float
    ) -> tuple[float, NDArray[np.float64]]:
        """:meth:`clearance` at ``posture`` and its forward differences along each joint,
        ``(clearance(posture + eps e_j) - clearance(posture)) / eps`` [m/rad], shape (9,).

        A joint whose turn by ``eps`` cannot change the smallest distance is not asked
        about (its difference is exactly 0): every contact with a geom that the turn moves
        is farther than the smallest distance by more than the turn can move any point
        (``eps`` times the joint's distal reach, twice over), and so is the margin beyond
        which MuJoCo reports no pair; the smallest distance then belongs to a pair that
        does not move, whose distance MuJoCo computes from the same numbers again.

        The contacts at ``posture`` are MuJoCo's from the last query where that was the last
        posture asked about (the movement check's failing moment, as a rule), else asked for.
        """
        q = np.asarray(posture, dtype=np.float64)
        key = q.tobytes()
        if key == self._contacts:
            d = self.data  # (its contacts are those at ``posture``)
        else:
            d = self._collide(q)
            self._held = self._contacts = key
        # How far past the smallest distance each joint's turn may reach (9 floats).
        reach = self._turn_reach.get(eps)
        if reach is None:
            reach = self._turn_reach[eps] = (2.0 * abs(eps) * self._reach + 1e-9).tolist()
        if d.ncon:
            contact = self._contact
            near = contact.dist.tolist()
            dist = min(near)
            # (Joint by joint in Python floats: the same sums and comparisons as over the
            # arrays of every joint and contact, for less on a few contacts.)
            # Each joint's nearest contact among those with a geom that its turn moves
            # (some contact within a limit, exactly when the nearest is).
            bits, moving = self._moved_bits, self._moving
            nearest = [math.inf] * len(reach)
            for x, (a, b) in zip(near, contact.geom.tolist()):
                m = bits[a] | bits[b]
                joints = moving.get(m)
                if joints is None:
                    joints = moving[m] = [j for j in range(len(reach)) if m >> j & 1]
                for j in joints:
                    if x < nearest[j]:
                        nearest[j] = x
            margin = self.margin
            asked = []
            for j, r in enumerate(reach):
                limit = r + dist
                if limit >= margin or nearest[j] <= limit:
                    asked.append(j)
        else:
            dist = self.margin
            asked = list(range(len(q)))
        self._memo.setdefault(key, dist)
        grad = np.zeros(len(q))
        for j in asked:
            dq = q.copy()
            dq[j] += eps
            grad[j] = (self.clearance(dq) - dist) / eps
        return dist, grad

    def displacement(
        self,
        a: NDArray[np.float64],
        b: NDArray[np.float64],
        ka: bytes | None = None,
        kb: bytes | None = None,
    ) -> float:
        """Largest distance [m] that any joint, tip or pad of the arm moves between postures
        ``a`` and ``b`` (MuJoCo's forward kinematics; no collision query); ``ka``, ``kb``:
        their bytes, where the caller already has them."""
        if ka is None:
            ka = np.asarray(a, dtype=np.float64).tobytes()
        if kb is None:
            kb = np.asarray(b, dtype=np.float64).tobytes()
        key = ka + kb
        last = self._last_displacement
        if key == last[0]:
            return last[1]
        # (``b`` first: as a rule the posture last asked about, whose kinematics the scratch
        # data still holds.)
        pb = self._chain_points(b, kb)
        diff = pb - self._chain_points(a, ka)
        diff *= diff
        # (NumPy's own sum, without the method's Python layers: the same numbers.)
        value = math.sqrt(max(_add_reduce(diff, 1).tolist()))
        self._last_displacement = (key, value)
        return value

    def _chain_points(self, posture: NDArray[np.float64], key: bytes) -> NDArray[np.float64]:
        """The chain's joints, tips and pads at ``posture`` (bytes ``key``) [m], (n, 3): from
        MuJoCo's kinematics, or remembered from the last time."""
        points = self._points.get(key)
        if points is None:
            if key != self._held:  # (else the scratch data holds its kinematics already)
                self._qpos[self.qpos_adr] = posture
                _kinematics(self.model, self.data)
                self._held = key
            points = np.concatenate((self._xpos[self._body_run], self._site_xpos[self._site_run]))
            if len(self._points) >= _MEMO_SIZE:
                self._points.clear()
            self._points[key] = points
        return points

    def closest(self, posture: NDArray[np.float64]) -> tuple[float, tuple[str, str]]:
        """Smallest geometric distance (as :meth:`clearance`) and the names of the two geoms
        that meet there."""
        contact = self._collide(posture).contact
        dist, geom = contact.dist, contact.geom
        if not dist.size:
            return self.margin, ("", "")
        i = int(np.argmin(dist))
        names = (self.model.geom(int(geom[i, 0])).name, self.model.geom(int(geom[i, 1])).name)
        return float(dist[i]), names

    def hand_min_distance(
        self, posture: NDArray[np.float64], object_xy: NDArray[np.float64], object_yaw: float
    ) -> float:
        """Smallest distance of the hand to itself or to the object moved to ``object_xy``.

        Used for the hand's goal (constraints 1-2): the object is placed between the pads,
        wherever the arm happens to hold the hand.  Asked on the hand's own model copy
        (:attr:`hand_model`), whose collision bits keep only the hand and the object.
        """
        x, y = object_xy
        return self.hand_distance(posture, float(x), float(y), float(object_yaw))

    def hand_distance(self, posture: NDArray[np.float64], x: float, y: float, yaw: float) -> float:
        """:meth:`hand_min_distance` with the object's place as three floats, ``x``, ``y``
        [m] and ``yaw`` [rad] (the hand's goal search asks this some hundred times a plan)."""
        qpos = self._hand_qpos
        qpos[self.qpos_adr] = posture
        a = self.obj_adr
        qpos[a] = x
        qpos[a + 1] = y
        half = 0.5 * yaw
        qpos[a + 3] = math.cos(half)
        qpos[a + 6] = math.sin(half)
        _kinematics(self.hand_model, self.hand_data)
        _collision(self.hand_model, self.hand_data)
        self.calls += 1
        # (The few contacts one by one in Python floats: the same differences and the same
        # least, without NumPy's per-call cost on the strided contact fields; no contacts,
        # an empty list.)
        contact = self._hand_contact
        dist = contact.dist.tolist()
        if not dist:
            return self.margin
        extra = self._extra_rows
        return min([x - extra[a][b] for x, (a, b) in zip(dist, contact.geom.tolist())])

    def path_clear(
        self,
        postures: NDArray[np.float64],
        clearance: NDArray[np.float64],
        order: NDArray[np.int64] | None = None,
    ) -> tuple[bool, int]:
        """Whether every posture keeps its required (geometric) clearance.

        Args:
            postures: moments of a movement [rad], shape (g, 9).
            clearance: required distance at each moment [m], shape (g,).
            order: the order to check the moments in (the first to fail ends the check).

        Returns:
            ``(clear, index)``: ``index`` is the first moment that failed, or -1.
        """
        idx = range(len(postures)) if order is None else order
        for i in idx:
            if self.clearance(postures[i]) < clearance[i]:
                return False, int(i)
        return True, -1


def _run(ids: NDArray[np.int64]) -> slice | NDArray[np.int64]:
    """``ids`` as a slice where they are the ids from one to another in some order (the
    same rows of an array, read without a copy by index), else ``ids`` themselves."""
    low, high = int(ids.min()), int(ids.max())
    if high - low + 1 == len(ids) == len(set(ids.tolist())):
        return slice(low, high + 1)
    return ids


@dataclass(frozen=True)
class _Prepared:
    """A checker's model copies and pair tables for one scene and setting (read-only once
    made; shared by every checker of that scene and setting, each with its own data), and
    the scratch data of checkers that are gone, for the next ones."""

    model: mujoco.MjModel
    hand_model: mujoco.MjModel
    qpos: NDArray[np.float64]
    hand_qpos: NDArray[np.float64]
    hand_pairs: NDArray[np.bool_]
    extra: NDArray[np.float64]
    arm_bodies: NDArray[np.int64]
    arm_sites: NDArray[np.int64]
    moved: NDArray[np.bool_]
    extra_rows: list[list[float]]
    object_rows: list[list[bool]]
    obstacle_rows: list[list[bool]]
    spare: list[tuple[mujoco.MjData, mujoco.MjData]] = field(default_factory=list)


#: Prepared model copies per scene (by identity; dropped with the scene) and setting.
_PREPARED: dict[
    int, tuple[weakref.ref[Scene], dict[tuple[float, float, bool, bool], _Prepared]]
] = {}


def _forget(ref: weakref.ref[Scene], key: int) -> None:
    entry = _PREPARED.get(key)
    if entry is not None and entry[0] is ref:
        del _PREPARED[key]


def _prepared(
    scene: Scene, margin: float, grip_clearance: float, capsules: bool, midphase: bool
) -> _Prepared:
    """The checker's model copies for ``scene``, made once per scene and setting (see
    :class:`CollisionChecker` for what they hold)."""
    entry = _PREPARED.get(id(scene))
    if entry is None or entry[0]() is not scene:
        entry = (weakref.ref(scene, functools.partial(_forget, key=id(scene))), {})
        _PREPARED[id(scene)] = entry
    key = (margin, grip_clearance, capsules, midphase)
    found = entry[1].get(key)
    if found is None:
        found = _prepare(scene, *key)
        entry[1][key] = found
    return found


@functools.cache
def _margin_share() -> float:
    """The share of a pair's margin each of its geoms carries, so that MuJoCo reports a pair
    exactly when it is closer than the checker's margin: MuJoCo 3 reports a pair within the
    larger of its two geoms' margins (share 1), MuJoCo 4 within their sum (share 1/2).
    Probed once on two spheres whose gap lies between the two readings."""
    m = mujoco.MjModel.from_xml_string(_MARGIN_PROBE)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    mujoco.mj_collision(m, d)
    return 0.5 if d.ncon else 1.0


def _prepare(
    scene: Scene, margin: float, grip_clearance: float, capsules: bool, midphase: bool
) -> _Prepared:
    m = copy.deepcopy(scene.model)
    # Every pair the checks count has two geoms of the checker's margin share, so MuJoCo
    # reports it within ``margin`` whichever way its version combines them.
    m.geom_margin[:] = margin * _margin_share()
    # Nothing the checks ask about involves the table (the arm lies above it; the object
    # rests on it), so it leaves the checker's model: half the cost of mj_collision.
    table = m.geom("table").id
    m.geom_contype[table] = m.geom_conaffinity[table] = 0
    ng = m.ngeom
    arm = np.zeros(ng, dtype=bool)
    arm[list(scene.arm_geoms)] = True
    data = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, data, 0)
    if capsules:
        _cylinders_as_capsules(m, data, np.flatnonzero(~arm), scene.arm.plane_z)
    # Collision bits: the body's geoms (bit 0 both ways) meet each other and everything
    # else; the object and the obstacles (contype bit 0, no affinity) meet only the body.
    solid = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
    m.geom_contype[arm] = m.geom_conaffinity[arm] = 1
    m.geom_contype[solid & ~arm] = 1
    m.geom_conaffinity[solid & ~arm] = 0
    if not midphase:
        # MuJoCo's bounding-volume pass inside a body pair drops geom pairs that are within
        # the margin when several obstacles share the world body (too large clearances
        # near obstacles), and with a capsule or two per body it costs more than it saves;
        # without it every pair that the broad phase passes reaches the narrow phase.
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_MIDPHASE)
    obj_adr = scene.object_qpos_adr
    hand_ids = {m.body(b).id for b in HAND_BODIES}
    hand = arm & np.isin(m.geom_bodyid, list(hand_ids))
    obj = np.zeros(ng, dtype=bool)
    obj[scene.object_geom] = True
    # Pairs that count for hand-only checks: the hand against the object or itself (the
    # collision bits already keep only pairs with a part of the body in them).
    hand_obj = (hand[:, None] & (hand | obj)[None, :]) | ((hand | obj)[:, None] & hand[None, :])
    hand_pairs = hand_obj
    # The hand's checks run on their own copy, in which only the hand and the object take
    # part in collisions: MuJoCo's collision bits select exactly ``hand_pairs`` (and its
    # broad phase skips the rest of the body and the obstacles).
    hm = copy.deepcopy(m)
    others = ~(hand | obj)
    hm.geom_contype[others] = hm.geom_conaffinity[others] = 0
    hand_data = mujoco.MjData(hm)
    hand_data.qpos[:] = data.qpos
    hand_data.qpos[obj_adr + 4 : obj_adr + 6] = 0.0
    # A precision grip: at the object only the distal phalanges come close; every other
    # part of the hand keeps ``grip_clearance`` more (subtracted from its distances).
    distal = np.isin(m.geom_bodyid, [m.body(b).id for b in PAD_BODIES])
    extra = np.zeros((ng, ng))
    others = hand & ~distal
    extra[np.ix_(others, obj)] = grip_clearance
    extra[np.ix_(obj, others)] = grip_clearance
    # The geoms of the obstacles (their pairs: min_distances' second answer).
    obstacle = np.zeros(ng, dtype=bool)
    obstacle[list(scene.obstacle_geoms)] = True
    arm_bodies = np.unique(m.geom_bodyid[arm])
    # The chain's points beyond its joints: the tips and the pads (not the grasp site,
    # a tool point in front of the palm).
    arm_sites = np.array([m.site(n).id for n in _CHAIN_SITES])
    # The geoms that each of the arm's joints (Table 1 order) carries: those of its body and
    # of every body beyond it.
    qpos_adr = list(scene.arm.qpos_adr)
    joint_of = {int(m.jnt_qposadr[j]): j for j in range(m.njnt)}
    beyond = np.eye(m.nbody, dtype=bool)  # beyond[b, a]: body b is a or lies beyond it
    for b in range(1, m.nbody):  # (a parent's id is smaller than its children's)
        beyond[b] |= beyond[int(m.body_parentid[b])]
    roots = [int(m.jnt_bodyid[joint_of[int(adr)]]) for adr in qpos_adr]
    moved = np.ascontiguousarray(beyond[m.geom_bodyid][:, roots].T)
    return _Prepared(
        m,
        hm,
        data.qpos.copy(),
        hand_data.qpos.copy(),
        hand_pairs,
        extra,
        arm_bodies,
        arm_sites,
        moved,
        extra.tolist(),
        # (The pair tables as nested lists: the checks read a few entries at a time.)
        (obj[:, None] | obj[None, :]).tolist(),
        (obstacle[:, None] | obstacle[None, :]).tolist(),
        # (The scratch data made here, for the first checker: every check sets the posture
        # and recomputes the kinematics before it reads anything.)
        [(data, hand_data)],
    )


def _cylinders_as_capsules(
    m: mujoco.MjModel,
    d: mujoco.MjData,
    geoms: NDArray[np.int64],
    plane_z: float,
    tol: float = 1e-9,
) -> None:
    """Turn upright cylinders that span the arm's plane into upright capsules, in place.

    Every collision geom of the arm is a capsule whose axis lies in the plane ``z = plane_z``,
    so its closest points to an upright cylinder lie in that plane, where the cylinder's
    cross-section is its circle.  A capsule of the same radius centred on the plane has the
    same cross-section there, hence the same signed distances to the arm; MuJoCo tests
    capsule pairs analytically, about twice as fast as the general convex solver that a
    cylinder needs.  Cylinders that are tilted or do not reach across the plane are kept.
    ``d`` holds the scene's rest state (its kinematics are recomputed here).
    """
    mujoco.mj_kinematics(m, d)
    for g in geoms.tolist():
        if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_CYLINDER:
            continue
        axis = d.geom_xmat[g].reshape(3, 3)[:, 2]
        centre_z = float(d.geom_xpos[g][2])
        radius, half = float(m.geom_size[g][0]), float(m.geom_size[g][1])
        if abs(abs(float(axis[2])) - 1.0) > tol or not (
            centre_z - half < plane_z < centre_z + half
        ):
            continue
        body_rot = d.xmat[m.geom_bodyid[g]].reshape(3, 3)
        m.geom_pos[g] += body_rot.T @ np.array([0.0, 0.0, plane_z - centre_z])
        straight = min(half, 0.5 * radius)
        m.geom_type[g] = mujoco.mjtGeom.mjGEOM_CAPSULE
        m.geom_size[g][1] = straight
        m.geom_rbound[g] = radius + straight
        m.geom_aabb[g] = (0.0, 0.0, 0.0, radius, radius, radius + straight)


def recheck(checker: CollisionChecker, trajectory: Trajectory, samples: int) -> Clearance:
    """Check a trajectory at ``samples`` evenly spaced moments after its start.

    The planner checks g moments; this re-check (usually 10 g) shows what falls between them.
    """
    moments = trajectory.moments(samples)
    best, pair, when, deepest = checker.margin, ("", ""), 1.0, 0.0
    for i, q in enumerate(moments):
        dist, names = checker.closest(q)
        deepest = max(deepest, -dist)
        if i < len(moments) - 1 and dist < best:
            best, pair, when = dist, names, (i + 1) / samples
    return Clearance(best, deepest, when, pair, samples)
