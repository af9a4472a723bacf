"""Video writing: frames rendered on the main thread into a ring of reused buffers, encoded
to H.264 by ffmpeg (imageio-ffmpeg's binary) fed from a writer thread."""

from __future__ import annotations

import os
import queue
import subprocess
import tempfile
import threading
import time as _time
from fractions import Fraction
from pathlib import Path
from typing import IO

import numpy as np
from numpy.typing import NDArray

from prehension import validation as v
from prehension.errors import InvalidInputError, RenderError
from prehension.record import Record
from prehension.render.backend import make_renderer
from prehension.render.camera import _scene_option, _set_flags, check_camera, render_model
from prehension.render.frames import (
    _check_record,
    _FrameSource,
    _fresh_data,
    _pose_data,
    _poses,
    frame_record,
    frame_times,
)
from prehension.render.settings import RenderSettings
from prehension.scene import Scene


def _tmp_name(path: Path, suffix: str) -> Path:
    return path.with_name(f".{path.stem}.{os.getpid()}.{threading.get_ident()}.tmp{suffix}")


#: How much lower the encoder's scheduling priority is than the renderer's (niceness).  On a
#: machine whose cores the CPU renderer keeps busy, ffmpeg then encodes in the renderer's idle
#: moments (its serial parts, the waits on the GL threads) instead of taking turns with it.
ENCODER_NICENESS = 10


#: The x264 encoder's threads.  One thread: ffmpeg encodes in one thread that shares the CPU
#: with Mesa's renderer instead of spreading frame threads over the same two cores (measured:
#: about a fifth less encoder CPU time at 640x480, ``ultrafast``).  The decoded videos were
#: the same, bit for bit, as with x264's own thread count (five videos: three cameras, sizes
#: 160x120 to 640x480, ``ultrafast`` and ``veryfast``; a test checks one), though x264 does not
#: promise that for every input.
ENCODER_THREADS = 1

#: The pipe to ffmpeg holds a whole frame where the system allows (Linux: up to
#: ``/proc/sys/fs/pipe-max-size``, 1 MiB by default): one write and one wake-up a frame
#: instead of one per 64 KiB.
PIPE_BYTES = 1 << 20


def encoder_command(path: Path, settings: RenderSettings) -> list[str]:
    """The ffmpeg command line that encodes raw RGB frames, bottom row first, from its
    standard input into an H.264 MP4 at ``path`` (imageio-ffmpeg's ffmpeg; the arguments
    imageio-ffmpeg's ``write_frames`` passes, with the encoder's thread count).

    Args:
        path: the video file ffmpeg writes.
        settings: frame size, frame rate, ``crf`` and ``preset``.
    """
    import imageio_ffmpeg

    s = settings
    fps = Fraction(s.fps).limit_denominator()
    return [
        imageio_ffmpeg.get_ffmpeg_exe(),
        "-y",
        "-f",
        "rawvideo",
        "-vcodec",
        "rawvideo",
        "-s",
        f"{s.width:d}x{s.height:d}",
        "-pix_fmt",
        "rgb24",
        "-r",
        str(fps),
        "-i",
        "-",
        "-an",
        "-vcodec",
        "libx264",
        "-pix_fmt",
        "yuv420p",
        "-v",
        "error",
        # The frames come bottom row first (OpenGL's order, no flip on the renderer's side):
        # ffmpeg's vflip turns them upright by walking the rows backwards.
        "-vf",
        "vflip",
        "-preset",
        s.preset,
        "-crf",
        str(s.crf),
        "-threads",
        str(ENCODER_THREADS),
        "-movflags",
        "+faststart",
        str(path),
    ]


class _Encoder(threading.Thread):
    """An H.264 encoder (ffmpeg, reading raw frames from a pipe) fed from a bounded queue.

    The ffmpeg process starts on this thread as soon as the thread does, so its start-up
    overlaps with the renderer's; frames then go to ffmpeg's pipe while the main thread
    renders the next ones.  At the end the thread closes the pipe and waits for ffmpeg to
    exit (a blocking wait, not a poll).  An error is kept and reported on the main thread.
    """

    def __init__(self, path: Path, settings: RenderSettings, depth: int) -> None:
        super().__init__(name="prehension-video-writer", daemon=True)
        self.path = path
        self.settings = settings
        self.frames: queue.Queue[NDArray[np.uint8] | None] = queue.Queue(maxsize=depth)
        self.error: BaseException | None = None

    def _open(self, log: IO[bytes]) -> subprocess.Popen[bytes]:
        proc = subprocess.Popen(
            encoder_command(self.path, self.settings),
            stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            stderr=log,
            # Its own session: a Ctrl-C in the terminal does not cut the file short.
            start_new_session=True,
        )
        _widen_pipe(proc.stdin, self.settings.width * self.settings.height * 3)
        return proc

    def run(self) -> None:
        proc = None
        with tempfile.TemporaryFile() as log:
            try:
                _lower_priority(ENCODER_NICENESS)
                proc = self._open(log)
            except BaseException as exc:  # reported on the main thread
                self.error = RenderError(f"cannot start the video encoder (ffmpeg): {exc}")
            while True:
                frame = self.frames.get()
                if frame is None:
                    break
                if self.error is None and proc is not None and proc.stdin is not None:
                    try:
                        proc.stdin.write(np.ascontiguousarray(frame).data)
                    except BaseException as exc:
                        self.error = exc
            if proc is not None:
                self._close(proc, log)

    def _close(self, proc: subprocess.Popen[bytes], log: IO[bytes]) -> None:
        """Close ffmpeg's input, wait for it to finish the file, and keep its error."""
        try:
            if proc.stdin is not None:
                proc.stdin.close()
        except BaseException as exc:
            self.error = self.error or exc
        code = proc.wait()
        if code != 0 or self.error is not None:
            log.seek(0)
            said = [x.strip() for x in log.read().decode(errors="replace").splitlines()]
            said = [x for x in said if x]
            reason = f"ffmpeg exited with status {code}" if code != 0 else str(self.error)
            if said:
                reason += f"; ffmpeg: {said[-1]}"
            self.error = RenderError(f"the video encoder failed: {reason}")

    def put(self, frame: NDArray[np.uint8] | None) -> None:
        self.frames.put(frame)
        if self.error is not None:
            raise _encoder_error(self.error)

    def finish(self) -> None:
        """Flush the queue, close ffmpeg and wait for the thread."""
        self.frames.put(None)
        self.join()


