"""How frames are rendered and encoded: :class:`RenderSettings`.

Quality settings, chosen from costs measured on Mesa's llvmpipe at 640x480 (2 shared cores;
frames/s of the bare renderer, best of four interleaved runs):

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
"""

from __future__ import annotations

from dataclasses import dataclass

from prehension import validation as v
from prehension.errors import InvalidInputError

#: The scene's named cameras (``models/scene.xml``).
CAMERAS: tuple[str, ...] = ("top", "oblique", "side")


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
        show_torso: draw the person's trunk and head (geom group 1).
        frame: move the camera along its line of sight so that the person, the arm's whole
            movement, the object and the obstacles fill the frame (the scene file fixes each
            camera's orientation); false: the camera where the scene file puts it.
        crf: H.264 constant rate factor, 0 (lossless) to 51 (worst); 20 looks clean.
        preset: x264 speed preset (``ultrafast`` ... ``veryslow``).  ``ultrafast``: the
            encoder shares the CPU with Mesa's renderer, and its 1.7 ms a frame (against 2.6
            ms for ``veryfast``) keeps the pipeline close to bare rendering; the files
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
    show_torso: bool = True
    frame: bool = True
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
