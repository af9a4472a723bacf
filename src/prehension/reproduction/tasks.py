"""The grasp task that the sweep runs in worker processes: scene, planner, plan and its measures."""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from prehension.model import FINGER_JOINTS
from prehension.reproduction.fits import _jsonable
from prehension.sweep import grouped

#: The task fields that make a grasp task's scene (:func:`_scene_of`).
SCENE_FIELDS = ("x", "y", "diameter", "obstacles", "start")
#: Scenes a worker process keeps for the next tasks on the same table (see
#: :func:`scene_key`): a sweep runs the tasks of one scene one after another.
_SCENE_CACHE_SIZE = 4
_SCENES: OrderedDict[str, Any] = OrderedDict()
_SCENES_LOCK = threading.Lock()


def _scene_of(task: Mapping[str, Any]) -> Any:
    """The task's scene: its cylinder, obstacles and start posture."""
    from prehension.scene import Cylinder, Shape, compose

    obstacles: list[Shape] = [
        Cylinder(pos=(float(o["x"]), float(o["y"])), diameter=float(o["diameter"]))
        for o in task.get("obstacles") or ()
    ]
    start = task.get("start")
    return compose(
        Cylinder(pos=(float(task["x"]), float(task["y"])), diameter=float(task["diameter"])),
        obstacles,
        start=None if start is None else np.asarray(start, dtype=np.float64),
    )


def scene_key(task: Mapping[str, Any]) -> str:
    """What makes a task's scene, as a string: tasks with equal keys are planned in equal
    scenes (Table 2's grains share their objects), so a sweep runs them one after another
    on one worker, which composes the scene once (:func:`prehension.sweep.grouped`)."""
    from prehension.sweep import _dumps

    return _dumps([task.get(k) for k in SCENE_FIELDS])


def cached_scene(task: Mapping[str, Any]) -> Any:
    """The task's scene (:func:`_scene_of`), composed once per process for the tasks of a
    scene that follow one another (a few kept, the least recent dropped).

    A composed scene is a value (its model is never changed after composing), so a plan in
    the kept scene is the plan in a fresh one, bit for bit; only the composition and the
    collision checker's model copies are saved.
    """
    key = scene_key(task)
    with _SCENES_LOCK:
        scene = _SCENES.get(key)
        if scene is not None:
            _SCENES.move_to_end(key)
            return scene
    scene = _scene_of(task)
    with _SCENES_LOCK:
        _SCENES[key] = scene
        while len(_SCENES) > _SCENE_CACHE_SIZE:
            _SCENES.popitem(last=False)
    return scene


def planner_params(task: Mapping[str, Any]) -> Any:
    """The :class:`~prehension.planner.PlannerParams` of a task: its ``preset``
    (``"article"`` or ``"physical"``, the default) with the task's ``grain``, ``deadline``,
    ``memory``, ``instructed_time`` and ``expense`` where set, and any further fields in
    ``params`` (a dict of :class:`~prehension.planner.PlannerParams` fields)."""
    from prehension.planner import PlannerParams

    keys = ("grain", "deadline", "memory", "instructed_time", "expense")
    params = {k: task[k] for k in keys if task.get(k) is not None}
    if "expense" in params:
        params["expense"] = tuple(float(e) for e in params["expense"])
    for k, val in dict(task.get("params") or {}).items():
        params[k] = tuple(val) if isinstance(val, list) else val
    if task.get("preset", "physical") == "article":
        return PlannerParams.article(**params)
    if task.get("preset", "physical") != "physical":
        from prehension.errors import InvalidInputError

        raise InvalidInputError(
            "preset", f"must be 'article' or 'physical', got {task['preset']!r}"
        )
    return PlannerParams.physical(**params)


def plan_task(task: Mapping[str, Any], seed: int) -> tuple[Any, Any]:
    """Plan one task with a fresh planner seeded by ``seed``; ``(scene, plan)``."""
    from prehension.planner import Planner

    scene = cached_scene(task)
    planner = Planner(planner_params(task), rng=np.random.default_rng(seed))
    return scene, planner.plan(scene)


def plan_measures(plan: Any, path_samples: int = 0) -> dict[str, Any]:
    """The JSON-ready measures of one plan (see :func:`grasp_task`)."""
    out: dict[str, Any] = {
        "feasible": bool(plan.feasible),
        "reason": str(plan.reason),
        "postures_evaluated": int(plan.postures_evaluated),
        "deadline_before": int(plan.deadline_before),
        "deadline_after": int(plan.deadline_after),
        "travel_cost": float(plan.travel_cost),
        "planning_s": float(plan.planning_s),
        "min_distance_m": float(plan.min_distance),
        "aperture_error_cm": 100.0 * float(plan.aperture_error),
        "grasp_point_error_cm": 100.0 * float(plan.grasp_point_error),
    }
    traj = plan.trajectory
    out["goal_deg"] = np.degrees(traj.goal).tolist()
    out["via_deg"] = np.degrees(traj.via).tolist()
    out["start_deg"] = np.degrees(traj.start).tolist()
    fingers = list(FINGER_JOINTS)
    out["via_overshoot_deg"] = float(np.degrees(np.abs(traj.via - traj.start)[fingers]).sum())
    out["has_via"] = bool(traj.has_via)
    out.update(_kinematics(traj))
    if path_samples:
        from prehension.model import Arm

        t, q = traj.sample(int(path_samples))
        pts: Any = Arm.load().planar(q)
        out["path"] = {
            "shoulder_deg": np.degrees(q[:, 0]).tolist(),
            "elbow_deg": np.degrees(q[:, 1]).tolist(),
            "index_pad_cm": (100 * np.asarray(pts.index_pad)).tolist(),
        }
    return out


