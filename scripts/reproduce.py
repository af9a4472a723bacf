#!/usr/bin/env python
"""Reproduce a result of the article (SPEC section 5): writes NAME.png and NAME.json.

Usage::

    MUJOCO_GL=egl python scripts/reproduce.py fig4
    python scripts/reproduce.py table2 --n 600 --workers 2 --seed 0
    python scripts/reproduce.py table2 --dask tcp://scheduler:8786
    python scripts/reproduce.py all            # every result, then docs/reproduction.md
    python scripts/reproduce.py experiment --levels 1.0 --distances 0.3   # a reduced grid

A sweep's rows go to ``OUT/NAME.jsonl`` as they finish; run the same command again to
resume an interrupted sweep.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from prehension.errors import InvalidInputError
from prehension.reproduction import RESULTS, RunOptions, reproduce


def _floats(text: str) -> tuple[float, ...]:
    """A comma-separated list of numbers."""
    try:
        return tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas: {text}") from exc


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("name", choices=[*RESULTS, "all"])
    parser.add_argument("--out", type=Path, default=Path("renders/reproduction"))
    parser.add_argument("--n", type=int, default=None, help="grasps per condition")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=None, help="default: all cores")
    parser.add_argument("--dask", default=None, metavar="ADDRESS", help="Dask scheduler")
    parser.add_argument("--physics", action="store_true", help="replay each grasp in MuJoCo")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument(
        "--levels", type=_floats, default=(0.5, 1.0, 1.5), help="experiment expense levels"
    )
    parser.add_argument(
        "--distances", type=_floats, default=(0.20, 0.30, 0.40), help="experiment distances [m]"
    )
    parser.add_argument(
        "--doc", type=Path, default=Path("docs/reproduction.md"), help="where `all` writes"
    )
    args = parser.parse_args(argv)
    opts = RunOptions(
        out=args.out,
        n=args.n,
        seed=args.seed,
        workers=args.workers,
        dask=args.dask,
        physics=args.physics,
        progress=not args.no_progress,
        levels=args.levels,
        distances=args.distances,
        doc=args.doc,
    )
    try:
        results = reproduce(args.name, opts)
    except InvalidInputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.name == "all":
        print(f"doc: {opts.doc}")
    for name in results:
        print(f"{name}: {opts.out / (name + '.json')} {opts.out / (name + '.png')}")
    summary = {
        k: {kk: vv for kk, vv in v.items() if not isinstance(vv, (dict, list))}
        for k, v in results.items()
    }
    print(json.dumps(summary, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
