"""The replay's hand contacts with an upright cylinder, through its capsule twin.

MuJoCo has no analytic test between a capsule and a cylinder: every contact of the hand's
capsules with a cylinder object goes through its general convex solver (about 2.5-3.5 us a
pad a step here, the largest single cost of a replay step while the object is held), while a
capsule pair is tested analytically.  Every collision geom of the arm is a capsule whose
axis lies in the arm's plane ``z = plane_z``, so all of it lies within the slab
``|z - plane_z| <= r`` of its radius ``r``.  Within that slab an upright cylinder that spans
it and a capsule of the same radius whose straight part spans the cylinder's height have the
same surface, so their signed distances to the arm, contact points and normals are the
same.  The scene gives every cylinder object such an inert twin
(:data:`prehension.scene.OBJECT_CAPSULE`); :func:`hand_stand_in` lets the arm touch the twin
instead of the cylinder on the replay's own model copy, where that is exact at the start:
the object upright, its height spanning the slab of the arm's thickest capsule.  The
cylinder keeps every other contact (the table, the obstacles, the trunk), and the twin takes
the cylinder's contact parameters.

While the object tilts in the grip the two stay the same as long as the arm touches the
object's side, away from its end faces (the twin's rounded ends lie beyond them).

The table is a box, and MuJoCo tests a box against a cylinder or a mesh with the same
convex solver.  What rests on the table touches only its top face, and a plane through that
face (:data:`prehension.scene.TABLE_PLANE`, inert in the scene) gives the same contacts
there, analytically, with a cylinder, a box or a mesh; :func:`table_plane` lets it stand in
for the box where the object starts on the top face farther from its edges than the
transport carries it, with a margin (:data:`EDGE_MARGIN`).
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from prehension.scene import OBJECT_CAPSULE, TABLE_PLANE, Scene

#: How much farther than the transport carries it the object must start from the table
#: top's edges for the plane to stand in [m]: a grasp that pushes it farther has failed long
#: before (the replay's criteria allow 2 mm before contact and 5 mm of slip).
EDGE_MARGIN = 0.03

_CONTACT_FIELDS = (
    "geom_condim",
    "geom_friction",
    "geom_solref",
    "geom_solimp",
    "geom_adhesion",
    "geom_surfacevel",
    "geom_priority",
    "geom_margin",
    "geom_gap",
)


def _meets(m: mujoco.MjModel) -> NDArray[np.bool_]:
    """MuJoCo's collision-bit filter for every geom pair, shape (ngeom, ngeom)."""
    ct = m.geom_contype.astype(np.int64)
    ca = m.geom_conaffinity.astype(np.int64)
    return ((ct[:, None] & ca[None, :]) | (ca[:, None] & ct[None, :])) != 0


def _body_bits(m: mujoco.MjModel) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Each body's collision bits as MuJoCo's compiler sets them (its geoms' bits or-ed),
    which its broad phase tests before any geom pair."""
    ct = np.zeros(m.nbody, dtype=np.int64)
    ca = np.zeros(m.nbody, dtype=np.int64)
    np.bitwise_or.at(ct, m.geom_bodyid, m.geom_contype.astype(np.int64))
    np.bitwise_or.at(ca, m.geom_bodyid, m.geom_conaffinity.astype(np.int64))
    return ct, ca


def _free_bits(m: mujoco.MjModel, k: int) -> list[int] | None:
    used = int(np.bitwise_or.reduce(m.geom_contype | m.geom_conaffinity))
    bits = [1 << b for b in range(31) if not used & (1 << b)]
    return bits[:k] if len(bits) >= k else None


def _exact_at_start(m: mujoco.MjModel, d: mujoco.MjData, scene: Scene, twin: int) -> bool:
    """The object upright, its twin the same radius and height, the arm planar capsules in
    a slab the cylinder spans (``d`` holds the start's kinematics)."""
    obj = scene.object_geom
    if m.geom_type[obj] != mujoco.mjtGeom.mjGEOM_CYLINDER:
        return False
    if (
        m.geom_type[twin] != mujoco.mjtGeom.mjGEOM_CAPSULE
        or m.geom_bodyid[twin] != m.geom_bodyid[obj]
    ):
        return False
    radius, half = float(m.geom_size[obj][0]), float(m.geom_size[obj][1])
    if not (m.geom_size[twin][0] == radius and m.geom_size[twin][1] == half):
        return False
    if not (np.array_equal(d.geom_xpos[twin], d.geom_xpos[obj])):
        return False
    if abs(float(d.geom_xmat[obj][8]) - 1.0) > 1e-9:  # the cylinder's axis is vertical
        return False
    plane_z = scene.arm.plane_z
    thickest = 0.0
    for g in scene.arm_geoms:
        if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_CAPSULE:
            return False
        if abs(float(d.geom_xmat[g][8])) > 1e-9 or abs(float(d.geom_xpos[g][2]) - plane_z) > 1e-9:
            return False  # its axis is not in the arm's plane
        thickest = max(thickest, float(m.geom_size[g][0]))
    centre = float(d.geom_xpos[obj][2])
    return centre - half <= plane_z - thickest and centre + half >= plane_z + thickest


def hand_stand_in(m: mujoco.MjModel, d: mujoco.MjData, scene: Scene) -> int:
    """Let the arm touch the object's capsule twin instead of its cylinder, on the replay's
    model copy ``m`` (in place), where that is exact at the start.

    Two collision bits unused in the model carry the change: the twin gets one that only the
    arm's geoms accept; the cylinder drops the arm's bits and gets another that every other
    geom it met accepts.  The pair filter is then checked against the old one (the same
    pairs, with the twin for the cylinder towards the arm); if anything differs, or no bits
    are free, ``m`` is left as it was.  The bodies' bits follow their geoms', and MuJoCo's
    midphase is turned off (its trees were built without the inert twin).

    Args:
        m: the replay's copy of the scene's model (changed in place).
        d: its data at the start posture, kinematics computed.
        scene: the scene the copy was made from.

    Returns:
        The geom the arm touches on the object: the twin, or the object's geom where the twin
        does not apply.
    """
    obj = scene.object_geom
    twin = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, OBJECT_CAPSULE)
    if twin < 0 or not _exact_at_start(m, d, scene, twin):
        return obj
    bits = _free_bits(m, 2)
    body_ct, body_ca = _body_bits(m)
    if (
        bits is None
        or not np.array_equal(body_ct, m.body_contype)
        or not np.array_equal(body_ca, m.body_conaffinity)
    ):
        return obj  # no bits to spare, or body bits this module does not know how to keep
    to_twin, to_cylinder = bits
    before = _meets(m)
    saved = (m.geom_contype.copy(), m.geom_conaffinity.copy())
    arm = np.zeros(m.ngeom, dtype=bool)
    arm[list(scene.arm_geoms)] = True
    touches = arm & before[obj]
    others = ~arm & before[obj]
    others[[obj, twin]] = False
    ct, ca = m.geom_contype, m.geom_conaffinity
    arm_bits = int(np.bitwise_or.reduce(ct[arm] | ca[arm]))
    ct[obj] = (int(ct[obj]) & ~arm_bits) | to_cylinder
    ca[obj] = int(ca[obj]) & ~arm_bits
    ca[others] |= to_cylinder
    ct[twin], ca[twin] = to_twin, 0
    ca[touches] |= to_twin
    after = _meets(m)
    want = before.copy()
    want[twin, :] = want[:, twin] = False
    want[twin, touches] = want[touches, twin] = True
    want[obj, touches] = want[touches, obj] = False
    if not np.array_equal(after, want):
        m.geom_contype[:], m.geom_conaffinity[:] = saved
        return obj
    m.body_contype[:], m.body_conaffinity[:] = _body_bits(m)
    # The compiler leaves a geom that collides with nothing out of its body's bounding-volume
    # tree, so MuJoCo's midphase would never hand the twin on: without the midphase every
    # geom pair of two bodies whose bounding boxes meet is tested by its bounding spheres.
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_MIDPHASE)
    for field in _CONTACT_FIELDS:
        getattr(m, field)[twin] = getattr(m, field)[obj]
    return twin