@grouped(scene_key)
def grasp_task(task: dict[str, Any], seed: int) -> dict[str, Any]:
    """Plan one grasp (and replay it in physics if ``task["physics"]``); its measures.

    Args:
        task: ``x``, ``y`` (object centre [m]), ``diameter`` [m]; optional ``grain``,
            ``deadline``, ``memory``, ``instructed_time``, ``expense`` (9 factors), ``start``
            (posture [rad], 9 values), ``obstacles`` (list of ``{"x", "y", "diameter"}``
            cylinders [m]), ``path_samples`` (store that many samples of the shoulder-elbow
            and index-pad paths) and ``physics`` (bool).
        seed: the task's seed (the planner's generator).

    Returns:
        The plan's diagnostics (``feasible``, ``reason``, ...), the kinematic summary of its
        trajectory (:func:`prehension.measures.kinematics_summary`), the via overshoot index
        [deg] (sum of ``|via - start|`` over the index and thumb joints, Fig. 7), and with
        physics the physical criteria of the replay (``physics_*`` keys).
    """
    scene, plan = plan_task(task, seed)
    out = plan_measures(plan, int(task.get("path_samples") or 0))
    if task.get("physics"):
        out.update(_physics(scene, plan.trajectory))
    return out


#: The keys of :func:`trajectory_measures`, in order.
_TRAJECTORY_KEYS = (
    "max_aperture_cm",
    "max_aperture_time_pct",
    "final_aperture_cm",
    "index_reverses",
    "thumb_reverses",
    "wrist_peak_speed_time_pct",
    "wrist_acceleration_shorter_than_deceleration",
)
#: The one key of :func:`trajectory_measures` that ``measures.kinematics_summary`` lacks.
_WRIST_KEY = "wrist_acceleration_shorter_than_deceleration"


def _kinematics(traj: Any) -> dict[str, Any]:
    """:func:`trajectory_measures`, overridden by ``measures.kinematics_summary``: in the
    former's key order, then the summary's further keys.

    Only the one measure that the summary does not override is computed of the former (the
    same numbers as computing them all and overriding them).
    """
    from prehension.measures import kinematics_summary

    summary: dict[str, Any] = dict.fromkeys(_TRAJECTORY_KEYS)
    summary[_WRIST_KEY] = _wrist_acceleration_shorter(traj)
    summary.update(dict(kinematics_summary(traj)))
    return {k: _jsonable(v) for k, v in summary.items()}


def _wrist_acceleration_shorter(traj: Any, n: int = 501) -> bool:
    """Whether the wrist speed peaks before half the movement time (``n`` samples), as in
    :func:`trajectory_measures`."""
    from prehension.model import Arm

    t, q = traj.sample(n)
    wrist_speed = _wrist_speed(Arm.load().planar(q), t)
    return bool(t[int(np.argmax(wrist_speed))] < 0.5 * t[-1])


def _wrist_speed(pts: Any, t: NDArray[np.float64]) -> NDArray[np.float64]:
    """The wrist's speed [m/s] along sampled planar points at times ``t`` [s]."""
    return np.asarray(np.linalg.norm(np.gradient(pts.wrist, t, axis=0), axis=-1))


def _physics(scene: Any, traj: Any) -> dict[str, Any]:
    """Replay ``traj`` in MuJoCo; the physical criteria (object push, grip, slip, tracking)
    as ``physics_*`` keys."""
    from prehension import measures
    from prehension.simulate import replay

    record = replay(scene, traj)
    crit = measures.summary(record)["physics"]
    return {f"physics_{k}": _jsonable(v) for k, v in dict(crit).items()}


def trajectory_measures(traj: Any, n: int = 501) -> dict[str, Any]:
    """Aperture, wrist speed and reversal measures of a planned trajectory (Fig. 4).

    Args:
        traj: a :class:`~prehension.movement.Trajectory`.
        n: samples over the movement.

    Returns:
        ``max_aperture_cm``, ``max_aperture_time_pct`` (% of movement time),
        ``final_aperture_cm``, ``index_reverses`` / ``thumb_reverses`` (the index proximal and
        thumb distal joints' velocity changes sign, each side above 2 % of the joint's peak
        speed), ``wrist_peak_speed_time_pct`` and
        ``wrist_acceleration_shorter_than_deceleration`` (wrist speed peaks before 50 %).
    """
    from prehension.model import Arm

    arm = Arm.load()
    t, q = traj.sample(n)
    pts: Any = arm.planar(q)
    aperture = np.linalg.norm(pts.index_pad - pts.thumb_pad, axis=-1)
    wrist_speed = _wrist_speed(pts, t)
    qd = traj.velocity(t)
    i_max = int(np.argmax(aperture))
    i_peak = int(np.argmax(wrist_speed))
    return {
        "max_aperture_cm": float(100 * aperture[i_max]),
        "max_aperture_time_pct": float(100 * t[i_max] / t[-1]),
        "final_aperture_cm": float(100 * aperture[-1]),
        "index_reverses": _reverses(qd[:, 5]),
        "thumb_reverses": _reverses(qd[:, 8]),
        "wrist_peak_speed_time_pct": float(100 * t[i_peak] / t[-1]),
        "wrist_acceleration_shorter_than_deceleration": bool(t[i_peak] < 0.5 * t[-1]),
    }


def _reverses(vel: NDArray[np.float64], frac: float = 0.02) -> bool:
    peak = float(np.max(np.abs(vel)))
    if peak <= 0:
        return False
    big = vel[np.abs(vel) > frac * peak]
    return bool(np.any(big > 0) and np.any(big < 0))
