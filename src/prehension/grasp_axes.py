"""Grasp axes of a non-round object: where the pad line can cross its cross-section.

A person takes a box across whichever pair of faces the hand reaches best.  For the object's
cross-section at the plane of the hand (a box's rectangle, a mesh's section from trimesh),
every direction of the pad line gives, for each line of that direction across the section,
a width (the distance between the outermost crossings, where the closing pads first touch)
and a pair of contact points.  A pair is *antipodal* when the pads would press on opposite
faces whose outward normals lie within ``atan(mu)`` of the pad line (the friction cone), so
that the squeeze cannot push the object out of the grip.

:func:`antipodal_axes` scans directions and offsets and keeps, for every run of neighbouring
directions that admits an antipodal pair, the one deepest inside both friction cones: the
candidate :class:`GraspAxis` objects among which the planner's hand and arm choose
(constraints 2 and 5).  A cylinder has no preferred axis and is grasped as the article's
round object.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, Protocol, TypeVar

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from prehension.scene import Target


@dataclass(frozen=True)
class GraspAxis:
    """One way across the object's cross-section.

    Attributes:
        direction: world angle of the pad line [rad], in [0, pi) (either pad may take
            either end).
        width: distance between the two contact points along the pad line [m].
        centre: midpoint of the contact points (x, y) [m], world frame; the grasp point.
        contacts: the two contact points, shape (2, 2) [m], the first at the smaller
            coordinate along ``direction``.
        margin: how far inside the friction cone the worse of the two contact normals lies
            [rad] (``atan(mu)`` minus its angle to the pad line).
        offset: ``centre`` minus the object's origin, in the object's own frame (x, y) [m].
        span: the range of neighbouring directions that are antipodal too [rad]; ``pi``
            for a round section, which the pads may take along any line.
        symmetric: whether the section looks the same turned half a turn about ``centre``
            (a box, a hexagon across its middle): then which pad takes which contact makes no
            difference to the hand; otherwise the two ways differ (a U-shaped section, a
            grasp off the middle).
    """

    direction: float
    width: float
    centre: NDArray[np.float64]
    contacts: NDArray[np.float64]
    margin: float
    offset: NDArray[np.float64]
    span: float = 0.0
    symmetric: bool = True

    @property
    def round(self) -> bool:
        """Whether every direction of the pad line is antipodal (a round section)."""
        return self.span >= math.pi - 1e-9

    def as_dict(self) -> dict[str, object]:
        """JSON-ready description (degrees and metres)."""
        return {
            "direction_deg": math.degrees(self.direction),
            "width_m": self.width,
            "centre_m": [float(x) for x in self.centre],
            "contacts_m": self.contacts.tolist(),
            "friction_margin_deg": math.degrees(self.margin),
            "span_deg": math.degrees(self.span),
            "symmetric": self.symmetric,
        }


def box_section(size: tuple[float, float], pos: tuple[float, float], yaw: float) -> list[NDArray]:
    """The rectangle of a box's cross-section: one closed ring (5, 2) [m], world frame."""
    hx, hy = 0.5 * size[0], 0.5 * size[1]
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]])
    return [_place(local, pos, yaw)]


def _place(local: NDArray[np.float64], pos: tuple[float, float], yaw: float) -> NDArray:
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    return np.asarray(local @ rot.T + np.asarray(pos))


def mesh_section(
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    plane_z: float,
    pos: tuple[float, float],
    yaw: float,
) -> list[NDArray[np.float64]]:
    """The edges of a mesh's cross-section at ``plane_z`` (trimesh), world frame, each a
    two-point polyline (2, 2) [m].

    Args:
        vertices: the mesh in the object's frame, shape (n, 3) [m].
        faces: triangles, shape (m, 3).
        plane_z: height of the hand's plane [m].
        pos: the object's origin on the table (x, y) [m].
        yaw: the object's rotation about the vertical [rad].
    """
    import trimesh

    tm = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    segments = trimesh.intersections.mesh_plane(
        tm, plane_normal=[0.0, 0.0, 1.0], plane_origin=[0.0, 0.0, plane_z]
    )
    # Each cut edge as its own two-point polyline: the crossings need edges, not loops.
    return [_place(np.asarray(seg)[:, :2], pos, yaw) for seg in segments]


