"""The arm and hand as a dm_control composer entity, to attach into one's own arenas.

Example::

    from dm_control import composer
    arena = composer.Arena()
    arm = ArmEntity()
    arena.attach(arm)            # or attach to a site or frame of the arena
    arm.observables.enable_all()

The entity's MJCF is ``models/arm.xml`` (Rosenbaum et al. 2001, Table 1) as parsed by
``dm_control.mjcf``; its keyframe is dropped, since a keyframe's size must match the whole
model it ends up in.  :meth:`ArmEntity.initialize_episode` puts the arm into the article's
start posture instead.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from dm_control import composer, mjcf
from dm_control.composer.observation import observable
from numpy.typing import NDArray

from prehension import validation as v
from prehension.model import (
    HOME_POSTURE_DEG,
    INDEX_PAD_SITE,
    JOINT_NAMES,
    THUMB_PAD_SITE,
    WRIST_SITE,
)
from prehension.paths import model_path


class ArmEntity(composer.Entity):
    """The planar nine-joint arm and hand of ``models/arm.xml``.

    Joints and actuators are held in Table 1 order (:data:`~prehension.model.JOINT_NAMES`);
    the position actuators' control ranges are the joint ranges [rad].
    """

    def _build(self, name: str | None = None) -> None:
        """Parse ``arm.xml``.

        Args:
            name: the model's name, which prefixes every element once attached (default
                ``prehension_arm``).
        """
        root = mjcf.from_path(str(model_path("arm.xml")))
        if name is not None:
            root.model = name
        for key in list(root.keyframe.key):
            key.remove()
        _to_radians(root)
        self._mjcf_root = root
        self._joints = [root.find("joint", n) for n in JOINT_NAMES]
        self._actuators = [root.find("actuator", n) for n in JOINT_NAMES]
        self._pad_sites = [root.find("site", INDEX_PAD_SITE), root.find("site", THUMB_PAD_SITE)]
        self._wrist_site = root.find("site", WRIST_SITE)

    def _build_observables(self) -> ArmObservables:
        return ArmObservables(self)

    @property
    def mjcf_model(self) -> mjcf.RootElement:
        return self._mjcf_root

    @property
    def joints(self) -> list[Any]:
        """The nine hinge joints' MJCF elements, Table 1 order."""
        return list(self._joints)

    @property
    def actuators(self) -> list[Any]:
        """The nine position actuators' MJCF elements, Table 1 order."""
        return list(self._actuators)

    @property
    def pad_sites(self) -> list[Any]:
        """The index and thumb pad sites (the aperture's end points)."""
        return list(self._pad_sites)

    @property
    def wrist_site(self) -> Any:
        return self._wrist_site

    @property
    def home(self) -> NDArray[np.float64]:
        """The article's start posture [rad], shape (9,), Table 1 order."""
        return np.radians(np.array(HOME_POSTURE_DEG))

    def set_posture(self, physics: mjcf.Physics, posture: NDArray[np.float64]) -> None:
        """Put the arm into ``posture`` [rad] (shape (9,)) and hold it there by its servos."""
        q = v.vector("posture", posture, len(JOINT_NAMES))
        physics.bind(self._joints).qpos = q
        physics.bind(self._joints).qvel = 0.0
        physics.bind(self._actuators).ctrl = q

    def initialize_episode(
        self, physics: mjcf.Physics, random_state: np.random.RandomState
    ) -> None:
        """Start each episode in the article's start posture."""
        del random_state
        self.set_posture(physics, self.home)


def _to_radians(root: mjcf.RootElement) -> None:
    """Rewrite the joint ranges of ``arm.xml`` (degrees) in radians, dm_control's default.

    Composer arenas compile with ``angle="radian"``, and an attached model must agree with its
    parent.  Joint ranges are the file's only angles (in joint defaults and joints).
    """
    if root.compiler.angle == "radian":
        return

    stack = [root.default]
    while stack:
        d = stack.pop()
        if d.joint is not None and d.joint.range is not None:
            d.joint.range = np.radians(np.asarray(d.joint.range, dtype=np.float64))
        stack.extend(c for c in d.all_children() if c.tag == "default")
    for joint in root.find_all("joint"):
        if joint.range is not None:
            joint.range = np.radians(np.asarray(joint.range, dtype=np.float64))
    root.compiler.angle = "radian"


class ArmObservables(composer.Observables):
    """Joint angles and velocities [rad], [rad/s] (9,), pad (2, 3) and wrist (3,) positions [m]."""

    _entity: ArmEntity

    @composer.observable
    def joint_angles(self) -> observable.MJCFFeature:
        return observable.MJCFFeature("qpos", self._entity.joints)

    @composer.observable
    def joint_velocities(self) -> observable.MJCFFeature:
        return observable.MJCFFeature("qvel", self._entity.joints)

    @composer.observable
    def pad_positions(self) -> observable.MJCFFeature:
        return observable.MJCFFeature("xpos", self._entity.pad_sites)

    @composer.observable
    def wrist_position(self) -> observable.MJCFFeature:
        return observable.MJCFFeature("xpos", self._entity.wrist_site)
