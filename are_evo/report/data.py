"""The data of the report: run directories and campaigns read into :class:`RunData`.

:func:`find_runs` names the run directories of run or campaign directories;
:func:`load_runs` and :func:`load_run` read each one's ``run.db`` (through
:class:`are_evo.database.RunDatabase`), and beside it ``selection.json`` (or the selection
:func:`are_evo.selection.select_run` computes) and ``train.db`` (through
:class:`are_evo.training.TrainDatabase`) when they exist. A directory that holds no run,
or a file that cannot be read, raises :class:`ReportError`.
"""

from __future__ import annotations

import json
import math
import sqlite3
from collections.abc import Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from are_design import Genome
from are_design.jsonio import load_json
from are_evo.database import FILENAME, DatabaseError, Evaluations, RunDatabase
from are_evo.selection import SELECTION_FILENAME, check_picks, select_run
from are_evo.training import FILENAME as TRAIN_FILENAME
from are_evo.training import TrainDatabase


class ReportError(Exception):
    """A directory that holds no run, or a file that cannot be read: the message is the
    whole line to print (``FILE: problem``)."""


# -- the data ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SelectionData:
    """A run's selection for downstream training (``selection.json``'s content).

    Attributes:
        threshold: the fitness threshold.
        front: evaluation ids of the Pareto front, in front order.
        picks: pick name (``fittest``, ``middle``, ``sparsest``) -> evaluation id.
        ids, fitness, sparsity: every design above the threshold.
        source: ``selection.json``, or ``computed`` (by :func:`are_evo.selection.select_run`,
            for a run without the file).
    """

    threshold: float
    front: tuple[int, ...]
    picks: dict[str, int]
    ids: np.ndarray
    fitness: np.ndarray
    sparsity: np.ndarray
    source: str


@dataclass(frozen=True, eq=False)
class JobData:
    """One (robot, task) training job of a ``train.db``.

    Attributes:
        id: the job's id.
        robot: the pick name or robot file stem.
        evaluation_id: the run.db evaluation it came from, if known.
        method: ``mehk``/``mefc`` (the run's method when the row has none).
        task: the downstream task.
        status: pending, running, done or failed.
        best_score: the best task score (None until known).
        evaluations: evaluations done.
        wall_time_s: the job's wall time.
        curve: (k, 2) cumulative evaluations and best-so-far score per generation.
    """

    id: int
    robot: str
    evaluation_id: int | None
    method: str
    task: str
    status: str
    best_score: float | None
    evaluations: int
    wall_time_s: float
    curve: np.ndarray


@dataclass(frozen=True, eq=False)
class RunData:
    """What the report needs of one run.

    Attributes:
        name: the run's label (its directory name, with its parent's when two clash).
        directory: the run directory.
        method: the run's method (from its configuration).
        config: the stored configuration.
        started: the run's start (Unix time).
        status: ``running``, ``interrupted`` or ``finished``.
        evaluated: evaluations recorded (counted or not).
        last_recorded: the time of the last recorded evaluation (None before the first).
        evaluations: the counted evaluations with a score.
        genomes: the genomes of the best design and of the picks, by evaluation id.
        selection: the selection, if stored (or computed), else None.
        jobs: the training jobs of the run's ``train.db`` (empty without one).
    """

    name: str
    directory: Path
    method: str
    config: dict[str, Any]
    started: float
    status: str
    evaluated: int
    last_recorded: float | None
    evaluations: Evaluations
    genomes: dict[int, Genome]
    selection: SelectionData | None
    jobs: tuple[JobData, ...]

    @classmethod
    def from_database(cls, database: RunDatabase, directory: str | Path, *,
                      name: str | None = None, selection: SelectionData | None = None
                      ) -> RunData:
        """A run's data read from its open database, without training jobs (:func:`load_run`
        reads the whole run directory: the selection, ``train.db``).

        Args:
            database: the run's database (read-only is enough).
            directory: the run directory.
            name: the run's label (default: the directory's name).
            selection: the run's selection, if any: its picks' genomes are read too.

        Returns:
            the run's data, with the genomes of its best design and of the picks.

        Raises:
            DatabaseError: a database that cannot be read (or a stored genome of another
                version).
        """
        summary = database.summary()
        info, evaluations = summary.info, database.counted_evaluations()
        wanted = [i for i in (_best(evaluations),) if i is not None]
        wanted += list(selection.picks.values()) if selection else []
        directory = Path(directory)
        return cls(name=name or directory.resolve().name, directory=directory,
                   method=str(info.config.get("method", "unknown")), config=info.config,
                   started=info.started, status=info.status, evaluated=summary.evaluated,
                   last_recorded=summary.last_recorded, evaluations=evaluations,
                   genomes=database.genomes(wanted), selection=selection, jobs=())

    @property
    def best_id(self) -> int | None:
        """The id of the fittest design whose episode was ``ok`` (None if none)."""
        return _best(self.evaluations)

    @property
    def best_score(self) -> float | None:
        """The best exploration score (None before any ``ok`` evaluation)."""
        ev = self.evaluations
        return float(ev.fitness[ev.ok].max()) if ev.ok.any() else None

    @property
    def hours(self) -> float | None:
        """Wall clock hours: last recorded evaluation minus the run's start."""
        return None if self.last_recorded is None else (self.last_recorded - self.started) / 3600

    @property
    def cpu_hours(self) -> float:
        """The summed wall time of the counted evaluations, in hours."""
        return float(self.evaluations.wall_time_s.sum()) / 3600


