"""Compose a task scene: the arm at its table, the object to grasp, obstacles, the start posture.

Everything compiles to one MuJoCo model through :class:`mujoco.MjSpec`, starting from
``models/scene.xml``.  The object to grasp is a free body resting on the table, so physics can
push it; obstacles are fixed to the world.

Example::

    scene = compose(Cylinder(pos=(0.21, 0.41), diameter=0.05))
    scene.model      # mujoco.MjModel
    scene.target     # where and how wide the object is at the plane of the hand
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from prehension import validation as v
from prehension.errors import InvalidInputError, SceneError
from prehension.grasp_axes import GraspAxis, antipodal_axes, box_section, mesh_section
from prehension.model import ARM_BODIES, JOINT_NAMES, JOINT_RANGES_DEG, Arm
from prehension.paths import model_path

#: The distal phalanges' collision geoms, whose friction the pads grip with.
PAD_GEOMS = ("index_3_collision", "thumb_3_collision")
#: Widest object the precision grip can take between the pads [m].
MAX_GRASP_WIDTH = 0.12
#: Objects and obstacles collide with the arm (bit 0) and rest on the table (bit 1).
_OBJECT_BITS = 3
#: An upright cylinder object's inert capsule twin: the same radius, its straight part the
#: cylinder's height.  It collides with nothing in the scene's model (the planner and every
#: scene query ignore it); the physics replay may let the hand touch it instead of the
#: cylinder (:mod:`prehension.replay_standin`).
OBJECT_CAPSULE = "object_capsule"
#: The table top's inert plane (and its static body, the last of the scene's bodies, so no
#: other id moves): the physics replay may rest the object on it instead of the table's box
#: (:mod:`prehension.replay_standin`); it collides with nothing in the scene's model.
TABLE_PLANE = "table_top"
_WORKSPACE = (-0.6, 0.8, 0.0, 0.8)  # table top: x min, x max, y min, y max [m]


def _xy(field_name: str, pos: tuple[float, float] | NDArray[np.float64]) -> tuple[float, float]:
    try:
        p = np.asarray(pos, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError(
            field_name, f"must be (x, y) on the table [m], got {pos!r}"
        ) from None
    if p.size != 2:
        raise InvalidInputError(field_name, f"must be (x, y) on the table [m], got {p.size} values")
    x0, x1, y0, y1 = _WORKSPACE
    v.in_range(f"{field_name}[0]", p[0], x0, x1, unit="m (table x)")
    v.in_range(f"{field_name}[1]", p[1], y0, y1, unit="m (table y)")
    return float(p[0]), float(p[1])


class OverlapError(InvalidInputError, SceneError):
    """The body overlaps itself in its start posture or passes through the trunk, the object
    or an obstacle overlaps the arm there, or they overlap each other.  Both an
    :class:`InvalidInputError` (``field`` is ``start``, ``target`` or ``obstacles[i]``) and a
    :class:`SceneError`."""


@dataclass(frozen=True)
class Cylinder:
    """A vertical cylinder standing on the table.

    Attributes:
        pos: centre on the table (x, y) [m].
        diameter: [m].
        height: [m].
    """

    pos: tuple[float, float]
    diameter: float
    height: float = 0.09

    def __post_init__(self) -> None:
        object.__setattr__(self, "pos", _xy("pos", self.pos))
        v.positive("diameter", self.diameter, unit="m")
        v.in_range("height", self.height, 0.0, 1.0, unit="m", low_open=True)

    def describe(self) -> dict[str, object]:
        """A JSON-ready description, its shape named."""
        return {
            "shape": "cylinder",
            "pos_m": list(self.pos),
            "diameter_m": self.diameter,
            "height_m": self.height,
        }


@dataclass(frozen=True)
class Box:
    """A box standing on the table (an obstacle, or an object to grasp).

    Attributes:
        pos: centre on the table (x, y) [m].
        size: full extents (x, y, z) [m].
        yaw: rotation about the vertical [rad].
    """

    pos: tuple[float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "pos", _xy("pos", self.pos))
        size = v.vector("size", self.size, 3, low=0.0, high=2.0, unit="m", low_open=True)
        object.__setattr__(self, "size", tuple(float(s) for s in size))
        v.finite("yaw", self.yaw)

    def describe(self) -> dict[str, object]:
        """A JSON-ready description, its shape named."""
        return {
            "shape": "box",
            "pos_m": list(self.pos),
            "size_m": list(self.size),
            "yaw_rad": self.yaw,
        }


@dataclass(frozen=True)
class Mesh:
    """A watertight mesh file (any format trimesh reads) standing on the table.

    Attributes:
        path: the mesh file.
        pos: where the centre of its cross-section at the plane of the hand goes (x, y) [m].
        scale: uniform scale applied to the file's coordinates (e.g. 0.001 for millimetres).
        yaw: rotation about the vertical [rad].
    """

    path: str | Path
    pos: tuple[float, float]
    scale: float = 1.0
    yaw: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "pos", _xy("pos", self.pos))
        v.positive("scale", self.scale)
        v.finite("yaw", self.yaw)
        if not Path(self.path).is_file():
            raise InvalidInputError("path", f"mesh file not found: {self.path}")

    def describe(self) -> dict[str, object]:
        """A JSON-ready description, its shape named."""
        return {
            "shape": "mesh",
            "path": str(self.path),
            "pos_m": list(self.pos),
            "scale": self.scale,
            "yaw_rad": self.yaw,
        }


Shape = Cylinder | Box | Mesh


@dataclass(frozen=True)
class Target:
    """The object to grasp as the planner sees it, at the plane of the hand.

    Attributes:
        centre: centre of the object's cross-section (x, y) [m].
        width: grasp width, the diameter of a cylinder or the narrowest width of a mesh's
            cross-section [m].
        axis: direction, in the object's frame, across which ``width`` is measured [rad].
    """

    centre: NDArray[np.float64]
    width: float
    axis: float = 0.0
    axes: tuple[GraspAxis, ...] = ()
    yaw: float = 0.0


@dataclass(frozen=True)
class _MeshData:
    vertices: NDArray[np.float64]  # (n, 3), in the body frame
    faces: NDArray[np.int64]  # (m, 3)
    width: float
    axis: float
    height: float


def _load_mesh(mesh: Mesh, plane_z: float) -> _MeshData:
    import trimesh

    try:
        tm = trimesh.load(str(mesh.path), force="mesh")
    except Exception as exc:  # trimesh raises many kinds
        raise InvalidInputError("path", f"cannot read mesh {mesh.path}: {exc}") from None
    if not isinstance(tm, trimesh.Trimesh) or len(tm.faces) == 0:
        raise InvalidInputError("path", f"{mesh.path} holds no triangle mesh")
    if not tm.is_watertight:
        raise InvalidInputError(
            "path", f"must be a watertight (closed) triangle mesh; {mesh.path} is not watertight"
        )
    tm = tm.copy()
    tm.apply_scale(float(mesh.scale))
    tm.apply_translation([0.0, 0.0, -tm.bounds[0, 2]])  # stand it on the table
    height = float(tm.bounds[1, 2])
    if not 0.0 < plane_z < height:
        raise InvalidInputError(
            "path", f"mesh is {height:.3f} m tall; it must reach the hand's plane z={plane_z} m"
        )
    section = tm.section(plane_origin=[0.0, 0.0, plane_z], plane_normal=[0.0, 0.0, 1.0])
    if section is None:
        raise SceneError(f"mesh {mesh.path} has no cross-section at z={plane_z} m")
    pts = np.asarray(section.vertices)[:, :2]
    centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    width, axis = _narrowest_width(pts)
    # Body frame: origin at the section's centre at table height.
    vertices = np.asarray(tm.vertices) - [centre[0], centre[1], 0.0]
    return _MeshData(vertices, np.asarray(tm.faces, dtype=np.int64), width, axis, height)


def _narrowest_width(points: NDArray[np.float64]) -> tuple[float, float]:
    """Narrowest width of a planar point set and the direction it is measured along."""
    angles = np.linspace(0.0, math.pi, 360, endpoint=False)
    dirs = np.stack((np.cos(angles), np.sin(angles)), axis=1)
    proj = points @ dirs.T
    widths = proj.max(axis=0) - proj.min(axis=0)
    i = int(np.argmin(widths))
    return float(widths[i]), float(angles[i])


def check_start(start: Sequence[float] | NDArray[np.float64]) -> tuple[float, ...]:
    """A start posture [rad], shape (9,), checked against Table 1's joint ranges.

    Raises:
        InvalidInputError: naming the joint (``start[i] (name)``) and its range.
    """
    try:
        q = np.asarray(start, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError(
            "start", f"must be {len(JOINT_NAMES)} joint angles [rad], got {start!r}"
        ) from None
    if q.size != len(JOINT_NAMES):
        raise InvalidInputError(
            "start", f"must be {len(JOINT_NAMES)} joint angles [rad] {JOINT_NAMES}, got {q.size}"
        )
    for i, (name, x) in enumerate(zip(JOINT_NAMES, q, strict=True)):
        lo, hi = JOINT_RANGES_DEG[name]
        field = f"start[{i}] ({name})"
        allowed = f"[{lo:g}, {hi:g}] deg = [{math.radians(lo):.4f}, {math.radians(hi):.4f}] rad"
        if not math.isfinite(x):
            raise InvalidInputError(field, f"must be a finite angle in {allowed}, got {x}")
        if not math.radians(lo) - 1e-9 <= x <= math.radians(hi) + 1e-9:
            raise InvalidInputError(
                field,
                f"outside the joint limits: must be in {allowed} (Table 1), "
                f"got {math.degrees(x):.2f} deg",
            )
    return tuple(float(x) for x in q)


@dataclass(frozen=True)
class SceneSpec:
    """What a task puts on the table.

    Attributes:
        target: the object to grasp (a :class:`Cylinder`, :class:`Box` or :class:`Mesh`).
        obstacles: fixed obstacles (cylinders, boxes, meshes).
        start: start posture [rad], shape (9,), :data:`~prehension.model.JOINT_NAMES` order;
            ``None`` is the ``home`` keyframe.
        object_mass: mass of the object [kg].
        friction: sliding friction coefficient of the object.
    """

    target: Shape
    obstacles: tuple[Shape, ...] = ()
    start: tuple[float, ...] | None = None
    object_mass: float = 0.1
    friction: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.target, (Cylinder, Box, Mesh)):
            raise InvalidInputError(
                "target", f"must be a Cylinder, Box or Mesh, got {type(self.target).__name__}"
            )
        obstacles = tuple(self.obstacles)
        for i, ob in enumerate(obstacles):
            if not isinstance(ob, (Cylinder, Box, Mesh)):
                raise InvalidInputError(
                    f"obstacles[{i}]", f"must be a Cylinder, Box or Mesh, got {type(ob).__name__}"
                )
        object.__setattr__(self, "obstacles", obstacles)
        if self.start is not None:
            object.__setattr__(self, "start", check_start(self.start))
        v.in_range("object_mass", self.object_mass, 0.0, 10.0, unit="kg", low_open=True)
        v.in_range("friction", self.friction, 0.0, 5.0, low_open=True)


@dataclass(frozen=True)
class Scene:
    """A compiled task scene.

    Attributes:
        spec: what was composed.
        model: the compiled MuJoCo model.
        target: the object to grasp at the plane of the hand.
        start: the start posture [rad], shape (9,).
    """

    spec: SceneSpec
    model: mujoco.MjModel
    target: Target
    start: NDArray[np.float64]
    object_geom: int
    obstacle_geoms: tuple[int, ...]

    @cached_property
    def arm(self) -> Arm:
        return Arm(self.model)

    @cached_property
    def object_body(self) -> int:
        return int(self.model.body("object").id)

    @cached_property
    def object_qpos_adr(self) -> int:
        """First ``qpos`` address of the object's free joint (3 position + 4 quaternion)."""
        return int(self.model.joint("object_free").qposadr[0])

    @cached_property
    def arm_geoms(self) -> frozenset[int]:
        """Collision geoms of the arm and hand."""
        ids = {self.model.body(b).id for b in ARM_BODIES}
        return frozenset(
            g
            for g in range(self.model.ngeom)
            if self.model.geom_bodyid[g] in ids and self.model.geom_contype[g] != 0
        )

    def data(self, posture: NDArray[np.float64] | None = None) -> mujoco.MjData:
        """A fresh ``MjData`` at ``posture`` (default: the start), kinematics computed."""
        d = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, d, 0)
        q = self.start if posture is None else np.asarray(posture)
        d.qpos[self.arm.qpos_adr] = q
        d.ctrl[:] = q
        mujoco.mj_forward(self.model, d)
        return d