def _edges(rings: list[NDArray[np.float64]]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The polylines' edges: start and end points, each (e, 2) [m]."""
    starts = np.vstack([r[:-1] for r in rings])
    ends = np.vstack([r[1:] for r in rings])
    keep = np.linalg.norm(ends - starts, axis=1) > 1e-12
    return starts[keep], ends[keep]


def antipodal_axes(
    rings: list[NDArray[np.float64]],
    origin: tuple[float, float],
    yaw: float,
    mu: float,
    max_width: float,
    min_width: float = 0.01,
    directions: int = 180,
    offsets: int = 15,
    pad_reach: float = 0.004,
) -> tuple[GraspAxis, ...]:
    """The object's antipodal grasp axes, one per pair of faces, narrowest first.

    For each of ``directions`` pad-line directions over [0, pi) and ``offsets`` parallel
    lines across the section, the outermost crossings of the line with the boundary are the
    contacts (the closing pads touch there first, even across a concavity).  A line is kept
    when its width lies in ``[min_width, max_width]``, both crossed edges' normals lie within
    ``atan(mu)`` of the pad line, and the lines ``pad_reach`` [m] to either side (a pad's
    width) are antipodal too, with a width within 2 mm.  Per direction the kept line
    deepest in the friction cones (less half its distance from the origin [m], as a
    tie-break) wins; each run of neighbouring directions with a kept line gives one axis, the
    direction of the run deepest in the cones.

    Args:
        rings: the cross-section's boundary as polylines (closed rings or single edges),
            world frame, each (k, 2) [m].
        origin: the object's origin (x, y) [m].
        yaw: the object's rotation [rad].
        mu: friction coefficient of the pads on the object.
        max_width: widest span of the pads [m].
        min_width: narrowest width worth a grasp [m].
        directions: directions sampled over [0, pi).
        offsets: parallel lines per direction.
        pad_reach: half-width of a pad [m].

    Returns:
        The axes, ordered by width (narrowest first); empty if none is antipodal.
    """
    if not rings:
        return ()
    a, b = _edges(rings)
    if not len(a):
        return ()
    e = b - a
    normal = np.stack((e[:, 1], -e[:, 0]), axis=1) / np.linalg.norm(e, axis=1, keepdims=True)
    cone = math.atan(mu)
    org = np.asarray(origin, dtype=np.float64)
    angles = np.arange(directions) * math.pi / directions
    u = np.stack((np.cos(angles), np.sin(angles)), axis=1)  # (D, 2)
    nv = np.stack((-u[:, 1], u[:, 0]), axis=1)
    pts = np.vstack((a, b))
    side = pts @ nv.T  # (P, D)
    lo, hi = side.min(axis=0) + pad_reach, side.max(axis=0) - pad_reach
    frac = np.linspace(0.0, 1.0, offsets)
    s_mid = lo[:, None] + (hi - lo)[:, None] * frac[None, :]  # (D, O)
    shifts = np.array([-pad_reach, 0.0, pad_reach])
    lines = s_mid[:, :, None] + shifts[None, None, :]  # (D, O, 3)
    an, bn = (a @ nv.T).T, (b @ nv.T).T  # (D, E)
    au, bu = (a @ u.T).T, (b @ u.T).T
    sa = an[:, None, None, :] - lines[..., None]  # (D, O, 3, E)
    sb = bn[:, None, None, :] - lines[..., None]
    hit = sa * sb < 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(hit, sa / (sa - sb), 0.0)
    t = au[:, None, None, :] + f * (bu - au)[:, None, None, :]
    t_lo = np.where(hit, t, np.inf)
    t_hi = np.where(hit, t, -np.inf)
    i_lo, i_hi = t_lo.argmin(axis=-1), t_hi.argmax(axis=-1)  # (D, O, 3)
    tmin = np.take_along_axis(t_lo, i_lo[..., None], -1)[..., 0]
    tmax = np.take_along_axis(t_hi, i_hi[..., None], -1)[..., 0]
    enough = hit.sum(axis=-1) >= 2
    tmin, tmax = np.where(enough, tmin, 0.0), np.where(enough, tmax, 0.0)
    width = tmax - tmin
    n_lo, n_hi = normal[i_lo], normal[i_hi]  # (D, O, 3, 2)
    cos_lo = np.abs(np.einsum("dosk,dk->dos", n_lo, u))
    cos_hi = np.abs(np.einsum("dosk,dk->dos", n_hi, u))
    dev = np.maximum(np.arccos(np.clip(cos_lo, 0.0, 1.0)), np.arccos(np.clip(cos_hi, 0.0, 1.0)))
    margin = cone - dev[:, :, 1]
    w = width[:, :, 1]
    # The pad's width: its neighbour lines must be antipodal too, and about as wide.
    steady = enough.all(axis=-1) & (dev < cone).all(axis=-1)
    for k in (0, 2):
        steady &= np.abs(width[:, :, k] - w) < 0.002
    valid = steady & (w >= min_width) & (w <= max_width) & (margin > 0.0) & (hi > lo)[:, None]
    p_lo = nv[:, None, :] * s_mid[..., None] + tmin[:, :, 1, None] * u[:, None, :]
    p_hi = nv[:, None, :] * s_mid[..., None] + tmax[:, :, 1, None] * u[:, None, :]
    mid = 0.5 * (p_lo + p_hi)
    key = np.where(valid, margin - 0.5 * np.linalg.norm(mid - org, axis=-1), -np.inf)
    pick = key.argmax(axis=1)  # (D,)
    rows = np.arange(directions)
    has = valid[rows, pick]
    best_key = key[rows, pick]
    axes: list[GraspAxis] = []
    done = ~has
    c, s_ = math.cos(yaw), math.sin(yaw)
    for i in range(directions):
        if done[i]:
            continue
        run = [i]
        done[i] = True
        for step in (1, -1):
            j = (i + step) % directions
            while not done[j]:
                run.append(j)
                done[j] = True
                j = (j + step) % directions
        top = max(run, key=lambda r: float(best_key[r]))
        o = pick[top]
        contacts = np.stack((p_lo[top, o], p_hi[top, o]))
        centre = contacts.mean(axis=0)
        rel = centre - org
        offset = np.array([c * rel[0] + s_ * rel[1], -s_ * rel[0] + c * rel[1]])
        axes.append(
            GraspAxis(
                float(angles[top]),
                float(w[top, o]),
                centre,
                contacts,
                float(margin[top, o]),
                offset,
                len(run) * math.pi / directions,
                _half_turn_symmetric(pts, centre),
            )
        )
    axes.sort(key=lambda x: (round(x.width, 6), x.direction))
    return tuple(axes)


def _half_turn_symmetric(
    points: NDArray[np.float64], centre: NDArray[np.float64], tol: float = 1e-5
) -> bool:
    """Whether the section's boundary points (p, 2) [m], turned half a turn about ``centre``,
    land on boundary points again, within ``tol`` [m]."""
    turned = 2.0 * np.asarray(centre)[None, :] - points
    gaps = np.linalg.norm(turned[:, None, :] - points[None, :, :], axis=-1).min(axis=1)
    return bool(gaps.max() <= tol)


class GraspOption(NamedTuple):
    """One way of taking the object, as the hand's and the arm's hierarchies need it.

    Attributes:
        width: the width the aperture must match (constraint 2) [m].
        centre: where the pads' midpoint must land (constraint 5), (x, y) [m].
        object_axis: angle of the pad line in the object's frame [rad]: the hand's check
            (constraint 1) places the object between the pads turned by it.
        offset: the grasp point in the object's frame (x, y) [m] (``None``: its origin).
        direction: world angle of the pad line that constraint 5 asks for [rad], modulo pi
            (``None``: any, a round object).
        axis: the grasp axis (``None`` for a cylinder).
        either_way: constraint 5 lets either pad take either contact; where the section is
            not half-turn symmetric about the grasp point the two ways place the object
            differently against the hand, and constraint 1 accepts a hand clear of it
            placed either way (``False``: the two ways are one, a cylinder or a box).
    """

    width: float
    centre: NDArray[np.float64]
    object_axis: float
    offset: NDArray[np.float64] | None
    direction: float | None
    axis: GraspAxis | None
    either_way: bool = False


def grasp_options(target: Target) -> list[GraspOption]:
    """The ways of taking ``target``: a cylinder across its diameter (any direction); a box
    or a mesh across each of its antipodal grasp axes, narrowest first (a round mesh, whose
    one axis spans every direction, along any line)."""
    if not target.axes:
        return [GraspOption(target.width, target.centre, target.axis, None, None, None)]
    return [
        GraspOption(
            a.width,
            a.centre,
            a.direction - target.yaw,
            a.offset,
            None if a.round else a.direction,
            a,
            not a.symmetric,
        )
        for a in target.axes
    ]


class _Ranked(Protocol):
    @property
    def ok(self) -> bool: ...

    @property
    def cost(self) -> float: ...


R = TypeVar("R", bound=_Ranked)


def rank_goals(goals: Sequence[R]) -> list[R]:
    """Goals for the ways of taking an object, best first: those that meet every
    requirement of constraints 1-6 before those that do not, then by the travel cost of the
    whole posture (eq. 3), the order kept among equals (the way the hand reaches best)."""
    return sorted(goals, key=lambda g: (not g.ok, g.cost))


__all__ = [
    "GraspAxis",
    "GraspOption",
    "antipodal_axes",
    "box_section",
    "grasp_options",
    "mesh_section",
    "rank_goals",
]
