"""The arm and hand: joint names and groups, Table 1's lengths and ranges, planar kinematics.

Postures are arrays of the nine joint angles in radians in the order of the article's Table 1
(:data:`JOINT_NAMES`), which is also the order of the model's actuators.  MuJoCo orders the
joints in ``qpos`` by the body tree instead; :attr:`Arm.qpos_adr` maps between the two.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from prehension import lattice
from prehension.paths import model_path

#: The nine joints in the order of the article's Table 1.
JOINT_NAMES: tuple[str, ...] = (
    "shoulder",
    "elbow",
    "wrist",
    "thumb_base",
    "index_mcp",
    "index_proximal",
    "index_distal",
    "thumb_proximal",
    "thumb_distal",
)

#: Table 1: length of each joint's distal segment [m].
SEGMENT_LENGTHS: dict[str, float] = {
    "shoulder": 0.30,
    "elbow": 0.25,
    "wrist": 0.10,
    "thumb_base": 0.09,
    "index_mcp": 0.04,
    "index_proximal": 0.04,
    "index_distal": 0.04,
    "thumb_proximal": 0.06,
    "thumb_distal": 0.04,
}

#: Table 1: joint ranges [deg].
JOINT_RANGES_DEG: dict[str, tuple[float, float]] = {
    "shoulder": (-60.0, 110.0),
    "elbow": (0.0, 160.0),
    "wrist": (-60.0, 60.0),
    "thumb_base": (15.0, 50.0),
    "index_mcp": (0.0, 35.0),
    "index_proximal": (0.0, 40.0),
    "index_distal": (0.0, 45.0),
    "thumb_proximal": (-40.0, 0.0),
    "thumb_distal": (-45.0, 0.0),
}

#: Indices into a posture: the proximal joints (constraints 4-6) and the digits (1-3).
ARM_JOINTS: tuple[int, ...] = (0, 1, 2)
FINGER_JOINTS: tuple[int, ...] = (3, 4, 5, 6, 7, 8)
INDEX_CHAIN: tuple[int, ...] = (4, 5, 6)
THUMB_CHAIN: tuple[int, ...] = (3, 7, 8)

#: Site names: the wrist, the two pad points (the aperture's end points) and the digit tips.
WRIST_SITE = "wrist"
INDEX_PAD_SITE = "index_pad"
THUMB_PAD_SITE = "thumb_pad"
PAD_SITES = (INDEX_PAD_SITE, THUMB_PAD_SITE)

#: Bodies of the hand (everything distal to the wrist joint).
HAND_BODIES: tuple[str, ...] = (
    "hand",
    "index_1",
    "index_2",
    "index_3",
    "thumb_1",
    "thumb_2",
    "thumb_3",
)
ARM_BODIES: tuple[str, ...] = ("upper_arm", "forearm", *HAND_BODIES)
PAD_BODIES: tuple[str, ...] = ("index_3", "thumb_3")

#: The start posture of the article's experiment [deg]: the hand 20 cm in
#: front of the body midline, fingers pointing medially, palm towards the body.
HOME_POSTURE_DEG: tuple[float, ...] = (
    69.15996882,
    129.59325907,
    -18.75322789,
    20.0,
    5.0,
    5.0,
    5.0,
    -5.0,
    -5.0,
)


@functools.lru_cache(maxsize=4)
def _load_arm(name: str) -> Arm:
    return Arm(mujoco.MjModel.from_xml_path(str(model_path(name))))


class PlanarPoints:
    """Points of the planar chain for a batch of postures (article equation 2).

    Attributes hold ``(..., 2)`` arrays [m] in the world's x-y plane.
    """

    __slots__ = (
        "shoulder",
        "elbow",
        "wrist",
        "index_base",
        "index_tip",
        "thumb_tip",
        "index_pad",
        "thumb_pad",
        "joints",
        "hand_angle",
    )

    shoulder: NDArray[np.float64]
    elbow: NDArray[np.float64]
    wrist: NDArray[np.float64]
    index_base: NDArray[np.float64]
    index_tip: NDArray[np.float64]
    thumb_tip: NDArray[np.float64]
    index_pad: NDArray[np.float64]
    thumb_pad: NDArray[np.float64]
    joints: NDArray[np.float64]
    hand_angle: NDArray[np.float64]

    def __init__(self, **points: NDArray[np.float64]) -> None:
        for name, value in points.items():
            setattr(self, name, value)


def varying_joints(postures: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Which joints' angles differ within a batch of postures (n, 9) (:meth:`Arm.pads`)."""
    known = lattice.varying(postures)
    if known is not None:
        return known
    flat = np.asarray(postures, dtype=np.float64).reshape(-1, 9)
    return np.asarray((flat != flat[0]).any(axis=0)) if len(flat) else np.zeros(9, dtype=bool)


