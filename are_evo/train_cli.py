"""``are train``: NCMA-ES downstream training of a robot file or of a run's three picks.

``are train ROBOT.json --task locomotion -o DIR`` trains one robot (a genome or design
file) into ``DIR/train.db``; ``are train RUN_DIR --task all`` trains the run's three
picks (``selection.json`` if the run has one, else :func:`are_evo.selection.select_run`,
then written) on every downstream task, into ``RUN_DIR/train.db``. The best controller
of each job is also written as ``trained/<robot>-<task>.params.json`` (for
``are sim --controller elman --params``) beside ``trained/<robot>.design.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from are_design import decode
from are_design.grid import DEFAULT_VOXEL_SIZE
from are_evo.cli import (
    InputError,
    _check_executor_options,
    _duration,
    _executor_options,
    _open_executor,
    load_robot,
    write_text_atomic,
)

_TASK_HELP = "locomotion, rough, hill, push, a comma-separated list of them, or all"
#: The options of ``are train`` that are part of a training's configuration.
_CONFIG_FLAGS = {"budget": "--budget", "population": "--population",
                 "duration": "--duration", "seed": "--seed", "novelty_step": "--novelty-step"}


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``are train`` to the ``are`` command line."""
    p = sub.add_parser(
        "train", help="train Elman controllers with NCMA-ES on the downstream tasks",
        description="NCMA-ES (CMA-ES with a fading novelty bonus) of an Elman controller "
                    "per robot and task. ROBOT: a genome or design file, results in -o "
                    "DIR/train.db; RUN_DIR: the run's three picks (fittest, middle, "
                    "sparsest), results in RUN_DIR/train.db. A training stopped in any "
                    "way continues with --resume.")
    p.add_argument("source", metavar="ROBOT_OR_RUN_DIR")
    p.add_argument("--task", help=f"the tasks: {_TASK_HELP} (required unless --resume)")
    p.add_argument("--budget", type=int, help="evaluations per robot and task (default 10000)")
    p.add_argument("--population", type=int, help="NCMA-ES population (default 50)")
    p.add_argument("--duration", type=float,
                   help="simulated seconds per episode (default: the task's, 240 s; hill 120 s)")
    p.add_argument("--seed", type=int, help="the training's seed (default 0)")
    p.add_argument("--novelty-step", type=float,
                   help="weight moved from novelty to the task score per generation "
                        "(default 0.05: pure score from generation 20)")
    _executor_options(p)
    p.add_argument("--resume", action="store_true", help="continue the training where it "
                                                         "stopped")
    p.add_argument("-o", "--output", metavar="DIR",
                   help="the training directory for a robot file (required then)")
    p.set_defaults(func=cmd_train)


def _tasks(text: str | None) -> tuple[str, ...] | None:
    from are_evo.training import DOWNSTREAM_TASKS

    if text is None:
        return None
    if text == "all":
        return DOWNSTREAM_TASKS
    names = tuple(dict.fromkeys(t.strip() for t in text.split(",") if t.strip()))
    unknown = [t for t in names if t not in DOWNSTREAM_TASKS]
    if unknown or not names:
        raise InputError(f"--task {text}: expected {_TASK_HELP}")
    return names


def _run_jobs(run_dir: Path, tasks: tuple[str, ...]) -> list:
    """The jobs of a run's three picks on ``tasks`` (writes selection.json if missing)."""
    from are_evo.database import FILENAME, DatabaseError, RunDatabase
    from are_evo.selection import SELECTION_FILENAME, select_run, write_selection
    from are_evo.training import TrainJob

    selection_path = run_dir / SELECTION_FILENAME
    try:
        if selection_path.exists():
            doc = json.loads(selection_path.read_text())
            picks, method = {str(k): int(v) for k, v in doc["picks"].items()}, doc["method"]
        else:
            selection = select_run(run_dir)
            write_selection(run_dir, selection)
            picks, method = selection.picks, selection.method
        with RunDatabase.open(run_dir / FILENAME, readonly=True) as database:
            genomes = database.genomes(picks.values())
    except (json.JSONDecodeError, KeyError, TypeError, AttributeError, ValueError) as exc:
        where = selection_path if selection_path.exists() else run_dir
        raise InputError(f"{where}: cannot select the designs to train ({exc})") from None
    except DatabaseError as exc:
        raise InputError(str(exc)) from None
    missing = sorted(set(picks.values()) - set(genomes))
    if missing:
        raise InputError(f"{selection_path}: evaluation {missing[0]} is not in "
                         f"{run_dir / FILENAME}")
    designs = {name: decode(genomes[i]).to_json() for name, i in picks.items()}
    return [TrainJob(name, task, designs[name], picks[name], method)
            for name in picks for task in tasks]


def _file_jobs(path: str, tasks: tuple[str, ...]) -> list:
    """The jobs of one robot file on ``tasks``."""
    from are_evo.training import TrainJob

    design, _ = load_robot(path, argparse.Namespace(voxel_size=DEFAULT_VOXEL_SIZE,
                                                    catalogue=None))
    if not design.viable:
        raise InputError(f"{path}: the design is not viable ({design.reason}); nothing "
                         "to train")
    return [TrainJob(Path(path).stem, task, design.to_json()) for task in tasks]


