"""Downstream commands: ``are select`` (the fit and diverse picks of a run), ``train``
(NCMA-ES of Elman controllers), ``campaign`` (the paper's protocol, resumably) and
``report`` (its figures and HTML page)."""

from __future__ import annotations

import argparse
import functools
from dataclasses import fields

import numpy as np

from are_evo.campaign import LIST_FIELDS, CampaignConfig, parse_names, parse_thresholds
from are_evo.cli.common import (
    add_command,
    add_decode_options,
    add_executor_options,
    add_field_option,
    add_printer_option,
    add_timestep_option,
    catalogue,
    check_executor_options,
    check_output,
    dry_run,
    open_executor,
    printer,
    refused,
)
from are_evo.cli.config_file import add_config_option
from are_evo.downstream import StopRules, parse_tasks
from are_evo.downstream._plan import TASKS_TEXT as TASK_HELP
from are_evo.downstream._selection import (
    DEFAULT_K,
    DEFAULT_THRESHOLDS,
    THRESHOLD_DURATION,
)
from are_evo.downstream._train_database import TrainConfig
from are_evo.evolution import DatabaseError, RunConfig
from are_evo.evolution._estimate import DRY_RUN_HELP
from are_evo.options import count, field_flags, fraction, read_by, seed

#: The options of the stop rules (:class:`are_evo.downstream.StopRules`), ``are train``'s
#: and ``are campaign``'s (which says ``--train-max-population``).
RULE_FLAGS = field_flags(*StopRules().stop_rules())
#: The options of ``are train`` that are part of a training's configuration.
TRAIN_FLAGS = {**field_flags("budget", "population", "duration", "seed", "novelty_step",
                             "timestep"), **RULE_FLAGS}
#: The options of ``are campaign`` that are part of its configuration.
CAMPAIGN_FLAGS = {**field_flags("replicates", "first_seed", "methods", "budget", "population",
                                "duration", "tasks", "thresholds", "rescore", "rescore_top",
                                "rescore_seeds", "train_budget", "train_population",
                                "novelty_step", "timestep"),
                  **RULE_FLAGS, "max_population": "--train-max-population"}


def _given(args: argparse.Namespace, flags: dict[str, str]) -> dict:
    """The configuration values given on the command line, by field, the rules' texts read
    (:meth:`are_evo.downstream.StopRules.parse_texts`)."""
    return StopRules.parse_texts({k: getattr(args, k) for k in flags
                                  if getattr(args, k) is not None})


# -- select -------------------------------------------------------------------------------


def cmd_select(args: argparse.Namespace) -> int:
    """Select a run's designs (print, write ``selection.json``, export the picks) with
    :func:`are_evo.downstream.select_and_export`."""
    from are_evo.downstream import select_and_export
    from are_evo.progress import pick_exported, selection_written

    target = check_output(args.output, "-o", folder=True, overwrite=args.overwrite) \
        if args.output else None
    with refused(DatabaseError, ValueError, OSError):  # ExportError is a ValueError
        done = select_and_export(args.run_dir, target, threshold=args.threshold, k=args.k,
                                 printer=printer(args), catalogue=catalogue(args),
                                 voxel_size=args.voxel_size, overwrite=args.overwrite,
                                 on_select=selection_written, on_export=pick_exported)
    for stale in done.removed:
        print(f"removed {stale}/ (a pick of an earlier selection)")
    return 0


# -- train --------------------------------------------------------------------------------


def cmd_train(args: argparse.Namespace) -> int:
    """Plan a training with :func:`are_evo.downstream.plan_training`, train with
    :func:`are_evo.downstream.train` on the executor the options name and print each
    job's result; the exit status (130 on Ctrl-C)."""
    from are_evo.downstream import plan_training, train
    from are_evo.progress import TrainView

    check_executor_options(args)
    with refused(ValueError, DatabaseError, command="train", kept=TRAIN_FLAGS, args=args):
        plan = plan_training(args.source, args.output, tasks=args.task,
                             config=_given(args, TRAIN_FLAGS), resume=args.resume)
    executor = open_executor(args)
    view = TrainView(plan.directory, args.executor, prefix="are train: ")
    with executor, refused(ValueError, DatabaseError):
        view.started(plan.job_count, plan.config, executor.workers)
        try:
            results = train(plan.directory, plan.jobs, plan.config, executor=executor,
                            resume=args.resume, on_record=view)
        except KeyboardInterrupt:
            executor.close(abandon=True)
            view.interrupted(f"are train {args.source}"
                             + (f" -o {args.output}" if args.output else "") + " --resume")
            return 130
    view.finished(results)
    return 0


