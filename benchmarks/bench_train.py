"""Downstream training cost: wall time per candidate evaluation on each task (default
durations, serial, one core), evaluations per second of a training on N workers, and
the projected cost of the paper's whole protocol (``are campaign`` at full size).

    python benchmarks/bench_train.py [--designs 50] [--evaluations 1] [--workers 2]
        [--spent-share S] [--tasks T ...] [--json FILE]
    python benchmarks/bench_train.py --from-json AFTER --compare BEFORE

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

``--tasks`` times only (a), on those tasks; ``--json FILE`` writes (a)'s evaluations (task,
design, seed, score, wall time). ``--from-json AFTER --compare BEFORE`` sets two such
files (the same evaluations, before and after a change of the simulation) side by side:
per task the score medians with the Brunner-Munzel p of the difference (the episodes are
chaotic, so they are compared as samples), and the ratio of the mean wall times.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time

import numpy as np
from _compare import check_same, shift
from _timing import wall_line

from are_design import Genome, decode, random_genome
from are_evo.campaign import CampaignConfig
from are_evo.campaign_estimate import project_campaign
from are_evo.downstream import DOWNSTREAM_TASKS, StopRules, TrainConfig, TrainJob, train
from are_evo.downstream._train_evaluation import controller_size, evaluate_controller
from are_evo.evolution import evaluate


def viable_genomes(count: int, seed: int) -> list[Genome]:
    """The first ``count`` random genomes of a seed whose designs are viable."""
    rng = np.random.default_rng(seed)
    found = []
    while len(found) < count:
        genome = random_genome(rng)
        if decode(genome).viable:
            found.append(genome)
    return found


def per_task(designs: list[str], evaluations: int,
             tasks: tuple[str, ...] = DOWNSTREAM_TASKS) -> list[dict]:
    """Print the wall times of one evaluation per task.

    Args:
        designs: the designs' JSON.
        evaluations: random controllers per design and task.
        tasks: the tasks.

    Returns:
        every evaluation's record: task, design (its index), seed, status, score, wall_s.
    """
    records = []
    rng = np.random.default_rng(1)
    print(f"(a) one evaluation (random Elman controller, the task's duration), serial; "
          f"{len(designs)} designs x {evaluations} evaluations each, after one warm-up")
    for task in tasks:
        walls, statuses = [], {}
        for index, design in enumerate(designs):
            n_params = controller_size(design, task)[2]
            evaluate_controller(design, rng.uniform(-1, 1, n_params).tolist(), task=task,
                                duration=None, seed=0)  # builds and caches the scene
            for seed in range(evaluations):
                result = evaluate_controller(design, rng.uniform(-1, 1, n_params).tolist(),
                                             task=task, duration=None, seed=seed)
                walls.append(result["wall_time_s"])
                statuses[result["status"]] = statuses.get(result["status"], 0) + 1
                records.append({"task": task, "design": index, "seed": seed,
                                "status": result["status"], "score": result["score"],
                                "wall_s": result["wall_time_s"]})
        print(f"  {task:<10} {wall_line(walls)} per evaluation; statuses {statuses}")
    return records


def mean_walls(records: list[dict]) -> dict[str, float]:
    """Each task's mean wall time of one evaluation (s), from :func:`per_task`'s records."""
    tasks = dict.fromkeys(r["task"] for r in records)
    return {t: float(np.mean([r["wall_s"] for r in records if r["task"] == t])) for t in tasks}


def comparison(before: list[dict], after: list[dict]) -> list[str]:
    """Lines setting the evaluations ``after`` a change beside the same ones ``before``.

    Args:
        before, after: :func:`per_task`'s records of the same evaluations.

    Returns:
        a heading, then per task the score medians with the Brunner-Munzel p of the
        difference, and the mean wall times with their ratio.

    Raises:
        SystemExit: the files hold other evaluations.
    """
    check_same(before, after, ("task", "design", "seed"), "bench_train")
    lines = ["task score before -> after, medians (Brunner-Munzel p of the difference); mean "
             "wall time per evaluation before -> after"]
    walls_before, walls_after = mean_walls(before), mean_walls(after)
    for task in walls_before:
        a = [r["score"] for r in before if r["task"] == task]
        b = [r["score"] for r in after if r["task"] == task]
        failed = sum(r.get("status", "ok") != "ok" for r in [*before, *after]
                     if r["task"] == task)
        lines.append(f"  {task:<10} ({len(a)}) {shift(a, b, digits=4)}; "
                     f"{walls_before[task]:.3f} s -> {walls_after[task]:.3f} s "
                     f"({walls_after[task] / walls_before[task]:.3f})"
                     + (f"; {failed} evaluations not ok (scored 0)" if failed else ""))
    return lines


def evolution_evaluation(genomes: list[str]) -> float:
    """Print the wall times of one MEHK evaluation of 1200 s; return their mean (s)."""
    walls = [evaluate(g, method="mehk", duration=1200.0, seed=k)["wall_time_s"]
             for k, g in enumerate(genomes)]
    print(f"(c) one MEHK evolution evaluation (1200 s explore), serial; {len(walls)} "
          f"designs: {wall_line(walls)}")
    return float(np.mean(walls))


def projection(evolve_s: float, train_s: dict[str, float], spent_share: float) -> None:
    """Print the paper's protocol's cost (:func:`are_evo.campaign_estimate.project_campaign`
    of the default campaign, every method at MEHK's evaluation time)."""
    config = CampaignConfig()
    estimate = project_campaign(config, dict.fromkeys(config.methods, evolve_s), train_s,
                                spent_share=spent_share)
    per_run_evolve, per_run_train = estimate.evolution["mehk"], estimate.run_training_hours
    total = estimate.cpu_hours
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
            config = TrainConfig(budget=budget, population=10, seed=0,
                                 **StopRules.off().stop_rules())
            results = train(tmp, jobs, config, executor=executor, workers=count)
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
    parser.add_argument("--tasks", nargs="+", choices=DOWNSTREAM_TASKS,
                        help="time only (a), on these tasks")
    parser.add_argument("--json", help="write (a)'s evaluations to this file")
    parser.add_argument("--from-json", help="with --compare: (a)'s evaluations after a change")
    parser.add_argument("--compare", help="with --from-json: the same evaluations before it")
    args = parser.parse_args()
    if not 0 < args.spent_share <= 1:
        parser.error(f"--spent-share {args.spent_share}: expected a share in (0, 1]")
    if bool(args.from_json) != bool(args.compare):
        parser.error("--from-json and --compare go together")
    if args.compare:
        files = {}
        for name in (args.from_json, args.compare):
            try:
                with open(name) as saved:
                    files[name] = json.load(saved)
            except (OSError, ValueError) as exc:
                parser.error(f"{name}: {exc}")
        print("\n".join(comparison(files[args.compare], files[args.from_json])))
        return
    designs = [decode(g).to_json() for g in viable_genomes(args.designs, seed=0)]
    records = per_task(designs, args.evaluations, tuple(args.tasks or DOWNSTREAM_TASKS))
    if args.json:
        with open(args.json, "w") as out:
            json.dump(records, out)
    if args.tasks:
        return
    train_s = mean_walls(records)
    throughput(designs[0], args.workers, args.budget)
    genomes = [g.to_json() for g in viable_genomes(args.designs, seed=2)]
    projection(evolution_evaluation(genomes), train_s, args.spent_share)


if __name__ == "__main__":
    main()