def compose(
    target: Shape | SceneSpec,
    obstacles: Sequence[Shape] = (),
    *,
    start: NDArray[np.float64] | tuple[float, ...] | None = None,
    object_mass: float = 0.1,
    friction: float = 1.0,
) -> Scene:
    """Compose and compile a task scene.

    Args:
        target: the object to grasp, or a whole :class:`SceneSpec`.
        obstacles: fixed obstacles.
        start: start posture [rad], shape (9,); default the ``home`` keyframe.
        object_mass: [kg].
        friction: sliding friction of the object.

    Raises:
        InvalidInputError: a value is out of range (the message names the field).
        SceneError: things overlap in the start posture, or a mesh cannot be used.
    """
    if isinstance(target, SceneSpec):
        spec = target
    else:
        spec = SceneSpec(
            target=target,
            obstacles=tuple(obstacles),
            start=None if start is None else tuple(np.asarray(start, dtype=float).ravel()),
            object_mass=object_mass,
            friction=friction,
        )
    mj, target_info, obstacle_names = compose_spec(spec)
    try:
        model = mj.compile()
    except Exception as exc:
        raise SceneError(f"the composed scene does not compile: {exc}") from exc
    arm = Arm(model)
    start_q = arm.home if spec.start is None else np.asarray(spec.start)
    if not bool(arm.in_limits(start_q, atol=1e-9)):
        bad = [
            f"{n} {np.degrees(q):.1f} deg not in [{np.degrees(lo):.0f}, {np.degrees(hi):.0f}]"
            for n, q, lo, hi in zip(JOINT_NAMES, start_q, arm.lower, arm.upper, strict=True)
            if not lo - 1e-9 <= q <= hi + 1e-9
        ]
        raise InvalidInputError("start", "outside the joint limits: " + "; ".join(bad))
    scene = Scene(
        spec=spec,
        model=model,
        target=target_info,
        start=start_q.astype(np.float64),
        object_geom=int(model.geom("object").id),
        obstacle_geoms=tuple(int(model.geom(n).id) for n in obstacle_names),
    )
    _check_overlaps(scene)
    return scene


