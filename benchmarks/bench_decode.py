"""Decode benchmark: time per genome and what 1000 random genomes give.

The targets are those of docs/method/design-space.md ("What random genomes must give").

Run: ``python benchmarks/bench_decode.py [--genomes 1000] [--seed 0]``. Prints the median
decode time (repair included), the share of viable and of distinct designs, and the
distributions of voxel counts and of organ counts per type. It also prints the same
shares for the raw random networks (before ``random_genome`` redraws networks that draw
no robot), so the effect of that initialisation rule is visible.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np

import are_design.genome as genome_module
from are_design import ORGAN_TYPES, decode, random_genome
from are_design.variation import random_network


def _shares(designs: list) -> tuple[float, float]:
    viable = float(np.mean([d.viable for d in designs]))
    keys = {(d.voxels.tobytes(), tuple((o.type, o.voxel, o.normal) for o in d.organs))
            for d in designs}
    return viable, len(keys) / len(designs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--genomes", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--p0-scale", type=float, default=genome_module.P0_SCALE,
                        help="try another scale of the activation slope p0")
    args = parser.parse_args()
    genome_module.P0_SCALE = args.p0_scale

    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    genomes = [random_genome(rng) for _ in range(args.genomes)]
    draw_ms = (time.perf_counter() - t0) / args.genomes * 1000
    for g in genomes[:20]:  # warm up caches and imports
        decode(g)
    times, designs = [], []
    for g in genomes:
        t = time.perf_counter()
        designs.append(decode(g))
        times.append(time.perf_counter() - t)
    times_ms = np.array(times) * 1000

    viable, distinct = _shares(designs)
    raw = [decode(random_network(np.random.default_rng([args.seed, k])))
           for k in range(args.genomes)]
    raw_viable, raw_distinct = _shares(raw)

    print(f"genomes:            {args.genomes} (seed {args.seed}, p0 scale {args.p0_scale})")
    print(f"decode time:        median {np.median(times_ms):.2f} ms, p90 "
          f"{np.percentile(times_ms, 90):.2f} ms, max {times_ms.max():.2f} ms per genome "
          f"(target <= 5 ms median)")
    print(f"random_genome:      {draw_ms:.2f} ms per genome (redraws included)")
    print(f"viable:             {viable:.1%} (target >= 80 %)")
    print(f"distinct:           {distinct:.1%} (target >= 95 %)")
    raw_voxels = np.array([d.traits.voxel_count for d in raw])
    print(f"raw networks:       {raw_viable:.1%} viable, {raw_distinct:.1%} distinct, "
          f"{np.mean(raw_voxels == 24):.1%} bare ring, {np.mean(raw_voxels >= 1000):.1%} "
          ">= 1000 voxels (without the redraw rule)")
    voxels = np.array([d.traits.voxel_count for d in designs])
    qs = np.percentile(voxels, [0, 10, 25, 50, 75, 90, 100]).astype(int)
    print("voxel count:        min {} p10 {} p25 {} median {} p75 {} p90 {} max {}".format(*qs))
    edges = [24, 25, 100, 200, 400, 600, 800, 1000, 1057]
    hist, _ = np.histogram(voxels, bins=edges)
    print("  histogram:        " + ", ".join(
        f"[{lo}, {hi}): {n}" for lo, hi, n in zip(edges[:-1], edges[1:], hist, strict=True)))
    print("organs per design:  " + ", ".join(
        f"{k}: {v}" for k, v in sorted(Counter(len(d.organs) for d in designs).items())))
    for organ in ORGAN_TYPES:
        counts = Counter(d.traits.organ_counts[organ] for d in designs)
        mean = np.mean([d.traits.organ_counts[organ] for d in designs])
        print(f"  {organ:<7} mean {mean:.2f}; designs with n: " + ", ".join(
            f"{k}: {v}" for k, v in sorted(counts.items())))
    reasons = Counter(r.rule for d in designs for r in d.rejected)
    print("rejected candidates: " + ", ".join(f"{k} {v}" for k, v in reasons.most_common()))


if __name__ == "__main__":
    main()
