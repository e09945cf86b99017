"""Startup benchmark: the wall time of ``are --help``, ``are runs RUN`` on a small run and
``are CMD --help`` of the commands that simulate, export and draw.

Run: ``python benchmarks/bench_startup.py [--repeats 9] [--against DIR]``. Makes a run of
four evaluations (one-second episodes, serial) in a temporary directory, then starts each
command ``--repeats`` times in a fresh interpreter (the ``are`` console script beside
this Python) and prints the best and median wall time (on a shared machine the best is
the steadier), the imports' own total (``python -X importtime``: the top-level imports'
cumulative times, best of 3), how many modules it loaded and which of the heavy libraries.
``--against DIR`` also times the toolkit's sources in DIR (an older checkout, e.g. made
with ``git archive``; put first on ``PYTHONPATH``), interleaved with this checkout's runs
so that both see the same load. The target is docs/performance.md's: well under 0.5 s.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

COMMANDS = (["--help"], ["runs", "run"], ["sim", "--help"], ["evolve", "--help"],
            ["export", "--help"], ["report", "--help"])
HEAVY = ("trimesh", "mujoco", "numba", "scipy", "matplotlib", "pxr")
PROBE = ("import json, sys\n"
         "from are_evo.cli import main\n"
         "main(sys.argv[1:])\n"
         f"print(json.dumps([len(sys.modules), sorted(m for m in {HEAVY!r} "
         "if m in sys.modules)]))\n")
"""``are ARGV`` as the console script runs it, then how many modules it loaded and the
heavy ones among them."""


def console_script() -> list[str]:
    """The ``are`` command of this Python's environment."""
    script = Path(sys.executable).with_name("are")
    return [str(script)] if script.exists() else [sys.executable, "-m", "are_evo.cli"]


def import_seconds(argv: list[str], env: dict[str, str], cwd: Path) -> float:
    """The top-level imports' cumulative time of ``are ARGV`` (``-X importtime``), best of 3."""
    totals = []
    for _ in range(3):
        done = subprocess.run([sys.executable, "-X", "importtime", "-c", PROBE, *argv],
                              cwd=cwd, env=env, capture_output=True, text=True, check=True)
        top = re.findall(r"^import time:\s+\d+ \|\s+(\d+) \| \S", done.stderr, flags=re.M)
        totals.append(sum(int(t) for t in top) / 1e6)
    return min(totals)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9, help="starts per command")
    parser.add_argument("--against", type=Path, metavar="DIR",
                        help="also time the toolkit's sources in DIR")
    args = parser.parse_args()
    from are_evo.evolution import RunConfig, evolve

    trees = {"this checkout": dict(os.environ)}
    if args.against:
        trees[str(args.against)] = dict(os.environ, PYTHONPATH=str(args.against.resolve()))
    with tempfile.TemporaryDirectory() as tmp:
        cwd = Path(tmp)
        evolve(cwd / "run", RunConfig(budget=4, population=4, duration=1.0, seed=3),
               executor="serial")
        print(f"run: 4 evaluations in {cwd / 'run'}; {args.repeats} starts per command")
        for argv in COMMANDS:
            walls: dict[str, list[float]] = {name: [] for name in trees}
            for _ in range(args.repeats):
                for name, env in trees.items():
                    start = time.perf_counter()
                    subprocess.run([*console_script(), *argv], cwd=cwd, env=env,
                                   stdout=subprocess.DEVNULL, check=True)
                    walls[name].append(time.perf_counter() - start)
            for name, env in trees.items():
                loaded = subprocess.run([sys.executable, "-c", PROBE, *argv], cwd=cwd,
                                        env=env, capture_output=True, text=True, check=True)
                modules, heavy = json.loads(loaded.stdout.splitlines()[-1])
                print(f"are {' '.join(argv):<13} {name}: wall best {min(walls[name]):.3f} s, "
                      f"median {np.median(walls[name]):.3f} s; imports "
                      f"{import_seconds(argv, env, cwd):.3f} s; {modules} modules: "
                      f"{', '.join(heavy) or 'none of ' + ', '.join(HEAVY)}")


if __name__ == "__main__":
    main()
