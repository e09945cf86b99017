"""Run a small MEHK experiment on this machine's cores and export the best robots.

    python examples/04_local_experiment.py [--budget 200] [--workers 2] [-o DIR]

Morpho-evolution with the homeokinetic controller (MEHK) on the exploration task, on a
local pool of worker processes (one per core by default). Every evaluation goes to the
run database DIR/run/run.db (SQLite: `are runs DIR/run` reads it, also while the run
goes on). Stopped in any way (Ctrl-C, kill, power cut), the same command continues it
where it stopped. Then the fittest designs are exported as bundles in DIR/best/.
The defaults (200 evaluations of 300 s episodes, population 20) take 2 to 4 minutes on
2 cores; the paper's run is RunConfig() (10000 evaluations of 1200 s, population 100).

Example 05 runs the same experiment on a Ray cluster with this file's functions.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from are_evo.evolution import RunConfig, RunProgress, evolve, export_best
from are_evo.executors import Executor, executor_name, make_executor


def run(run_dir: Path, config: RunConfig, executor: Executor) -> None:
    """Run the evolution in ``run_dir`` to the end of its budget, or resume it there
    (with the configuration it was started with: naming it again also trusts its task),
    printing every tenth of the budget."""
    resume = (run_dir / "run.db").exists()
    every = max(1, config.budget // 10)

    def progress(state: RunProgress) -> None:
        if state.last is None:  # the session starts
            if resume:
                print(f"resuming {run_dir} at {state.counted}/{state.budget} counted "
                      "evaluations")
            if not state.done:
                print(f"evolving: {state.config.method}, budget {state.budget}, population "
                      f"{state.config.population}, {state.config.duration:g} s episodes, on "
                      f"{state.workers} {executor_name(executor)} worker(s)", flush=True)
        elif state.last[2] and (state.counted % every == 0 or state.done):
            print(f"  {state.counted}/{state.budget} counted ({state.evaluated} evaluated), "
                  f"best fitness {state.best:.4f}", flush=True)

    summary = evolve(run_dir, config, executor=executor, resume=resume, on_record=progress)
    print(f"finished: {summary.counted} counted evaluations, best fitness "
          f"{summary.best.fitness:.4f}")


def export(run_dir: Path, out: Path, n: int) -> None:
    """Export the ``n`` fittest designs of a run as bundles ``out/<rank>_id<id>/``."""
    for rank, (row, bundle) in enumerate(export_best(run_dir, out, n, overwrite=True), 1):
        verdict = "printable" if bundle.report.printable else "NOT printable"
        print(f"{rank}. evaluation {row.id}: fitness {row.fitness:.4f} -> "
              f"{bundle.directory}/ ({verdict})")


def parser(name: str, doc: str) -> argparse.ArgumentParser:
    """The options of examples 04 and 05 (``name``: the default output directory)."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument("--budget", type=int, default=200, help="counted evaluations (default 200)")
    p.add_argument("--population", type=int, default=20, help="population (default 20)")
    p.add_argument("--duration", type=float, default=300.0,
                   help="simulated seconds per evaluation (default 300)")
    p.add_argument("--seed", type=int, default=0, help="the run's seed (default 0)")
    p.add_argument("--workers", type=int, help="evaluations at once (default: every core)")
    p.add_argument("-n", "--best", type=int, default=3, help="robots to export (default 3)")
    p.add_argument("-o", "--output", type=Path, default=Path(name),
                   help=f"output directory (default ./{name})")
    p.add_argument("--quick", action="store_true",
                   help="4 evaluations of 5 s episodes, population 2, 1 robot exported")
    return p


def settings(args: argparse.Namespace) -> tuple[RunConfig, int]:
    """The run's configuration and how many robots to export, --quick applied."""
    if args.quick:
        return RunConfig(method="mehk", budget=4, population=2, duration=5.0,
                         seed=args.seed), 1
    return RunConfig(method="mehk", budget=args.budget, population=args.population,
                     duration=args.duration, seed=args.seed), args.best


def main(argv: list[str] | None = None) -> int:
    args = parser("04_local_experiment", __doc__).parse_args(argv)
    config, n_best = settings(args)
    run_dir = args.output / "run"
    try:
        with make_executor("process", args.workers) as executor:
            run(run_dir, config, executor)
    except KeyboardInterrupt:
        print(f"interrupted; run the same command again to continue {run_dir}",
              file=sys.stderr)
        return 130
    print(f"run database: {run_dir / 'run.db'} (see `are runs {run_dir}`)")
    export(run_dir, args.output / "best", n_best)
    return 0


if __name__ == "__main__":
    sys.exit(main())
