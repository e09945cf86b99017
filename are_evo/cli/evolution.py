"""Evolution commands: ``are quickstart``, ``evolve``, ``runs`` and ``best``; ``are runs``
reads a run without importing the simulator."""

from __future__ import annotations

import argparse
import functools
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from are_evo.cli.common import (
    InputError,
    add_command,
    add_decode_options,
    add_executor_options,
    add_field_option,
    add_printer_option,
    add_timestep_option,
    catalogue,
    check_executor_options,
    check_output,
    cli_words,
    dry_run,
    open_executor,
    printer,
    refused,
)
from are_evo.cli.config_file import add_config_option
from are_evo.evolution._database import FILENAME, DatabaseError, RunDatabase
from are_evo.options import FIELD_OPTIONS, count, field_flags, field_help

if TYPE_CHECKING:
    from are_evo.evolution import RunConfig

#: The options of ``are evolve`` that are part of a run's configuration, and their flags
#: (``tournament`` has none: ``--config`` files give it).
CONFIG_FLAGS = field_flags("method", "budget", "population", "tournament", "duration", "seed",
                           "task", "profile", "timestep", tournament="--config tournament")


def run_evolution(run_dir: Path, config: RunConfig | None, args: argparse.Namespace, *,
                  resume: bool) -> int:
    """Drive a run with :func:`are_evo.evolution.evolve` on the executor that ``args`` names
    (:func:`~are_evo.cli.common.add_executor_options`), printing its progress; a resumed
    run's own task is code, imported if ``--task`` names it again or ``--trust-task``.

    Returns:
        the exit status: 0, or 130 after Ctrl-C.
    """
    from are_evo.evolution import evolve
    from are_evo.progress import RunView

    view = RunView(run_dir, args.executor, prefix="are evolve: ", quiet=args.quiet)
    trust_task = args.trust_task or (resume and args.task is not None)
    with refused(ValueError, DatabaseError):
        try:
            summary = evolve(run_dir, config, executor=args.executor, workers=args.workers,
                             address=args.address, resume=resume, on_record=view,
                             trust_task=trust_task, budget=args.budget if resume else None)
        except KeyboardInterrupt:
            view.interrupted()
            return 130
    view.finished(summary)
    return 0


def cmd_evolve(args: argparse.Namespace) -> int:
    check_executor_options(args)
    run_dir = check_output(args.run_dir, "RUN_DIR", folder=True, replaces=False)
    given = {k: getattr(args, k) for k in CONFIG_FLAGS if getattr(args, k) is not None}
    config = new_config(run_dir, given, args, resume=args.resume)
    if args.dry_run:
        return dry_run(config, args)
    return run_evolution(run_dir, config, args, resume=args.resume)


def new_config(run_dir: Path, given: dict, args: argparse.Namespace, *, resume: bool
               ) -> RunConfig | None:
    """:func:`are_evo.evolution.plan_run` of the options given (by :data:`CONFIG_FLAGS`
    name; the quick start gives its own): a new run's configuration, or None for a
    resumed run, checked; refusals said of the command line ``args`` (or its
    configuration file)."""
    from are_evo.evolution import plan_run

    with refused(ValueError, DatabaseError, command="evolve", kept=CONFIG_FLAGS, args=args):
        return plan_run(run_dir, given, resume=resume)


def cmd_quickstart(args: argparse.Namespace) -> int:
    out = Path(args.output)
    run_dir, best_dir = out / "run", out / "best"
    check_executor_options(args)
    resume = (run_dir / FILENAME).exists()
    given = {"method": "mehk", "budget": args.budget, "population": args.population,
             "duration": args.duration, "seed": args.seed}
    status = run_evolution(run_dir, new_config(run_dir, given, args, resume=resume), args,
                           resume=resume)
    if status != 0:
        return status
    export_best(run_dir, best_dir, 1, args, overwrite=True)
    print(f"next: 'are runs {run_dir}' for the run, {best_dir}/ for the printable files "
          f"(chassis.stl, chassis.3mf, print.ini, robot.urdf, robot.usda, robot.xml, "
          "robot.glb, report.md, bom.csv, assembly.html)")
    return 0