def compose_spec(spec: SceneSpec) -> tuple[mujoco.MjSpec, Target, tuple[str, ...]]:
    """The uncompiled ``MjSpec`` of a scene: ``scene.xml`` plus the object and the obstacles.

    :func:`compose` compiles and checks it; :mod:`prehension.tasks` edits it further.

    Returns:
        The spec, the object as the planner sees it, and the obstacles' geom names.
    """
    mj = _base_spec()
    plane_z = float(mj.body("upper_arm").pos[2])
    target = _add_object(mj, spec, plane_z)
    names = tuple(
        _add_obstacle(mj, f"obstacle_{i}", ob, plane_z) for i, ob in enumerate(spec.obstacles)
    )
    _add_table_plane(mj)
    return mj, target, names


#: ``scene.xml``'s spec with its textures' texels (:func:`_pregenerated_textures`), by path:
#: parsed once per process, and each scene composed on a copy of it.
_PARSED_SCENE_FILES: dict[str, mujoco.MjSpec] = {}
_PARSED_LOCK = threading.Lock()


def _base_spec() -> mujoco.MjSpec:
    """A fresh copy of ``scene.xml``'s spec with its textures' texels handed over.

    Parsing the file and handing over the texels (the skybox alone is over a megabyte) cost
    several times the copy; the copy compiles to the same model, array for array.
    """
    path = str(model_path("scene.xml"))
    with _PARSED_LOCK:
        base = _PARSED_SCENE_FILES.get(path)
        if base is None:
            base = mujoco.MjSpec.from_file(path)
            _pregenerated_textures(base)
            _PARSED_SCENE_FILES[path] = base
        return base.copy()