def _widen_pipe(pipe: IO[bytes] | None, frame_bytes: int) -> None:
    """Let ``pipe`` hold ``frame_bytes`` (at most :data:`PIPE_BYTES`) where the system allows
    it (Linux's ``F_SETPIPE_SZ``); leaves it as it is otherwise."""
    if pipe is None:
        return
    try:
        import fcntl

        setsize = getattr(fcntl, "F_SETPIPE_SZ", None)
        if setsize is None:
            return
        fcntl.fcntl(pipe.fileno(), setsize, min(PIPE_BYTES, max(frame_bytes, 1 << 16)))
    except (ImportError, OSError, ValueError):
        pass


def _lower_priority(increment: int) -> None:
    """Raise the calling thread's niceness by ``increment`` (Linux: per thread; a process it
    starts inherits it); does nothing where that is not supported."""
    if increment <= 0 or not hasattr(os, "setpriority"):
        return
    try:
        tid = threading.get_native_id()
        now = os.getpriority(os.PRIO_PROCESS, tid)
        os.setpriority(os.PRIO_PROCESS, tid, min(19, now + increment))
    except OSError:
        pass


def _encoder_error(exc: BaseException) -> RenderError:
    """One readable :class:`RenderError`: the failure's first line."""
    if isinstance(exc, RenderError):
        return exc
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    reason = lines[0] if lines else type(exc).__name__
    return RenderError(f"the video encoder failed: {reason}")


def render_video(
    scene: Scene,
    record: Record,
    path: str | Path,
    settings: RenderSettings | None = None,
    *,
    progress: bool = True,
    queue_depth: int = 16,
) -> Path:
    """Render the record into an MP4 video (H.264, yuv420p: plays in ordinary players).

    The frames show the record at the video's frame rate, in real time or ``slow_motion``
    times slower, with the pads' paths traced.  Encoding (ffmpeg through imageio-ffmpeg) runs
    on a writer thread fed through a bounded queue and starts while the renderer is created,
    so encoding overlaps with rendering.  The file is written under a temporary name in the
    same folder and renamed when complete.  A tqdm progress bar appears on a terminal when the
    render takes longer than a second.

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
    from tqdm import tqdm

    settings = settings or RenderSettings()
    v.integer("queue_depth", queue_depth, 1, 256)
    out = Path(path)
    if out.suffix.lower() != ".mp4":
        raise InvalidInputError("path", f"must end in .mp4, got {out.name!r}")
    _check_record(scene, record)
    check_camera(scene.model, settings.camera)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp_name(out, ".mp4")
    times = frame_times(record, settings)
    encoder = _Encoder(tmp, settings, queue_depth)
    encoder.start()
    ok = False
    try:
        source = _FrameSource(scene, record, settings)
        try:
            poses = _poses(record, times)
            with tqdm(
                total=len(times),
                unit="frame",
                desc=f"rendering {out.name}",
                delay=1.0,
                disable=None if progress else True,
                leave=False,
            ) as bar:
                # Frames are read into a ring of preallocated buffers: the queue holds at most
                # queue_depth of them and the encoder one more, so the buffer rendered into
                # is one the encoder has finished writing.
                ring: list[NDArray[np.uint8]] = []
                size = queue_depth + 2
                for k in range(len(times)):
                    if len(ring) < size:
                        ring.append(np.empty((settings.height, settings.width, 3), np.uint8))
                    frame = ring[k % size]
                    source.render_bottom_up(poses, k, frame)
                    encoder.put(frame)
                    bar.update(1)
        finally:
            source.close()
        ok = True
    finally:
        encoder.finish()
        if (not ok or encoder.error is not None) and (tmp.is_file() or tmp.is_symlink()):
            tmp.unlink()
    if encoder.error is not None:
        raise _encoder_error(encoder.error) from encoder.error
    os.replace(tmp, out)
    return out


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
    frame_record(scene, model, record, settings)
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