@dataclass(frozen=True)
class Arm:
    """The compiled arm: limits, addresses and fast planar kinematics read off the MJCF.

    Args:
        model: a compiled model that contains the arm (``scene.xml`` or a composed scene).
    """

    model: mujoco.MjModel

    @classmethod
    def load(cls, name: str = "scene.xml") -> Arm:
        """The arm of a model file in ``models/`` (``arm.xml`` or ``scene.xml``).

        Compiled once per name and shared: an :class:`Arm` only reads its model.
        """
        return _load_arm(name)

    @cached_property
    def joint_ids(self) -> NDArray[np.int64]:
        return np.array([self.model.joint(n).id for n in JOINT_NAMES], dtype=np.int64)

    @cached_property
    def qpos_adr(self) -> NDArray[np.int64]:
        """``qpos`` address of each joint, in :data:`JOINT_NAMES` order, shape (9,)."""
        return np.array([self.model.jnt_qposadr[j] for j in self.joint_ids], dtype=np.int64)

    @cached_property
    def dof_adr(self) -> NDArray[np.int64]:
        """``qvel`` address of each joint, in :data:`JOINT_NAMES` order, shape (9,)."""
        return np.array([self.model.jnt_dofadr[j] for j in self.joint_ids], dtype=np.int64)

    @cached_property
    def lower(self) -> NDArray[np.float64]:
        """Lower joint limits [rad], shape (9,)."""
        return np.array(self.model.jnt_range[self.joint_ids, 0], dtype=np.float64)

    @cached_property
    def upper(self) -> NDArray[np.float64]:
        """Upper joint limits [rad], shape (9,)."""
        return np.array(self.model.jnt_range[self.joint_ids, 1], dtype=np.float64)

    @property
    def span(self) -> NDArray[np.float64]:
        """Range of motion of each joint [rad], shape (9,)."""
        return self.upper - self.lower

    @cached_property
    def shoulder_xy(self) -> NDArray[np.float64]:
        """Shoulder position in the world [m], shape (2,)."""
        return np.array(self.model.body("upper_arm").pos[:2], dtype=np.float64)

    @cached_property
    def plane_z(self) -> float:
        """Height of the plane of the arm [m]."""
        return float(self.model.body("upper_arm").pos[2])

    @cached_property
    def _offsets(self) -> dict[str, NDArray[np.float64]]:
        m = self.model

        def xy(v: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.array(v[:2], dtype=np.float64)

        return {
            "upper": xy(m.body("forearm").pos),
            "fore": xy(m.body("hand").pos),
            "palm": xy(m.body("index_1").pos),
            "thumb0": xy(m.body("thumb_1").pos),
            "i1": xy(m.body("index_2").pos),
            "i2": xy(m.body("index_3").pos),
            "i3": xy(m.site("index_tip").pos),
            "t1": xy(m.body("thumb_2").pos),
            "t2": xy(m.body("thumb_3").pos),
            "t3": xy(m.site("thumb_tip").pos),
            "ipad": xy(m.site(INDEX_PAD_SITE).pos),
            "tpad": xy(m.site(THUMB_PAD_SITE).pos),
        }

    @cached_property
    def distal_reach(self) -> NDArray[np.float64]:
        """For each joint, the farthest any point of the body reaches beyond it [m], (9,).

        A joint turning by ``a`` radians moves no point more than ``a`` times this; capsule
        radii are included.
        """
        lengths = np.array([SEGMENT_LENGTHS[n] for n in JOINT_NAMES])
        radius = float(self.model.geom_size[:, 0].max())
        index = lengths[4] + lengths[5] + lengths[6]
        thumb = lengths[3] + lengths[7] + lengths[8]
        hand = max(lengths[2] + index, thumb)
        reach = np.array(
            [
                lengths[0] + lengths[1] + hand,
                lengths[1] + hand,
                hand,
                thumb,
                index,
                lengths[5] + lengths[6],
                lengths[6],
                lengths[7] + lengths[8],
                lengths[8],
            ]
        )
        return reach + min(radius, 0.05)

    @cached_property
    def _complex_offsets(self) -> dict[str, complex]:
        return {k: complex(v[0], v[1]) for k, v in self._offsets.items()}

    def in_limits(self, posture: NDArray[np.float64], atol: float = 1e-12) -> NDArray[np.bool_]:
        """Whether each posture of a ``(..., 9)`` batch lies within the joint limits."""
        p = np.asarray(posture)
        return np.all((p >= self.lower - atol) & (p <= self.upper + atol), axis=-1)

    def clip(self, posture: NDArray[np.float64]) -> NDArray[np.float64]:
        """Postures clipped into the joint limits, same shape."""
        return np.clip(posture, self.lower, self.upper)

    def planar(self, posture: NDArray[np.float64]) -> PlanarPoints:
        """The article's planar forward kinematics (equation 2) for a batch of postures.

        Args:
            posture: joint angles [rad], shape (..., 9), :data:`JOINT_NAMES` order.

        Returns:
            Joint, tip and pad positions [m], each of shape (..., 2), and the hand's absolute
            angle [rad] (shape (...)).  ``joints`` stacks the nine joint locations and the two
            tips, shape (..., 11, 2).
        """
        q = np.asarray(posture, dtype=np.float64)
        o = self._complex_offsets
        # Points as complex numbers x + iy: turning a segment by angle a is a product with
        # exp(ia), so every absolute segment angle costs one complex exponential.
        a_upper = q[..., 0]
        a_fore = a_upper + q[..., 1]
        a_hand = a_fore + q[..., 2]
        a_i1 = a_hand + q[..., 4]
        a_i2 = a_i1 + q[..., 5]
        a_i3 = a_i2 + q[..., 6]
        a_t1 = a_hand + q[..., 3]
        a_t2 = a_t1 + q[..., 7]
        a_t3 = a_t2 + q[..., 8]
        turn = np.exp(1j * np.stack((a_upper, a_fore, a_hand, a_i1, a_i2, a_i3, a_t1, a_t2, a_t3)))
        shoulder = np.broadcast_to(complex(*self.shoulder_xy), q.shape[:-1])
        elbow = shoulder + o["upper"] * turn[0]
        wrist = elbow + o["fore"] * turn[1]
        index_base = wrist + o["palm"] * turn[2]
        thumb_base = wrist + o["thumb0"] * turn[2]
        i2 = index_base + o["i1"] * turn[3]
        i3 = i2 + o["i2"] * turn[4]
        t2 = thumb_base + o["t1"] * turn[6]
        t3 = t2 + o["t2"] * turn[7]
        points = np.stack(
            (
                shoulder,
                elbow,
                wrist,
                thumb_base,
                index_base,
                i2,
                i3,
                t2,
                t3,
                i3 + o["i3"] * turn[5],
                t3 + o["t3"] * turn[8],
                i3 + o["ipad"] * turn[5],
                t3 + o["tpad"] * turn[8],
            ),
            axis=-1,
        )
        xy = np.stack((points.real, points.imag), axis=-1)  # (..., 13, 2)
        return PlanarPoints(
            shoulder=xy[..., 0, :],
            elbow=xy[..., 1, :],
            wrist=xy[..., 2, :],
            index_base=xy[..., 4, :],
            index_tip=xy[..., 9, :],
            thumb_tip=xy[..., 10, :],
            index_pad=xy[..., 11, :],
            thumb_pad=xy[..., 12, :],
            joints=xy[..., :11, :],
            hand_angle=a_hand,
        )

    def pads(
        self,
        posture: NDArray[np.float64],
        varying: NDArray[np.bool_] | None = None,
        turns: NDArray[np.complex128] | None = None,
    ) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
        """The two pad points as complex numbers x + iy [m], each of shape (...).

        The same equation 2 as :meth:`planar`, along the two digit chains only and in nested
        (Horner) form, ``wrist + e^{i hand} (palm + e^{i q4} (...))``.  The searches ask for
        the pads of thousands of candidates that share some joint angles (the hand's search
        keeps the arm's, the arm's keeps the digits'): a joint whose angle is the same in the
        whole batch costs one complex exponential, not one per posture.

        Args:
            posture: postures [rad], shape (..., 9).
            varying: which joints to treat as varying, shape (9,); default those whose angle
                differs within the batch.  Rows of a larger batch, given that batch's
                ``varying``, get its values bit for bit (:func:`varying_joints`).
            turns: ``np.exp(1j * posture[:, varying]).T`` where known, (varying joints, n).
        """
        q = np.asarray(posture, dtype=np.float64)
        flat = q.reshape(-1, 9)
        if not len(flat):
            empty = np.zeros(q.shape[:-1], dtype=np.complex128)
            return empty, empty.copy()
        if varying is None:
            varying = varying_joints(flat)
        if turns is None:
            turns = lattice.turns(q, varying)  # (varying joints, n)
        if turns is None:
            turns = np.exp(1j * flat[:, varying]).T
        e: list[Any] = []
        k = 0
        for j in range(9):
            if varying[j]:
                e.append(turns[k])
                k += 1
            else:
                e.append(complex(np.exp(1j * flat[0, j])))
        index, thumb = self.pads_of_turns(e)
        shape = q.shape[:-1]

        def batch(point: Any) -> NDArray[np.complex128]:
            if isinstance(point, np.ndarray):  # some joint of its chain varies
                return point.reshape(shape)
            return np.broadcast_to(point, (len(flat),)).reshape(shape)

        return batch(index), batch(thumb)

    def pads_of_turns(self, e: Sequence[Any]) -> tuple[Any, Any]:
        """The two pad points as complex numbers x + iy [m] from each joint's unit turn
        ``e[j] = exp(i q_j)`` (complex numbers, or arrays of them, :meth:`pads`' nested form).

        :meth:`pads` of one posture is this of ``complex(np.exp(1j * q_j))`` for each joint,
        as ``np.asarray``; a caller that changes one joint at a time (finite differences)
        computes only that joint's turn again.
        """
        o = self._complex_offsets
        hand = e[0] * e[1] * e[2]
        wrist = complex(*self.shoulder_xy) + e[0] * (o["upper"] + e[1] * o["fore"])
        index = wrist + hand * (o["palm"] + e[4] * (o["i1"] + e[5] * (o["i2"] + e[6] * o["ipad"])))
        thumb = wrist + hand * (
            o["thumb0"] + e[3] * (o["t1"] + e[7] * (o["t2"] + e[8] * o["tpad"]))
        )
        return index, thumb

    def aperture(self, posture: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distance between the two pad points [m] for postures of shape (..., 9)."""
        index, thumb = self.pads(posture)
        return np.asarray(np.abs(index - thumb))

    def grasp_point(self, posture: NDArray[np.float64]) -> NDArray[np.float64]:
        """Midpoint of the pads [m], shape (..., 2)."""
        index, thumb = self.pads(posture)
        mid = 0.5 * (index + thumb)
        return np.stack((mid.real, mid.imag), axis=-1)

    @property
    def home(self) -> NDArray[np.float64]:
        """The article's start posture [rad], shape (9,)."""
        return np.radians(np.array(HOME_POSTURE_DEG))