# -- campaign -----------------------------------------------------------------------------


def cmd_campaign(args: argparse.Namespace) -> int:
    """Evolve, select and train every run of a campaign (:func:`are_evo.campaign.run_campaign`),
    printing each step; with ``--dry-run``, print its projected cost instead."""
    from are_evo.campaign import run_campaign, stored_campaign
    from are_evo.progress import CampaignView

    check_executor_options(args)
    directory = check_output(args.directory, "DIR", folder=True, replaces=False)
    with refused(command="campaign", kept=CAMPAIGN_FLAGS, args=args):
        config = CampaignConfig.for_directory(directory, _given(args, CAMPAIGN_FLAGS))
    if args.dry_run:
        return dry_run(config or stored_campaign(directory), args)
    view = CampaignView(directory, args.executor,
                        prefixes=("are campaign: ", "are evolve: ", "are train: "))
    with refused(ValueError, DatabaseError):
        try:
            done = run_campaign(directory, config, executor=args.executor,
                                workers=args.workers, address=args.address,
                                on_step=view.step, on_record=view,
                                on_rescore=view.episode)
        except KeyboardInterrupt:
            view.interrupted()
            return 130
    view.finished(done)
    return 0


# -- report -------------------------------------------------------------------------------


def cmd_report(args: argparse.Namespace) -> int:
    from are_evo.report import ReportError, load_runs, method_summary, write_report

    out = check_output(args.output, "-o", folder=True, replaces=False)
    with refused(ReportError):
        runs = load_runs(args.dirs)
    methods = ", ".join(f"{row['replicates']} {row['method']}" for row in method_summary(runs))
    print(f"read {len(runs)} run(s): {methods}", flush=True)
    write_report(runs, out, gallery=args.gallery, rng=np.random.default_rng(args.seed),
                 on_write=lambda path: print(f"wrote {path}", flush=True))
    return 0


# -- the parsers --------------------------------------------------------------------------


def add_report(sub: argparse._SubParsersAction) -> None:
    from are_evo.report.data import GALLERY_DEFAULT

    p = add_command(
        sub, "report", cmd_report,
        description="Draw the paper's figures (PNG and SVG) from run databases, with "
                    "selection.json and train.db where present, or from run records, and "
                    "an index.html that shows them all. Each argument is a run directory "
                    "(with run.db), a run record (a .json file of 'are runs RUN --record') "
                    "or a campaign directory (its subdirectories with run.db and its "
                    "*.run.json records are its runs); a record of a run also read from "
                    "its directory is left out.")
    p.add_argument("dirs", nargs="+", metavar="DIR_OR_RUNS",
                   help="run or campaign directories, run records")
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="the output directory (created; files of the same name replaced)")
    p.add_argument("--gallery", type=count(0), default=GALLERY_DEFAULT, metavar="N",
                   help="the most robots in the gallery: each run's best, then the "
                        "picks (default %(default)s; 0 leaves it out)")
    p.add_argument("--seed", type=seed, default=0,
                   help="seed of the random subsample of each density estimate (default 0)")


def add_select(sub: argparse._SubParsersAction) -> None:
    thresholds = ", ".join(f"{t:g} for {m}" for m, t in DEFAULT_THRESHOLDS.items())
    p = add_command(
        sub, "select", cmd_select, "run_dir",
        description="Keep a run's designs whose fitness is above a threshold, score each "
                    "one's sparsity (mean distance of its morphological descriptor to its "
                    "K nearest among all evaluated designs), take the Pareto front of "
                    "(fitness, sparsity) and pick its fittest end, its middle and its "
                    "sparsest end. Writes RUN_DIR/selection.json; with -o, exports each "
                    "pick as a bundle DIR/<pick>_id<id>/. Works while the run goes on.")
    p.add_argument("-o", "--output", metavar="DIR", help="export the three picks here")
    p.add_argument("--threshold", type=fraction, metavar="T",
                   help=f"fitness to exceed, in [0, 1] (default: {thresholds}, scaled by "
                        f"the run's episode length below {THRESHOLD_DURATION:g} s)")
    p.add_argument("-k", type=count(), default=DEFAULT_K, metavar="K",
                   help="neighbours averaged in the sparsity (default %(default)s)")
    add_printer_option(p)
    p.add_argument("--overwrite", action="store_true",
                   help="replace existing bundles (and remove the pick folders of an "
                        "earlier selection)")
    add_decode_options(p)


