#!/usr/bin/env python3
"""Batched MuJoCo routes for the checker's clearance queries, against its Python loop.

    MUJOCO_GL=egl python scripts/batch_routes.py [--scene fig11|clutter] [--seeds 3]
        [--batches 8 32 128 512] [--repeats 7]

Whether a batch inside MuJoCo, on one thread or two, beats the checker's loop of
``mj_kinematics`` + ``mj_collision`` per posture. The postures are the ones the planner asks
about (every posture of ``--seeds`` plans on the scene). The batched route is
``mujoco.rollout`` over a copy of the checker's model (the same margins, collision bits and
capsule stand-ins) with one contact sensor over every contact (``found`` and ``dist``,
reduced to the smallest distance), ``nstep=1``, gravity, actuation, springs, dampers,
limits, equality and friction loss off; collisions stay on (MuJoCo skips them with the
constraints off). It prints whether the sensor's values equal the checker's clearances bit
for bit and whether two threads give the same values as one, then microseconds per posture
(best of ``--repeats``) for the loop, ``rollout.rollout`` on one thread, a persistent
``rollout.Rollout`` pool with one and with two threads (arguments unchecked), and a
persistent ``mujoco.batch.Batch`` (MuJoCo 4) of the batch's size whose ``forward`` stops
after the position stage (kinematics, collisions, position sensors: no step), with one and
with two threads, per batch size. Wall times: compare within one run, on a quiet machine.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from mujoco import rollout  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

import prehension.collision as collision  # noqa: E402
from benchmark import clutter_scene  # noqa: E402
from prehension import cli  # noqa: E402
from prehension.collision import CollisionChecker  # noqa: E402
from prehension.planner import Planner, PlannerParams  # noqa: E402
from prehension.scene import Cylinder, compose, compose_spec  # noqa: E402

#: The checker model's fields that the sensor model takes over (the same geometry).
_GEOM_FIELDS = (
    "geom_margin",
    "geom_gap",
    "geom_contype",
    "geom_conaffinity",
    "geom_type",
    "geom_size",
    "geom_pos",
    "geom_quat",
    "geom_rbound",
    "geom_aabb",
)


def scene_named(name: str) -> Any:
    if name == "clutter":
        return clutter_scene()
    return compose(
        Cylinder(pos=(0.0, 0.5), diameter=0.04), [Cylinder(pos=(-0.04, 0.40), diameter=0.024)]
    )


def asked_postures(scene: Any, checker: CollisionChecker, seeds: int) -> np.ndarray:
    """Every full ``qpos`` that plans on ``scene`` hand to ``mj_collision`` on the checker's
    model (the hand's own model copy left out)."""
    seen: list[np.ndarray] = []
    real = collision._collision

    def recording(m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if m is checker.model:
            seen.append(d.qpos.copy())
        real(m, d)

    collision._collision = recording
    try:
        for seed in range(seeds):
            Planner(PlannerParams(), rng=np.random.default_rng(seed)).plan(scene)
    finally:
        collision._collision = real
    return np.array(seen)


def sensor_model(scene: Any, checker: CollisionChecker) -> mujoco.MjModel:
    """The checker's model with one contact sensor (found, dist; the least distance) and
    everything but positions and collisions off."""
    spec = compose_spec(scene.spec)[0]
    # intprm: data bits found (1) | dist (8), reduce 1 (mindist), one contact.
    spec.add_sensor(type=mujoco.mjtSensor.mjSENS_CONTACT, intprm=[1 | 8, 1, 1])
    m = spec.compile()
    if m.ngeom != checker.model.ngeom or m.nq != checker.model.nq:
        raise RuntimeError("the sensor model does not match the checker's")
    for name in _GEOM_FIELDS:
        getattr(m, name)[:] = getattr(checker.model, name)
    off = mujoco.mjtDisableBit
    m.opt.disableflags = int(checker.model.opt.disableflags) | int(
        off.mjDSBL_GRAVITY
        | off.mjDSBL_ACTUATION
        | off.mjDSBL_SPRING
        | off.mjDSBL_DAMPER
        | off.mjDSBL_LIMIT
        | off.mjDSBL_EQUALITY
        | off.mjDSBL_FRICTIONLOSS
        | off.mjDSBL_WARMSTART
        | off.mjDSBL_CLAMPCTRL
    )
    # (The contacts still enter the constraint solver: frictionless and one iteration.)
    m.geom_condim[:] = 1
    m.opt.iterations = m.opt.ls_iterations = 1
    return m


def best(f: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv: Sequence[str] | None = None) -> int:
    ap = cli.Parser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", choices=("fig11", "clutter"), default="fig11")
    ap.add_argument("--seeds", type=cli.integer(1, 100), default=3, help="plans asked")
    ap.add_argument("--batches", type=cli.integer(1, 100_000), nargs="+", default=[8, 32, 128, 512])
    ap.add_argument("--repeats", type=cli.integer(1, 1000), default=7, help="best of")
    args = ap.parse_args(argv)
    scene = scene_named(args.scene)
    checker = CollisionChecker(scene)
    m, d = checker.model, checker.data
    postures = asked_postures(scene, checker, args.seeds)
    margin = checker.margin

    def loop(qs: np.ndarray) -> list[float]:
        out = []
        for q in qs:
            d.qpos[:] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_collision(m, d)
            near = d.contact.dist.tolist()
            out.append(min(near) if near else margin)
        return out

    sm = sensor_model(scene, checker)
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS.value
    nstate = mujoco.mj_stateSize(sm, full)
    datas = [mujoco.MjData(sm) for _ in range(2)]
    template = np.empty(nstate)
    datas[0].qpos[:] = d.qpos
    mujoco.mj_getState(sm, datas[0], template, full)

    def states(qs: np.ndarray) -> np.ndarray:
        s = np.tile(template, (len(qs), 1))
        s[:, 1 : 1 + sm.nq] = qs  # (the state's time, then qpos)
        return s

    def sensed(sensordata: np.ndarray) -> np.ndarray:
        return np.where(sensordata[:, 0, 0] > 0, sensordata[:, 0, 1], margin)

    want = np.array(loop(postures))
    _, one = rollout.rollout(sm, datas[0], states(postures), nstep=1)
    _, two = rollout.rollout(sm, datas, states(postures), nstep=1)
    print(f"{args.scene}: {len(postures)} postures the planner asks about")
    print(f"rollout's contact sensor == checker, bit for bit: {np.array_equal(sensed(one), want)}")
    print(f"rollout, two threads == one: {bool(np.array_equal(one, two))}")
    try:
        import mujoco.batch as batch
    except ImportError:  # (MuJoCo before 4)
        batch = None
    position = mujoco.mjtStage.mjSTAGE_POS.value

    def batched(qs: np.ndarray, nthread: int) -> Callable[[], np.ndarray]:
        sims = batch.Batch(sm, len(qs), nthread=nthread, persistent=True)
        qpos, sensordata = sims.bind("qpos"), sims.bind("sensordata")

        def run() -> np.ndarray:
            qpos[:] = qs
            sims.forward(stage=position)
            return np.where(sensordata[:, 0] > 0, sensordata[:, 1], margin)

        return run

    if batch is not None:
        for k in (1, 2):
            same = np.array_equal(batched(postures, k)(), want)
            print(f"mujoco.batch forward (position stage), {k} thread(s) == checker: {same}")
    pools = {1: rollout.Rollout(nthread=0), 2: rollout.Rollout(nthread=2)}
    ctrl_spec = mujoco.mjtState.mjSTATE_CTRL.value
    rng = np.random.default_rng(0)
    heads = ("loop", "rollout", "pool 1", "pool 2", "batch 1", "batch 2")
    print(f"{'batch':>6s} " + " ".join(f"{h:>8s}" for h in heads) + "  us/posture")

    def timings(qs: np.ndarray) -> tuple[float, ...]:
        b = len(qs)
        s = states(qs)
        ctrl = np.zeros((b, 1, sm.nu))
        st, sd = np.empty((b, 1, nstate)), np.empty((b, 1, sm.nsensordata))
        rounds = max(1, 512 // b)

        def us(f: Callable[[], object]) -> float:
            return best(lambda: [f() for _ in range(rounds)], args.repeats) / (rounds * b) * 1e6

        def pooled(k: int) -> Callable[[], object]:
            pool, ds = pools[k].rollout_, datas[:k]
            return lambda: pool.rollout([sm] * b, ds, 1, ctrl_spec, s, None, ctrl, st, sd, None)

        return (
            us(lambda: loop(qs)),
            us(lambda: rollout.rollout(sm, datas[0], s, nstep=1)),
            us(pooled(1)),
            us(pooled(2)),
            *(us(batched(qs, k)) if batch is not None else float("nan") for k in (1, 2)),
        )

    for b in args.batches:
        qs = postures[rng.choice(len(postures), size=b, replace=len(postures) < b)]
        print(f"{b:6d} " + " ".join(f"{x:8.2f}" for x in timings(qs)))
    for pool in pools.values():
        pool.close()
    print(f"load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} cores")
    return cli.EXIT_OK


if __name__ == "__main__":
    sys.exit(cli.run(main))