def _add_table_plane(mj: mujoco.MjSpec) -> None:
    """The table top's inert plane (:data:`TABLE_PLANE`), in a static body after all others."""
    table = mj.geom("table")
    top = [float(table.pos[0]), float(table.pos[1]), float(table.pos[2] + table.size[2])]
    mj.worldbody.add_body(name=TABLE_PLANE, pos=top).add_geom(
        name=TABLE_PLANE,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[float(table.size[0]), float(table.size[1]), 0.1],
        contype=0,
        conaffinity=0,
        group=3,
    )


#: Texels of the builtin textures of ``scene.xml``, by their defining attributes
#: (:func:`_pregenerated_textures`).
_TEXTURES: dict[tuple[object, ...], tuple[bytes, int, int, int]] = {}


def _texture_key(t: Any) -> tuple[object, ...]:
    return (
        t.name,
        int(t.type),
        int(t.builtin),
        int(t.mark),
        tuple(np.asarray(t.rgb1).tolist()),
        tuple(np.asarray(t.rgb2).tolist()),
        tuple(np.asarray(t.markrgb).tolist()),
        float(t.random),
        int(t.width),
        int(t.height),
        int(t.nchannel),
    )


def _pregenerated_textures(mj: mujoco.MjSpec) -> None:
    """Give the builtin (procedural) textures their texels, generated once per process.

    MuJoCo's compiler draws every builtin texture afresh on each compile, which is most of a
    scene's compile time (the skybox alone is 256 x 1536 texels); the texels are a function of
    the texture's attributes, so they are taken from the first compile of ``scene.xml`` and
    handed over as data.  The compiled model is the same, array for array.
    """
    if not _TEXTURES:
        plain = mujoco.MjSpec.from_file(str(model_path("scene.xml")))
        keys = [_texture_key(t) for t in plain.textures]
        model = plain.compile()
        for i, key in enumerate(keys):
            if key[2] == int(mujoco.mjtBuiltin.mjBUILTIN_NONE):
                continue
            w, h, c = int(model.tex_width[i]), int(model.tex_height[i]), int(model.tex_nchannel[i])
            a = int(model.tex_adr[i])
            _TEXTURES[key] = (model.tex_data[a : a + w * h * c].tobytes(), w, h, c)
    for t in mj.textures:
        if int(t.builtin) == int(mujoco.mjtBuiltin.mjBUILTIN_NONE):
            continue
        hit = _TEXTURES.get(_texture_key(t))
        if hit is None:
            continue
        data, w, h, c = hit
        t.builtin = mujoco.mjtBuiltin.mjBUILTIN_NONE
        t.width, t.height, t.nchannel = w, h, c
        t.data = data


