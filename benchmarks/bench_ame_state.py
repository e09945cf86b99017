"""The evolution loop's state: its size and cost by population, the numbers behind
``are_evo.evolution._ame.MAX_POPULATION``.

Run: ``python benchmarks/bench_ame_state.py [--sizes 100 1000 10000] [--steps 200]``.
For each population it prints, for a new loop, the time to make it and its first state
(JSON) and that state's size; then, once the population is full (fitness drawn on the
1/64 lattice, as the exploration score is), the state's size per commit and per member,
the time to serialise it, the memory the loop holds (the members' genomes, traced by
``tracemalloc``) and the mean time of one ask and tell.
"""

from __future__ import annotations

import argparse
import gc
import json
import time
import tracemalloc

import numpy as np

from are_evo.evolution import AME


def measure(population: int, steps: int) -> list[str]:
    """The two lines of one population size (see the module)."""
    start = time.perf_counter()
    ame = AME(np.random.default_rng(0), population_size=population, budget=2 * population)
    first = json.dumps(ame.state())
    made = time.perf_counter() - start
    scores = np.random.default_rng(1)
    tracemalloc.start()
    while ame.counted < population:
        candidate = ame.ask()
        ame.tell(candidate, {"status": "ok", "fitness": int(scores.integers(0, 65)) / 64})
    del candidate
    gc.collect()
    held = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    start = time.perf_counter()
    for _ in range(steps):
        candidate = ame.ask()
        ame.tell(candidate, {"status": "ok", "fitness": int(scores.integers(0, 65)) / 64})
    step = (time.perf_counter() - start) / steps
    start = time.perf_counter()
    full = json.dumps(ame.state())
    serialised = time.perf_counter() - start
    return [f"population {population}: new loop and its first state in {made * 1e3:.1f} ms, "
            f"{len(first)} bytes",
            f"  full: state {len(full) / 1e3:.0f} kB a commit ({len(full) / population:.1f} "
            f"bytes a member), serialised in {serialised * 1e3:.1f} ms; genomes held "
            f"{held / 1e6:.0f} MB; ask and tell {step * 1e3:.2f} ms"]


def warm_up() -> None:
    """Draw and mutate a few genomes first, so that what is loaded once (modules, caches)
    is not counted as the population's memory."""
    ame = AME(np.random.default_rng(2), population_size=2, budget=8)
    while not ame.done:
        candidate = ame.ask()
        ame.tell(candidate, {"status": "ok", "fitness": 0.5})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10000])
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args()
    warm_up()
    for population in args.sizes:
        print("\n".join(measure(population, args.steps)), flush=True)


if __name__ == "__main__":
    main()
