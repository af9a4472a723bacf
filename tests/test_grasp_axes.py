"""Boxes and meshes as targets: antipodal grasp axes, chosen by the hand's and arm's search."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from prehension.clutter import extrude, hexagon, u_shape, write_mesh
from prehension.errors import InvalidInputError
from prehension.grasp_axes import GraspOption, antipodal_axes, box_section, grasp_options
from prehension.measures import physics_summary
from prehension.planner import Planner, PlannerParams
from prehension.scene import Box, Cylinder, Mesh, Scene, compose
from prehension.simulate import replay


def _plan(scene, seed: int = 0):  # type: ignore[no-untyped-def]
    return Planner(PlannerParams(), rng=np.random.default_rng(seed)).plan(scene)


def test_a_box_has_two_face_pairs_within_the_friction_cone() -> None:
    yaw = 0.3
    axes = antipodal_axes(box_section((0.04, 0.06), (0.1, 0.4), yaw), (0.1, 0.4), yaw, 1.0, 0.12)
    assert [round(a.width, 4) for a in axes] == [0.04, 0.06]
    for a, face in zip(axes, (yaw, yaw + math.pi / 2), strict=True):
        # The pad line along the faces' normal, the contacts on the two faces.
        assert abs((a.direction - face + math.pi / 2) % math.pi - math.pi / 2) < math.radians(1.5)
        assert a.margin == pytest.approx(math.atan(1.0), abs=math.radians(1.5))
        np.testing.assert_allclose(a.centre, (0.1, 0.4), atol=1e-3)
        assert np.linalg.norm(a.contacts[1] - a.contacts[0]) == pytest.approx(a.width)
    # Friction 0.01: a cone under a degree; the 1-degree scan still finds the normals.
    slippery = antipodal_axes(box_section((0.04, 0.06), (0.0, 0.4), 0.0), (0, 0.4), 0.0, 0.02, 0.12)
    assert len(slippery) == 2
    # Too wide for the hand across either pair: no axis, and compose says so.
    assert antipodal_axes(box_section((0.2, 0.3), (0, 0.4), 0.0), (0, 0.4), 0.0, 1.0, 0.12) == ()
    with pytest.raises(InvalidInputError, match="size"):
        compose(Box(pos=(0.0, 0.45), size=(0.2, 0.3, 0.09)))


def test_box_taken_across_each_pair_of_faces() -> None:
    # The same 4.5 x 5 cm box turned a quarter turn: the hand takes it across whichever pair
    # of faces it reaches (here the pair facing the hand's pad line), the narrower pair in one
    # pose and the wider in the other, and the grasp holds in physics.
    widths = []
    for yaw in (0.0, math.pi / 2):
        scene = compose(Box(pos=(0.1, 0.35), size=(0.045, 0.05, 0.09), yaw=yaw))
        assert len(scene.target.axes) == 2
        plan = _plan(scene)
        assert plan.feasible, plan.reason
        assert plan.grasp_axis is not None
        widths.append(round(plan.grasp_axis.width, 4))
        phys = physics_summary(replay(scene, plan.trajectory))
        assert phys["ok"], phys
    assert sorted(widths) == [0.045, 0.05]


def test_prism_taken_across_the_face_pair_its_start_favours(tmp_path: Path) -> None:
    # A hexagonal prism offers three face pairs 60 degrees apart; where two of them lie within
    # the hand's reach, the start posture decides (travel cost): these two starts favour
    # different pairs.  (A box's pairs lie 90 degrees apart, more than the 84 degrees of
    # pad-line directions that Table 1's wrist range reaches at any one place on the table,
    # so a box at one pose is taken across one pair only.)
    path = write_mesh(tmp_path / "hex.stl", hexagon(0.025))
    starts = (
        [-45.4, 37.9, 36.2, 35.4, 3.3, 17.3, 21.6, -33.6, -11.9],
        [58.4, 46.8, -59.8, 49.1, 10.4, 12.6, 40.1, -16.6, -23.8],
    )
    chosen = []
    for start in starts:
        scene = compose(Mesh(path, (0.1, 0.35), 1.0, math.radians(40)), start=np.radians(start))
        assert len(scene.target.axes) == 3
        plan = _plan(scene)
        assert plan.feasible, plan.reason
        assert plan.grasp_axis is not None
        chosen.append(round(math.degrees(plan.grasp_axis.direction)))
        phys = physics_summary(replay(scene, plan.trajectory))
        assert phys["ok"], phys
    assert chosen[0] != chosen[1]


def test_non_convex_mesh_has_an_antipodal_pair_across_its_slot(tmp_path: Path) -> None:
    verts, faces = extrude(u_shape(0.06), 0.09)
    import trimesh

    assert trimesh.Trimesh(verts, faces).is_watertight
    path = write_mesh(tmp_path / "u.stl", u_shape(0.06))
    scene = compose(Mesh(path, (0.05, 0.45), 1.0, 0.0))
    axes = scene.target.axes
    assert axes
    # Across the slot: the contacts on the two outer faces, the object's material absent
    # between them at the grasp point (the U's slot), the normals within the cone.
    across = [a for a in axes if abs(a.width - 0.06) < 1e-3 and abs(math.sin(a.direction)) < 0.05]
    assert across, [(a.direction, a.width) for a in axes]
    mid = across[0].centre - np.array([0.05, 0.45])
    assert abs(mid[0]) < 0.01 and -0.01 < mid[1] < 0.03  # inside the slot, not the material
    assert across[0].margin > 0
    plan = _plan(scene)
    assert plan.feasible, plan.reason
    phys = physics_summary(replay(scene, plan.trajectory))
    assert phys["ok"], phys


def test_cylinder_keeps_its_single_round_grasp() -> None:
    scene = compose(Cylinder(pos=(0.0, 0.45), diameter=0.05))
    assert scene.target.axes == ()
    (opt,) = grasp_options(scene.target)
    assert opt.direction is None and opt.width == 0.05 and opt.axis is None
    assert _plan(scene).grasp_axis is None


def test_round_mesh_taken_along_any_line(tmp_path: Path) -> None:
    import trimesh

    path = tmp_path / "round.stl"
    trimesh.creation.cylinder(radius=0.025, height=0.09, sections=48).export(str(path))
    scene = compose(Mesh(path, (0.0, 0.45)))
    (axis,) = scene.target.axes
    assert axis.round
    (opt,) = grasp_options(scene.target)
    assert opt.direction is None


def test_hand_judged_against_either_way_of_taking_an_asymmetric_section(
    tmp_path: Path,
) -> None:
    # Constraint 5 lets either pad take either contact.  A box or a hexagon looks the same
    # turned half a turn about its grasp point; a U does not, so the hand's check places the
    # U both ways, and a grasp clear of the real U (pads the other way round) is no longer
    # refused by constraint 1.
    from prehension.clutter import clutter_scenes, sampled_goals
    from prehension.collision import CollisionChecker
    from prehension.grasp import HandClear

    box = compose(Box(pos=(0.0, 0.45), size=(0.04, 0.06, 0.09), yaw=0.3))
    hexa = compose(Mesh(write_mesh(tmp_path / "hex.stl", hexagon(0.025)), (0.0, 0.45), 1.0))
    assert all(not o.either_way for s in (box, hexa) for o in grasp_options(s.target))
    scene = clutter_scenes(26, np.random.default_rng(1), tmp_path)[25]
    assert "u_" in scene.spec.target.describe()["path"]
    options = grasp_options(scene.target)
    assert options and all(o.either_way for o in options)
    checker = CollisionChecker(scene)
    turned_ways = 0
    for goal in sampled_goals(scene, np.random.default_rng(25), count=4):
        assert checker.min_distance(goal) >= 0.0005  # clear of the real U
        for o in options:
            if not bool(_on_axis(scene, o, goal)):
                continue
            one = HandClear(checker, scene.arm, o.object_axis, 0.0, o.offset)
            both = HandClear(checker, scene.arm, o.object_axis, 0.0, o.offset, either_way=True)
            miss_one, miss_both = (
                float(one.evaluate(goal[None])[0]),
                float(both.evaluate(goal[None])[0]),
            )
            assert miss_both <= miss_one
            assert miss_both == 0.0
            turned_ways += miss_one > 0.002
    assert turned_ways  # some clear grasp has the pads the other way round


def _on_axis(scene: Scene, option: GraspOption, goal: np.ndarray) -> bool:
    """Whether ``goal`` puts the pads on ``option``'s grasp point along its axis."""
    from prehension.grasp import GraspOnTarget

    on = GraspOnTarget(scene.arm, option.centre, 0.002, option.direction)
    return bool(on.evaluate(goal[None])[0] == 0.0)