def _add_object(mj: mujoco.MjSpec, spec: SceneSpec, plane_z: float) -> Target:
    t = spec.target
    common = {
        "contype": _OBJECT_BITS,
        "conaffinity": _OBJECT_BITS,
        "friction": [spec.friction, 0.005, 0.0001],
        "condim": 4,
        "mass": spec.object_mass,
        "rgba": [0.9, 0.75, 0.2, 1.0],
    }
    if isinstance(t, Cylinder):
        if t.diameter > MAX_GRASP_WIDTH:
            raise InvalidInputError(
                "diameter",
                f"must be in (0, {MAX_GRASP_WIDTH}] m, the widest the hand can span; "
                f"got {t.diameter:g}",
            )
        if t.height <= plane_z:
            raise InvalidInputError(
                "height",
                f"must exceed the hand's plane, {plane_z} m, to be grasped; got {t.height}",
            )
        body = mj.worldbody.add_body(name="object", pos=[t.pos[0], t.pos[1], t.height / 2])
        body.add_freejoint(name="object_free")
        body.add_geom(
            name="object",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[t.diameter / 2, t.height / 2, 0.0],
            **common,
        )
        body.add_geom(
            name=OBJECT_CAPSULE,
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            size=[t.diameter / 2, t.height / 2, 0.0],
            contype=0,
            conaffinity=0,
            group=3,
            mass=0.0,
        )
        return Target(np.array(t.pos, dtype=np.float64), float(t.diameter), 0.0)
    # The pads' friction on the object: the arm's geoms take priority in MuJoCo's contact
    # parameters, so theirs holds.
    mu = float(mj.geom(PAD_GEOMS[0]).friction[0])
    if isinstance(t, Box):
        if t.size[2] <= plane_z:
            raise InvalidInputError(
                "size[2]",
                f"must exceed the hand's plane, {plane_z} m, to be grasped; got {t.size[2]}",
            )
        axes = antipodal_axes(
            box_section((t.size[0], t.size[1]), t.pos, t.yaw), t.pos, t.yaw, mu, MAX_GRASP_WIDTH
        )
        if not axes:
            raise InvalidInputError(
                "size",
                f"the box must be at most {MAX_GRASP_WIDTH} m across one pair of faces, the "
                f"widest the hand can span; got {t.size[0]:g} x {t.size[1]:g} m",
            )
        quat = [math.cos(t.yaw / 2), 0.0, 0.0, math.sin(t.yaw / 2)]
        body = mj.worldbody.add_body(
            name="object", pos=[t.pos[0], t.pos[1], t.size[2] / 2], quat=quat
        )
        body.add_freejoint(name="object_free")
        body.add_geom(
            name="object",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[t.size[0] / 2, t.size[1] / 2, t.size[2] / 2],
            **common,
        )
        narrow = axes[0]
        return Target(
            np.array(t.pos, dtype=np.float64),
            narrow.width,
            (narrow.direction - t.yaw) % math.pi,
            axes,
            float(t.yaw),
        )
    md = _load_mesh(t, plane_z)
    if md.width > MAX_GRASP_WIDTH:
        raise InvalidInputError(
            "path",
            f"grasp width must be in (0, {MAX_GRASP_WIDTH}] m, the widest the hand can span; "
            f"this mesh is {md.width:.3f} m at its narrowest",
        )
    axes = antipodal_axes(
        mesh_section(md.vertices, md.faces, plane_z, t.pos, t.yaw),
        t.pos,
        t.yaw,
        mu,
        MAX_GRASP_WIDTH,
    )
    if not axes:
        raise InvalidInputError(
            "path",
            f"the mesh's cross-section at z={plane_z} m offers no antipodal pair of contacts "
            f"at most {MAX_GRASP_WIDTH} m apart (the widest the hand can span)",
        )
    _add_mesh_asset(mj, "object_mesh", md)
    quat = [math.cos(t.yaw / 2), 0.0, 0.0, math.sin(t.yaw / 2)]
    body = mj.worldbody.add_body(name="object", pos=[t.pos[0], t.pos[1], 0.0], quat=quat)
    body.add_freejoint(name="object_free")
    body.add_geom(name="object", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="object_mesh", **common)
    return Target(np.array(t.pos, dtype=np.float64), md.width, md.axis, axes, float(t.yaw))