def cmd_runs(args: argparse.Namespace) -> int:
    from are_evo.campaign_status import campaign_status, is_runs_folder
    from are_evo.run_status import (
        OUTPUT_HELP,
        TOP,
        check_outputs,
        run_config_toml,
        run_status,
        write_outputs,
    )

    folder = Path(args.run_dir)
    if not (folder / FILENAME).exists() and is_runs_folder(folder):  # a campaign, or runs
        given = [f"--{name}" for name in ("top", *OUTPUT_HELP, "config")
                 if getattr(args, name) not in (None, False)]
        if given:
            raise InputError(f"{folder}: a folder of runs, not a run (are runs prints a "
                             f"line per run of it); leave out {', '.join(given)}")
        with refused(words=False):
            print(campaign_status(folder))
        return 0
    if args.config:
        if any(getattr(args, name) for name in OUTPUT_HELP):
            raise InputError("--config: prints the run's configuration alone; leave out "
                             "--plot, --csv, --json and --record")
        print(run_config_toml(Path(args.run_dir)), end="")
        return 0
    with refused():
        outputs = check_outputs(args.run_dir, vars(args))
    piped = None in outputs.values()  # standard output carries a table or the record only
    say = functools.partial(print, file=sys.stderr) if piped else print
    refusals: tuple[type[Exception], ...] = (ValueError,)
    if "record" in outputs:  # the record reads the run as the report does (its refusals)
        from are_evo.report import ReportError

        refusals += (ReportError,)
    with RunDatabase.open(Path(args.run_dir) / FILENAME, readonly=True) as database:
        if not piped:
            print(cli_words(run_status(database, top=TOP if args.top is None else args.top)))
        with refused(*refusals):
            write_outputs(database, args.run_dir, outputs, on_write=say)
    return 0


def export_best(run_dir: Path, out: Path, n: int, args: argparse.Namespace, *,
                overwrite: bool) -> None:
    """Export a run's ``n`` fittest designs (:func:`are_evo.evolution.export_best`), printing
    each bundle."""
    from are_evo.evolution._run import export_best as export
    from are_evo.progress import best_exported

    with refused(ValueError, DatabaseError):  # exports' ExportError is a ValueError
        export(run_dir, out, n, printer=printer(args), catalogue=catalogue(args),
               voxel_size=args.voxel_size, overwrite=overwrite, on_export=best_exported)


def cmd_rescore(args: argparse.Namespace) -> int:
    """Re-evaluate a run's best designs on fresh seeds with
    :func:`are_evo.evolution.rescore`, printing each design's scores."""
    from are_evo.evolution import rescore
    from are_evo.progress import RescoreView

    check_executor_options(args)
    executor = open_executor(args)
    view = RescoreView(args.run_dir, top=args.top, seeds=args.seeds, controller=args.controller,
                       quiet=args.quiet, prefix="are rescore: ")
    with executor, refused(ValueError, DatabaseError):
        try:
            done = rescore(args.run_dir, top=args.top, seeds=args.seeds,
                           controller=args.controller, executor=executor,
                           trust_task=args.trust_task, on_record=view)
        except KeyboardInterrupt:
            executor.close(abandon=True)
            view.interrupted()
            return 130
    view.finished(done)
    return 0


def cmd_best(args: argparse.Namespace) -> int:
    check_output(args.output, "-o", folder=True, overwrite=args.overwrite)
    export_best(Path(args.run_dir), Path(args.output), args.n, args, overwrite=args.overwrite)
    return 0


# -- the parsers --------------------------------------------------------------------------


def add_quickstart(sub: argparse._SubParsersAction) -> None:
    from are_design.grid import DEFAULT_VOXEL_SIZE
    from are_evo.evolution import RunConfig

    p = add_command(sub, "quickstart", cmd_quickstart,
                    description="Evolve robots with MEHK on the embedded defaults (a "
                                "small budget, a local process pool, DIR/run/run.db), then "
                                "export the best one as a bundle in DIR/best/. Run it "
                                "again to continue a stopped run.")
    p.add_argument("-o", "--output", default="are-quickstart", metavar="DIR",
                   help="where the run and the exported robot go (default %(default)s)")
    for name, default in (("budget", 200), ("population", 20), ("duration", 300.0)):
        add_field_option(p, RunConfig, name, default=default)
    p.add_argument("--workers", type=count(), help="evaluations at once (default: one per core)")
    add_field_option(p, RunConfig, "seed", default=RunConfig.seed)
    p.set_defaults(voxel_size=DEFAULT_VOXEL_SIZE, catalogue=None, printer=None,
                   executor="process", address=None, trust_task=False, task=None)


