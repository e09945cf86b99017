"""Evolution benchmark: a small MEHK run on the serial executor and on process pools.

Run: ``python benchmarks/bench_evolve.py [--budget 50] [--population 10] [--duration 60]
[--workers 1 2] [--ray] [--seed 0]``; ``--ray`` adds a local Ray with the largest worker
count (the extra ``[ray]``). Each configuration runs the same seeded evolution into a
fresh run database (in a temporary folder) and prints its wall time (from the start to
the last result, the workers' start included), its steady rate (counted evaluations
per minute and per hour from the first counted result to the last), the speed-up of
that rate over the serial executor, the non-viable designs, and the projected wall time
of a paper-sized run (10000 counted evaluations of 1200 s) at the simulated seconds per
wall second of the steady rate. The projection scales this run's evaluations, build
cost included, to 1200 s episodes, so it is on the slow side.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from are_evo.evolution import RunConfig, RunDatabase
from are_evo.evolution._run import drive
from are_evo.executors import make_executor

PAPER_EVALUATIONS = 10000
PAPER_DURATION_S = 1200.0


def timed_run(config: RunConfig, executor_name: str, workers: int | None, folder: Path
              ) -> tuple[float, float, int, int]:
    """Run ``config`` to its end.

    Returns:
        wall seconds from the start (workers starting included), the steady rate in
        counted evaluations per minute (from the first counted result to the last), the
        evaluations told and the non-viable ones among them.
    """
    ame = config.new_loop()
    executor = make_executor(executor_name, workers)
    stamps: list[float] = []

    def on_record(_candidate, _result, counted: bool) -> None:
        if counted:
            stamps.append(time.perf_counter())

    with RunDatabase.create(folder / "run.db", config.to_dict(), ame.state(),
                            executor=executor_name, workers=executor.workers) as database:
        start = time.perf_counter()
        with executor:
            drive(ame, executor, database, config, on_record=on_record)
        elapsed = stamps[-1] - start
        (non_viable,) = database.query(
            "SELECT count(*) FROM evaluation WHERE status = 'non-viable'")[0]
    steady = 60.0 * (len(stamps) - 1) / (stamps[-1] - stamps[0])
    return elapsed, steady, ame.told, non_viable


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=50)
    parser.add_argument("--population", type=int, default=10)
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2],
                        help="process pool sizes to time (default 1 2)")
    parser.add_argument("--ray", action="store_true",
                        help="also time a local Ray with the largest worker count")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    config = RunConfig(method="mehk", budget=args.budget, population=args.population,
                       duration=args.duration, seed=args.seed)
    print(f"MEHK run: budget {config.budget}, population {config.population}, "
          f"{config.duration:g} s episodes, seed {config.seed}")
    runs = [("serial", None)] + [("process", n) for n in args.workers]
    if args.ray:
        runs.append(("ray", max(args.workers)))
    serial_rate = None
    with tempfile.TemporaryDirectory() as tmp:
        for k, (name, workers) in enumerate(runs):
            elapsed, steady, told, non_viable = timed_run(config, name, workers,
                                                          Path(tmp) / str(k))
            serial_rate = serial_rate or steady
            sim_per_wall = steady * config.duration / 60.0
            paper_h = PAPER_EVALUATIONS * PAPER_DURATION_S / sim_per_wall / 3600.0
            label = name if workers is None else f"{name} x{workers}"
            print(f"{label:<11} {elapsed:6.1f} s in all  steady {steady:6.1f} evaluations/min "
                  f"= {60 * steady:6.0f} /h  speed-up {steady / serial_rate:4.2f}  "
                  f"non-viable {non_viable}/{told}  paper-sized run: {paper_h:5.1f} h")

if __name__ == "__main__":
    main()
