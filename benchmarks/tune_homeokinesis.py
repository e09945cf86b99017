"""Which homeokinesis settings explore best? (docs/method/homeokinesis.md, "Profiles".)

Run: ``python benchmarks/tune_homeokinesis.py [--designs 12] [--duration 300]``. Runs the
same random viable designs on the exploration task under several settings (the MEHK
preset, variations of it, and the plain Sox defaults) and prints the median and mean
exploration score of each.
"""

from __future__ import annotations

import argparse

import numpy as np

from are_design import build, decode, random_genome
from are_sim import get_task, run_episode
from are_sim.controllers.homeokinesis import MEHK_PROFILE, SOX_DEFAULTS

SETTINGS = {
    "MEHK preset": {},
    "MEHK, eps_c 0.15": {"eps_c": 0.15},
    "MEHK, eps_c 0.3": {"eps_c": 0.3},
    "MEHK, creativity 0": {"creativity": 0.0},
    "Sox defaults": {key: SOX_DEFAULTS[key] for key in MEHK_PROFILE},
    "Sox, eps_c 0.3": {**{key: SOX_DEFAULTS[key] for key in MEHK_PROFILE}, "eps_c": 0.3},
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=12)
    parser.add_argument("--duration", type=float, default=300.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    robots = []
    while len(robots) < args.designs:
        design = decode(random_genome(rng))
        if design.viable:
            robots.append(build(design))
    task = get_task("explore")
    print(f"{args.designs} random viable designs (seed {args.seed}), exploration "
          f"{args.duration:g} s, one episode each (seed 0)")
    for name, options in SETTINGS.items():
        scores = [run_episode(robot, task, "hk", args.duration, seed=0,
                              controller_options=options).score for robot in robots]
        print(f"  {name:<22} median {np.median(scores):.3f}  mean {np.mean(scores):.3f}  "
              f"max {max(scores):.3f}")


if __name__ == "__main__":
    main()