def table_plane(m: mujoco.MjModel, d: mujoco.MjData, scene: Scene, carry: float) -> int | None:
    """Let the table's top plane stand in for the table's box, on the replay's model copy
    ``m`` (in place), where the object starts on the top face at least ``carry`` plus
    :data:`EDGE_MARGIN` plus its bounding radius from the face's edges.

    The plane takes the box's collision bits and contact parameters, the box collides with
    nothing; the pair filter is checked against the old one (the plane's pairs are the box's)
    and ``m`` left as it was if anything differs.

    Args:
        m: the replay's copy of the scene's model (changed in place).
        d: its data at the start, kinematics computed.
        scene: the scene the copy was made from.
        carry: the transport's length [m].

    Returns:
        The plane's geom, or ``None`` where it does not stand in.
    """
    plane = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, TABLE_PLANE)
    box = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "table")
    if plane < 0 or box < 0 or m.geom_type[box] != mujoco.mjtGeom.mjGEOM_BOX:
        return None
    if m.geom_type[plane] != mujoco.mjtGeom.mjGEOM_PLANE or m.body_weldid[m.geom_bodyid[plane]]:
        return None  # not a plane fixed to the world
    rot = d.geom_xmat[box].reshape(3, 3)
    if not np.allclose(d.geom_xmat[plane], d.geom_xmat[box], atol=1e-12) or abs(rot[2, 2]) < 1:
        return None  # the plane is not parallel to an upright box
    half = m.geom_size[box]
    top = d.geom_xpos[box] + rot[:, 2] * half[2]
    if abs(float(d.geom_xpos[plane][2] - top[2])) > 1e-12:
        return None  # not through the top face
    reach = carry + EDGE_MARGIN + float(m.geom_rbound[scene.object_geom])
    offset = rot.T @ (d.geom_xpos[scene.object_geom] - top)
    if np.any(np.abs(offset[:2]) + reach > half[:2]):
        return None  # the object could leave the top face
    before = _meets(m)
    saved = (m.geom_contype.copy(), m.geom_conaffinity.copy())
    ct, ca = m.geom_contype, m.geom_conaffinity
    ct[plane], ca[plane] = ct[box], ca[box]
    ct[box] = ca[box] = 0
    after = _meets(m)
    want = before.copy()
    want[plane, :], want[:, plane] = before[box, :], before[:, box]
    want[plane, plane] = before[box, box]
    want[box, :] = want[:, box] = False
    if not np.array_equal(after, want):
        m.geom_contype[:], m.geom_conaffinity[:] = saved
        return None
    m.body_contype[:], m.body_conaffinity[:] = _body_bits(m)
    for field in _CONTACT_FIELDS:
        getattr(m, field)[plane] = getattr(m, field)[box]
    return plane


__all__ = ["EDGE_MARGIN", "hand_stand_in", "table_plane"]
