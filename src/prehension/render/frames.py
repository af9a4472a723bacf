"""Frames: a record's poses at the video's times, and the renderer that draws them."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from prehension import validation as v
from prehension.errors import InvalidInputError
from prehension.model import INDEX_PAD_SITE, THUMB_PAD_SITE
from prehension.movement import Trajectory
from prehension.record import REACH, Record
from prehension.render.backend import _render_error, make_renderer
from prehension.render.camera import (
    INDEX_TRACE_RGBA,
    MAX_TRACE_SEGMENTS,
    THUMB_TRACE_RGBA,
    TRACE_TOLERANCE,
    TraceLayer,
    _scene_option,
    _set_flags,
    check_camera,
    fit_camera,
    framed_geoms,
    geom_corners,
    render_model,
    simplify_paths,
    trace_width,
)
from prehension.render.settings import RenderSettings
from prehension.scene import Scene


def _lerp_rows(
    time: NDArray[np.float64], values: NDArray[np.float64], t: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Linear interpolation of the rows of ``values`` (n, k) sampled at ``time`` (n,) at ``t``."""
    tt = np.clip(np.asarray(t, dtype=np.float64), time[0], time[-1])
    if len(time) == 1:
        return np.repeat(values[:1], len(tt), axis=0)
    i = np.clip(np.searchsorted(time, tt, side="right") - 1, 0, len(time) - 2)
    span = time[i + 1] - time[i]
    w = np.where(span > 0, (tt - time[i]) / np.where(span > 0, span, 1.0), 0.0)[:, None]
    return np.asarray(values[i] * (1.0 - w) + values[i + 1] * w)


@dataclass(frozen=True)
class _Poses:
    """Arm postures, object poses and pad positions at a set of times."""

    time: NDArray[np.float64]  # (k,)
    qpos: NDArray[np.float64]  # (k, 9)
    object_pos: NDArray[np.float64]  # (k, 3)
    object_quat: NDArray[np.float64]  # (k, 4)
    index_pad: NDArray[np.float64]  # (k, 3)
    thumb_pad: NDArray[np.float64]  # (k, 3)


def _poses(record: Record, t: NDArray[np.float64]) -> _Poses:
    time = np.asarray(record.time, dtype=np.float64)
    quat = _lerp_rows(time, np.asarray(record.object_quat, dtype=np.float64), t)
    quat /= np.maximum(np.linalg.norm(quat, axis=1, keepdims=True), 1e-12)
    return _Poses(
        time=np.asarray(t, dtype=np.float64),
        qpos=_lerp_rows(time, np.asarray(record.qpos, dtype=np.float64), t),
        object_pos=_lerp_rows(time, np.asarray(record.object_pos, dtype=np.float64), t),
        object_quat=quat,
        index_pad=_lerp_rows(time, np.asarray(record.sites[INDEX_PAD_SITE]), t),
        thumb_pad=_lerp_rows(time, np.asarray(record.sites[THUMB_PAD_SITE]), t),
    )


def _pose_data(
    scene: Scene, model: mujoco.MjModel, data: mujoco.MjData, poses: _Poses, k: int
) -> None:
    """Put sample ``k`` of ``poses`` into ``data`` and compute the kinematics (no physics)."""
    data.qpos[scene.arm.qpos_adr] = poses.qpos[k]
    adr = scene.object_qpos_adr
    data.qpos[adr : adr + 3] = poses.object_pos[k]
    data.qpos[adr + 3 : adr + 7] = poses.object_quat[k]
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)