def add_rescore(sub: argparse._SubParsersAction) -> None:
    from are_evo.evolution._rescore_summary import RESCORE_CONTROLLERS

    p = add_command(sub, "rescore", cmd_rescore, "run_dir",
                    description="Evaluate a run's K fittest designs again, each on S fresh "
                                "episode seeds (none an episode seed of the run), and store "
                                "every result in the run's database: a re-scoring that "
                                "stops continues where it stopped.")
    p.add_argument("--top", type=count(), default=5, metavar="K",
                   help="how many of the fittest designs (default 5)")
    p.add_argument("--seeds", type=count(), default=5, metavar="S",
                   help="fresh seeds per design (default 5)")
    p.add_argument("--controller", choices=RESCORE_CONTROLLERS, default="own",
                   help="own: the run's method's (default), hk: homeokinesis, fixed: the "
                        "paper's fixed random controller, scripted: the scripted explorer")
    p.add_argument("--trust-task", action="store_true",
                   help="import the run's task when it is your own code")
    p.add_argument("-q", "--quiet", action="store_true", help="no line per episode")
    add_executor_options(p)


def add_best(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "best", cmd_best, "run_dir",
                    description="Export the K fittest evaluated designs of a run, each "
                                "as an export bundle in DIR/<rank>_id<id>/ (chassis.stl, "
                                "print.ini, robot.urdf, robot.xml, robot.glb, the assembly "
                                "sheet... as 'are export' writes them, and evaluation.json: "
                                "'are sim' replays it).")
    p.add_argument("-n", type=count(), default=3, help="how many designs (default 3)")
    p.add_argument("-o", "--output", required=True, metavar="DIR",
                   help="where the bundles go (created)")
    add_printer_option(p)
    p.add_argument("--overwrite", action="store_true", help="replace existing bundles")
    add_decode_options(p)


def add_evolve(sub: argparse._SubParsersAction) -> None:
    from are_evo.evolution import METHODS, RunConfig
    from are_evo.evolution._estimate import DRY_RUN_HELP
    from are_sim.names import PROFILE_NAMES as PROFILES

    p = add_command(sub, "evolve", cmd_evolve,
                    description="Asynchronous morpho-evolution on the exploration task; "
                                "every result goes to RUN_DIR/run.db (SQLite). A run "
                                "stopped in any way continues with --resume.")
    p.add_argument("run_dir", metavar="RUN_DIR", help="a new (or empty) run directory")
    add_field_option(p, RunConfig, "method", choices=list(METHODS))
    for name in ("budget", "population", "duration", "task", "seed"):
        add_field_option(p, RunConfig, name)
    add_field_option(p, RunConfig, "profile", choices=list(PROFILES))
    add_timestep_option(p, kept="a resumed run keeps its own")
    add_executor_options(p)
    once = p.add_mutually_exclusive_group()
    once.add_argument("--resume", action="store_true",
                      help="continue the run where it stopped (a larger --budget extends it)")
    once.add_argument("--dry-run", action="store_true",
                      help=DRY_RUN_HELP.format(what="run"))
    p.add_argument("--trust-task", action="store_true",
                   help="on --resume, import the run's own task (package.module:factory) "
                        "without naming it again: it is code, run it only if you trust "
                        "whoever made the run")
    add_config_option(p, extra={"tournament": (FIELD_OPTIONS["tournament"]["type"],
                                                field_help(RunConfig, "tournament"))})


def add_runs(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "runs", cmd_runs, "run_dir",
                    description="Print a run's configuration, budget used, timings and "
                                "best designs (also while it runs). Given a folder of runs "
                                "(a campaign's, or any folder whose subdirectories hold "
                                "run.db), print a line per run instead: its evolution, "
                                "re-scorings, picks, training and last activity.")
    from are_evo.run_status import OUTPUT_HELP, TOP

    p.add_argument("-n", "--top", type=count(0),
                   help=f"how many of the best designs to list (default {TOP})")

    for name, (metavar, text) in OUTPUT_HELP.items():
        p.add_argument(f"--{name}", metavar=metavar, help=text)
    p.add_argument("--config", action="store_true",
                   help="print only the run's configuration, as a TOML file with which "
                        "'are evolve NEW_DIR --config FILE' repeats the run")
