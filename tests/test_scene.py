"""Scene composition on real MuJoCo: what it builds, and the errors bad input gets."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest

from prehension.errors import InvalidInputError, PrehensionError, SceneError
from prehension.model import ARM_BODIES, Arm
from prehension.scene import (
    MAX_GRASP_WIDTH,
    Box,
    Cylinder,
    Mesh,
    OverlapError,
    SceneSpec,
    Shape,
    compose,
    default_scene_spec,
)

NAN, INF = float("nan"), float("inf")
#: A free spot on the table, forward and right of the hand at home.
FREE = (0.212, 0.412)


def _box_stl(tmp_path: Path, extents: tuple[float, float, float], name: str = "box") -> Path:
    import trimesh

    path = tmp_path / f"{name}.stl"
    trimesh.creation.box(extents=extents).export(str(path))
    return path


def _cylinder_stl(tmp_path: Path, radius: float = 0.03, height: float = 0.12) -> Path:
    import trimesh

    path = tmp_path / "cylinder.stl"
    trimesh.creation.cylinder(radius=radius, height=height, sections=64).export(str(path))
    return path


# --- what compose builds -------------------------------------------------------------------


def test_cylinder_object_is_a_free_body_resting_on_the_table() -> None:
    scene = compose(Cylinder(pos=FREE, diameter=0.05, height=0.09), object_mass=0.2, friction=0.7)
    m = scene.model
    body = m.body("object")
    assert m.jnt_type[body.jntadr[0]] == mujoco.mjtJoint.mjJNT_FREE
    assert m.body_mass[body.id] == pytest.approx(0.2)
    g = m.geom("object")
    assert g.type[0] == mujoco.mjtGeom.mjGEOM_CYLINDER
    np.testing.assert_allclose(g.size[:2], [0.025, 0.045])
    assert g.friction[0] == pytest.approx(0.7)
    assert scene.target.width == pytest.approx(0.05)
    np.testing.assert_allclose(scene.target.centre, FREE)
    d = scene.data()
    np.testing.assert_allclose(d.xpos[body.id], [*FREE, 0.045], atol=1e-12)
    # Physics: it stays put on the table while the arm holds the start posture.
    for _ in range(500):
        mujoco.mj_step(m, d)
    assert np.linalg.norm(d.xpos[body.id] - [*FREE, 0.045]) < 1e-3
    assert int(d.warning.number.sum()) == 0


def test_contact_bits_and_excludes() -> None:
    scene = compose(default_scene_spec())
    m = scene.model
    arm_ids = {m.body(b).id for b in ARM_BODIES}
    table = m.geom("table")
    assert (int(table.contype[0]), int(table.conaffinity[0])) == (2, 2)
    for g in scene.arm_geoms:
        assert m.geom_bodyid[g] in arm_ids
        assert (int(m.geom_contype[g]), int(m.geom_conaffinity[g])) == (1, 1)
        # The arm never collides with the table (bit 1).
        assert not (
            m.geom_contype[g] & table.conaffinity[0] or table.contype[0] & m.geom_conaffinity[g]
        )
    assert len(scene.arm_geoms) == len(ARM_BODIES)  # one collision capsule per segment
    for g in range(m.ngeom):
        if m.geom_bodyid[g] in arm_ids and g not in scene.arm_geoms:
            assert m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0  # visual only
            assert m.geom_group[g] == 2
    obj = m.geom("object")
    assert (int(obj.contype[0]), int(obj.conaffinity[0])) == (3, 3)
    pairs = {
        frozenset(
            (
                m.body(int(m.exclude_signature[i]) >> 16).name,
                m.body(int(m.exclude_signature[i]) & 0xFFFF).name,
            )
        )
        for i in range(m.nexclude)
    }
    for a, b in (
        ("upper_arm", "forearm"),
        ("forearm", "hand"),
        ("hand", "index_1"),
        ("index_1", "index_2"),
        ("index_2", "index_3"),
        ("hand", "thumb_1"),
        ("thumb_1", "thumb_2"),
        ("thumb_2", "thumb_3"),
    ):
        assert frozenset((a, b)) in pairs


def test_obstacles_of_each_kind_are_fixed_and_collide_with_the_arm(tmp_path: Path) -> None:
    obstacles: list[Shape] = [
        Cylinder(pos=(-0.1, 0.5), diameter=0.04, height=0.2),
        Box(pos=(0.35, 0.5), size=(0.05, 0.06, 0.1), yaw=0.4),
        Mesh(path=_box_stl(tmp_path, (0.04, 0.04, 0.1)), pos=(0.5, 0.3)),
    ]
    scene = compose(Cylinder(pos=(0.1, 0.45), diameter=0.07), obstacles)
    m = scene.model
    assert len(scene.obstacle_geoms) == 3
    kinds = [m.geom_type[g] for g in scene.obstacle_geoms]
    assert kinds == [
        mujoco.mjtGeom.mjGEOM_CYLINDER,
        mujoco.mjtGeom.mjGEOM_BOX,
        mujoco.mjtGeom.mjGEOM_MESH,
    ]
    for g in scene.obstacle_geoms:
        assert m.geom_bodyid[g] == 0  # fixed to the world
        assert m.geom_contype[g] & 1 and m.geom_conaffinity[g] & 1
    # Box: full extents given, yaw about the vertical, standing on the table.
    box = scene.obstacle_geoms[1]
    np.testing.assert_allclose(m.geom_size[box], [0.025, 0.03, 0.05])
    np.testing.assert_allclose(m.geom_pos[box], [0.35, 0.5, 0.05])
    np.testing.assert_allclose(m.geom_quat[box], [math.cos(0.2), 0, 0, math.sin(0.2)], atol=1e-12)
    # A mesh obstacle stands on the table: its lowest vertex at z = 0.
    mesh = scene.obstacle_geoms[2]
    d = scene.data()
    mid = m.geom_dataid[mesh]
    verts = m.mesh_vert[m.mesh_vertadr[mid] : m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
    world = verts @ d.geom_xmat[mesh].reshape(3, 3).T + d.geom_xpos[mesh]
    assert world[:, 2].min() == pytest.approx(0.0, abs=1e-6)  # float32 vertices
    assert world[:, 2].max() == pytest.approx(0.1, abs=1e-6)


def test_mesh_object_grasp_width_from_its_cross_section(tmp_path: Path) -> None:
    box = compose(Mesh(path=_box_stl(tmp_path, (0.05, 0.08, 0.12)), pos=FREE))
    assert box.target.width == pytest.approx(0.05, abs=1e-6)
    assert box.target.axis == pytest.approx(0.0, abs=1e-9)  # across x, the narrow side
    np.testing.assert_allclose(box.target.centre, FREE)
    cyl = compose(Mesh(path=_cylinder_stl(tmp_path, radius=0.03), pos=FREE))
    assert 0.06 * math.cos(math.pi / 64) - 1e-6 <= cyl.target.width <= 0.06 + 1e-6
    # Millimetre files: scale.
    mm = compose(Mesh(path=_box_stl(tmp_path, (50.0, 80.0, 120.0), "mm"), pos=FREE, scale=0.001))
    assert mm.target.width == pytest.approx(0.05, abs=1e-6)


def test_start_posture_sets_the_arm_and_the_servos() -> None:
    arm = Arm.load()
    start = arm.home.copy()
    start[0] += math.radians(5.0)
    start[1] -= math.radians(5.0)
    scene = compose(Cylinder(pos=(0.3, 0.55), diameter=0.04), start=start)
    np.testing.assert_allclose(scene.start, start)
    d = scene.data()
    np.testing.assert_allclose(d.qpos[scene.arm.qpos_adr], start)
    np.testing.assert_allclose(d.ctrl[:9], start)
    # Default: the home keyframe.
    np.testing.assert_allclose(compose(default_scene_spec()).start, arm.home)


# --- bad input -----------------------------------------------------------------------------


def _raises(fn: Callable[[], Any], field: str, *needles: str) -> InvalidInputError:
    with pytest.raises(InvalidInputError) as info:
        fn()
    err = info.value
    assert isinstance(err, PrehensionError)
    assert err.field == field, str(err)
    text = str(err)
    assert text.startswith(f"{field}: ")
    for needle in needles:
        assert needle in text, text
    return err


@pytest.mark.parametrize("diameter", [0.0, -0.01])
def test_diameter_not_positive(diameter: float) -> None:
    _raises(lambda: Cylinder(pos=FREE, diameter=diameter), "diameter", "(0, inf) m")


def test_diameter_wider_than_the_hand_can_span() -> None:
    too_wide = MAX_GRASP_WIDTH + 0.005
    _raises(
        lambda: compose(Cylinder(pos=(0.3, 0.55), diameter=too_wide)),
        "diameter",
        f"(0, {MAX_GRASP_WIDTH}] m",
    )
    # As an obstacle, a wide cylinder is fine.
    compose(Cylinder(pos=FREE, diameter=0.05), [Cylinder(pos=(-0.3, 0.6), diameter=too_wide)])


def test_mesh_wider_than_the_hand_can_span(tmp_path: Path) -> None:
    path = _box_stl(tmp_path, (0.15, 0.15, 0.1))
    _raises(lambda: compose(Mesh(path=path, pos=(0.3, 0.6))), "path", f"(0, {MAX_GRASP_WIDTH}] m")


@pytest.mark.parametrize("bad", [NAN, INF, -INF])
@pytest.mark.parametrize(
    ("make", "field", "allowed"),
    [
        (lambda x: Cylinder(pos=(x, 0.4), diameter=0.05), "pos[0]", "[-0.6, 0.8] m"),
        (lambda x: Cylinder(pos=(0.2, x), diameter=0.05), "pos[1]", "[0, 0.8] m"),
        (lambda x: Cylinder(pos=FREE, diameter=x), "diameter", "(0, inf) m"),
        (lambda x: Cylinder(pos=FREE, diameter=0.05, height=x), "height", "(0, 1] m"),
        (lambda x: Box(pos=FREE, size=(0.05, x, 0.1)), "size[1]", "(0, 2] m"),
        (lambda x: Box(pos=FREE, size=(0.05, 0.05, 0.1), yaw=x), "yaw", "(-inf, inf)"),
        (
            lambda x: SceneSpec(Cylinder(pos=FREE, diameter=0.05), object_mass=x),
            "object_mass",
            "(0, 10] kg",
        ),
        (lambda x: SceneSpec(Cylinder(pos=FREE, diameter=0.05), friction=x), "friction", "(0, 5]"),
    ],
)
def test_nan_and_inf_name_the_field_and_range(
    make: Callable[[float], Any], field: str, allowed: str, bad: float
) -> None:
    _raises(lambda: make(bad), field, allowed)


@pytest.mark.parametrize("bad", [NAN, INF])
def test_nan_scale_and_start(tmp_path: Path, bad: float) -> None:
    path = _box_stl(tmp_path, (0.05, 0.05, 0.1))
    _raises(lambda: Mesh(path=path, pos=FREE, scale=bad), "scale", "(0, inf)")
    start = Arm.load().home.copy()
    start[2] = bad
    _raises(
        lambda: compose(Cylinder(pos=FREE, diameter=0.05), start=start),
        "start[2] (wrist)",
        "[-60, 60] deg",
    )


def test_position_off_the_table() -> None:
    _raises(lambda: Cylinder(pos=(0.2, -0.1), diameter=0.05), "pos[1]", "[0, 0.8] m", "-0.1")
    _raises(
        lambda: Cylinder(pos=(0.2,), diameter=0.05),  # type: ignore[arg-type]
        "pos",
        "got 1 values",
    )


def test_object_lower_than_the_hand_plane() -> None:
    _raises(lambda: compose(Cylinder(pos=FREE, diameter=0.05, height=0.03)), "height", "0.045 m")


@pytest.mark.parametrize(
    ("joint", "index", "angle_deg", "allowed"),
    [
        ("elbow", 1, 170.0, "[0, 160] deg"),
        ("shoulder", 0, -61.0, "[-60, 110] deg"),
        ("thumb_base", 3, 10.0, "[15, 50] deg"),
        ("thumb_distal", 8, 1.0, "[-45, 0] deg"),
    ],
)
def test_start_posture_outside_the_joint_limits(
    joint: str, index: int, angle_deg: float, allowed: str
) -> None:
    start = Arm.load().home.copy()
    start[index] = math.radians(angle_deg)
    _raises(
        lambda: compose(Cylinder(pos=FREE, diameter=0.05), start=start),
        f"start[{index}] ({joint})",
        allowed,
        "joint limits",
    )


def test_start_posture_of_the_wrong_size() -> None:
    _raises(
        lambda: compose(Cylinder(pos=FREE, diameter=0.05), start=(0.0,) * 8), "start", "9 joint"
    )


def test_mesh_file_missing(tmp_path: Path) -> None:
    _raises(lambda: Mesh(path=tmp_path / "nothing.stl", pos=FREE), "path", "not found")


def test_mesh_not_watertight(tmp_path: Path) -> None:
    import trimesh

    tm = trimesh.creation.box(extents=(0.05, 0.05, 0.1))
    tm.update_faces(np.arange(len(tm.faces)) != 0)  # knock out one triangle: a hole
    assert not tm.is_watertight
    path = tmp_path / "open.stl"
    tm.export(str(path))
    _raises(lambda: compose(Mesh(path=path, pos=FREE)), "path", "watertight")
    _raises(
        lambda: compose(Cylinder(pos=FREE, diameter=0.05), [Mesh(path=path, pos=(0.4, 0.6))]),
        "path",
        "watertight",
    )


def _overlap(fn: Callable[[], Any], field: str) -> None:
    err = _raises(fn, field, "overlap", "allowed overlap: none")
    assert isinstance(err, OverlapError) and isinstance(err, SceneError)


def test_object_overlapping_the_arm_in_its_start_posture() -> None:
    # The hand's middle at home is (0, 0.2): a cylinder there goes through the palm.
    _overlap(lambda: compose(Cylinder(pos=(0.0, 0.2), diameter=0.05)), "target")


def test_obstacle_overlapping_the_arm_in_its_start_posture(tmp_path: Path) -> None:
    elbow = Arm.load().planar(Arm.load().home).elbow
    target = Cylinder(pos=FREE, diameter=0.05)
    _overlap(
        lambda: compose(target, [Box(pos=tuple(elbow), size=(0.05, 0.05, 0.2))]), "obstacles[0]"
    )
    mesh = Mesh(path=_box_stl(tmp_path, (0.04, 0.04, 0.1)), pos=tuple(elbow))
    _overlap(
        lambda: compose(target, [Cylinder(pos=(-0.3, 0.6), diameter=0.03), mesh]), "obstacles[1]"
    )


def test_object_and_obstacle_overlapping_each_other(tmp_path: Path) -> None:
    target = Cylinder(pos=FREE, diameter=0.05)
    near = (FREE[0] + 0.03, FREE[1])
    _overlap(lambda: compose(target, [Cylinder(pos=near, diameter=0.04)]), "obstacles[0]")
    mesh = Mesh(path=_box_stl(tmp_path, (0.04, 0.04, 0.1)), pos=(-0.3, 0.62))
    _overlap(
        lambda: compose(target, [Box(pos=(-0.3, 0.6), size=(0.05, 0.05, 0.1)), mesh]),
        "obstacles[1]",
    )
    # Just apart: fine.
    compose(target, [Cylinder(pos=(FREE[0] + 0.046, FREE[1]), diameter=0.04)])


def test_wrong_types() -> None:
    _raises(
        lambda: SceneSpec(target="box"),  # type: ignore[arg-type]
        "target",
        "Cylinder, Box or Mesh",
    )
    _raises(
        lambda: SceneSpec(target=Cylinder(pos=FREE, diameter=0.05), obstacles=("box",)),  # type: ignore[arg-type]
        "obstacles[0]",
        "Cylinder, Box or Mesh",
    )


def test_pregenerated_textures_compile_to_the_same_model() -> None:
    """The builtin textures' texels, generated once and handed to later compiles, give the
    same compiled model as MuJoCo drawing them afresh."""
    from prehension import scene as scene_module
    from prehension.paths import model_path

    spec = default_scene_spec()
    fast = compose(spec).model
    mj = mujoco.MjSpec.from_file(str(model_path("scene.xml")))
    assert any(int(t.builtin) != 0 for t in mj.textures)  # the reference draws them
    scene_module._add_object(mj, spec, float(mj.body("upper_arm").pos[2]))
    scene_module._add_table_plane(mj)
    reference = mj.compile()
    assert fast.ntex == reference.ntex > 0
    for name in dir(reference):
        value = getattr(reference, name, None)
        if not name.startswith("_") and isinstance(value, np.ndarray):
            assert np.array_equal(getattr(fast, name), value, equal_nan=True), name


def test_a_start_posture_through_the_trunk_is_refused() -> None:
    arm = compose(default_scene_spec()).arm
    q = arm.home.copy()
    q[:2] = np.radians([110.0, 160.0])  # the hand folded back into the chest
    with pytest.raises(OverlapError) as info:
        compose(Cylinder(pos=(0.3, 0.5), diameter=0.04), start=arm.clip(q))
    assert info.value.field == "start" and "trunk" in str(info.value)
    # The trunk is solid in the physics model too (the arm's collision bits), the head is not.
    m = compose(default_scene_spec()).model
    trunk, head = m.geom("trunk"), m.geom("head")
    assert trunk.contype[0] & 1 and trunk.conaffinity[0] & 1
    assert head.contype[0] == 0 and head.conaffinity[0] == 0


def _model_arrays(model: mujoco.MjModel) -> dict[str, bytes]:
    out = {}
    for name in dir(model):
        if name.startswith("_"):
            continue
        try:
            value = getattr(model, name)
        except Exception:  # noqa: BLE001 - a field the bindings cannot read
            continue
        if isinstance(value, np.ndarray):
            out[name] = value.tobytes()
    return out


def test_scenes_composed_on_copies_of_the_parsed_spec_are_those_parsed_afresh() -> None:
    """Each scene starts from a copy of ``scene.xml``'s spec, parsed once per process: its
    model is the one composed on the file parsed afresh, array for array (texels included),
    and what one scene adds (obstacles) stays out of the next."""
    from prehension import scene as scene_module
    from prehension.paths import model_path

    def afresh(spec: SceneSpec) -> mujoco.MjModel:
        mj = mujoco.MjSpec.from_file(str(model_path("scene.xml")))
        scene_module._pregenerated_textures(mj)
        plane_z = float(mj.body("upper_arm").pos[2])
        scene_module._add_object(mj, spec, plane_z)
        for i, ob in enumerate(spec.obstacles):
            scene_module._add_obstacle(mj, f"obstacle_{i}", ob, plane_z)
        scene_module._add_table_plane(mj)
        return mj.compile()

    specs = [
        SceneSpec(
            target=Cylinder(pos=(0.02, 0.48), diameter=0.05),
            obstacles=(
                Cylinder(pos=(-0.04, 0.40), diameter=0.024),
                Box(pos=(0.1, 0.4), size=(0.03, 0.03, 0.1)),
            ),
        ),
        SceneSpec(target=Box(pos=(0.05, 0.45), size=(0.04, 0.06, 0.1), yaw=0.3)),
        SceneSpec(target=Cylinder(pos=(0.0, 0.5), diameter=0.04)),
    ]
    for spec in specs:
        got, want = _model_arrays(compose(spec).model), _model_arrays(afresh(spec))
        assert got.keys() == want.keys() and len(got) > 100
        assert [k for k in want if got[k] != want[k]] == []
