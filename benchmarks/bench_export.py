"""Export-chain benchmark: decode -> solid -> mounts -> checks -> all files -> validation.

Run: ``python benchmarks/bench_export.py [--robots 20] [--seed 0]``. Prints the median and
max time of the whole chain per robot and of its stages (target: median <= 250 ms), and the
chain's CPU time (this process's), which other work on a shared machine inflates less.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from are_design import Catalogue, build, decode, random_genome
from are_design.printability import blocked_corridors, report
from exports.bundle import export_bundle


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    catalogue = Catalogue.default()
    stages: dict[str, list[float]] = {"decode": [], "build (solid, mounts, parts)": [],
                                      "checks": [], "whole chain (bundle)": [],
                                      "whole chain, CPU time": []}
    printable = 0
    with tempfile.TemporaryDirectory() as tmp:
        export_bundle(decode(random_genome(np.random.default_rng(10**6))), Path(tmp) / "warm",
                      catalogue=catalogue)  # imports and caches, not timed
        done = 0
        while done < args.robots:
            genome = random_genome(rng)
            t0, c0 = time.perf_counter(), time.process_time()
            design = decode(genome)
            t1, c1 = time.perf_counter(), time.process_time()
            if not design.viable:
                continue
            model = build(design, catalogue=catalogue)
            t2 = time.perf_counter()
            verdict = report(model, blocked_corridors=len(blocked_corridors(
                design, catalogue=catalogue)))
            t3, c3 = time.perf_counter(), time.process_time()
            export_bundle(design, Path(tmp) / f"robot{done}", genome=genome, catalogue=catalogue)
            t4, c4 = time.perf_counter(), time.process_time()
            stages["decode"].append(t1 - t0)
            stages["build (solid, mounts, parts)"].append(t2 - t1)
            stages["checks"].append(t3 - t2)
            stages["whole chain (bundle)"].append((t1 - t0) + (t4 - t3))
            stages["whole chain, CPU time"].append((c1 - c0) + (c4 - c3))
            printable += verdict.printable
            done += 1
    print(f"robots: {args.robots} random viable designs (seed {args.seed})")
    for name, values in stages.items():
        ms = np.array(values) * 1000
        print(f"  {name:<30} median {np.median(ms):7.1f} ms   max {ms.max():7.1f} ms")
    print(f"printable on the default printer: {printable} of {args.robots}")
    print("target: whole chain median <= 250 ms")


if __name__ == "__main__":
    main()
