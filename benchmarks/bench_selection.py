"""Selection benchmark: the sparsity score of 1000 and 10000 designs.

The target is that of docs/method/downstream.md ("Selection for downstream tasks").

Run: ``python benchmarks/bench_selection.py [--pool 300] [--sizes 1000 10000] [--seed 0]``.
The descriptors are drawn like a run's: ``--pool`` random genomes are decoded, and each
benchmark descriptor is a random pool member whose organs were each moved, with
probability 0.3, to another voxel that some pool design holds an organ on, and retyped
with probability 0.1 (as mutation moves organs about a lineage's chassis), so that some
designs repeat and most are close to others. Prints the time of
:func:`are_evo.downstream.sparsity` (k = 15, every design scored against all the others;
wall and CPU time, the best of ``--repeats``: on a shared machine the CPU time is the
steadier one), the share of distinct descriptors and the median score.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from are_design import decode, random_genome
from are_evo.downstream._selection import descriptor_matrix, sparsity

MOVE, RETYPE = 0.3, 0.1


def draw_descriptors(pool: list[list[tuple[int, int]]], n: int,
                     rng: np.random.Generator) -> list[list[tuple[int, int]]]:
    """``n`` descriptors perturbed from random members of ``pool`` (see the module)."""
    voxels = np.unique([index for d in pool for index, _ in d])
    found = []
    for member in rng.integers(len(pool), size=n):
        cells: dict[int, int] = {}
        for index, code in pool[member]:
            if rng.random() < MOVE:
                index = int(rng.choice(voxels))
            if rng.random() < RETYPE:
                code = int(rng.integers(1, 5))
            cells[index] = code  # a move onto a taken voxel keeps one organ, as decode does
        found.append(sorted(cells.items()))
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pool", type=int, default=300, help="random genomes decoded")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000])
    parser.add_argument("--repeats", type=int, default=3, help="timings per size (best)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    rng = np.random.default_rng(args.seed)
    pool = [d for d in (list(decode(random_genome(rng)).descriptor) for _ in range(args.pool))
            if d]
    sizes = [len(d) for d in pool]
    print(f"pool: {len(pool)} decoded random designs with organs (seed {args.seed}); "
          f"organs per descriptor median {np.median(sizes):g}, max {max(sizes)}")
    sparsity(pool[:50])  # imports and first calls out of the timing
    for n in args.sizes:
        descriptors = draw_descriptors(pool, n, rng)
        times, cpu = [], []
        for _ in range(args.repeats):
            started, started_cpu = time.perf_counter(), time.process_time()
            scores = sparsity(descriptors, k=15)
            times.append(time.perf_counter() - started)
            cpu.append(time.process_time() - started_cpu)
        matrix = descriptor_matrix(descriptors)
        distinct = len({tuple(d) for d in descriptors}) / n
        print(f"{n:>6} designs: sparsity (k 15) wall best {min(times):.3f} s, median "
              f"{float(np.median(times)):.3f} s of {args.repeats} (CPU best {min(cpu):.3f} s); "
              f"{matrix.nnz} non-zeros, {distinct:.1%} distinct; score median "
              f"{float(np.median(scores)):.3f}, max {float(scores.max()):.3f}")
    print("target: 10000 designs in seconds (docs/method/downstream.md)")


if __name__ == "__main__":
    main()