def add_rule_options(p: argparse.ArgumentParser, *,
                     max_flag: str = "--max-population") -> None:
    """The options of NCMA-ES's stop rules (ARE's; :class:`are_evo.downstream.StopRules`)."""
    for name in StopRules().stop_rules():
        add_field_option(p, StopRules, name, values={"max_flag": max_flag},
                         **({"flag": max_flag, "dest": name} if name == "max_population"
                            else {}))


def add_train(sub: argparse._SubParsersAction) -> None:
    p = add_command(
        sub, "train", cmd_train,
        description="NCMA-ES (CMA-ES with a fading novelty bonus) of an Elman controller "
                    "per robot and task. ROBOT: a genome or design file, results in -o "
                    "DIR/train.db; RUN_DIR: the run's three picks (fittest, middle, "
                    "sparsest), results in RUN_DIR/train.db. A training stopped in any "
                    "way continues with --resume.")
    p.add_argument("source", metavar="ROBOT_OR_RUN_DIR",
                   help="a genome or design file, or a run directory (its three picks)")
    p.add_argument("--task", type=read_by(parse_tasks),
                   help=f"the tasks: {TASK_HELP} (required unless --resume)")
    for name in ("budget", "population", "duration", "seed"):
        add_field_option(p, TrainConfig, name)
    add_field_option(p, TrainConfig, "novelty_step", values={
        "generations": round(1 / TrainConfig.novelty_step)})
    add_rule_options(p)
    add_timestep_option(p, kept="a resumed training keeps its own")
    add_executor_options(p)
    p.add_argument("--resume", action="store_true", help="continue the training where it "
                                                         "stopped")
    p.add_argument("-o", "--output", metavar="DIR",
                   help="the training directory for a robot file (required then)")
    add_config_option(p)


def add_campaign(sub: argparse._SubParsersAction) -> None:
    p = add_command(
        sub, "campaign", cmd_campaign,
        description="For each replicate r and method: evolve DIR/<method>-<rr>/ (seed r), "
                    "re-score its fittest designs if --rescore names controllers, "
                    "select its three picks, train them on every downstream task with "
                    "NCMA-ES. DIR/campaign.json keeps the configuration; run the same "
                    "command again to continue a stopped campaign. Then: are report DIR.")
    p.add_argument("directory", metavar="DIR", help="the campaign directory (created)")
    names = {name: read_by(functools.partial(parse_names, name)) for name in LIST_FIELDS}
    for name in ("replicates", "first_seed"):
        add_field_option(p, CampaignConfig, name)
    add_field_option(p, CampaignConfig, "methods", type=names["methods"])
    helps = {f.name: f.metadata.get("help", {}) for f in fields(CampaignConfig)}
    for name in ("budget", "population", "duration"):
        add_field_option(p, RunConfig, name, help=helps["run"][name])
    thresholds = ",".join(f"{m}={t:g}" for m, t in DEFAULT_THRESHOLDS.items())
    add_field_option(p, CampaignConfig, "thresholds", type=read_by(parse_thresholds),
                     values={"thresholds": thresholds})
    add_field_option(p, CampaignConfig, "tasks", type=names["tasks"])
    add_field_option(p, CampaignConfig, "rescore", type=names["rescore"])
    for name in ("rescore_top", "rescore_seeds"):
        add_field_option(p, CampaignConfig, name)
    for name in ("budget", "population"):
        add_field_option(p, TrainConfig, name, flag=f"--train-{name}", dest=f"train_{name}",
                         help=helps["train"].get(name))
    add_field_option(p, TrainConfig, "novelty_step", help=helps["train"]["novelty_step"])
    add_rule_options(p, max_flag="--train-max-population")
    add_timestep_option(p, kept="for every run and training; a continued campaign keeps its own")
    add_executor_options(p)
    p.add_argument("--dry-run", action="store_true",
                   help=DRY_RUN_HELP.format(what="campaign (its runs and trainings)"))
    add_config_option(p)
