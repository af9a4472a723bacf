"""Cameras and scene decoration: the render model, the camera, visibility and the pad traces."""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from prehension.errors import InvalidInputError
from prehension.render.settings import RenderSettings
from prehension.scene import Scene

#: Colours (RGBA) of the traces of the index and thumb pads.
INDEX_TRACE_RGBA = (1.0, 0.55, 0.1, 1.0)
THUMB_TRACE_RGBA = (0.1, 0.75, 0.95, 1.0)
#: Most trace segments drawn per pad (the path is resampled to at most this many).
MAX_TRACE_SEGMENTS = 160
#: How far a video's trace may pass from its samples [m]: samples that straight segments
#: pass within this distance of are dropped (a fraction of a pixel at any frame size that
#: shows the whole arm; 0.2 mm is 0.13 px in a 640x480 frame of the default grasp).
TRACE_TOLERANCE = 2e-4

_TORSO_GROUP = 1
_ZERO3 = np.zeros(3)
_EYE9 = np.eye(3).ravel()
_ARM_VISUAL_GROUP = 2


def check_camera(model: mujoco.MjModel, camera: str) -> int:
    """The id of the named camera, or an :class:`InvalidInputError` listing the valid names."""
    names = [model.camera(i).name for i in range(model.ncam)]
    if camera not in names:
        raise InvalidInputError("camera", f"must be one of {names}, got {camera!r}")
    return names.index(camera)


def render_model(scene: Scene, settings: RenderSettings) -> mujoco.MjModel:
    """A copy of the scene's model with its off-screen buffer sized for the frames.

    ``vis.global_.offwidth``/``offheight`` become the frame size and ``vis.quality.offsamples``
    the multisampling; the scene's own model is left alone.
    """
    check_camera(scene.model, settings.camera)
    model = copy.deepcopy(scene.model)
    model.vis.global_.offwidth = settings.width
    model.vis.global_.offheight = settings.height
    model.vis.quality.offsamples = settings.samples
    return model


#: Fraction of the frame's half-width and half-height left free around the framed things.
FRAME_MARGIN = 0.08

_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)


def framed_geoms(scene: Scene, model: mujoco.MjModel) -> NDArray[np.int64]:
    """Ids of the geoms a camera frames: the person and the arm (render groups 1 and 2), the
    object and the obstacles."""
    shown = np.isin(model.geom_group, (_TORSO_GROUP, _ARM_VISUAL_GROUP))
    shown[scene.object_geom] = True
    shown[list(scene.obstacle_geoms)] = True
    shown &= model.geom_type != mujoco.mjtGeom.mjGEOM_PLANE
    return np.flatnonzero(shown)


def geom_corners(model: mujoco.MjModel, data: mujoco.MjData, geoms: NDArray[np.int64]) -> Any:
    """The world corners of the geoms' bounding boxes [m], shape (8 * len(geoms), 3), with
    anything below the table top (z < 0) raised to it: what lies under the table is not
    framed."""
    aabb = model.geom_aabb[geoms]  # (n, 6): centre and half-sizes in the geom's frame
    local = aabb[:, None, :3] + _CORNERS[None, :, :] * aabb[:, None, 3:]
    rot = data.geom_xmat[geoms].reshape(-1, 3, 3)
    world = np.einsum("nij,nkj->nki", rot, local) + data.geom_xpos[geoms][:, None, :]
    pts = world.reshape(-1, 3)
    pts[:, 2] = np.maximum(pts[:, 2], 0.0)
    return pts


