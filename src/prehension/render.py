"""Off-screen rendering: grasp videos, time-lapse stills and the frames behind them.

Rendering goes through MuJoCo's :class:`mujoco.Renderer`.  On a machine with no GPU and no
display it runs on the CPU through Mesa's EGL (llvmpipe), so ``MUJOCO_GL=egl`` is the default:
this module sets it when it is first imported unless the user has set ``MUJOCO_GL``.

Backends (the environment variable ``MUJOCO_GL``):

* ``egl`` (default): headless, needs ``libegl1`` and Mesa's drivers (``libgl1-mesa-dri``), or
  a GPU driver that exposes EGL devices.
* ``osmesa``: the fallback where EGL is missing; needs ``libosmesa6``.  MuJoCo cannot import
  at all with ``MUJOCO_GL=osmesa`` when OSMesa is absent, so it is never switched to silently.
* ``glfw``: needs a display.

MuJoCo picks its OpenGL backend when ``mujoco`` is first imported, and PyOpenGL fixes its
platform when ``OpenGL`` is first imported.  ``import prehension`` imports ``mujoco`` before this
module runs, so when the user has not set ``MUJOCO_GL`` this module re-selects MuJoCo's context
class for EGL (which is safe as long as nothing has imported ``OpenGL`` yet).  A program that
imports MuJoCo's GL machinery (``mujoco.egl``, ``OpenGL``, dm_control's rendering) before
``prehension.render`` must set ``MUJOCO_GL`` (and ``PYOPENGL_PLATFORM``) itself.  When no backend
can start, one :class:`~prehension.errors.RenderError` says what to install or set
(:data:`BACKEND_HELP`).

Quality settings (see :class:`RenderSettings`), chosen from costs measured on Mesa's llvmpipe
at 640x480 (2 shared cores; frames/s of the bare renderer, best of four interleaved runs):

* shadows cost about two thirds of a frame (4x multisampling: 26 -> 8 frames/s; none:
  88 -> 17), so videos leave them off; the time-lapse still, one picture, keeps them;
* the table's reflection (MuJoCo draws the scene a second time for a reflective plane) costs
  about a third (26 -> 18) for a barely visible effect (reflectance 0.05): off everywhere;
* multisampling is all or nothing on llvmpipe (2x costs what 4x does, about 3.4x the time of
  no multisampling) but the thin fingers and the trace lines flicker without it, so videos
  keep 4x (a default grasp still renders in a few seconds) and stills use 8x;
  ``samples=0`` is the fast choice for long or many renders;
* the model's off-screen buffer is set to exactly the frame size (a copy of the model:
  ``vis.global_.offwidth``/``offheight``), never the scene's 1280x960 default.

Example::

    scene = compose(default_scene_spec())
    record = simulate.replay(scene, plan.trajectory, params)
    render_video(scene, record, "renders/grasp.mp4")
    timelapse_still(scene, record, "renders/grasp.png")
"""

from __future__ import annotations

import os

#: Whether the user chose ``MUJOCO_GL`` before this module was imported.
_USER_SET_MUJOCO_GL = "MUJOCO_GL" in os.environ
os.environ.setdefault("MUJOCO_GL", "egl")

import copy  # noqa: E402
import importlib  # noqa: E402
import math  # noqa: E402
import queue  # noqa: E402
import sys  # noqa: E402
import threading  # noqa: E402
import time as _time  # noqa: E402
from collections.abc import Iterator, Sequence  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from prehension import validation as v  # noqa: E402
from prehension.errors import InvalidInputError, RenderError  # noqa: E402
from prehension.fileio import atomic_path  # noqa: E402
from prehension.model import INDEX_PAD_SITE, THUMB_PAD_SITE  # noqa: E402
from prehension.movement import Trajectory  # noqa: E402
from prehension.record import CLOSE, REACH, Record  # noqa: E402
from prehension.scene import Scene  # noqa: E402

#: What the :class:`RenderError` raised when no OpenGL backend can start says to do.
BACKEND_HELP = (
    "no OpenGL backend could start for off-screen rendering (MUJOCO_GL={backend!r}: {cause}). "
    "Headless rendering on the CPU needs Mesa's EGL: install it with "
    "`apt-get install libegl1 libgl1-mesa-dri` and use MUJOCO_GL=egl (the default); "
    "or install OSMesa with `apt-get install libosmesa6` and set MUJOCO_GL=osmesa; "
    "with a display, MUJOCO_GL=glfw works too. Set MUJOCO_GL (and leave PYOPENGL_PLATFORM "
    "unset or equal to it) before anything imports mujoco."
)

