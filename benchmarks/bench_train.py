"""Downstream training cost: wall time per candidate evaluation on each task (default
durations, serial, one core), and evaluations per second of a training on N workers.

    python benchmarks/bench_train.py [--designs 3] [--evaluations 3] [--workers 2]
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from are_design import Genome, decode
from are_evo.training import (
    DOWNSTREAM_TASKS,
    TrainJob,
    controller_size,
    evaluate_controller,
    train,
)


def viable_designs(count: int, seed: int) -> list[str]:
    """The first ``count`` viable random designs of a seed, as JSON."""
    rng = np.random.default_rng(seed)
    found = []
    while len(found) < count:
        design = decode(Genome.random(rng))
        if design.viable:
            found.append(design.to_json())
    return found


def per_task(designs: list[str], evaluations: int) -> None:
    rng = np.random.default_rng(1)
    print(f"(a) one evaluation (random Elman controller, the task's duration), serial; "
          f"{len(designs)} designs x {evaluations} evaluations each, after one warm-up")
    for task in DOWNSTREAM_TASKS:
        walls, statuses = [], {}
        for design in designs:
            n_params = controller_size(design, task)[2]
            evaluate_controller(design, rng.uniform(-1, 1, n_params).tolist(), task=task,
                                duration=None, seed=0)  # builds and caches the scene
            for seed in range(evaluations):
                result = evaluate_controller(design, rng.uniform(-1, 1, n_params).tolist(),
                                             task=task, duration=None, seed=seed)
                walls.append(result["wall_time_s"])
                statuses[result["status"]] = statuses.get(result["status"], 0) + 1
        print(f"  {task:<10} median {np.median(walls):6.3f} s, max {max(walls):6.3f} s "
              f"per evaluation; statuses {statuses}")


def throughput(design: str, workers: int, budget: int) -> None:
    print(f"(b) a training of 2 jobs (locomotion, push; budget {budget}, population 10, "
          "default durations): evaluations per second")
    jobs = [TrainJob("bench", "locomotion", design), TrainJob("bench", "push", design)]
    for executor, count in (("serial", 1), ("process", workers)):
        with tempfile.TemporaryDirectory() as tmp:
            started = time.perf_counter()
            results = train(tmp, jobs, executor=executor, workers=count, budget=budget,
                            population=10, seed=0)
            elapsed = time.perf_counter() - started
        done = sum(r.evaluations for r in results)
        print(f"  {executor:<8} {count} worker(s): {done} evaluations in {elapsed:6.1f} s = "
              f"{done / elapsed:5.2f} evaluations/s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=3)
    parser.add_argument("--evaluations", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--budget", type=int, default=20)
    args = parser.parse_args()
    designs = viable_designs(args.designs, seed=0)
    per_task(designs, args.evaluations)
    throughput(designs[0], args.workers, args.budget)
    print("paper budget: 10000 evaluations per robot and task, 3 robots x 4 tasks per run")


if __name__ == "__main__":
    main()