def _add_mesh_asset(mj: mujoco.MjSpec, name: str, md: _MeshData) -> None:
    mesh = mj.add_mesh(name=name)
    mesh.uservert = md.vertices.ravel().tolist()
    mesh.userface = md.faces.ravel().tolist()


def _add_obstacle(mj: mujoco.MjSpec, name: str, ob: Shape, plane_z: float) -> str:
    common = {
        "contype": _OBJECT_BITS,
        "conaffinity": _OBJECT_BITS,
        "rgba": [0.55, 0.25, 0.25, 1.0],
    }
    if isinstance(ob, Cylinder):
        mj.worldbody.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            pos=[ob.pos[0], ob.pos[1], ob.height / 2],
            size=[ob.diameter / 2, ob.height / 2, 0.0],
            **common,
        )
    elif isinstance(ob, Box):
        sx, sy, sz = ob.size
        mj.worldbody.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[ob.pos[0], ob.pos[1], sz / 2],
            quat=[math.cos(ob.yaw / 2), 0.0, 0.0, math.sin(ob.yaw / 2)],
            size=[sx / 2, sy / 2, sz / 2],
            **common,
        )
    else:
        md = _load_mesh(ob, plane_z)
        _add_mesh_asset(mj, f"{name}_mesh", md)
        mj.worldbody.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=f"{name}_mesh",
            pos=[ob.pos[0], ob.pos[1], 0.0],
            quat=[math.cos(ob.yaw / 2), 0.0, 0.0, math.sin(ob.yaw / 2)],
            **common,
        )
    return name


