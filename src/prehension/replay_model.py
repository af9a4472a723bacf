"""The physics replay's own copy of a scene's model, made once per scene and settings.

The copy takes the replay's time step and sleep settings, starts the resting object asleep
and lets the hand touch an upright cylinder through its capsule twin
(:mod:`prehension.replay_standin`) and rests the object on the table's top plane; the
scene's model is never changed.  Copying a scene's
model (its textures and meshes included) and allocating its ``MjData`` cost more than a
tenth of a whole replay, so the copy is kept while the scene lives and shared, read-only,
by every replay of that scene and setting; each replay takes an ``MjData`` of its own from
a pool (one a replay gave back, reset by the replay, or a new one).
"""

from __future__ import annotations

import copy
import functools
import weakref
from dataclasses import dataclass, field

import mujoco

from prehension.model import INDEX_PAD_SITE, PAD_BODIES, THUMB_PAD_SITE
from prehension.replay_contacts import ContactCache
from prehension.replay_pairs import never_touching, without_pairs
from prehension.replay_rollout import OpenLoop, available
from prehension.replay_standin import hand_stand_in, table_plane
from prehension.scene import Scene


@dataclass(frozen=True)
class ModelNames:
    """Names and ids a replay looks up in its model.

    Attributes:
        sites: site names by id.
        geoms: geom names by id.
        pad_sites: the index and thumb pad sites.
        pad_geoms: the geoms of the index's and the thumb's distal phalanx.
    """

    sites: tuple[str, ...]
    geoms: tuple[str, ...]
    pad_sites: tuple[int, int]
    pad_geoms: tuple[frozenset[int], ...]


@dataclass
class ReplayModel:
    """A scene's model as one replay setting runs it.

    Attributes:
        model: the copy (shared; never changed after it is made).
        pad_target: the geom the pads touch on the object: its own, or its capsule twin.
        recorded_as: stand-in geoms and the geoms whose contacts they make (the twin's are
            the object's, the table plane's the table's).
        spare: ``MjData`` of the copy that replays gave back.
        spare_loops: the batches (:class:`~prehension.replay_rollout.OpenLoop`) that replays
            gave back.
        spare_probes: ``MjData`` of :attr:`probe` that replays gave back.
    """

    model: mujoco.MjModel
    pad_target: int
    recorded_as: dict[int, int]
    spare: list[mujoco.MjData] = field(default_factory=list)
    spare_loops: list[OpenLoop] = field(default_factory=list)
    spare_probes: list[mujoco.MjData] = field(default_factory=list)
    _contacts: dict[int, ContactCache] = field(default_factory=dict)

    def contacts_of(self, d: mujoco.MjData) -> ContactCache:
        """The views of the contacts of ``d`` (an ``MjData`` from :meth:`take_data`, which
        lives as long as this), made once for the life of ``d``."""
        found = self._contacts.get(id(d))
        if found is None or found.d is not d:
            found = self._contacts[id(d)] = ContactCache(d)
        return found

    @functools.cached_property
    def probe(self) -> mujoco.MjModel:
        """The transport's collision probe (:func:`~prehension.replay_transport.clear_direction`):
        a copy of :attr:`model` with every geom margin 1 cm and sleep off (all awake), made
        once and shared, never changed."""
        m = copy.copy(self.model)
        m.geom_margin[:] = 0.01
        m.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        return m

    def take_probe(self) -> mujoco.MjData:
        """An ``MjData`` of :attr:`probe` (give it back to :attr:`spare_probes` after); the
        probe sets its positions and runs kinematics and collision before each read."""
        try:
            return self.spare_probes.pop()
        except IndexError:
            return mujoco.MjData(self.probe)

    @functools.cached_property
    def names(self) -> ModelNames:
        """The model's site and geom names and the pads' sites and geoms, looked up once."""
        m = self.model
        pad_bodies = [m.body(b).id for b in PAD_BODIES]
        body_of = m.geom_bodyid.tolist()
        return ModelNames(
            sites=tuple(m.site(i).name for i in range(m.nsite)),
            geoms=tuple(m.geom(i).name for i in range(m.ngeom)),
            pad_sites=(m.site(INDEX_PAD_SITE).id, m.site(THUMB_PAD_SITE).id),
            pad_geoms=tuple(
                frozenset(g for g in range(m.ngeom) if body_of[g] == b) for b in pad_bodies
            ),
        )

    def take_data(self, owner: object) -> mujoco.MjData:
        """An ``MjData`` of :attr:`model` for ``owner``, given back when ``owner`` is gone
        (its state is whatever the last owner left: reset it)."""
        try:
            d = self.spare.pop()  # (atomic: two threads never get the same one)
        except IndexError:
            d = mujoco.MjData(self.model)
        weakref.finalize(owner, self.spare.append, d)
        return d

    def take_loop(self) -> OpenLoop | None:
        """A batch of :attr:`model` for a replay's open-loop stretch (give it back to
        :attr:`spare_loops` after); ``None`` where this MuJoCo has no ``mujoco.batch``."""
        if not available():
            return None
        try:
            return self.spare_loops.pop()
        except IndexError:
            return OpenLoop(self.model)