def _fresh_data(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    if model.nkey > 0:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    return data


def _trace_path(record: Record, t0: float, t1: float) -> tuple[NDArray[np.float64], _Poses]:
    inside = int(np.count_nonzero((record.time >= t0) & (record.time <= t1)))
    n = min(MAX_TRACE_SEGMENTS + 1, max(2, inside))
    tt = np.linspace(t0, t1, n)
    return tt, _poses(record, tt)


# --------------------------------------------------------------------------- frames


#: Moments of the record whose postures the camera frames (with the object where it is then).
FRAMING_MOMENTS = 24


def frame_record(
    scene: Scene, model: mujoco.MjModel, record: Record, settings: RenderSettings
) -> None:
    """Place the settings' camera in ``model`` so that the whole record fills the frame.

    The person, the arm in :data:`FRAMING_MOMENTS` postures spread over the record, the
    object (where it is at those moments) and the obstacles are framed by
    :func:`~prehension.render.camera.fit_camera`; the camera keeps its orientation.  Does
    nothing when ``settings.frame`` is false.
    """
    if not settings.frame:
        return
    camera = check_camera(model, settings.camera)
    data = _fresh_data(model)
    t = np.linspace(float(record.time[0]), float(record.time[-1]), FRAMING_MOMENTS)
    poses = _poses(record, t)
    geoms = framed_geoms(scene, model)
    pts = []
    for k in range(len(t)):
        _pose_data(scene, model, data, poses, k)
        pts.append(geom_corners(model, data, geoms))
    fit_camera(model, camera, np.concatenate(pts), settings.width / settings.height)


def frame_times(record: Record, settings: RenderSettings) -> NDArray[np.float64]:
    """Record times [s] of the video's frames, shape (n,).

    The video lasts ``slow_motion`` times the record's duration; frame ``k`` shows the record at
    ``time[0] + k / (fps * slow_motion)``.
    """
    t0, t1 = float(record.time[0]), float(record.time[-1])
    step = 1.0 / (settings.fps * settings.slow_motion)
    n = int(math.floor((t1 - t0) / step + 1e-9)) + 1
    return np.asarray(t0 + step * np.arange(n), dtype=np.float64)


class _FrameSource:
    """Renders the record's frames one after another with one renderer."""

    def __init__(self, scene: Scene, record: Record, settings: RenderSettings) -> None:
        _check_record(scene, record)
        self.scene = scene
        self.settings = settings
        self.model = render_model(scene, settings)
        frame_record(scene, self.model, record, settings)
        self.data = _fresh_data(self.model)
        self.camera = check_camera(self.model, settings.camera)
        self.option = _scene_option(settings)
        self.renderer = make_renderer(self.model, settings.width, settings.height)
        _set_flags(self.renderer, settings)
        self.record = record
        self.line_width = trace_width(settings.height)
        trace_t, trace = _trace_path(record, float(record.time[0]), float(record.time[-1]))
        # Every line costs the CPU renderer a draw call: samples on straight stretches go.
        keep = simplify_paths((trace.index_pad, trace.thumb_pad), TRACE_TOLERANCE)
        self.traces = TraceLayer(
            (trace.index_pad[keep], trace.thumb_pad[keep]),
            trace_t[keep],
            (INDEX_TRACE_RGBA, THUMB_TRACE_RGBA),
            trace_width(settings.height),
        )

    def close(self) -> None:
        self.renderer.close()

    def _update(self, poses: _Poses, k: int) -> mujoco.Renderer:
        _pose_data(self.scene, self.model, self.data, poses, k)
        r = self.renderer
        r.update_scene(self.data, camera=self.camera, scene_option=self.option)
        if self.settings.trace:
            self.traces.draw(
                r.scene, float(poses.time[k]), (poses.index_pad[k], poses.thumb_pad[k])
            )
        _set_flags(r, self.settings)
        return r

    def render(self, poses: _Poses, k: int) -> NDArray[np.uint8]:
        """Frame ``k`` of ``poses``, a new (height, width, 3) uint8 array, top row first."""
        r = self._update(poses, k)
        try:
            return np.asarray(r.render(), dtype=np.uint8)
        except mujoco.FatalError as exc:  # pragma: no cover - a context lost mid-render
            raise _render_error(exc) from exc

    def render_bottom_up(self, poses: _Poses, k: int, out: NDArray[np.uint8]) -> None:
        """Frame ``k`` read straight into ``out`` (height, width, 3), uint8, C-contiguous, in
        OpenGL's row order: the bottom row first (what :meth:`render` returns upside down).

        Skips the renderer's flip, a copy of the frame through a temporary, and its new
        array; a video's encoder flips the rows instead.  Falls back to :meth:`render` where
        the renderer does not expose its GL context (another MuJoCo version).
        """
        r = self._update(poses, k)
        gl, rect, context = (getattr(r, a, None) for a in ("_gl_context", "_rect", "_mjr_context"))
        try:
            if gl is None or rect is None or context is None:
                out[:] = np.asarray(r.render(), dtype=np.uint8)[::-1]
                return
            gl.make_current()
            mujoco.mjr_render(rect, r.scene, context)
            mujoco.mjr_readPixels(out, None, rect, context)
        except mujoco.FatalError as exc:  # pragma: no cover - a context lost mid-render
            raise _render_error(exc) from exc


def _check_record(scene: Scene, record: Record) -> None:
    if not isinstance(record, Record):
        raise InvalidInputError(
            "record", f"must be a prehension.record.Record, got {type(record).__name__}"
        )
    n = len(record.time)
    if n < 1:
        raise InvalidInputError("record", "has no samples")
    if np.asarray(record.qpos).shape != (n, len(scene.arm.qpos_adr)):
        raise InvalidInputError(
            "record.qpos",
            f"must have shape ({n}, {len(scene.arm.qpos_adr)}), got {np.shape(record.qpos)}",
        )
    if np.any(np.diff(record.time) < 0):
        raise InvalidInputError("record.time", "must not decrease")
    for site in (INDEX_PAD_SITE, THUMB_PAD_SITE):
        if site not in record.sites:
            raise InvalidInputError(
                "record.sites", f"must hold {site!r}; has {sorted(record.sites)}"
            )


def iter_frames(
    scene: Scene,
    record: Record,
    settings: RenderSettings | None = None,
    times: Sequence[float] | NDArray[np.float64] | None = None,
) -> Iterator[NDArray[np.uint8]]:
    """Render the record's frames one at a time.

    Args:
        scene: the scene the record was replayed in.
        record: the physics replay (or :func:`record_from_trajectory`).
        settings: frame size, camera, quality; default :class:`RenderSettings`.
        times: record times [s] to show, shape (n,); default :func:`frame_times`.

    Yields:
        RGB frames, shape (height, width, 3), uint8.
    """
    settings = settings or RenderSettings()
    source = _FrameSource(scene, record, settings)
    try:
        t = (
            frame_times(record, settings)
            if times is None
            else np.asarray(times, dtype=np.float64).ravel()
        )
        poses = _poses(record, t)
        for k in range(len(t)):
            yield source.render(poses, k)
    finally:
        source.close()


def render_frames(
    scene: Scene,
    record: Record,
    settings: RenderSettings | None = None,
    times: Sequence[float] | NDArray[np.float64] | None = None,
) -> NDArray[np.uint8]:
    """All frames of a render in one array, shape (n, height, width, 3), uint8 (for tests)."""
    settings = settings or RenderSettings()
    frames = list(iter_frames(scene, record, settings, times))
    if not frames:
        return np.zeros((0, settings.height, settings.width, 3), dtype=np.uint8)
    return np.stack(frames)


# --------------------------------------------------------------------------- planned records


def record_from_trajectory(
    scene: Scene, trajectory: Trajectory, sample_rate: float = 200.0
) -> Record:
    """A kinematic :class:`Record` of a planned movement: no physics, the object stays put.

    ``qpos`` follows ``trajectory.position`` and ``qvel`` its analytic velocity; the sites come
    from MuJoCo's forward kinematics; every sample is in the reach phase.  Lets the renders and
    plots show planned movements, and tests run without the physics replay.

    Args:
        scene: the scene (its arm and object).
        trajectory: the planned movement.
        sample_rate: [Hz], 1 to 10000.

    Returns:
        A record with ``round(duration * sample_rate) + 1`` samples.
    """
    rate = v.in_range("sample_rate", sample_rate, 1.0, 10_000.0, unit="Hz")
    if not isinstance(trajectory, Trajectory):
        raise InvalidInputError(
            "trajectory", f"must be a Trajectory, got {type(trajectory).__name__}"
        )
    n = max(2, int(round(trajectory.duration * rate)) + 1)
    t = np.linspace(0.0, trajectory.duration, n)
    q = trajectory.position(t)
    qd = trajectory.velocity(t)
    model = scene.model
    data = scene.data()
    site_names = [model.site(i).name for i in range(model.nsite)]
    sites = {name: np.zeros((n, 3)) for name in site_names}
    adr = scene.object_qpos_adr
    obj_pos = np.tile(data.qpos[adr : adr + 3], (n, 1))
    obj_quat = np.tile(data.qpos[adr + 3 : adr + 7], (n, 1))
    for k in range(n):
        data.qpos[scene.arm.qpos_adr] = q[k]
        mujoco.mj_kinematics(model, data)
        for i, name in enumerate(site_names):
            sites[name][k] = data.site_xpos[i]
    from prehension.record import Contact

    no_contacts: tuple[Contact, ...] = ()
    return Record(
        time=t,
        phase=np.full(n, REACH, dtype=np.int64),
        qpos=q,
        qvel=qd,
        target=q.copy(),
        sites=sites,
        object_pos=obj_pos,
        object_quat=obj_quat,
        pad_contact=np.zeros((n, 2), dtype=np.bool_),
        pad_force=np.zeros((n, 2)),
        contacts=tuple(no_contacts for _ in range(n)),
        reach_duration=trajectory.duration,
        close_end=trajectory.duration,
        transport_end=trajectory.duration,
        sample_rate=rate,
        timestep=float(model.opt.timestep),
        warnings=(),
        trajectory=trajectory,
        object_width=float(scene.target.width),
    )