def _check_overlaps(scene: Scene) -> None:
    """Reject a start posture in which the body overlaps itself, and an object or obstacle
    that overlaps the arm at the start, or each other.

    Raises:
        OverlapError: naming the field (``start``, ``target`` or ``obstacles[i]``) and the
            allowed overlap (none).
    """
    m = scene.model
    d = scene.data()
    arm = scene.arm_geoms
    things = {
        scene.object_geom: "target",
        **{g: f"obstacles[{i}]" for i, g in enumerate(scene.obstacle_geoms)},
    }
    worst: dict[int, tuple[float, int]] = {}  # thing -> (deepest penetration [m], arm geom)
    for c in d.contact[: d.ncon]:
        g1, g2 = int(c.geom1), int(c.geom2)
        if c.dist >= 0:
            continue
        if g1 in arm and g2 in arm:
            raise OverlapError(
                "start",
                f"the body overlaps itself in the start posture ({m.geom(g1).name} and "
                f"{m.geom(g2).name} by {-c.dist * 1000:.1f} mm); allowed overlap: none. "
                "Choose another start posture",
            )
        for a, b in ((g1, g2), (g2, g1)):
            if a in arm and b in things and -c.dist > worst.get(b, (0.0, -1))[0]:
                worst[b] = (-float(c.dist), a)
    # The person's trunk is a solid body too: a start posture may not pass through it.
    trunk = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "trunk")
    for c in d.contact[: d.ncon]:
        g1, g2 = int(c.geom1), int(c.geom2)
        if c.dist < 0 and trunk in (g1, g2) and (g2 if g1 == trunk else g1) in arm:
            a = g2 if g1 == trunk else g1
            raise OverlapError(
                "start",
                f"the arm ({m.geom(a).name}) passes through the trunk by {-c.dist * 1000:.1f} "
                "mm; allowed overlap: none (distance >= 0 mm). Choose another start posture",
            )
    for b in things:  # in field order: the target first, then the obstacles
        if b in worst:
            depth, a = worst[b]
            raise OverlapError(
                things[b],
                f"overlaps the arm ({m.geom(a).name}) by {depth * 1000:.1f} mm in the start "
                "posture; allowed overlap: none (distance >= 0 mm). Move it or change the "
                "start posture",
            )
    # Obstacles are fixed to the world, so MuJoCo does not collide them with each other:
    # ask the distance query instead.
    ids = list(things)
    fromto = np.zeros(6)
    for i, a in enumerate(ids):
        for b in ids[i + 1 :]:
            dist = mujoco.mj_geomDistance(m, d, a, b, 0.01, fromto)
            if dist < 0:
                raise OverlapError(
                    things[b],
                    f"overlaps {things[a]} by {-dist * 1000:.1f} mm; allowed overlap: none "
                    "(distance >= 0 mm). Move one of them",
                )