#: The scene's named cameras (``models/scene.xml``).
CAMERAS: tuple[str, ...] = ("top", "oblique", "side")

#: Colours (RGBA) of the traces of the index and thumb pads.
INDEX_TRACE_RGBA = (1.0, 0.55, 0.1, 1.0)
THUMB_TRACE_RGBA = (0.1, 0.75, 0.95, 1.0)
#: Most trace segments drawn per pad (the path is resampled to at most this many).
MAX_TRACE_SEGMENTS = 160

_TORSO_GROUP = 1
_ARM_VISUAL_GROUP = 2


@dataclass(frozen=True)
class RenderSettings:
    """How frames are rendered and encoded.

    Attributes:
        width: frame width [px], even (H.264 with yuv420p needs even sizes), 16 to 4096.
        height: frame height [px], even, 16 to 4096.
        camera: a named camera of the scene (``top``, ``oblique`` or ``side``).
        fps: video frame rate [frames/s], 1 to 240.
        slow_motion: how many times slower than real time the video plays (1 is real time),
            1 to 100.
        shadows: draw shadows.  On the CPU renderer they cost about two thirds of a frame
            (640x480, 4x multisampling: 8 instead of 26 frames/s), so videos leave them off.
        reflections: draw the table's reflection (the scene is drawn twice: about a third of
            a frame); off by default, the table's reflectance is small.
        samples: multisampling anti-aliasing samples (the model's ``vis.quality.offsamples``),
            0 to 16; on llvmpipe any multisampling costs about 3.4x, 0 is the fast choice.
        trace: draw the paths of the two pads up to the current moment.
        show_torso: draw the torso box (geom group 1); it hides the arm from the ``oblique``
            camera, so it is off by default.
        crf: H.264 constant rate factor, 0 (lossless) to 51 (worst); 20 looks clean.
        preset: x264 speed preset (``ultrafast`` ... ``veryslow``).  ``ultrafast``: the
            encoder shares the CPU with Mesa's renderer, and its 1.7 ms a frame (against 2.6
            ms for ``veryfast``) keeps the pipeline at about 0.8 of bare rendering; the files
            are several times larger, still well under a megabyte for a seconds-long grasp.
    """

    width: int = 640
    height: int = 480
    camera: str = "oblique"
    fps: float = 30.0
    slow_motion: float = 1.0
    shadows: bool = False
    reflections: bool = False
    samples: int = 4
    trace: bool = True
    show_torso: bool = False
    crf: int = 20
    preset: str = "ultrafast"

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = v.integer(name, getattr(self, name), 16, 4096)
            if value % 2:
                raise InvalidInputError(
                    name, f"must be an even integer in [16, 4096] px, got {value}"
                )
        if not isinstance(self.camera, str) or not self.camera:
            raise InvalidInputError("camera", f"must be a camera name, one of {list(CAMERAS)}")
        v.in_range("fps", self.fps, 1.0, 240.0, unit="frames/s")
        v.in_range(
            "slow_motion", self.slow_motion, 1.0, 100.0, unit="(times slower than real time)"
        )
        v.integer("samples", self.samples, 0, 16)
        v.integer("crf", self.crf, 0, 51)
        presets = (
            "ultrafast",
            "superfast",
            "veryfast",
            "faster",
            "fast",
            "medium",
            "slow",
            "slower",
            "veryslow",
        )
        if self.preset not in presets:
            raise InvalidInputError(
                "preset", f"must be one of {list(presets)}, got {self.preset!r}"
            )


#: Settings of the time-lapse still: one picture, so shadows and 8x multisampling.
STILL_SETTINGS = RenderSettings(width=960, height=720, camera="top", shadows=True, samples=8)


# --------------------------------------------------------------------------- the GL backend


def _backend() -> str:
    return os.environ.get("MUJOCO_GL", "").strip().lower()


