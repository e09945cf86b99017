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

from are_design import decode
from are_evo import AME, Executor, RunConfig, RunDatabase, drive, make_executor
from exports import export_bundle


def evolve(run_dir: Path, config: RunConfig, executor: Executor, executor_name: str) -> AME:
    """Run the evolution in ``run_dir`` to the end of its budget, or resume it there.

    Args:
        run_dir: the run directory (its database is ``run_dir/run.db``).
        config: the configuration of a new run (a resumed run keeps its own).
        executor: where the evaluations run.
        executor_name: its name, stored in the database (``process``, ``ray``...).

    Returns:
        the loop, finished.
    """
    path = run_dir / "run.db"
    if path.exists():  # a run stopped earlier: its loop as last committed
        database = RunDatabase.open(path)
        config = RunConfig.from_dict(database.run_info().config)
        state = database.state()
        ame = AME.from_state(state, database.genomes(i for i, _ in state["population"]))
        print(f"resuming {run_dir} at {ame.counted}/{ame.budget} counted evaluations")
    else:
        ame = config.new_loop()
        run_dir.mkdir(parents=True, exist_ok=True)
        database = RunDatabase.create(path, config.to_dict(), ame.state(),
                                      executor=executor_name, workers=executor.workers)
    every = max(1, config.budget // 10)

    def progress(_candidate, _result, counted: bool) -> None:
        if counted and (ame.counted % every == 0 or ame.done):
            best = max(ame.population.values())
            print(f"  {ame.counted}/{ame.budget} counted ({ame.told} evaluated), "
                  f"best fitness {best:.4f}", flush=True)

    with database:
        database.set_status("running", executor=executor_name, workers=executor.workers)
        if not ame.done:
            print(f"evolving: {config.method}, budget {config.budget}, population "
                  f"{config.population}, {config.duration:g} s episodes, on "
                  f"{executor.workers} {executor_name} worker(s)", flush=True)
        try:
            drive(ame, executor, database, config, on_record=progress)
        except KeyboardInterrupt:  # every finished evaluation is already committed
            executor.close(abandon=True)
            database.set_status("interrupted")
            raise
        database.set_status("finished")
    return ame


def export_best(run_dir: Path, out: Path, n: int) -> list[Path]:
    """Export the ``n`` fittest designs of a run (counted, episode ``ok``) as bundles.

    Returns:
        the bundle directories, fittest first (``out/<rank>_id<evaluation id>``).
    """
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        rows = database.query("SELECT id, fitness FROM evaluation WHERE status = 'ok' AND "
                              "counted = 1 ORDER BY fitness DESC, id LIMIT ?", (n,))
        genomes = database.genomes(row["id"] for row in rows)
    folders = []
    for rank, row in enumerate(rows, 1):
        genome = genomes[row["id"]]
        bundle = export_bundle(decode(genome), out / f"{rank:02d}_id{row['id']}",
                               genome=genome, overwrite=True)
        verdict = "printable" if bundle.report.printable else "NOT printable"
        print(f"{rank}. evaluation {row['id']}: fitness {row['fitness']:.4f} -> "
              f"{bundle.directory}/ ({verdict})")
        folders.append(bundle.directory)
    return folders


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
            evolve(run_dir, config, executor, "process")
    except KeyboardInterrupt:
        print(f"interrupted; run the same command again to continue {run_dir}",
              file=sys.stderr)
        return 130
    print(f"run database: {run_dir / 'run.db'} (see `are runs {run_dir}`)")
    export_best(run_dir, args.output / "best", n_best)
    return 0


if __name__ == "__main__":
    sys.exit(main())