def find_runs(paths: Iterable[str | Path]) -> list[Path]:
    """The run directories named by run or campaign directories.

    Args:
        paths: run directories (holding ``run.db``) or campaign directories (whose
            subdirectories holding ``run.db`` are the runs).

    Returns:
        the run directories, in argument order (a campaign's sorted by name), each once.

    Raises:
        ReportError: a path that is not a directory, or one with no run.db in it or in
            its subdirectories.
    """
    found: list[Path] = []
    for given in paths:
        path = Path(given)
        if not path.is_dir():
            problem = "is a file, expected a run or campaign directory" if path.exists() \
                else "no such directory"
            raise ReportError(f"{path}: {problem}")
        if (path / FILENAME).is_file():
            runs = [path]
        else:
            runs = sorted(p for p in path.iterdir() if (p / FILENAME).is_file())
        if not runs:
            raise ReportError(f"{path}: no {FILENAME} here or in its subdirectories")
        found += [r for r in runs if r.resolve() not in {f.resolve() for f in found}]
    return found


def load_runs(paths: Iterable[str | Path]) -> list[RunData]:
    """Read every run named by ``paths`` (see :func:`find_runs`).

    Args:
        paths: run or campaign directories.

    Returns:
        the runs, named by their directory (with the parent's name where two clash).

    Raises:
        ReportError: no run under a path, or a database or file that cannot be read.
    """
    directories = find_runs(paths)
    names = [d.name for d in directories]
    runs = []
    for directory in directories:
        name = directory.name
        if names.count(name) > 1:
            name = f"{directory.resolve().parent.name}/{name}"
        runs.append(load_run(directory, name=name))
    return runs


def load_run(directory: str | Path, *, name: str | None = None) -> RunData:
    """Read one run directory: ``run.db``, and ``selection.json``/``train.db`` if there.

    Args:
        directory: the run directory.
        name: its label (default: the directory's name).

    Returns:
        the run's data.

    Raises:
        ReportError: a missing or corrupt run database, selection or training database.
    """
    directory = Path(directory)
    path = directory / FILENAME
    try:
        database = RunDatabase.open(path, readonly=True)
    except DatabaseError as exc:
        raise ReportError(str(exc)) from None
    with database:
        try:
            run = RunData.from_database(database, directory, name=name or directory.name,
                                        selection=_read_selection(directory))
        except DatabaseError as exc:  # a stored genome of another version, a computed
            raise ReportError(str(exc)) from None  # selection's malformed descriptor
        except (sqlite3.DatabaseError, ValueError, TypeError, KeyError) as exc:
            raise ReportError(f"{path}: corrupt run database ({exc})") from None
    selection = run.selection
    for pick, i in (selection.picks.items() if selection is not None else ()):
        if i not in run.genomes or (selection is not None and i not in selection.ids):
            raise ReportError(f"{directory / SELECTION_FILENAME}: pick {pick} is evaluation {i}, "
                              f"which is not " + ("among its designs" if i in run.genomes
                                                  else f"an evaluation of {path}"))
    return replace(run, jobs=_read_train(directory / TRAIN_FILENAME, run.method))


def _best(ev: Evaluations) -> int | None:
    if not ev.ok.any():
        return None
    return int(ev.ids[int(np.argmax(np.where(ev.ok, ev.fitness, -np.inf)))])


def _read_selection(directory: Path) -> SelectionData | None:
    path = directory / SELECTION_FILENAME
    if not path.is_file():
        return _computed_selection(directory)
    try:
        doc = load_json(path.read_text())
        designs = doc["designs"]
        selection = SelectionData(
            threshold=float(doc["threshold"]), front=tuple(int(i) for i in doc["front"]),
            picks=check_picks(doc["picks"]),  # fittest, middle, sparsest only
            ids=np.array([int(d["id"]) for d in designs], dtype=np.int64),
            fitness=np.array([float(d["fitness"]) for d in designs]),
            sparsity=np.array([float(d["sparsity"]) for d in designs]),
            source=SELECTION_FILENAME)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ReportError(f"{path}: cannot read ({exc})") from None
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ReportError(f"{path}: not a selection document (expected threshold, front, "
                          f"picks, designs; {type(exc).__name__}: {exc})") from None
    return selection


def _computed_selection(directory: Path) -> SelectionData | None:
    """The selection :func:`are_evo.selection.select_run` makes (None: no design is above
    the method's threshold)."""
    try:
        doc = select_run(directory).to_dict()
    except DatabaseError as exc:
        raise ReportError(str(exc)) from None
    except ValueError:
        return None
    return SelectionData(threshold=float(doc["threshold"]), front=tuple(doc["front"]),
                     picks=dict(doc["picks"]),
                     ids=np.array([d["id"] for d in doc["designs"]], dtype=np.int64),
                     fitness=np.array([d["fitness"] for d in doc["designs"]], dtype=float),
                     sparsity=np.array([d["sparsity"] for d in doc["designs"]], dtype=float),
                     source="computed")


def _read_train(path: Path, run_method: str) -> tuple[JobData, ...]:
    if not path.is_file():
        return ()
    try:
        with TrainDatabase.open(path, readonly=True) as database:
            jobs = database.jobs()
    except DatabaseError as exc:
        raise ReportError(str(exc)) from None
    except sqlite3.DatabaseError as exc:
        raise ReportError(f"{path}: corrupt or not a training database ({exc})") from None
    return tuple(
        JobData(id=j.id, robot=j.job.robot, evaluation_id=j.job.evaluation_id,
                method=str(j.job.method or run_method), task=j.job.task, status=j.status,
                best_score=j.best_score, evaluations=int(j.evaluations or 0),
                wall_time_s=float(j.wall_time_s or 0.0),
                curve=np.array([(float(n), math.nan if b is None else float(b))
                                for n, b in j.curve], dtype=float).reshape(-1, 2))
        for j in jobs)