def _select_backend() -> None:
    """Make MuJoCo's GL context class match ``MUJOCO_GL`` if it was chosen before we set it."""
    try:
        gl_context = importlib.import_module("mujoco.rendering.classic.gl_context")
    except Exception:  # an older MuJoCo layout: it read MUJOCO_GL at import, nothing to do
        return
    chosen = str(getattr(gl_context, "_MUJOCO_GL", _backend()))
    if chosen == _backend() or _USER_SET_MUJOCO_GL or "OpenGL" in sys.modules:
        return
    importlib.reload(gl_context)


def _render_error(exc: BaseException) -> RenderError:
    cause = f"{type(exc).__name__}: {exc}".strip()
    return RenderError(BACKEND_HELP.format(backend=_backend(), cause=cause))


def make_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """A :class:`mujoco.Renderer` for ``model``, or one clear error if no backend can start.

    Args:
        model: the model to render; its off-screen buffer must hold ``width`` x ``height``.
        width: [px].
        height: [px].

    Raises:
        RenderError: no OpenGL backend could start; the message says what to install or set
            (:data:`BACKEND_HELP`).
    """
    _select_backend()
    try:
        renderer = mujoco.Renderer(model, height=height, width=width)
    except (ImportError, RuntimeError, OSError, AttributeError, mujoco.FatalError) as exc:
        raise _render_error(exc) from exc
    return renderer


# --------------------------------------------------------------------------- model and data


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


def _scene_option(settings: RenderSettings) -> mujoco.MjvOption:
    opt = mujoco.MjvOption()
    opt.geomgroup[_TORSO_GROUP] = 1 if settings.show_torso else 0
    return opt


def _set_flags(renderer: mujoco.Renderer, settings: RenderSettings) -> None:
    flags = renderer.scene.flags
    flags[mujoco.mjtRndFlag.mjRND_SHADOW] = settings.shadows
    flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = settings.reflections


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


# --------------------------------------------------------------------------- scene decorations


def trace_width(height: int) -> float:
    """Width of the trace lines [px] for a frame ``height`` px tall (3 px at 480 px)."""
    return max(1.5, height / 160.0)


