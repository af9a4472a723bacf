"""The replay's collision pairs that can never touch, proved so and left out of its model.

MuJoCo tests every geom pair its collision bits admit and its broad phase passes at every
step.  The trunk sits beside the shoulder on the world's body, which the broad phase pairs
with every body, so the trunk's box and the upper arm's capsule reach the capsule-box test
at every step of a replay (with the forearm's, about 4 % of a replay's MuJoCo work), though
the shoulder's range keeps them centimetres apart.  :func:`never_touching` proves which
pairs of a fixed geom (one on the world's body that is not an obstacle: the body's own
trunk) and an arm geom no posture within the joint ranges (widened by :data:`SLACK`) brings
within :data:`CLEARANCE` of contact, asking MuJoCo's own distance query
(``mj_geomDistance``); :func:`without_pairs` re-encodes the collision bits of the replay's
model copy so that exactly the other pairs remain.  A pair that never touches makes no
contact, so every step, contact and record is the same, bit for bit.

The proof is a branch and bound over the joints between the world and the arm geom's body
(hinges only): a box of joint angles is cleared where the distance at its centre, less the
most any point of the geom can move within the box (per joint its half-width times an upper
bound of the point's distance from the joint's axis, the chain's link lengths plus the
geom's bounding radius), exceeds the clearance.  Boxes whose centre comes within the
clearance, or a search past its budget, leave the pair in.
"""

from __future__ import annotations

import copy
import math

import mujoco
import numpy as np

from prehension.scene import Scene

#: How far past its range a joint is taken to reach in the proof [rad]: MuJoCo's joint limits
#: are soft constraints, passed by milliradians under the replay's forces.
SLACK = 0.1

#: Nearest a pair may come, beyond its contact margin, to be left out [m].
CLEARANCE = 0.002

#: Distance queries one pair's proof may ask before it gives up (the pair then stays).
BUDGET = 3000

#: Most joints between the world and a geom's body for its pairs to be tried.
MAX_JOINTS = 3

_HINGE = int(mujoco.mjtJoint.mjJNT_HINGE)

#: Geom types whose shape their type and size give whole (not meshes, height fields, SDFs).
_PRIMITIVE = frozenset(
    int(t)
    for t in (
        mujoco.mjtGeom.mjGEOM_PLANE,
        mujoco.mjtGeom.mjGEOM_SPHERE,
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        mujoco.mjtGeom.mjGEOM_ELLIPSOID,
        mujoco.mjtGeom.mjGEOM_CYLINDER,
        mujoco.mjtGeom.mjGEOM_BOX,
    )
)

#: Proofs already made, by the geometry they depend on (the same arm and trunk in every scene).
_PROVED: dict[bytes, bool] = {}


def _chain(m: mujoco.MjModel, body: int) -> list[int] | None:
    """The joints from the world to ``body``, root first; ``None`` where one is not a
    hinge or a body on the way has more than one joint."""
    joints: list[int] = []
    b = body
    while b > 0:
        n = int(m.body_jntnum[b])
        if n > 1:
            return None
        if n == 1:
            j = int(m.body_jntadr[b])
            if int(m.jnt_type[j]) != _HINGE:
                return None
            joints.append(j)
        b = int(m.body_parentid[b])
    return joints[::-1]


def _related(m: mujoco.MjModel, a: int, b: int) -> bool:
    """MuJoCo's collision-bit filter of geoms ``a`` and ``b``."""
    ct, ca = m.geom_contype, m.geom_conaffinity
    return bool((int(ct[a]) & int(ca[b])) | (int(ct[b]) & int(ca[a])))


def _ancestors(m: mujoco.MjModel, body: int) -> list[int]:
    """``body`` and the bodies above it, the world's body left out."""
    out = []
    while body > 0:
        out.append(body)
        body = int(m.body_parentid[body])
    return out


def _key(m: mujoco.MjModel, fixed: int, geom: int, joints: list[int]) -> bytes:
    """The bytes the proof of ``fixed`` and ``geom`` depends on: their shapes and margins,
    where each sits on its body, the bodies' poses up to the world and the joints' axes,
    anchors, references and ranges."""
    moving = _ancestors(m, int(m.geom_bodyid[geom]))
    bodies = moving + _ancestors(m, int(m.geom_bodyid[fixed]))
    adr = [int(m.jnt_qposadr[j]) for j in joints]
    parts = [
        np.array([m.geom_type[fixed], m.geom_type[geom], len(moving), len(bodies)]),
        m.geom_size[[fixed, geom]],
        m.geom_pos[[fixed, geom]],
        m.geom_quat[[fixed, geom]],
        m.geom_margin[[fixed, geom]],
        m.body_pos[bodies],
        m.body_quat[bodies],
        m.jnt_pos[joints],
        m.jnt_axis[joints],
        m.jnt_range[joints],
        m.qpos0[adr],
        np.array(m.jnt_limited[joints], dtype=np.float64),
        np.array([SLACK, CLEARANCE, BUDGET], dtype=np.float64),
    ]
    return b"".join(np.ascontiguousarray(p, dtype=np.float64).tobytes() for p in parts)


