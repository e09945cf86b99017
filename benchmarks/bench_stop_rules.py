"""The share of the NCMA-ES budget that ARE's stop rules spend: the same jobs trained with
the rules on (ARE's values) and off (every job to its budget), on a reduced setting.

    python benchmarks/bench_stop_rules.py [--designs 2] [--tasks locomotion,push]
        [--budget 1200] [--population 6] [--max-population 10] [--duration 20]
        [--workers 2]

The jobs are the first viable random designs of seed 0 (those of ``bench_train.py``) on
each task. The rules act in generations (a stagnation window of 20, one IPOP restart
from the paper's population 50 to the maximum 80), so the reduced setting keeps the
paper's numbers of generations and shrinks the populations: the default budget is 200
generations of the first population, as 10000 is of 50, and the maximum population is
1.6 times the first, as 80 is of 50. Shorter episodes than the tasks' change what the
robots do, so the share measured here is that setting's, not the paper's.

It prints each job's restarts, stopping rule, generation, evaluations and best score
with the rules on, its best score with them off, and the share of the budget spent in
all.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from bench_train import viable_genomes

from are_design import decode
from are_evo.downstream import StopRules, train
from are_evo.downstream._train_database import (
    DOWNSTREAM_TASKS,
    FILENAME,
    TrainConfig,
    TrainDatabase,
    TrainJob,
)


def trained(jobs: list[TrainJob], rules: StopRules, args: argparse.Namespace
            ) -> tuple[list, dict[int, str], float]:
    """Train the jobs in a temporary directory: the results, each job's restarts (as
    ``GENERATION RULE`` words) and the wall time."""
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        config = TrainConfig(budget=args.budget, population=args.population,
                             duration=args.duration, seed=0, **rules.stop_rules())
        results = train(tmp, jobs, config, executor="process", workers=args.workers)
        elapsed = time.perf_counter() - started
        restarts: dict[int, list[str]] = {}
        with TrainDatabase.open(Path(tmp) / FILENAME, readonly=True) as database:
            for row in database.query("SELECT job_id, generation, rule FROM generation "
                                      "WHERE restarted = 1 ORDER BY job_id, generation"):
                restarts.setdefault(row["job_id"], []).append(
                    f"{row['generation']} {row['rule']}")
        return results, {i: ", ".join(r) for i, r in restarts.items()}, elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=2)
    parser.add_argument("--tasks", default="locomotion,push")
    parser.add_argument("--budget", type=int, default=1200)
    parser.add_argument("--population", type=int, default=6)
    parser.add_argument("--max-population", type=int, default=10)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    tasks = [t for t in args.tasks.split(",") if t]
    assert set(tasks) <= set(DOWNSTREAM_TASKS), tasks
    designs = [decode(g).to_json() for g in viable_genomes(args.designs, seed=0)]
    jobs = [TrainJob(f"design{d}", task, design) for d, design in enumerate(designs)
            for task in tasks]
    on = StopRules(max_population=args.max_population)
    print(f"{len(jobs)} jobs ({args.designs} designs x {', '.join(tasks)}): budget "
          f"{args.budget}, population {args.population}, {args.duration:g} s episodes, "
          f"{args.workers} workers")
    print("rules on:  " + ", ".join(f"{k} {v}" for k, v in on.stop_rules().items()))
    with_rules, restarts, on_s = trained(jobs, on, args)
    without, _, off_s = trained(jobs, StopRules.off(), args)
    print(f"  {'job':<18} {'restarts (generation, rule)':<28} {'stop rule':<10} "
          f"{'generation':>10} {'evaluations':>11} {'best on':>8} {'best off':>8}")
    for a, b in zip(with_rules, without, strict=True):
        print(f"  {a.job.robot + '/' + a.job.task:<18} {restarts.get(a.id, '-'):<28} "
              f"{a.stop_rule:<10} {a.stop_generation:>10} {a.evaluations:>11} "
              f"{a.best_score:>8.4f} {b.best_score:>8.4f}")
    budget = args.budget * len(jobs)
    spent = sum(r.evaluations for r in with_rules)
    for task in tasks:
        mine = [r.evaluations for r in with_rules if r.job.task == task]
        share = sum(mine) / (args.budget * len(mine))
        print(f"  {task:<10} share of the budget spent: {share:.3f}")
    episodes_on = sum(r.wall_time_s for r in with_rules)
    episodes_off = sum(r.wall_time_s for r in without)
    print(f"rules on:  {spent} of {budget} evaluations = {spent / budget:.3f} of the budget; "
          f"episodes {episodes_on:.0f} s, wall {on_s:.0f} s")
    print(f"rules off: {sum(r.evaluations for r in without)} of {budget} evaluations; "
          f"episodes {episodes_off:.0f} s, wall {off_s:.0f} s")
    print(f"episode time with the rules on / off: {episodes_on / episodes_off:.3f}")


if __name__ == "__main__":
    main()