def _add_trace(
    scn: mujoco.MjvScene, points: NDArray[np.float64], rgba: Sequence[float], width: float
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


def _trace_upto(
    path: NDArray[np.float64], path_t: NDArray[np.float64], t: float, now: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The part of a sampled path (k, 3) at times ``path_t`` up to time ``t``, ending at ``now``."""
    n = int(np.searchsorted(path_t, t, side="right"))
    return np.concatenate((path[:n], now[None, :]), axis=0)


def _trace_path(record: Record, t0: float, t1: float) -> tuple[NDArray[np.float64], _Poses]:
    inside = int(np.count_nonzero((record.time >= t0) & (record.time <= t1)))
    n = min(MAX_TRACE_SEGMENTS + 1, max(2, inside))
    tt = np.linspace(t0, t1, n)
    return tt, _poses(record, tt)


# --------------------------------------------------------------------------- frames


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
        self.data = _fresh_data(self.model)
        self.camera = check_camera(self.model, settings.camera)
        self.option = _scene_option(settings)
        self.renderer = make_renderer(self.model, settings.width, settings.height)
        _set_flags(self.renderer, settings)
        self.record = record
        self.line_width = trace_width(settings.height)
        self.trace_t, self.trace = _trace_path(
            record, float(record.time[0]), float(record.time[-1])
        )

    def close(self) -> None:
        self.renderer.close()

    def render(self, poses: _Poses, k: int) -> NDArray[np.uint8]:
        _pose_data(self.scene, self.model, self.data, poses, k)
        r = self.renderer
        r.update_scene(self.data, camera=self.camera, scene_option=self.option)
        if self.settings.trace:
            t = float(poses.time[k])
            for path, now, rgba in (
                (self.trace.index_pad, poses.index_pad[k], INDEX_TRACE_RGBA),
                (self.trace.thumb_pad, poses.thumb_pad[k], THUMB_TRACE_RGBA),
            ):
                _add_trace(r.scene, _trace_upto(path, self.trace_t, t, now), rgba, self.line_width)
        _set_flags(r, self.settings)
        try:
            return np.asarray(r.render(), dtype=np.uint8)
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


# --------------------------------------------------------------------------- video


def _tmp_name(path: Path, suffix: str) -> Path:
    return path.with_name(f".{path.stem}.{os.getpid()}.{threading.get_ident()}.tmp{suffix}")


class _Writer(threading.Thread):
    """Feeds frames from a bounded queue to an imageio FFMPEG writer on its own thread."""

    def __init__(self, writer: Any, depth: int) -> None:
        super().__init__(name="prehension-video-writer", daemon=True)
        self.writer = writer
        self.frames: queue.Queue[NDArray[np.uint8] | None] = queue.Queue(maxsize=depth)
        self.error: BaseException | None = None

    def run(self) -> None:
        while True:
            frame = self.frames.get()
            if frame is None:
                return
            if self.error is None:
                try:
                    self.writer.append_data(frame)
                except BaseException as exc:  # reported on the main thread
                    self.error = exc

    def put(self, frame: NDArray[np.uint8] | None) -> None:
        self.frames.put(frame)
        if self.error is not None:
            raise RenderError(f"the video encoder failed: {self.error}") from self.error


def render_video(
    scene: Scene,
    record: Record,
    path: str | Path,
    settings: RenderSettings | None = None,
    *,
    progress: bool = True,
    queue_depth: int = 8,
) -> Path:
    """Render the record into an MP4 video (H.264, yuv420p: plays in ordinary players).

    The frames show the record at the video's frame rate, in real time or ``slow_motion``
    times slower, with the pads' paths traced.  Encoding (imageio with imageio-ffmpeg) runs on a
    writer thread fed through a bounded queue, so it overlaps with rendering.  The file is
    written under a temporary name in the same folder and renamed when complete.  A tqdm
    progress bar appears on a terminal when the render takes longer than a second.

    Args:
        scene: the scene the record was replayed in.
        record: the physics replay (or :func:`record_from_trajectory`).
        path: where the video goes (``.mp4``); its folder is created.
        settings: frame size, camera, frame rate, slow motion, quality.
        progress: show the progress bar (on a terminal only).
        queue_depth: frames buffered between renderer and encoder, 1 to 256.

    Returns:
        The video's path.

    Raises:
        RenderError: no OpenGL backend could start, or the encoder failed.
        InvalidInputError: a setting or the camera name is invalid.
    """
    import imageio.v2 as imageio
    from tqdm import tqdm

    settings = settings or RenderSettings()
    v.integer("queue_depth", queue_depth, 1, 256)
    out = Path(path)
    if out.suffix.lower() != ".mp4":
        raise InvalidInputError("path", f"must end in .mp4, got {out.name!r}")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp_name(out, ".mp4")
    times = frame_times(record, settings)
    source = _FrameSource(scene, record, settings)
    poses = _poses(record, times)
    try:
        writer = imageio.get_writer(
            str(tmp),
            format="FFMPEG",
            mode="I",
            fps=settings.fps,
            codec="libx264",
            pixelformat="yuv420p",
            macro_block_size=2,
            ffmpeg_log_level="error",
            ffmpeg_params=[
                "-preset",
                settings.preset,
                "-crf",
                str(settings.crf),
                "-movflags",
                "+faststart",
            ],
        )
    except Exception as exc:
        source.close()
        raise RenderError(f"cannot start the video encoder (imageio-ffmpeg): {exc}") from exc
    feeder = _Writer(writer, queue_depth)
    feeder.start()
    ok = False
    try:
        with tqdm(
            total=len(times),
            unit="frame",
            desc=f"rendering {out.name}",
            delay=1.0,
            disable=None if progress else True,
            leave=False,
        ) as bar:
            for k in range(len(times)):
                feeder.put(source.render(poses, k))
                bar.update(1)
        ok = True
    finally:
        feeder.frames.put(None)
        feeder.join()
        source.close()
        try:
            writer.close()
        except Exception as exc:
            if ok:
                ok = False
                feeder.error = feeder.error or exc
        if not ok or feeder.error is not None:
            tmp.unlink(missing_ok=True)
    if feeder.error is not None:
        raise RenderError(f"the video encoder failed: {feeder.error}") from feeder.error
    os.replace(tmp, out)
    return out


# --------------------------------------------------------------------------- still


def _write_png(image: NDArray[np.uint8], path: str | Path) -> Path:
    import imageio.v2 as imageio

    out = Path(path)
    if out.suffix.lower() != ".png":
        raise InvalidInputError("path", f"must end in .png, got {out.name!r}")
    with atomic_path(out, suffix=".png") as tmp:
        imageio.imwrite(str(tmp), image, format="PNG")
    return out


def _as_record(scene: Scene, source: Record | Trajectory) -> Record:
    if isinstance(source, Trajectory):
        return record_from_trajectory(scene, source)
    if isinstance(source, Record):
        return source
    raise InvalidInputError(
        "record_or_trajectory", f"must be a Record or a Trajectory, got {type(source).__name__}"
    )


def timelapse_image(
    scene: Scene,
    record_or_trajectory: Record | Trajectory,
    settings: RenderSettings | None = None,
    *,
    moments: int = 7,
    ghost_alpha: tuple[float, float] = (0.15, 0.55),
) -> NDArray[np.uint8]:
    """Several moments of the movement in one picture (like the article's Fig. 1F and 4A).

    The arm is drawn solid at the grasp (the end of the closing phase, or of the record) and
    ghosted, more transparent the earlier, at ``moments - 1`` evenly spaced times from the
    start of the reach; the pads' paths, the object (where it is at the grasp) and the
    obstacles are drawn with it.

    Args:
        scene: the scene.
        record_or_trajectory: a :class:`Record`, or a planned :class:`Trajectory` (rendered
            through :func:`record_from_trajectory`).
        settings: default :data:`STILL_SETTINGS` (``top`` camera, shadows, 8x multisampling).
        moments: postures drawn, the grasp included, 2 to 30.
        ghost_alpha: opacity of the first and of the last ghost, each in (0, 1].

    Returns:
        RGB image, shape (height, width, 3), uint8.
    """
    settings = settings or STILL_SETTINGS
    v.integer("moments", moments, 2, 30)
    a0 = v.in_range("ghost_alpha[0]", ghost_alpha[0], 0.0, 1.0, low_open=True)
    a1 = v.in_range("ghost_alpha[1]", ghost_alpha[1], 0.0, 1.0, low_open=True)
    record = _as_record(scene, record_or_trajectory)
    _check_record(scene, record)
    t_start = float(record.time[0])
    reach_t = (
        record.time[record.phase == REACH] if len(record.phase) == len(record.time) else record.time
    )
    t_reach = float(reach_t[-1]) if len(reach_t) else float(record.time[-1])
    has_close = bool(np.any(record.phase == CLOSE))
    t_grasp = min(float(record.close_end), float(record.time[-1])) if has_close else t_reach
    t_grasp = max(t_grasp, t_start)
    ghost_t = np.linspace(t_start, t_reach, moments)[:-1]
    poses = _poses(record, np.concatenate((ghost_t, [t_grasp])))

    model = render_model(scene, settings)
    renderer = make_renderer(model, settings.width, settings.height)
    try:
        _set_flags(renderer, settings)
        data = _fresh_data(model)
        ghost_opt = mujoco.MjvOption()
        ghost_opt.geomgroup[:] = 0
        ghost_opt.geomgroup[_ARM_VISUAL_GROUP] = 1
        pert = mujoco.MjvPerturb()
        last = len(poses.time) - 1
        _pose_data(scene, model, data, poses, last)
        renderer.update_scene(
            data, camera=check_camera(model, settings.camera), scene_option=_scene_option(settings)
        )
        scn = renderer.scene
        ghost_data = _fresh_data(model)
        for k in range(last):
            _pose_data(scene, model, ghost_data, poses, k)
            first = scn.ngeom
            mujoco.mjv_addGeoms(
                model, ghost_data, ghost_opt, pert, mujoco.mjtCatBit.mjCAT_DYNAMIC, scn
            )
            alpha = a0 + (a1 - a0) * (k / max(1, last - 1))
            for i in range(first, scn.ngeom):
                scn.geoms[i].rgba[3] = alpha
        tt, path = _trace_path(record, t_start, t_grasp)
        _add_trace(scn, path.index_pad, INDEX_TRACE_RGBA, trace_width(settings.height))
        _add_trace(scn, path.thumb_pad, THUMB_TRACE_RGBA, trace_width(settings.height))
        _set_flags(renderer, settings)
        try:
            image = np.asarray(renderer.render(), dtype=np.uint8)
        except mujoco.FatalError as exc:  # pragma: no cover
            raise _render_error(exc) from exc
    finally:
        renderer.close()
    return image


def timelapse_still(
    scene: Scene,
    record_or_trajectory: Record | Trajectory,
    path: str | Path,
    settings: RenderSettings | None = None,
    *,
    moments: int = 7,
) -> Path:
    """Write :func:`timelapse_image` to a PNG (temporary name, then renamed); returns the path.

    Raises:
        RenderError: no OpenGL backend could start.
        InvalidInputError: ``path`` does not end in ``.png``, or a setting is invalid.
    """
    if Path(path).suffix.lower() != ".png":
        raise InvalidInputError("path", f"must end in .png, got {Path(path).name!r}")
    return _write_png(timelapse_image(scene, record_or_trajectory, settings, moments=moments), path)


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


# --------------------------------------------------------------------------- benchmarks


def raw_render_fps(
    scene: Scene, record: Record, settings: RenderSettings | None = None, frames: int = 60
) -> float:
    """Frames per second of a bare ``update_scene`` + ``render`` loop (no trace, no encoding).

    Same model copy, size, camera and quality flags as the pipeline; the arm is posed at each
    frame's moment so the scene changes as in a video.  Timed end to end like
    :func:`video_fps`: the model copy and the renderer's creation count, as they do for a
    video.
    """
    settings = settings or RenderSettings()
    v.integer("frames", frames, 1, 100_000)
    start = _time.perf_counter()
    model = render_model(scene, settings)
    data = _fresh_data(model)
    camera = check_camera(model, settings.camera)
    option = _scene_option(settings)
    t = np.linspace(float(record.time[0]), float(record.time[-1]), frames)
    poses = _poses(record, t)
    renderer = make_renderer(model, settings.width, settings.height)
    try:
        _set_flags(renderer, settings)
        for k in range(frames):
            _pose_data(scene, model, data, poses, k)
            renderer.update_scene(data, camera=camera, scene_option=option)
            renderer.render()
        elapsed = _time.perf_counter() - start
    finally:
        renderer.close()
    return frames / elapsed


def video_fps(
    scene: Scene, record: Record, path: str | Path, settings: RenderSettings | None = None
) -> tuple[float, int]:
    """Frames per second of :func:`render_video` end to end (render, trace, encode, rename).

    Returns:
        (frames per second, number of frames).
    """
    settings = settings or RenderSettings()
    n = len(frame_times(record, settings))
    start = _time.perf_counter()
    render_video(scene, record, path, settings, progress=False)
    return n / (_time.perf_counter() - start), n


__all__ = [
    "BACKEND_HELP",
    "CAMERAS",
    "STILL_SETTINGS",
    "RenderSettings",
    "benchmark_video",
    "check_camera",
    "frame_times",
    "iter_frames",
    "make_renderer",
    "raw_render_fps",
    "record_from_trajectory",
    "render_frames",
    "render_model",
    "render_video",
    "timelapse_image",
    "timelapse_still",
    "video_fps",
]


def benchmark_video(
    scene: Scene,
    record: Record,
    out_dir: str | Path,
    settings: RenderSettings | None = None,
    repeats: int = 3,
) -> dict[str, float]:
    """The video pipeline's speed against bare rendering, same scene, size and run.

    Alternates :func:`raw_render_fps` and :func:`video_fps` ``repeats`` times and keeps the
    best of each (the machine may be shared; the best run is the least disturbed).

    Returns:
        ``video_fps`` and ``raw_render_fps`` [frames/s], their ``ratio`` and ``frames``.
    """
    settings = settings or RenderSettings()
    v.integer("repeats", repeats, 1, 100)
    path = Path(out_dir) / "benchmark_video.mp4"
    n = len(frame_times(record, settings))
    raw, video = 0.0, 0.0
    for _ in range(repeats):
        raw = max(raw, raw_render_fps(scene, record, settings, frames=max(n, 2)))
        video = max(video, video_fps(scene, record, path, settings)[0])
    path.unlink(missing_ok=True)
    return {"video_fps": video, "raw_render_fps": raw, "ratio": video / raw, "frames": float(n)}