def _proved_apart(
    m: mujoco.MjModel, d: mujoco.MjData, fixed: int, geom: int, joints: list[int]
) -> bool:
    """Whether no posture of ``joints`` within their ranges widened by :data:`SLACK` brings
    ``geom`` within the pair's contact margin plus :data:`CLEARANCE` of the world-fixed ``fixed``
    (``d``: scratch data, its other joints anywhere)."""
    adr = [int(m.jnt_qposadr[j]) for j in joints]
    lo = []
    hi = []
    for j in joints:
        if m.jnt_limited[j]:
            lo.append(float(m.jnt_range[j, 0]) - SLACK)
            hi.append(float(m.jnt_range[j, 1]) + SLACK)
        else:
            lo.append(-math.pi)
            hi.append(math.pi)
    # MuJoCo 4 reports a pair within the sum of its geoms' margins, MuJoCo 3 within the
    # larger one: the sum bounds both.
    need = float(m.geom_margin[fixed]) + float(m.geom_margin[geom]) + CLEARANCE
    # Each joint's lever: the chain's link lengths from its anchor to the geom's centre plus
    # the geom's bounding radius, a bound of any of its points' distance from the axis (the
    # lengths between consecutive anchors are fixed by the rigid bodies between them).
    d.qpos[adr] = [0.5 * (a + b) for a, b in zip(lo, hi, strict=True)]
    mujoco.mj_kinematics(m, d)
    points = [d.xanchor[j].copy() for j in joints] + [d.geom_xpos[geom].copy()]
    links = [float(np.linalg.norm(points[i + 1] - points[i])) for i in range(len(joints))]
    rbound = float(m.geom_rbound[geom])
    lever = [sum(links[i:]) + rbound for i in range(len(joints))]
    stack = [(lo, hi)]
    asked = 0
    while stack:
        a, b = stack.pop()
        if asked >= BUDGET:
            return False
        centre = [0.5 * (x + y) for x, y in zip(a, b, strict=True)]
        d.qpos[adr] = centre
        mujoco.mj_kinematics(m, d)
        dist = mujoco.mj_geomDistance(m, d, fixed, geom, 1.0, None)
        asked += 1
        if dist <= need:
            return False
        moves = [0.5 * (y - x) * L for x, y, L in zip(a, b, lever, strict=True)]
        if dist - sum(moves) > need:
            continue
        k = max(range(len(moves)), key=moves.__getitem__)
        mid = centre[k]
        stack.append((a, b[:k] + [mid] + b[k + 1 :]))
        stack.append((a[:k] + [mid] + a[k + 1 :], b))
    return True


def never_touching(m: mujoco.MjModel, scene: Scene) -> list[tuple[int, int]]:
    """The pairs of a world-fixed geom that is not an obstacle and an arm geom that
    :mod:`this proof <prehension.replay_pairs>` shows never come within :data:`CLEARANCE`
    of contact, as (fixed geom, arm geom).

    Args:
        m: the replay's model (the scene's geom ids).
        scene: its scene (the arm's geoms and the obstacles).
    """
    obstacles = set(scene.obstacle_geoms)
    fixed = [
        g
        for g in range(m.ngeom)
        if int(m.body_weldid[m.geom_bodyid[g]]) == 0
        and int(m.body_mocapid[m.geom_bodyid[g]]) < 0
        and int(m.geom_type[g]) in _PRIMITIVE
        and g not in obstacles
        and (m.geom_contype[g] or m.geom_conaffinity[g])
    ]
    d: mujoco.MjData | None = None
    out = []
    for g in sorted(scene.arm_geoms):
        joints = _chain(m, int(m.geom_bodyid[g]))
        if not joints or len(joints) > MAX_JOINTS or int(m.geom_type[g]) not in _PRIMITIVE:
            continue
        for f in fixed:
            if not _related(m, f, g):
                continue
            key = _key(m, f, g, joints)
            found = _PROVED.get(key)
            if found is None:
                if d is None:
                    d = mujoco.MjData(m)
                found = _PROVED[key] = _proved_apart(m, d, f, g, joints)
            if found:
                out.append((f, g))
    return out


def without_pairs(m: mujoco.MjModel, pairs: list[tuple[int, int]]) -> mujoco.MjModel | None:
    """A copy of ``m`` whose collision bits admit every pair ``m``'s do except ``pairs``:
    each collidable geom gets a bit of its own as its type and the bits of the geoms it may
    touch as its affinity (the bodies' bits their geoms' union).  ``None`` where ``m`` has
    more collidable geoms than a bit mask holds (or ``pairs`` is empty): keep ``m``."""
    live = [g for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]]
    if not pairs or len(live) > 31:
        return None
    drop = {frozenset(p) for p in pairs}
    bit = {g: 1 << i for i, g in enumerate(live)}
    out = copy.copy(m)
    contype = np.zeros(m.ngeom, dtype=np.int64)
    affinity = np.zeros(m.ngeom, dtype=np.int64)
    for a in live:
        contype[a] = bit[a]
        for b in live:
            if b != a and _related(m, a, b) and frozenset((a, b)) not in drop:
                affinity[a] |= bit[b]
    out.geom_contype[:] = contype
    out.geom_conaffinity[:] = affinity
    body_type = np.zeros(m.nbody, dtype=np.int64)
    body_affinity = np.zeros(m.nbody, dtype=np.int64)
    np.bitwise_or.at(body_type, m.geom_bodyid, contype)
    np.bitwise_or.at(body_affinity, m.geom_bodyid, affinity)
    out.body_contype[:] = body_type
    out.body_conaffinity[:] = body_affinity
    return out


__all__ = ["BUDGET", "CLEARANCE", "MAX_JOINTS", "SLACK", "never_touching", "without_pairs"]
