"""Regenerate the small PNGs the README shows: the time-lapse still and the kinematic plots.

Plans the default grasp (SPEC section 2 start posture, the 5 cm cylinder that needs a detour)
with a seeded planner, replays it in physics and writes ``docs/img/grasp_still.png`` and
``docs/img/grasp_kinematics.png``.  Run from the repository root::

    MUJOCO_GL=egl .venv/bin/python scripts/make_doc_images.py [--out docs/img] [--seed 0]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from prehension.plots import kinematic_plots
from prehension.render import RenderSettings, timelapse_still
from prehension.scene import compose, default_scene_spec


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/img"), help="output folder")
    parser.add_argument("--seed", type=int, default=0, help="seed of the planner's generator")
    parser.add_argument("--width", type=int, default=480, help="still width [px], even")
    parser.add_argument("--height", type=int, default=360, help="still height [px], even")
    args = parser.parse_args(argv)

    from prehension.planner import Planner
    from prehension.simulate import replay

    scene = compose(default_scene_spec())
    plan = Planner(rng=np.random.default_rng(args.seed)).plan(scene)
    record = replay(scene, plan.trajectory)
    settings = RenderSettings(
        width=args.width, height=args.height, camera="top", shadows=True, samples=8
    )
    still = timelapse_still(scene, record, args.out / "grasp_still.png", settings)
    plots = kinematic_plots(record, args.out / "grasp_kinematics.png", size=(8.0, 6.0), dpi=80)
    print(f"still: {still}\nplots: {plots}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
