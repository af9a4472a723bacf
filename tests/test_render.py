"""Off-screen rendering, headless as CI runs it (MUJOCO_GL=egl, Mesa on the CPU)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest

from prehension.errors import InvalidInputError
from prehension.model import ARM_BODIES, WRIST_SITE
from prehension.movement import Trajectory
from prehension.render import (
    BACKEND_HELP,
    RenderSettings,
    frame_times,
    record_from_trajectory,
    render_frames,
    render_model,
    render_video,
    timelapse_still,
)
from prehension.render.frames import frame_record
from prehension.scene import Cylinder, Scene, compose, default_scene_spec

SMALL = RenderSettings(width=160, height=120, camera="top", samples=0)


@pytest.fixture(scope="module")
def scene() -> Scene:
    return compose(default_scene_spec())


@pytest.fixture(scope="module")
def trajectory(scene: Scene) -> Trajectory:
    """A movement with a detour: the shoulder and elbow extend, the wrist and fingers open."""
    start = scene.start
    goal = start + np.radians([-25.0, -45.0, 25.0, 10.0, 10.0, 10.0, 10.0, -10.0, -10.0])
    via = start + np.radians([0.0, 0.0, 20.0, 10.0, 25.0, 30.0, 30.0, -10.0, -10.0])
    return Trajectory(start, np.minimum(goal, scene.arm.upper), via, movement_time=40.0)


@pytest.fixture(scope="module")
def record(scene: Scene, trajectory: Trajectory):
    return record_from_trajectory(scene, trajectory, sample_rate=100.0)


def _project(
    model: mujoco.MjModel, data: mujoco.MjData, camera: str, point, width: int, height: int
):
    """Pixel (column, row) of a world point [m] seen by a named camera (pinhole model)."""
    cam = model.camera(camera).id
    pos = data.cam_xpos[cam]
    rot = data.cam_xmat[cam].reshape(3, 3)  # columns: camera x (right), y (up), -z (forward)
    p = rot.T @ (np.asarray(point) - pos)
    f = 0.5 * height / np.tan(np.radians(model.cam_fovy[cam]) / 2.0)
    col = width / 2.0 + f * p[0] / -p[2]
    row = height / 2.0 - f * p[1] / -p[2]
    return int(round(col)), int(round(row))


def test_record_from_trajectory_follows_the_plan(scene, trajectory, record) -> None:
    n = len(record.time)
    assert n == round(trajectory.duration * 100.0) + 1
    np.testing.assert_allclose(record.qpos[-1], trajectory.goal, atol=1e-12)
    # The sites are MuJoCo's forward kinematics: the wrist moves with the arm.
    planar = scene.arm.planar(record.qpos)
    np.testing.assert_allclose(record.sites[WRIST_SITE][:, :2], planar.wrist, atol=1e-9)
    assert record.object_pos.shape == (n, 3)


def test_short_render_shows_the_arm_where_the_model_puts_it(scene, record) -> None:
    times = np.array([0.0, record.time[-1] / 2, record.time[-1]])
    frames = render_frames(scene, record, SMALL, times=times)
    assert frames.shape == (3, 120, 160, 3) and frames.dtype == np.uint8
    for f in frames:
        assert f.std() > 10.0  # not blank
    # The movement changes the picture, frame after frame.
    assert np.abs(frames[1].astype(int) - frames[0]).mean() > 1.0
    assert np.abs(frames[2].astype(int) - frames[1]).mean() > 1.0

    # Where the model says the wrist is, the top camera (placed to frame the record) sees
    # the arm, not the table.
    model = render_model(scene, SMALL)
    frame_record(scene, model, record, SMALL)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    renderer = mujoco.Renderer(model, 120, 160)
    renderer.enable_segmentation_rendering()
    arm_bodies = {model.body(b).id for b in ARM_BODIES}
    table = model.geom("table").id
    try:
        for k, t in enumerate(times):
            i = int(np.argmin(np.abs(record.time - t)))
            data.qpos[scene.arm.qpos_adr] = record.qpos[i]
            mujoco.mj_kinematics(model, data)
            mujoco.mj_camlight(model, data)
            col, row = _project(model, data, "top", data.site(WRIST_SITE).xpos, 160, 120)
            assert 0 <= col < 160 and 0 <= row < 120
            renderer.update_scene(data, camera="top")
            seg = renderer.render()
            geom = int(seg[row, col, 0])
            assert geom >= 0 and model.geom_bodyid[geom] in arm_bodies, (k, geom)
            # The colour there is the arm's: far from the table's colour around it.
            table_px = frames[k][seg[:, :, 0] == table]
            assert len(table_px) > 100
            table_colour = np.median(table_px, axis=0)
            distance = np.abs(frames[k][row, col].astype(float) - table_colour).sum()
            assert distance > 60.0, (k, frames[k][row, col], table_colour)
    finally:
        renderer.close()


def test_trace_is_drawn(scene, record) -> None:
    end = [record.time[-1]]
    with_trace = render_frames(scene, record, SMALL, times=end)[0].astype(int)
    without = render_frames(
        scene, record, RenderSettings(**{**SMALL.__dict__, "trace": False}), times=end
    )
    changed = np.abs(with_trace - without[0]).sum(axis=2) > 60
    assert changed.sum() > 20


def test_mp4_reads_back_with_the_expected_frames(scene, record, tmp_path: Path) -> None:
    settings = RenderSettings(
        width=160, height=120, camera="oblique", fps=25.0, slow_motion=2.0, samples=0
    )
    n = len(frame_times(record, settings))
    assert n == int(np.floor(record.time[-1] * 25.0 * 2.0 + 1e-9)) + 1
    path = render_video(scene, record, tmp_path / "out" / "grasp.mp4", settings, progress=False)
    assert path == tmp_path / "out" / "grasp.mp4" and path.is_file()
    assert not [p for p in path.parent.iterdir() if p.name != "grasp.mp4"]  # no temporary left
    reader = imageio.get_reader(str(path), format="FFMPEG")
    try:
        meta = reader.get_meta_data()
        frames = [f for f in reader]
    finally:
        reader.close()
    assert len(frames) == n
    assert frames[0].shape == (120, 160, 3)
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p")
    assert meta["fps"] == pytest.approx(25.0)
    assert np.abs(frames[-1].astype(int) - frames[0]).mean() > 1.0


def test_still_is_a_valid_png(scene, trajectory, tmp_path: Path) -> None:
    settings = RenderSettings(width=200, height=150, camera="top", shadows=True, samples=2)
    path = timelapse_still(scene, trajectory, tmp_path / "still.png", settings, moments=4)
    image = imageio.imread(str(path))
    assert image.shape[:2] == (150, 200)
    assert image[..., :3].std() > 10.0
    assert [p.name for p in tmp_path.iterdir()] == ["still.png"]
    # Ghosts: the still differs from a plain frame of the final posture.
    last = render_frames(
        scene,
        record_from_trajectory(scene, trajectory, 100.0),
        settings,
        times=[trajectory.duration],
    )[0]
    assert np.abs(image[..., :3].astype(int) - last).sum(axis=2).__gt__(60).sum() > 100


def test_bad_settings_name_the_field(scene) -> None:
    with pytest.raises(
        InvalidInputError, match="camera: must be one of \\['top', 'oblique', 'side'\\]"
    ):
        render_model(scene, RenderSettings(camera="front"))
    with pytest.raises(InvalidInputError, match="^width"):
        RenderSettings(width=161)
    with pytest.raises(InvalidInputError, match="^slow_motion"):
        RenderSettings(slow_motion=0.5)
    with pytest.raises(InvalidInputError, match="^path"):
        render_video(scene, None, "x.avi")  # type: ignore[arg-type]


def test_offscreen_buffer_sized_for_the_frame(scene) -> None:
    model = render_model(scene, RenderSettings(width=320, height=240, samples=2))
    assert (model.vis.global_.offwidth, model.vis.global_.offheight) == (320, 240)
    assert model.vis.quality.offsamples == 2
    assert scene.model.vis.global_.offwidth == 1280  # the scene's own model is untouched


_RENDER_ONE = textwrap.dedent(
    """
    import numpy as np
    from prehension.errors import RenderError
    from prehension.render import RenderSettings, render_frames, record_from_trajectory
    from prehension.movement import Trajectory
    from prehension.scene import compose, default_scene_spec
    s = compose(default_scene_spec())
    rec = record_from_trajectory(s, Trajectory.direct(s.start, s.start, 10.0), 50.0)
    try:
        f = render_frames(s, rec, RenderSettings(width=32, height=24, samples=0), times=[0.0])
    except RenderError as e:
        print("RENDER_ERROR", e)
    else:
        print("OK", float(f.std()))
    """
)


def _run(env_overrides: dict[str, str | None]) -> str:
    env = dict(os.environ)
    for key, value in env_overrides.items():
        if value is None:
            env.pop(key, None)
        else:
            env[key] = value
    out = subprocess.run(
        [sys.executable, "-c", _RENDER_ONE], env=env, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    return out.stdout.strip().splitlines()[-1]


@pytest.mark.parametrize(
    "env",
    [
        # EGL asked for while PyOpenGL is pinned to another platform: EGL cannot load.
        {"MUJOCO_GL": "egl", "PYOPENGL_PLATFORM": "osmesa"},
        # EGL with no vendor library to drive it (no driver installed).
        {
            "MUJOCO_GL": "egl",
            "PYOPENGL_PLATFORM": None,
            "__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent.json",
        },
    ],
)
def test_impossible_backend_gives_the_documented_error(env) -> None:
    line = _run(env)
    assert line.startswith("RENDER_ERROR no OpenGL backend could start"), line
    head = BACKEND_HELP.split("{backend!r}")[0]
    assert head in line
    assert "apt-get install libegl1 libgl1-mesa-dri" in line
    assert "MUJOCO_GL=osmesa" in line and "libosmesa6" in line


def test_egl_is_the_default_when_unset() -> None:
    line = _run({"MUJOCO_GL": None, "PYOPENGL_PLATFORM": None, "DISPLAY": None})
    assert line.startswith("OK"), line
    assert float(line.split()[1]) > 5.0


def test_an_encoder_that_cannot_write_raises_render_error_and_leaves_nothing(
    scene, record, tmp_path: Path
) -> None:
    from prehension.errors import RenderError
    from prehension.render.video import _tmp_name

    out = tmp_path / "grasp.mp4"
    out.write_bytes(b"the previous video")
    # The encoder's temporary file cannot be created: a folder already has its name.
    blocker = _tmp_name(out, ".mp4")
    blocker.mkdir()
    with pytest.raises(RenderError, match="encoder"):
        render_video(scene, record, out, SMALL, progress=False)
    assert out.read_bytes() == b"the previous video"  # the old video is left as it was
    blocker.rmdir()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["grasp.mp4"]
    # A bad file name or camera is refused before anything starts.
    with pytest.raises(InvalidInputError, match="mp4"):
        render_video(scene, record, tmp_path / "grasp.avi", SMALL)
    with pytest.raises(InvalidInputError, match="camera"):
        render_video(scene, record, out, RenderSettings(camera="nope"))
    assert out.read_bytes() == b"the previous video"


def test_cameras_frame_objects_anywhere_in_reach(scene: Scene) -> None:
    from prehension.render.frames import frame_record

    for xy, obstacles in (
        ((0.0, 0.5), []),
        ((-0.3, 0.25), []),
        ((0.45, 0.55), [Cylinder(pos=(0.3, 0.45), diameter=0.03)]),
    ):
        task = compose(Cylinder(pos=xy, diameter=0.04), obstacles)
        rec = record_from_trajectory(task, Trajectory(task.start, task.start, task.start, 40.0))
        for camera in ("oblique", "top", "side"):
            settings = RenderSettings(width=160, height=120, camera=camera, samples=0)
            model = render_model(task, settings)
            frame_record(task, model, rec, settings)
            data = mujoco.MjData(model)
            mujoco.mj_resetDataKeyframe(model, data, 0)
            mujoco.mj_kinematics(model, data)
            mujoco.mj_camlight(model, data)
            things = [task.object_geom, *task.obstacle_geoms, model.geom("head").id]
            pixels = np.array(
                [_project(model, data, camera, data.geom_xpos[g], 160, 120) for g in things]
            )
            # Everything inside the frame, and the frame filled: the things and the person
            # spread over a good part of it (not a spot in a grey void).
            assert np.all((pixels >= 0) & (pixels < [160, 120])), (xy, camera, pixels)
            spread = pixels.max(axis=0) - pixels.min(axis=0)
            assert spread.max() > 0.35 * 160 or spread[1] > 0.35 * 120, (xy, camera, spread)


def test_traces_are_the_same_whatever_order_the_frames_come_in(scene, record) -> None:
    # The traces stay in the renderer's scene from frame to frame; a frame must not depend
    # on which frames came before it.
    t = np.linspace(record.time[0], record.time[-1], 6)
    forward = render_frames(scene, record, SMALL, times=t)
    backward = render_frames(scene, record, SMALL, times=t[::-1])[::-1]
    shuffled = render_frames(scene, record, SMALL, times=t[[3, 0, 5, 1, 4, 2]])
    np.testing.assert_array_equal(forward, backward)
    np.testing.assert_array_equal(forward[[3, 0, 5, 1, 4, 2]], shuffled)
    # And the trace grows: more of it is drawn at the end than at the start.
    plain = render_frames(
        scene, record, RenderSettings(**{**SMALL.__dict__, "trace": False}), times=t[[0, -1]]
    )
    drawn = [
        int((np.abs(forward[i].astype(int) - plain[j]).sum(axis=2) > 60).sum())
        for i, j in ((0, 0), (-1, 1))
    ]
    assert drawn[1] > drawn[0] + 20


def test_the_trace_puts_only_its_visible_segments_in_the_scene(scene, record) -> None:
    # Segments not reached yet are left out of the renderer's scene (on the CPU renderer a
    # hidden line still costs its draw call); those shown join consecutive path samples.
    from prehension.render.camera import TraceLayer

    t = np.linspace(0.0, 1.0, 11)
    paths = [np.column_stack((t, np.zeros(11), np.zeros(11))), np.column_stack((t, t, t))]
    layer = TraceLayer(paths, t, ((1, 0, 0, 1), (0, 0, 1, 1)), 3.0)
    scn = mujoco.MjvScene(scene.model, maxgeom=200)
    base = 7
    for when, segments in ((0.0, 0), (0.55, 5), (1.0, 10), (0.25, 2), (0.0, 0), (0.95, 9)):
        scn.ngeom = base  # what update_scene leaves: the model's geoms
        now = [p[0] + when * (p[-1] - p[0]) for p in paths]
        layer.draw(scn, when, now)
        assert scn.ngeom == base + 2 + 2 * segments, when
        for j in range(segments):
            for k, path in enumerate(paths):
                g = scn.geoms[base + 2 + 2 * j + k]
                # A line from path[j] (its position) as long as the step to path[j + 1].
                np.testing.assert_allclose(g.pos, path[j], atol=1e-6)
                step = float(np.linalg.norm(path[j + 1] - path[j]))
                assert g.size[2] == pytest.approx(step, rel=1e-5)
    with pytest.raises(InvalidInputError, match="paths"):
        TraceLayer([paths[0][:5]], t, ((1, 0, 0, 1),), 3.0)


def test_simplified_traces_pass_within_the_tolerance_of_every_sample() -> None:
    from prehension.render.camera import simplify_paths

    rng = np.random.default_rng(5)
    t = np.linspace(0.0, 1.0, 161)
    wiggle = np.column_stack((t, 0.02 * np.sin(7 * t), 0.001 * rng.standard_normal(161)))
    straight = np.column_stack((t, 2 * t, np.zeros(161)))
    keep = simplify_paths((wiggle, straight), 2e-4)
    assert keep[0] == 0 and keep[-1] == 160 and np.all(np.diff(keep) > 0)
    assert len(keep) < 161  # something was dropped
    for path in (wiggle, straight):
        for a, b in zip(keep[:-1], keep[1:], strict=True):
            p, q = path[a], path[b]
            for x in path[a + 1 : b]:
                s = np.clip((x - p) @ (q - p) / ((q - p) @ (q - p)), 0, 1)
                assert np.linalg.norm(x - p - s * (q - p)) <= 2e-4 + 1e-12
    # A straight path alone keeps its ends only; a zero tolerance keeps every bend.
    np.testing.assert_array_equal(simplify_paths((straight,), 2e-4), [0, 160])
    assert len(simplify_paths((wiggle,), 0.0)) > len(keep)


def test_the_video_shows_the_rendered_frames_upright(scene, record, tmp_path: Path) -> None:
    # The encoder gets the frames bottom row first and flips them: each decoded frame is
    # the frame the renderer shows (within the lossy coding), not its mirror image.
    settings = RenderSettings(width=160, height=120, camera="oblique", fps=10.0, samples=0)
    frames = render_frames(scene, record, settings)
    path = render_video(scene, record, tmp_path / "upright.mp4", settings, progress=False)
    reader = imageio.get_reader(str(path), format="FFMPEG")
    try:
        decoded = np.stack([f for f in reader])
    finally:
        reader.close()
    assert decoded.shape == frames.shape
    err = np.abs(decoded.astype(int) - frames).mean()
    mirrored = np.abs(decoded.astype(int) - frames[:, ::-1]).mean()
    assert err < 4.0 and mirrored > 4 * err, (err, mirrored)


def test_the_encoder_makes_the_video_imageio_ffmpeg_makes(scene, record, tmp_path: Path) -> None:
    # render_video runs ffmpeg itself (one x264 thread, a blocking wait at the end): the
    # decoded video is the one imageio-ffmpeg's write_frames makes of the same frames with
    # x264's own thread count, frame for frame and bit for bit.
    import imageio_ffmpeg

    from prehension.render.video import ENCODER_THREADS, encoder_command

    settings = RenderSettings(width=160, height=120, camera="oblique", fps=10.0, samples=0)
    cmd = encoder_command(tmp_path / "x.mp4", settings)
    assert cmd[cmd.index("-threads") + 1] == str(ENCODER_THREADS)
    frames = render_frames(scene, record, settings)
    ours = render_video(scene, record, tmp_path / "ours.mp4", settings, progress=False)
    theirs = tmp_path / "theirs.mp4"
    gen = imageio_ffmpeg.write_frames(
        str(theirs),
        (settings.width, settings.height),
        fps=settings.fps,
        quality=None,
        codec="libx264",
        macro_block_size=2,
        ffmpeg_log_level="error",
        output_params=["-vf", "vflip", "-preset", settings.preset, "-crf", str(settings.crf)]
        + ["-movflags", "+faststart"],
    )
    gen.send(None)
    for frame in frames:
        gen.send(np.ascontiguousarray(frame[::-1]))
    gen.close()

    def decoded(path: Path) -> np.ndarray:
        reader = imageio.get_reader(str(path), format="FFMPEG")
        try:
            return np.stack([f for f in reader])
        finally:
            reader.close()

    a, b = decoded(ours), decoded(theirs)
    assert a.shape == frames.shape
    np.testing.assert_array_equal(a, b)
