"""Downstream training cost: wall time per candidate evaluation on each task (default
durations, serial, one core), evaluations per second of a training on N workers, and
the projected cost of the paper's whole protocol (``are campaign`` at full size).

    python benchmarks/bench_train.py [--designs 50] [--evaluations 1] [--workers 2]
        [--spent-share S]

Each wall time is printed as its median, mean, 90th percentile and max. The projection
multiplies the mean wall time of one evaluation (one core: a run's throughput is set by
the mean, not the median) by the
paper's counts: per run 10000 evolution evaluations of 1200 s (MEHK) and 10000 NCMA-ES
evaluations for each of 3 picks x 4 tasks; 30 replicates x 2 methods. NCMA-ES's stop
rules end a job before its budget: ``--spent-share S`` (the share of the budget they
spend, which ``bench_stop_rules.py`` measures) scales the training's evaluations; the
default 1 projects every job to its whole budget. It prints CPU hours and the wall time
on C cores assuming perfect scaling (``bench_evolve.py`` measures the real scaling:
about 2.2x on 2 workers, so this is close).
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np
from _timing import wall_line

from are_design import Genome, decode
from are_evo.evaluation import evaluate
from are_evo.ncmaes import StopRules
from are_evo.training import (
    DOWNSTREAM_TASKS,
    TrainJob,
    controller_size,
    evaluate_controller,
    train,
)


def viable_genomes(count: int, seed: int) -> list[Genome]:
    """The first ``count`` random genomes of a seed whose designs are viable."""
    rng = np.random.default_rng(seed)
    found = []
    while len(found) < count:
        genome = Genome.random(rng)
        if decode(genome).viable:
            found.append(genome)
    return found


def per_task(designs: list[str], evaluations: int) -> dict[str, float]:
    """Print the wall times of one evaluation per downstream task; return their means (s)."""
    means = {}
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
        means[task] = float(np.mean(walls))
        print(f"  {task:<10} {wall_line(walls)} per evaluation; statuses {statuses}")
    return means


def evolution_evaluation(genomes: list[str]) -> float:
    """Print the wall times of one MEHK evaluation of 1200 s; return their mean (s)."""
    walls = [evaluate(g, method="mehk", duration=1200.0, seed=k)["wall_time_s"]
             for k, g in enumerate(genomes)]
    print(f"(c) one MEHK evolution evaluation (1200 s explore), serial; {len(walls)} "
          f"designs: {wall_line(walls)}")
    return float(np.mean(walls))


def projection(evolve_s: float, train_s: dict[str, float], spent_share: float) -> None:
    per_run_evolve = 10000 * evolve_s / 3600
    per_run_train = 10000 * spent_share * 3 * sum(train_s.values()) / 3600
    runs = 30 * 2
    total = runs * (per_run_evolve + per_run_train)
    spent = "" if spent_share == 1 else f" x a spent share of {spent_share:g}"
    print("(d) the paper's protocol at full size (30 replicates x 2 methods; mean "
          "evaluation times):")
    print(f"  per run: evolution {per_run_evolve:6.1f} CPU h, downstream training "
          f"{per_run_train:6.1f} CPU h (3 picks x 4 tasks x 10000 evaluations{spent})")
    print(f"  whole campaign: {total:7.0f} CPU h = "
          + ", ".join(f"{total / cores:6.1f} h on {cores} cores"
                      for cores in (2, 64, 256)))


def throughput(design: str, workers: int, budget: int) -> None:
    print(f"(b) a training of 2 jobs (locomotion, push; budget {budget}, population 10, "
          "default durations, the stop rules off): evaluations per second")
    jobs = [TrainJob("bench", "locomotion", design), TrainJob("bench", "push", design)]
    for executor, count in (("serial", 1), ("process", workers)):
        with tempfile.TemporaryDirectory() as tmp:
            started = time.perf_counter()
            results = train(tmp, jobs, executor=executor, workers=count, budget=budget,
                            population=10, seed=0, **StopRules.off().stop_rules())
            elapsed = time.perf_counter() - started
        done = sum(r.evaluations for r in results)
        print(f"  {executor:<8} {count} worker(s): {done} evaluations in {elapsed:6.1f} s = "
              f"{done / elapsed:5.2f} evaluations/s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=50)
    parser.add_argument("--evaluations", type=int, default=1)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--budget", type=int, default=20)
    parser.add_argument("--spent-share", type=float, default=1.0,
                        help="share of each NCMA-ES job's budget spent (bench_stop_rules.py; "
                             "default 1: all of it)")
    args = parser.parse_args()
    if not 0 < args.spent_share <= 1:
        parser.error(f"--spent-share {args.spent_share}: expected a share in (0, 1]")
    designs = [decode(g).to_json() for g in viable_genomes(args.designs, seed=0)]
    train_s = per_task(designs, args.evaluations)
    throughput(designs[0], args.workers, args.budget)
    genomes = [g.to_json() for g in viable_genomes(args.designs, seed=2)]
    projection(evolution_evaluation(genomes), train_s, args.spent_share)


if __name__ == "__main__":
    main()