class _Progress:
    """A bar over all jobs' evaluations on a terminal, else a log line every ``every_s``."""

    def __init__(self, stream=None, every_s: float = 30.0) -> None:
        self._stream = stream or sys.stdout
        self._every_s, self._last = every_s, time.monotonic()
        self._bar = None
        self._state = None

    def update(self, state) -> None:
        """After each evaluation result (the ``progress`` callback of ``train``)."""
        self._state = state
        if self._stream.isatty():
            if self._bar is None:
                from tqdm import tqdm

                self._bar = tqdm(total=state.total, initial=state.evaluations - 1,
                                 file=self._stream, unit="eval", dynamic_ncols=True)
            self._bar.update(state.evaluations - self._bar.n)
            self._bar.set_postfix_str(self._best(state))
        elif time.monotonic() - self._last >= self._every_s:
            self._last = time.monotonic()
            print(f"are train: {self.line()}", file=self._stream, flush=True)

    @staticmethod
    def _best(state) -> str:
        top = max(state.best.values(), default=None)
        return f"jobs {state.jobs_done}/{state.jobs}" + (
            "" if top is None else f", best score {top:.4f}")

    def line(self) -> str:
        """The progress as one line."""
        state = self._state
        return f"{state.evaluations}/{state.total} evaluations, {self._best(state)}"

    def close(self) -> None:
        """End the bar (or write the last log line)."""
        if self._bar is not None:
            self._bar.close()
        elif self._state is not None:
            print(f"are train: {self.line()}", file=self._stream, flush=True)


def _write_results(train_dir: Path, results) -> None:
    """The best controller of each finished job, and each robot's design."""
    out = train_dir / "trained"
    for result in results:
        if result.best_params is None:
            continue
        robot = result.job.robot
        write_text_atomic(out / f"{robot}.design.json", result.job.design)
        write_text_atomic(out / f"{robot}-{result.job.task}.params.json",
                          json.dumps(list(result.best_params)) + "\n")


def cmd_train(args: argparse.Namespace) -> int:
    from are_evo.database import DatabaseError
    from are_evo.training import FILENAME, TrainConfig, TrainDatabase, train

    _check_executor_options(args)
    source = Path(args.source)
    is_run = source.is_dir()
    if not source.exists():
        raise InputError(f"{source}: no such file or directory")
    if is_run:
        if args.output:
            raise InputError(f"-o {args.output}: a run directory trains in place "
                             f"({source}/{FILENAME}); leave -o out")
        if not (source / "run.db").is_file():
            raise InputError(f"{source}: not a run directory (no run.db)")
        train_dir = source
    elif not args.output:
        raise InputError(f"{source}: training a robot file needs -o DIR (where train.db goes)")
    else:
        train_dir = Path(args.output)
        if train_dir.exists() and not train_dir.is_dir():
            raise InputError(f"{train_dir}: is a file, expected a directory")
    path = train_dir / FILENAME
    tasks = _tasks(args.task)
    given = {k: getattr(args, k) for k in _CONFIG_FLAGS if getattr(args, k) is not None}
    if args.resume:
        try:
            with TrainDatabase.open(path, readonly=True) as database:
                stored, jobs_stored = database.config(), database.jobs()
            config = TrainConfig.from_dict(stored)
        except (DatabaseError, ValueError, TypeError, KeyError) as exc:
            raise InputError(str(exc) if isinstance(exc, DatabaseError)
                             else f"{path}: corrupt training configuration ({exc})") from None
        for name, value in given.items():
            if value != getattr(config, name):
                raise InputError(f"{_CONFIG_FLAGS[name]} {value}: the training was started "
                                 f"with {getattr(config, name)}, and a resumed training "
                                 "keeps its configuration")
        if tasks is not None and set(tasks) != {j.job.task for j in jobs_stored}:
            raise InputError(f"--task {args.task}: the training was started for "
                             + ", ".join(sorted({j.job.task for j in jobs_stored})))
        jobs = None if is_run else _file_jobs(args.source, tuple(dict.fromkeys(
            j.job.task for j in jobs_stored)))
    else:
        if path.exists():
            raise InputError(f"{path}: a training is there; pass --resume to continue it, "
                             "or choose another directory")
        if tasks is None:
            raise InputError("--task: say which tasks to train on: " + _TASK_HELP)
        try:
            config = TrainConfig(**given)
        except ValueError as exc:
            raise InputError(f"train: {exc}") from None
        jobs = _run_jobs(source, tasks) if is_run else _file_jobs(args.source, tasks)
    executor = _open_executor(args)
    resume_hint = f"are train {args.source}" + (f" -o {args.output}" if args.output else "") \
        + " --resume"
    progress = _Progress()
    with executor:
        count = len(jobs) if jobs is not None else len(jobs_stored)
        print(f"are train: {train_dir}: {count} job(s), budget {config.budget} each, "
              f"population {config.population}, seed {config.seed}, on {executor.workers} "
              f"{args.executor} worker(s)", flush=True)
        try:
            results = train(train_dir, jobs, executor=executor, budget=config.budget,
                            population=config.population, duration=config.duration,
                            seed=config.seed, novelty_step=config.novelty_step,
                            restarts=config.restarts, resume=args.resume,
                            progress=progress.update)
        except KeyboardInterrupt:
            executor.close(abandon=True)
            progress.close()
            print(f"are train: interrupted; every finished generation is saved in {path}. "
                  f"Resume with: {resume_hint}", file=sys.stderr)
            return 130
        except (ValueError, DatabaseError) as exc:
            raise InputError(str(exc)) from None
        progress.close()
    _write_results(train_dir, results)
    for result in results:
        score = "-" if result.best_score is None else f"{result.best_score:.4f}"
        extra = f" ({result.error})" if result.error else ""
        print(f"  {result.job.robot:<12} {result.job.task:<10} {result.status:<7} best "
              f"{score} after {result.evaluations} evaluations, "
              f"{_duration(result.wall_time_s)} of episodes{extra}")
    print(f"done: results in {path}, best controllers in {train_dir / 'trained'}/")
    return 0