def fit_camera(
    model: mujoco.MjModel,
    camera: int,
    points: NDArray[np.float64],
    aspect: float,
    margin: float = FRAME_MARGIN,
) -> NDArray[np.float64]:
    """Move a camera along its own axes so that ``points`` fill its frame; returns its position.

    The camera keeps its orientation and field of view (``cam_quat``, ``cam_fovy``); its
    position (``cam_pos``, in ``model``) becomes the one at which the points' projections are
    centred and the farthest of them lies ``margin`` from the frame's edge, horizontally or
    vertically.  Only cameras fixed to the world body move; others are left alone.

    Args:
        model: the render model (changed in place).
        camera: camera id.
        points: world points to frame [m], shape (n, 3).
        aspect: frame width / height.
        margin: free fraction of the frame's half-size on each side, in [0, 0.5).

    Returns:
        The camera's position [m], shape (3,).
    """
    pos = np.array(model.cam_pos[camera], dtype=np.float64)
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if model.cam_bodyid[camera] != 0 or model.cam_mode[camera] != 0 or len(pts) == 0:
        return pos
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, model.cam_quat[camera])
    rot = mat.reshape(3, 3)
    right, up, fwd = rot[:, 0], rot[:, 1], -rot[:, 2]
    ty = math.tan(math.radians(float(model.cam_fovy[camera])) / 2.0) * (1.0 - margin)
    tx = ty * aspect
    centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    dist = 1.0
    for _ in range(4):  # fit the distance, then centre the projections; converges fast
        rel = pts - centre
        x, y, z = rel @ right, rel @ up, rel @ fwd
        dist = float(max(np.max(np.abs(x) / tx - z), np.max(np.abs(y) / ty - z), 0.05))
        depth = dist + z
        u, w = x / depth, y / depth
        centre = centre + dist * (
            0.5 * (u.max() + u.min()) * right + 0.5 * (w.max() + w.min()) * up
        )
    rel = pts - centre
    x, y, z = rel @ right, rel @ up, rel @ fwd
    dist = float(max(np.max(np.abs(x) / tx - z), np.max(np.abs(y) / ty - z), 0.05))
    pos = centre - dist * fwd
    model.cam_pos[camera] = pos
    return pos


def _scene_option(settings: RenderSettings) -> mujoco.MjvOption:
    opt = mujoco.MjvOption()
    opt.geomgroup[_TORSO_GROUP] = 1 if settings.show_torso else 0
    return opt


def _set_flags(renderer: mujoco.Renderer, settings: RenderSettings) -> None:
    flags = renderer.scene.flags
    flags[mujoco.mjtRndFlag.mjRND_SHADOW] = settings.shadows
    flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = settings.reflections


# --------------------------------------------------------------------------- scene decorations


def trace_width(height: int) -> float:
    """Width of the trace lines [px] for a frame ``height`` px tall (3 px at 480 px)."""
    return max(1.5, height / 160.0)


def _add_trace(
    scn: mujoco.MjvScene,
    points: NDArray[np.float64],
    rgba: Sequence[float] | NDArray[np.float32],
    width: float,
) -> None:
    """Append lines joining consecutive ``points`` (k, 3) [m] to the renderer's scene.

    Lines (``mjGEOM_LINE``, ``width`` in pixels, unlit) cost next to nothing on the CPU
    renderer, where a trace of capsules costs more than the arm: 120 capsules tripled the
    time of a 640x480 frame, 480 line segments added under a tenth.
    """
    if len(points) < 2:
        return
    colour = np.asarray(rgba, dtype=np.float32)
    size = np.zeros(3)
    eye = np.eye(3).ravel()
    line = mujoco.mjtGeom.mjGEOM_LINE
    moved = np.linalg.norm(np.diff(points, axis=0), axis=1) >= 1e-7
    for a, b in zip(points[:-1][moved], points[1:][moved], strict=True):
        if scn.ngeom >= scn.maxgeom:
            return
        geom = scn.geoms[scn.ngeom]
        mujoco.mjv_initGeom(geom, line, size, a, eye, colour)
        mujoco.mjv_connector(geom, line, width, a, b)
        scn.ngeom += 1


