"""A harder grid: grasps over the whole reachable table, in clutter, from any start posture.

:func:`clutter_scenes` draws what a person at a table might be asked to grasp: a cylinder, a
box, a hexagonal prism or a U-shaped (non-convex) prism given as a mesh, anywhere within
reach over x -0.3..0.35 m, y 0.3..0.62 m; 0-3 obstacles of every kind (cylinders, boxes,
meshes), each either near the path from the hand to the object or beside the object; and a
random start posture within the joint ranges, clear of everything.  :func:`oracle` tells a
solvable scene from one with no clear goal or path: OMPL's RRTConnect from the start to each
of the hierarchy's best few goals and to grasps found without it (:func:`sampled_goals`),
each search bounded by a count of validity checks and seeded from the scene's seed, so the
solvable set is the same on every machine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from prehension import validation as v
from prehension.errors import InvalidInputError, SceneError
from prehension.scene import Box, Cylinder, Mesh, Scene, Shape, compose

#: Where objects are drawn: x range, y range [m].
OBJECT_REGION = ((-0.3, 0.35), (0.3, 0.62))
#: Height of every object and obstacle [m] (above the hand's plane).
HEIGHT = 0.09


def extrude(polygon: NDArray[np.float64], height: float) -> tuple[NDArray, NDArray]:
    """A watertight prism over a simple polygon (counter-clockwise, (k, 2) [m]) by ear
    clipping: vertices (2k, 3) and outward triangles (4k - 4, 3)."""
    poly = np.asarray(polygon, dtype=np.float64)
    k = len(poly)
    idx = list(range(k))
    cap: list[tuple[int, int, int]] = []

    def cross(o: NDArray, a: NDArray, b: NDArray) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    guard = 0
    while len(idx) > 3 and guard < 10 * k:
        guard += 1
        for j in range(len(idx)):
            i0, i1, i2 = idx[j - 1], idx[j], idx[(j + 1) % len(idx)]
            a, b, c = poly[i0], poly[i1], poly[i2]
            if cross(a, b, c) <= 1e-15:
                continue  # reflex corner
            inside = any(
                cross(a, b, poly[m]) > 0 and cross(b, c, poly[m]) > 0 and cross(c, a, poly[m]) > 0
                for m in idx
                if m not in (i0, i1, i2)
            )
            if inside:
                continue
            cap.append((i0, i1, i2))
            idx.pop(j)
            break
    cap.append((idx[0], idx[1], idx[2]))
    verts = np.vstack((np.c_[poly, np.zeros(k)], np.c_[poly, np.full(k, height)]))
    faces = [(c, b, a) for a, b, c in cap] + [(a + k, b + k, c + k) for a, b, c in cap]
    for i in range(k):
        j = (i + 1) % k
        faces += [(i, j, j + k), (i, j + k, i + k)]
    return verts, np.array(faces, dtype=np.int64)


def hexagon(radius: float) -> NDArray[np.float64]:
    """A regular hexagon of circumradius ``radius`` [m], counter-clockwise, (6, 2)."""
    a = np.arange(6) * math.pi / 3
    return np.stack((radius * np.cos(a), radius * np.sin(a)), axis=1)


def u_shape(size: float) -> NDArray[np.float64]:
    """A U (a square of side ``size`` [m] with a slot a third as wide cut two thirds deep
    from one side), counter-clockwise, (8, 2): non-convex."""
    h, t = size / 2, size / 6
    return np.array(
        [(-h, -h), (h, -h), (h, h), (t, h), (t, -h / 3), (-t, -h / 3), (-t, h), (-h, h)]
    )


def write_mesh(path: Path, polygon: NDArray[np.float64], height: float = HEIGHT) -> Path:
    """Write the prism over ``polygon`` as an STL file (trimesh); returns ``path``."""
    import trimesh

    verts, faces = extrude(polygon, height)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    trimesh.Trimesh(verts, faces, process=False).export(str(tmp), file_type="stl")
    tmp.replace(path)
    return path


@dataclass(frozen=True)
class _Kinds:
    folder: Path

    def mesh(self, kind: str, size: float) -> Path:
        name = f"{kind}_{size * 1000:.1f}mm.stl"
        path = self.folder / name
        if not path.is_file():
            poly = hexagon(size) if kind == "hex" else u_shape(size)
            write_mesh(path, poly)
        return path


def _random_start(rng: np.random.Generator, lower: NDArray, upper: NDArray) -> NDArray:
    """A posture drawn within the joint ranges with the hand over the table ahead."""
    return rng.uniform(lower, upper)


def _obstacle(rng: np.random.Generator, kinds: _Kinds, at: NDArray[np.float64]) -> Shape:
    kind = rng.choice(["cylinder", "box", "mesh"])
    pos = (float(at[0]), float(at[1]))
    if kind == "cylinder":
        return Cylinder(pos=pos, diameter=float(rng.uniform(0.02, 0.04)), height=HEIGHT)
    if kind == "box":
        return Box(
            pos=pos,
            size=(float(rng.uniform(0.02, 0.05)), float(rng.uniform(0.02, 0.05)), HEIGHT),
            yaw=float(rng.uniform(0, math.pi)),
        )
    return Mesh(
        kinds.mesh("hex", float(round(rng.uniform(0.012, 0.022), 3))),
        pos,
        1.0,
        float(rng.uniform(0, math.pi)),
    )


def _target(rng: np.random.Generator, kinds: _Kinds, pos: tuple[float, float]) -> Shape:
    r = rng.uniform()
    yaw = float(rng.uniform(0, math.pi))
    if r < 0.5:
        return Cylinder(pos=pos, diameter=float(rng.uniform(0.025, 0.10)), height=HEIGHT)
    if r < 0.75:
        w = float(rng.uniform(0.025, 0.08))
        d = float(rng.uniform(0.025, 0.10))
        return Box(pos=pos, size=(w, d, HEIGHT), yaw=yaw)
    if r < 0.875:
        return Mesh(kinds.mesh("hex", float(round(rng.uniform(0.016, 0.04), 3))), pos, 1.0, yaw)
    return Mesh(kinds.mesh("u", float(round(rng.uniform(0.04, 0.07), 3))), pos, 1.0, yaw)


def clutter_scenes(
    n: int, rng: np.random.Generator, mesh_folder: str | Path, max_obstacles: int = 3
) -> list[Scene]:
    """``n`` cluttered grasp scenes drawn from ``rng``.

    Objects: half cylinders (2.5-10 cm), a quarter boxes (2.5-8 by 2.5-10 cm, any yaw), an
    eighth hexagonal prisms and an eighth U-shaped prisms (meshes written to ``mesh_folder``),
    centred anywhere over :data:`OBJECT_REGION` within the arm's reach.  Obstacles: 0 to
    ``max_obstacles`` cylinders, boxes or hexagonal meshes, each 30-70 % of the way from the
    start's hand to the object and up to 4 cm to either side, or 4-9 cm from the object's
    centre in any direction.  Start: a random posture within the joint ranges.  Draws that
    overlap (the body itself, the object, the obstacles) or lie out of reach are redrawn.
    """
    v.integer("n", n, 0, 1_000_000)
    v.integer("max_obstacles", max_obstacles, 0, 10)
    kinds = _Kinds(Path(mesh_folder))
    from prehension.model import Arm

    arm = Arm.load()
    reach = 0.3 + 0.25 + 0.10
    shoulder = np.asarray(arm.shoulder_xy)
    (x0, x1), (y0, y1) = OBJECT_REGION
    scenes: list[Scene] = []
    while len(scenes) < n:
        pos = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])
        if np.linalg.norm(pos - shoulder) > reach - 0.02:
            continue
        start = _random_start(rng, arm.lower, arm.upper)
        pts = arm.planar(start)
        hand = 0.5 * (np.asarray(pts.index_pad) + np.asarray(pts.thumb_pad))
        if hand[1] < 0.05:
            continue  # the hand off the table's near edge
        try:
            target = _target(rng, kinds, (float(pos[0]), float(pos[1])))
            obstacles: list[Shape] = []
            for _ in range(int(rng.integers(0, max_obstacles + 1))):
                if rng.uniform() < 0.5:
                    f = rng.uniform(0.3, 0.7)
                    line = pos - hand
                    side = np.array([-line[1], line[0]]) / max(float(np.linalg.norm(line)), 1e-9)
                    at = hand + f * line + side * rng.uniform(-0.04, 0.04)
                else:
                    ang = rng.uniform(0, 2 * math.pi)
                    at = pos + rng.uniform(0.04, 0.09) * np.array([math.cos(ang), math.sin(ang)])
                obstacles.append(_obstacle(rng, kinds, at))
            scenes.append(compose(target, obstacles, start=start))
        except (InvalidInputError, SceneError):
            continue
    return scenes


def sampled_goals(
    scene: Scene, rng: np.random.Generator, hands: int = 60, count: int = 2
) -> list[NDArray[np.float64]]:
    """Grasp postures found without the planner's hierarchy, for the oracle.

    For each way of taking the object (:func:`~prehension.grasp_axes.grasp_options`) and
    each of ``hands`` random finger postures brought to an aperture 2.5 mm wider than the
    grasp width (Newton steps on the fingers), every arm posture that puts the pads'
    midpoint on the grasp point along the grasp axis (two-link inverse kinematics over the
    whole circle of hand angles) and leaves the body 0.5 mm clear (MuJoCo) is a candidate;
    up to ``count`` of them, those with the least arm motion from the start, hand angles at
    least 15 degrees apart.
    """
    from prehension.collision import CollisionChecker
    from prehension.goal_requirements import GraspOnTarget
    from prehension.grasp_axes import grasp_options
    from prehension.model import ARM_JOINTS, FINGER_JOINTS
    from prehension.refine import arm_family, on_axis, refine_hand

    arm = scene.arm
    checker = CollisionChecker(scene)
    fingers = list(FINGER_JOINTS)
    found: list[tuple[float, float, NDArray[np.float64]]] = []
    for option in grasp_options(scene.target):
        target = GraspOnTarget(arm, option.centre, 0.002, option.direction)
        for _ in range(hands):
            q = scene.start.copy()
            q[fingers] = rng.uniform(arm.lower[fingers], arm.upper[fingers])
            hand = refine_hand(arm, q, option.width + 0.0025)  # Newton steps on the aperture
            if hand is None:
                continue
            q = hand
            family = on_axis(arm_family(arm, q, option.centre, np.pi), target)
            for member in family[:: max(1, len(family) // 48)]:
                if checker.min_distance(member) >= 0.0005:
                    motion = float(np.abs(member[list(ARM_JOINTS)] - scene.start[:3]).sum())
                    found.append((motion, float(member[:3].sum()), member.copy()))
    found.sort(key=lambda f: f[0])
    out: list[NDArray[np.float64]] = []
    angles: list[float] = []
    for _, angle, q in found:
        if all(abs(angle - a) >= np.radians(15.0) for a in angles):
            out.append(q)
            angles.append(angle)
            if len(out) >= count:
                break
    return out


#: The oracle's search budget per goal [MuJoCo validity checks]: about what RRTConnect
#: makes in 1 s on a two-core machine shared by several runs, as a count, so that the verdict
#: does not depend on the machine or its load.
ORACLE_CHECKS = 50_000


@dataclass(frozen=True)
class OracleResult:
    """What the oracle found for one scene.

    Attributes:
        solvable: whether RRTConnect reached any of the goals.
        goals: how many of the hierarchy's goals it tried.
        reason: ``""``, ``"no clear goal"`` or ``"no path to any goal"``.
        planning_s: its wall time [s] (informative only: the verdict does not depend on it).
        validity_checks: MuJoCo validity checks it made over all the goals tried.
    """

    solvable: bool
    goals: int
    reason: str
    planning_s: float
    validity_checks: int = 0


def oracle(
    scene: Scene,
    goals: list[NDArray[np.float64]],
    rng: np.random.Generator,
    max_checks: int = ORACLE_CHECKS,
) -> OracleResult:
    """RRTConnect (OMPL) from the scene's start to each of ``goals`` until one is reached.

    Deterministic: each search ends after ``max_checks`` validity checks (not a wall time)
    and reseeds OMPL's generators from ``rng`` (the deterministic mode of
    :class:`~prehension.baselines.rrtconnect.RRTConnect`), so the same scene, goals and seed
    give the same verdict on any machine under any load.

    Args:
        scene: the task.
        goals: the hierarchy's best goal postures [rad], each (9,)
            (:meth:`prehension.planner.Planner.candidate_goals`).
        rng: seeds OMPL, one seed drawn per goal tried (pass one made from the scene's seed).
        max_checks: search budget per goal [validity checks], in [1, 10**8].
    """
    import time

    from prehension.baselines.rrtconnect import RRTConnect

    v.integer("max_checks", max_checks, 1, 10**8)
    t0 = time.perf_counter()
    if not goals:
        return OracleResult(False, 0, "no clear goal", time.perf_counter() - t0)
    rrt = RRTConnect(rng, max_checks=max_checks)
    checks = 0
    for i, goal in enumerate(goals, start=1):
        plan = rrt.plan(scene, goal)
        checks += int(plan.diagnostics["search_checks"])
        if plan.feasible:
            return OracleResult(True, i, "", time.perf_counter() - t0, checks)
    return OracleResult(False, len(goals), "no path to any goal", time.perf_counter() - t0, checks)


__all__ = [
    "OBJECT_REGION",
    "ORACLE_CHECKS",
    "OracleResult",
    "clutter_scenes",
    "extrude",
    "hexagon",
    "oracle",
    "sampled_goals",
    "u_shape",
    "write_mesh",
]