def random_grasp_scenes(
    n: int,
    rng: np.random.Generator,
    obstacle_every: int = 3,
    obstacle_offset: tuple[float, float] = (0.0, 0.02),
) -> list[Scene]:
    """``n`` grasp scenes drawn from ``rng``: a test grid over the workspace ahead of the hand.

    Object diameter uniform in 2.5-10 cm, centre uniform in x -0.15..0.15 m, y 0.38..0.5 m
    (10-30 cm in front of the resting hand); every ``obstacle_every``-th scene (0: none) adds a
    cylindrical obstacle of radius 1-1.5 cm 40-60% of the way from the hand to the object (the
    article's Fig. 11 kind), shifted sideways by a distance uniform in ``obstacle_offset`` [m]
    to either side.  Draws that overlap the arm or each other are redrawn.
    """
    v.integer("n", n, 0, 1_000_000)
    v.integer("obstacle_every", obstacle_every, 0, 1_000_000)
    hand = np.array([0.0, 0.2])
    scenes: list[Scene] = []
    while len(scenes) < n:
        d = rng.uniform(0.025, 0.10)
        pos = (rng.uniform(-0.15, 0.15), rng.uniform(0.38, 0.5))
        obstacles: list[Shape] = []
        if obstacle_every and len(scenes) % obstacle_every == obstacle_every - 1:
            f = rng.uniform(0.4, 0.6)
            side = rng.choice([-1.0, 1.0]) * rng.uniform(*obstacle_offset)
            ob = hand + f * (np.asarray(pos) - hand) + (side, 0.0)
            obstacles.append(Cylinder(pos=(ob[0], ob[1]), diameter=2 * rng.uniform(0.01, 0.015)))
        try:
            scenes.append(compose(Cylinder(pos=pos, diameter=d), obstacles))
        except (InvalidInputError, SceneError):
            continue
    return scenes


def default_scene_spec() -> SceneSpec:
    """The default grasp: a 5 cm cylinder 30 cm ahead of the hand (needs a detour)."""
    return SceneSpec(target=Cylinder(pos=DEFAULT_OBJECT_POS, diameter=DEFAULT_OBJECT_DIAMETER))


#: The default task's object: 30 cm straight ahead of the resting hand [m]; the straight joint-space
#: movement to it collides, so the planner needs a via posture (a detour).
DEFAULT_OBJECT_POS: tuple[float, float] = (0.0, 0.5)
DEFAULT_OBJECT_DIAMETER = 0.05


__all__ = [
    "MAX_GRASP_WIDTH",
    "OBJECT_CAPSULE",
    "TABLE_PLANE",
    "Box",
    "Cylinder",
    "Mesh",
    "OverlapError",
    "Scene",
    "SceneSpec",
    "Shape",
    "Target",
    "check_start",
    "compose",
    "compose_spec",
    "default_scene_spec",
    "random_grasp_scenes",
]