class TraceLayer:
    """Growing traces of several paths, kept in the renderer's scene from frame to frame.

    ``update_scene`` rewrites the scene's first geoms (the model's) on every frame and leaves
    the slots after them alone, so the traces live in a block right after the model's geoms:
    first one slot per path for the stretch from its last sample to the current point, then
    the paths' segments interleaved (segment ``j`` of every path, then ``j + 1``).  The paths
    share their sample times, so at any moment the same number of segments of each is
    visible and the visible ones are the block's start: the scene's geom count ends the block
    there and the segments not yet reached are never drawn (on the CPU renderer a hidden
    line still costs its draw call: 320 of them cost about a tenth of a 640x480 frame).  A
    segment joins two fixed samples, so it is set once, the first time it is shown; a frame
    sets only the segments that became visible since, and the current stretches.

    Args:
        paths: sampled paths, each of shape (k, 3) [m], at the times ``path_t``.
        path_t: sample times [s], shape (k,), increasing.
        colours: one RGBA per path.
        width: line width [px].
    """

    def __init__(
        self,
        paths: Sequence[NDArray[np.float64]],
        path_t: NDArray[np.float64],
        colours: Sequence[Sequence[float]],
        width: float,
    ) -> None:
        self.paths = [np.asarray(p, dtype=np.float64) for p in paths]
        self.path_t = np.asarray(path_t, dtype=np.float64)
        for p in self.paths:
            if p.ndim != 2 or p.shape != (len(self.path_t), 3):
                raise InvalidInputError(
                    "paths", f"each must have shape ({len(self.path_t)}, 3), got {p.shape}"
                )
        self.colours = [np.asarray(c, dtype=np.float32) for c in colours]
        self.width = float(width)
        self._base = -1
        self._ready = 0  # segments of each path set in the scene since the block started

    def _slots(self) -> int:
        return len(self.paths) * max(1, len(self.path_t))

    def _set(self, geom: Any, a: NDArray[np.float64], b: NDArray[np.float64], rgba: Any) -> None:
        line = mujoco.mjtGeom.mjGEOM_LINE
        mujoco.mjv_initGeom(geom, line, _ZERO3, a, _EYE9, rgba)
        if float(np.linalg.norm(b - a)) >= 1e-7:
            mujoco.mjv_connector(geom, line, self.width, a, b)

    def draw(self, scn: mujoco.MjvScene, t: float, now: Sequence[NDArray[np.float64]]) -> None:
        """Show each path up to time ``t`` [s], ending at its current point ``now[i]`` (3,)."""
        if scn.ngeom + self._slots() > scn.maxgeom:
            for path, point, rgba in zip(self.paths, now, self.colours, strict=True):
                _add_trace(scn, _trace_upto(path, self.path_t, t, point), rgba, self.width)
            return
        if scn.ngeom != self._base:  # first frame, or the model's geoms changed: start over
            self._base = scn.ngeom
            self._ready = 0
        k = len(self.paths)
        n = int(np.searchsorted(self.path_t, t, side="right"))
        real = max(0, min(n, len(self.path_t)) - 1)  # segments shown of each path
        segments = self._base + k
        for j in range(self._ready, real):
            for p, (path, rgba) in enumerate(zip(self.paths, self.colours, strict=True)):
                self._set(scn.geoms[segments + j * k + p], path[j], path[j + 1], rgba)
        self._ready = max(self._ready, real)
        for p, (path, point, rgba) in enumerate(zip(self.paths, now, self.colours, strict=True)):
            start = path[real] if n > 0 else np.asarray(point, dtype=np.float64)
            self._set(scn.geoms[self._base + p], start, np.asarray(point), rgba)
        scn.ngeom = segments + real * k


def simplify_paths(paths: Sequence[NDArray[np.float64]], tolerance: float) -> NDArray[np.int64]:
    """Indices of the samples that sampled paths sharing their sample times keep: straight
    segments between kept samples pass within ``tolerance`` [m] of every dropped sample, in
    every path (greedy: each segment runs as far as it can); the first and last samples are
    always kept.

    Args:
        paths: paths of the same length, each of shape (k, 3) [m].
        tolerance: [m], >= 0.

    Returns:
        Increasing sample indices, shape (m,), m >= min(k, 2).
    """
    pts = [np.asarray(p, dtype=np.float64) for p in paths]
    n = len(pts[0]) if pts else 0
    if n <= 2:
        return np.arange(n, dtype=np.int64)

    def straight(i: int, j: int) -> bool:
        for p in pts:
            a, ab = p[i], p[j] - p[i]
            rel = p[i + 1 : j] - a
            length2 = float(ab @ ab)
            s = np.clip(rel @ ab / length2, 0.0, 1.0) if length2 > 0 else np.zeros(len(rel))
            if np.any(np.linalg.norm(rel - s[:, None] * ab, axis=1) > tolerance):
                return False
        return True

    keep, i = [0], 0
    while i < n - 1:
        j = i + 1
        while j + 1 < n and straight(i, j + 1):
            j += 1
        keep.append(j)
        i = j
    return np.asarray(keep, dtype=np.int64)


def _trace_upto(
    path: NDArray[np.float64], path_t: NDArray[np.float64], t: float, now: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The part of a sampled path (k, 3) at times ``path_t`` up to time ``t``, ending at ``now``."""
    n = int(np.searchsorted(path_t, t, side="right"))
    return np.concatenate((path[:n], now[None, :]), axis=0)
