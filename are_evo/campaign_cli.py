"""``are campaign``: evolve, select and train every replicate of every method, resumably.

Each step is the command a user would run by hand (``are evolve``, ``are select``'s
selection, ``are train``), parsed from its command line, on the same executor; a step
that is already complete is skipped, so the same command line continues a stopped
campaign from where it was.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from are_evo.cli import (
    InputError,
    _check_executor_options,
    _executor_options,
    executor_argv,
    run_command,
    write_text_atomic,
)

_CONFIG_FLAGS = {"replicates": "--replicates", "methods": "--methods", "budget": "--budget",
                 "population": "--population", "duration": "--duration", "tasks": "--tasks",
                 "thresholds": "--thresholds", "train_budget": "--train-budget",
                 "train_population": "--train-population", "novelty_step": "--novelty-step"}


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``are campaign`` to the ``are`` command line."""
    p = sub.add_parser(
        "campaign", help="the paper's protocol: evolve, select and train every replicate",
        description="For each replicate r and method: evolve DIR/<method>-<rr>/ (seed r), "
                    "select its three picks, train them on every downstream task with "
                    "NCMA-ES. DIR/campaign.json keeps the configuration; run the same "
                    "command again to continue a stopped campaign. Then: are report DIR.")
    p.add_argument("directory", metavar="DIR")
    p.add_argument("--replicates", type=int, help="runs per method (default 30)")
    p.add_argument("--methods", help="comma-separated methods (default mehk,mefc)")
    p.add_argument("--budget", type=int, help="counted evaluations per run (default 10000)")
    p.add_argument("--population", type=int, help="evolution population (default 100)")
    p.add_argument("--duration", type=float,
                   help="simulated seconds per evolution episode (default 1200)")
    p.add_argument("--thresholds",
                   help="selection fitness thresholds, e.g. mehk=0.4,mefc=0.2 (default: "
                        "those, scaled by duration/1200 for episodes shorter than 1200 s)")
    p.add_argument("--tasks", help="downstream tasks, comma-separated or all (default all)")
    p.add_argument("--train-budget", type=int,
                   help="NCMA-ES evaluations per pick and task (default 10000)")
    p.add_argument("--train-population", type=int, help="NCMA-ES population (default 50)")
    p.add_argument("--novelty-step", type=float,
                   help="novelty weight moved to the score per generation (default 0.05)")
    _executor_options(p)
    p.set_defaults(func=cmd_campaign)


def _given(args: argparse.Namespace) -> dict:
    """The configuration values given on the command line, parsed."""
    from are_evo.train_cli import _tasks

    given = {k: getattr(args, k) for k in _CONFIG_FLAGS if getattr(args, k) is not None}
    if "methods" in given:
        given["methods"] = tuple(m.strip() for m in given["methods"].split(",") if m.strip())
    if "tasks" in given:
        given["tasks"] = _tasks(given["tasks"])
    if "thresholds" in given:
        try:
            pairs = [item.split("=") for item in given["thresholds"].split(",")]
            given["thresholds"] = {m.strip(): float(t) for m, t in pairs}
        except ValueError:
            raise InputError(f"--thresholds {args.thresholds}: expected METHOD=VALUE pairs, "
                             "e.g. mehk=0.4,mefc=0.2") from None
    return given


def _config(directory: Path, args: argparse.Namespace):
    """The campaign's configuration: the stored one (checked against the flags) or new."""
    from are_evo.campaign import FILENAME, CampaignConfig

    path = directory / FILENAME
    given = _given(args)
    if path.exists():
        try:
            config = CampaignConfig.from_json(path.read_text())
        except (OSError, ValueError) as exc:
            raise InputError(f"{path}: {exc}") from None
        for name, value in given.items():
            if value != getattr(config, name):
                raise InputError(f"{_CONFIG_FLAGS[name]} {getattr(args, name)}: the campaign "
                                 f"was started with {getattr(config, name)}, and a continued "
                                 "campaign keeps its configuration")
        return config
    if directory.exists() and not directory.is_dir():
        raise InputError(f"{directory}: is a file, expected a campaign directory")
    try:
        config = CampaignConfig(**given)
    except ValueError as exc:
        raise InputError(f"campaign: {exc}") from None
    write_text_atomic(path, config.to_json())
    return config


def cmd_campaign(args: argparse.Namespace) -> int:
    from are_evo.database import FILENAME as RUN_DB
    from are_evo.selection import SELECTION_FILENAME, select_run, write_selection
    from are_evo.training import FILENAME as TRAIN_DB

    _check_executor_options(args)
    directory = Path(args.directory)
    config = _config(directory, args)
    runs = config.runs()
    execution = executor_argv(args)
    for step, (method, replicate, name) in enumerate(runs, 1):
        run_dir = directory / name
        print(f"are campaign: run {step}/{len(runs)}: {name}", flush=True)
        status = run_command(
            ["evolve", run_dir, "--method", method, "--budget", config.budget,
             "--population", config.population, "--duration", config.duration,
             "--seed", replicate, *execution]
            + (["--resume"] if (run_dir / RUN_DB).exists() else []))
        if status != 0:
            return status
        if not (run_dir / SELECTION_FILENAME).exists():
            try:
                selection = select_run(run_dir, threshold=config.threshold(method))
            except ValueError as exc:
                raise InputError(f"{run_dir}: {exc}; lower it with --thresholds") from None
            write_selection(run_dir, selection)
            print(f"are campaign: {name}: picks " + json.dumps(selection.picks), flush=True)
        status = run_command(
            ["train", run_dir, "--task", ",".join(config.tasks),
             "--budget", config.train_budget, "--population", config.train_population,
             "--seed", replicate, "--novelty-step", config.novelty_step, *execution]
            + (["--resume"] if (run_dir / TRAIN_DB).exists() else []))
        if status != 0:
            return status
    print(f"are campaign: {directory}: all {len(runs)} runs evolved, selected and trained; "
          f"draw the figures with: are report {directory} -o {directory}/report")
    return 0