_Key = tuple[float, bool, bool, float | None, bool]
_MODELS: dict[int, tuple[weakref.ref[Scene], dict[_Key, ReplayModel]]] = {}


def _forget(_ref: weakref.ref[Scene], key: int) -> None:
    _MODELS.pop(key, None)


def replay_model(
    scene: Scene,
    timestep: float,
    sleep: bool,
    stand_in: bool,
    plane: float | None,
    prune: bool = True,
) -> ReplayModel:
    """The replay's model of ``scene`` for these settings, made on first use.

    Args:
        scene: the task scene (its model is copied, never changed).
        timestep: the physics time step [s].
        sleep: MuJoCo's island sleeping on, the object starting asleep at rest on the table.
        stand_in: let the hand touch an upright cylinder through its capsule twin where
            that is exact (:func:`~prehension.replay_standin.hand_stand_in`).
        plane: the transport's length [m], to let the table's top plane stand in for its
            box where the object cannot reach the top face's edges
            (:func:`~prehension.replay_standin.table_plane`); ``None``: the box.
        prune: leave out the pairs of the trunk and the arm that no posture brings into
            contact (:mod:`~prehension.replay_pairs`).
    """
    entry = _MODELS.get(id(scene))
    if entry is None or entry[0]() is not scene:
        entry = (weakref.ref(scene, functools.partial(_forget, key=id(scene))), {})
        _MODELS[id(scene)] = entry
    key = (
        float(timestep),
        bool(sleep),
        bool(stand_in),
        None if plane is None else float(plane),
        bool(prune),
    )
    found = entry[1].get(key)
    if found is None:
        found = _make(scene, *key)
        entry[1][key] = found
    return found


def _make(
    scene: Scene, timestep: float, sleep: bool, stand_in: bool, plane: float | None, prune: bool
) -> ReplayModel:
    m = copy.copy(scene.model)
    m.opt.timestep = timestep
    if sleep:
        m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        # The object starts asleep, at rest on the table where the scene puts it: it need
        # not be simulated settling (a sinking of its soft contacts, 0.15 mm) before the
        # hand comes.
        tree = m.body_treeid[scene.object_body]
        m.tree_sleep_policy[tree] = int(mujoco.mjtSleepPolicy.mjSLEEP_INIT)
    target = scene.object_geom
    recorded_as: dict[int, int] = {}
    if stand_in or plane is not None:
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, 0)
        mujoco.mj_kinematics(m, d)
        if stand_in:
            target = hand_stand_in(m, d, scene)
            if target != scene.object_geom:
                recorded_as[target] = scene.object_geom
        top = None if plane is None else table_plane(m, d, scene, plane)
        if top is not None:
            recorded_as[top] = int(m.geom("table").id)
    if prune:
        # (Last: the pair filter it re-encodes is the one the stand-ins set.)
        m = without_pairs(m, never_touching(m, scene)) or m
    return ReplayModel(m, target, recorded_as)


__all__ = ["ModelNames", "ReplayModel", "replay_model"]
