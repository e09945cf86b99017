"""A training planned and checked before any work (:func:`plan_training`): where its
database goes (a run directory trains in place, a robot file in a directory of its own),
its configuration (new, or a resumed training's stored one, the values given checked
against it) and its jobs.

Its refusals name the arguments (``argument out: ...``, ``argument tasks=TEXT: ...``,
``pass resume=True``), which the command line says as its options.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from are_evo.downstream._train_database import DOWNSTREAM_TASKS, FILENAME, TrainConfig, TrainJob
from are_evo.evolution._database import FILENAME as RUN_FILENAME
from are_evo.evolution._kept import check_kept

#: What a tasks text may be (:func:`parse_tasks`).
TASKS_TEXT = f"{', '.join(DOWNSTREAM_TASKS)}, a comma-separated list of them, or all"


def parse_tasks(text: str) -> tuple[str, ...]:
    """Downstream task names from a text: comma-separated (repeats dropped), or ``all``.

    Args:
        text: the names (:data:`TASKS_TEXT`).

    Returns:
        the task names, in the text's order (``all``: :data:`DOWNSTREAM_TASKS`).

    Raises:
        ValueError: no name, or a name that is not a downstream task.
    """
    if text.strip() == "all":
        return DOWNSTREAM_TASKS
    names = tuple(dict.fromkeys(t.strip() for t in text.split(",") if t.strip()))
    if not names or any(t not in DOWNSTREAM_TASKS for t in names):
        raise ValueError(f"argument tasks={text}: expected {TASKS_TEXT}")
    return names


@dataclass(frozen=True)
class TrainingPlan:
    """A training checked before any work, for :func:`are_evo.downstream.train`.

    Attributes:
        directory: where ``train.db`` is (or goes).
        config: the training's configuration (a resumed training's stored one).
        jobs: the jobs to create (None: a resumed run directory's stored ones).
        job_count: how many jobs the training has.
        resume: whether it continues a stored training.
    """

    directory: Path
    config: TrainConfig
    jobs: list[TrainJob] | None
    job_count: int
    resume: bool


def robot_file_jobs(path: str | Path, tasks: Sequence[str]) -> list[TrainJob]:
    """The jobs of one robot file (a genome or a design) on ``tasks``, named by its stem.

    Args:
        path: the robot file.
        tasks: downstream task names.

    Returns:
        a job per task.

    Raises:
        ValueError: a file that cannot be read or parsed, a design that is not viable, a
            file name that cannot name the outputs (messages name the file).
    """
    from are_design import robot_from_json
    from are_design.errors import FormatError
    from are_design.grid import DEFAULT_VOXEL_SIZE
    from are_design.jsonio import read_text

    text = read_text(path)
    try:
        design, _ = robot_from_json(text, voxel_size=DEFAULT_VOXEL_SIZE, catalogue=None)
    except FormatError as exc:
        raise ValueError(f"{path}: {exc}") from None
    if not design.viable:
        raise ValueError(f"{path}: the design is not viable ({design.reason}); nothing to "
                         "train")
    try:
        return [TrainJob(Path(path).stem, task, design.to_json()) for task in tasks]
    except ValueError as exc:  # the file's name names the outputs
        raise ValueError(f"{path}: {exc}; rename the file") from None


def plan_training(source: str | Path, out: str | Path | None = None, *,
                  tasks: str | Sequence[str] | None = None,
                  config: Mapping[str, Any] | None = None,
                  resume: bool = False) -> TrainingPlan:
    """Plan a training of a run directory's three picks (in place, ``RUN_DIR/train.db``)
    or of a robot file (in ``out``), checking everything before any work.

    Args:
        source: a run directory (with ``run.db``) or a robot file.
        out: the training directory of a robot file (None for a run directory).
        tasks: the downstream tasks (a text is read by :func:`parse_tasks`); required for
            a new training, and for a resumed one the tasks it was started for.
        config: :class:`~are_evo.downstream.TrainConfig` values by field; a resumed
            training's must be its stored ones.
        resume: continue the training stored in the directory.

    Returns:
        the plan.

    Raises:
        ValueError: a missing source, ``out`` given for a run directory or missing for a
            robot file, an output directory that cannot be filled, bad tasks, a training
            already there (new) or a corrupt configuration (resumed), a value differing
            from the stored one (:class:`~are_evo.evolution.KeptConfigError`), a bad
            configuration (``argument config: ...``), jobs that cannot be made.
        DatabaseError: a resumed training's database cannot be read.
    """
    from are_evo.downstream._train_database import TrainDatabase
    from exports.files import check_output_dir

    robot, source = source, Path(source)  # a robot file's messages name it as given
    given = dict(config or {})
    if not source.exists():
        raise ValueError(f"{source}: no such file or directory")
    is_run = source.is_dir()
    if is_run:
        if out:
            raise ValueError(f"argument out={out}: a run directory trains in place "
                             f"({source}/{FILENAME}); pass out=None")
        if not (source / RUN_FILENAME).is_file():
            raise ValueError(f"{source}: not a run directory (no run.db)")
        directory = source
    elif not out:
        raise ValueError(f"{source}: training a robot file needs out=DIR (where train.db "
                         "goes)")
    else:
        try:
            directory = check_output_dir(out, replaces=False)
        except ValueError as exc:
            raise ValueError(f"argument out: {exc}") from None
    path = directory / FILENAME
    text = tasks if isinstance(tasks, str) or tasks is None else ",".join(tasks)
    names = None if text is None else parse_tasks(text)
    if resume:
        try:
            with TrainDatabase.open(path, readonly=True) as database:
                stored, jobs_stored = database.config(), database.jobs()
            train_config = TrainConfig.from_dict(stored)
        except (ValueError, TypeError, KeyError) as exc:
            raise ValueError(f"{path}: corrupt training configuration ({exc})") from None
        check_kept(given, train_config, "training")
        started = tuple(dict.fromkeys(j.job.task for j in jobs_stored))
        if names is not None and set(names) != set(started):
            raise ValueError(f"argument tasks={text}: the training was started for "
                             + ", ".join(sorted(started)))
        jobs = None if is_run else robot_file_jobs(robot, started)
        return TrainingPlan(directory, train_config, jobs, len(jobs_stored), resume=True)
    if path.exists():
        raise ValueError(f"{path}: a training is there; pass resume=True to continue it, "
                         "or choose another directory")
    if names is None:
        raise ValueError("argument tasks: say which tasks to train on: " + TASKS_TEXT)
    try:
        train_config = TrainConfig(**given)
    except ValueError as exc:
        raise ValueError(f"argument config: {exc}") from None
    if is_run:
        from are_evo.downstream._training import run_jobs

        jobs = run_jobs(source, names)
    else:
        jobs = robot_file_jobs(robot, names)
    return TrainingPlan(directory, train_config, jobs, len(jobs), resume=False)
