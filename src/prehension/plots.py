"""Kinematic plots of a grasp: the article's Fig. 4, panels B-D, and the joint-space path.

One PNG with four panels over the reach's normalised time (Rosenbaum et al. 2001, Fig. 4):

* B: shoulder, elbow and wrist angular velocities [deg/s];
* C: wrist speed [cm/s] and aperture [cm] (the pads' distance), the maximum aperture marked;
* D: the index finger's proximal joint and the thumb's joints [deg/s] (the article plots the
  index proximal phalanx and the thumb's interphalangeal joint, our ``thumb_distal``);
* the shoulder-elbow path in joint space [deg] (the article's experiment compares these).

The time series come from :func:`prehension.measures.kinematics`, which reads a physics
:class:`~prehension.record.Record` (its reach samples) or a planned
:class:`~prehension.movement.Trajectory`.  Matplotlib runs on its Agg backend (no display).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # before pyplot; harmless if another backend was already in use

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from prehension import measures  # noqa: E402
from prehension import validation as v  # noqa: E402
from prehension.errors import InvalidInputError, RenderError  # noqa: E402
from prehension.fileio import atomic_path  # noqa: E402
from prehension.model import JOINT_NAMES, Arm  # noqa: E402
from prehension.movement import Trajectory  # noqa: E402
from prehension.record import Record  # noqa: E402

_J = {name: i for i, name in enumerate(JOINT_NAMES)}


def kinematic_figure(
    record_or_trajectory: Record | Trajectory,
    *,
    title: str | None = None,
    size: tuple[float, float] = (10.0, 7.5),
    dpi: int = 100,
    arm: Arm | None = None,
) -> Figure:
    """The four-panel figure (see the module docstring), not yet written anywhere.

    Args:
        record_or_trajectory: a physics replay or a planned movement.
        title: the figure's title; default says what was plotted.
        size: figure size [inch], each in [2, 40].
        dpi: resolution [dots per inch], 30 to 600.
        arm: the arm that places a trajectory's sites (default: ``models/scene.xml``).

    Returns:
        A matplotlib :class:`~matplotlib.figure.Figure` (Agg canvas).
    """
    if not isinstance(record_or_trajectory, (Record, Trajectory)):
        raise InvalidInputError(
            "record_or_trajectory",
            f"must be a Record or a Trajectory, got {type(record_or_trajectory).__name__}",
        )
    w = v.in_range("size[0]", size[0], 2.0, 40.0, unit="inch")
    h = v.in_range("size[1]", size[1], 2.0, 40.0, unit="inch")
    v.integer("dpi", dpi, 30, 600)
    k = measures.kinematics(record_or_trajectory, arm=arm)
    u = k.time / k.duration
    qvel = np.degrees(k.qvel)
    qpos = np.degrees(k.qpos)
    speed = 100.0 * measures.wrist_speed(k)
    aper = 100.0 * measures.aperture(k)
    i_max = int(np.argmax(aper))

    fig = Figure(figsize=(w, h), dpi=dpi, layout="constrained")
    ax = fig.subplots(2, 2)
    b, c, d, e = ax[0, 0], ax[0, 1], ax[1, 0], ax[1, 1]

    for name, colour in (("shoulder", "C0"), ("elbow", "C1"), ("wrist", "C2")):
        b.plot(u, qvel[:, _J[name]], color=colour, label=name)
    b.axhline(0.0, color="0.6", lw=0.8)
    b.set(
        title="B  proximal joints", xlabel="normalised time t/T", ylabel="angular velocity [deg/s]"
    )
    b.legend(loc="best", fontsize="small")

    c.plot(u, speed, color="C3", label="wrist speed")
    c.set(title="C  transport and grip", xlabel="normalised time t/T", ylabel="wrist speed [cm/s]")
    c2 = c.twinx()
    c2.plot(u, aper, color="C4", label="aperture")
    c2.plot([u[i_max]], [aper[i_max]], "o", color="C4")
    c2.annotate(
        f"max {aper[i_max]:.1f} cm at {100 * u[i_max]:.0f}%",
        (u[i_max], aper[i_max]),
        textcoords="offset points",
        xytext=(0, -16),
        ha="center",
        fontsize="small",
        color="C4",
    )
    c2.set_ylabel("aperture [cm]")
    lines = c.get_lines() + c2.get_lines()[:1]
    c.legend(lines, [str(x.get_label()) for x in lines], loc="upper left", fontsize="small")

    for name, colour, style in (
        ("index_proximal", "C5", "-"),
        ("thumb_distal", "C6", "-"),
        ("thumb_proximal", "C7", "--"),
    ):
        d.plot(u, qvel[:, _J[name]], color=colour, ls=style, label=name.replace("_", " "))
    d.axhline(0.0, color="0.6", lw=0.8)
    d.set(title="D  digits", xlabel="normalised time t/T", ylabel="angular velocity [deg/s]")
    d.legend(loc="best", fontsize="small")

    s, el = qpos[:, _J["shoulder"]], qpos[:, _J["elbow"]]
    e.plot(s, el, color="C0")
    e.plot(s[0], el[0], "o", color="k", label="start")
    e.plot(s[-1], el[-1], "s", color="C3", label="end")
    trajectory = (
        record_or_trajectory
        if isinstance(record_or_trajectory, Trajectory)
        else record_or_trajectory.trajectory
    )
    if isinstance(trajectory, Trajectory) and trajectory.has_via:
        via = np.degrees(trajectory.via)
        e.plot(via[_J["shoulder"]], via[_J["elbow"]], "^", color="C2", label="via posture")
    e.set(title="shoulder-elbow path", xlabel="shoulder [deg]", ylabel="elbow [deg]")
    e.legend(loc="best", fontsize="small")
    for axis in (b, c, d):
        axis.set_xlim(0.0, 1.0)
    fig.suptitle(
        title if title is not None else f"Reach and grasp, movement time {k.duration:.2f} s"
    )
    return fig


def kinematic_plots(
    record_or_trajectory: Record | Trajectory,
    path: str | Path,
    *,
    title: str | None = None,
    size: tuple[float, float] = (10.0, 7.5),
    dpi: int = 100,
    arm: Arm | None = None,
) -> Path:
    """Write :func:`kinematic_figure` to a PNG (temporary name, then renamed).

    Args:
        record_or_trajectory: a physics replay or a planned movement.
        path: where the PNG goes; its folder is created.
        title: the figure's title.
        size: figure size [inch]; the PNG is ``size * dpi`` pixels.
        dpi: [dots per inch].
        arm: the arm that places a trajectory's sites.

    Returns:
        The PNG's path.

    Raises:
        InvalidInputError: ``path`` does not end in ``.png``, or an argument is out of range.
        RenderError: the file cannot be written.
    """
    out = Path(path)
    if out.suffix.lower() != ".png":
        raise InvalidInputError("path", f"must end in .png, got {out.name!r}")
    fig = kinematic_figure(record_or_trajectory, title=title, size=size, dpi=dpi, arm=arm)
    try:
        with atomic_path(out, suffix=".png") as tmp:
            fig.savefig(str(tmp), format="png", dpi=dpi)
    except OSError as exc:
        raise RenderError(f"cannot write the plots to {out}: {exc}") from exc
    return out


__all__ = ["kinematic_figure", "kinematic_plots"]
