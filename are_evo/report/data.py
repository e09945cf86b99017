"""The data of the report: a run directory read into :class:`RunData`.

:func:`load_run` reads a run directory's ``run.db`` (through
:class:`are_evo.evolution.RunDatabase`), and beside it ``selection.json`` (or the selection
:func:`are_evo.downstream.select_run` computes) and ``train.db`` (through
:class:`are_evo.downstream.TrainDatabase`) when they exist. A directory that holds no run,
or a file that cannot be read, raises :class:`ReportError`. Run records and campaigns
(:func:`are_evo.report.record.load_runs`) build on this module.

:func:`run_method`, :func:`selection_from_document` and :func:`missing_pick` serve the
records too (they read and check the same things); :mod:`are_evo.report` does not
re-export them.
"""

from __future__ import annotations

import json
import math
import sqlite3
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from are_design import Genome
from are_design.jsonio import bounded_text, load_json
from are_evo.downstream import TrainDatabase
from are_evo.downstream._selection import SELECTION_FILENAME, check_picks, select_run
from are_evo.downstream._train_database import FILENAME as TRAIN_FILENAME
from are_evo.evolution._database import (
    FILENAME,
    DatabaseError,
    Evaluations,
    RescoreRow,
    RunDatabase,
)
from are_evo.evolution._rescore_summary import RescoreSummary, rescore_summary

#: Gallery robots drawn by default (:func:`are_evo.report.gallery.gallery_entries`; here,
#: where ``are report --help`` finds it without matplotlib).
GALLERY_DEFAULT = 12
TOP_GENOMES = 20
"""How many of a run's fittest designs the report (and a run record) keeps the genomes of."""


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
        source: ``selection.json``, or ``computed`` (by :func:`are_evo.downstream.select_run`,
            for a run without the file).
    """

    threshold: float
    front: tuple[int, ...]
    picks: dict[str, int]
    ids: np.ndarray
    fitness: np.ndarray
    sparsity: np.ndarray
    source: str

    @property
    def positions(self) -> dict[int, int]:
        """Evaluation id -> its position in ``ids``, ``fitness`` and ``sparsity``."""
        return {int(i): k for k, i in enumerate(self.ids)}

    @property
    def front_positions(self) -> list[int]:
        """The positions of the front's designs, in front order (those listed)."""
        where = self.positions
        return [where[i] for i in self.front if i in where]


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
        directory: the run directory (for a run read from a run record, the record file).
        method: the run's method (from its configuration).
        config: the stored configuration.
        versions: package -> version, as the run's database stores them (those of the
            session that created it; ``are-toolkit commit`` among them in a checkout).
        started: the run's start (Unix time).
        status: ``running``, ``interrupted`` or ``finished``.
        evaluated: evaluations recorded (counted or not).
        last_recorded: the time of the last recorded evaluation (None before the first).
        evaluations: the counted evaluations with a score.
        genomes: the genomes of the :data:`TOP_GENOMES` fittest designs and of the
            picks, by evaluation id.
        selection: the selection, if stored (or computed), else None.
        jobs: the training jobs of the run's ``train.db`` (empty without one).
        rescores: the run's re-evaluations on fresh seeds
            (:func:`are_evo.evolution.rescore`), empty without any.
    """

    name: str
    directory: Path
    method: str
    config: dict[str, Any]
    versions: dict[str, str]
    started: float
    status: str
    evaluated: int
    last_recorded: float | None
    evaluations: Evaluations
    genomes: dict[int, Genome]
    selection: SelectionData | None
    jobs: tuple[JobData, ...]
    rescores: tuple[RescoreRow, ...] = ()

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
            the run's data, with the genomes of its fittest designs and of the picks.

        Raises:
            DatabaseError: a database that cannot be read (or a stored genome of another
                version).
        """
        summary = database.summary()
        info, evaluations = summary.info, database.counted_evaluations()
        wanted = [row.id for row in database.best(TOP_GENOMES)]
        wanted += list(selection.picks.values()) if selection else []
        directory = Path(directory)
        return cls(name=name or directory.resolve().name, directory=directory,
                   method=run_method(info.config), config=info.config,
                   versions=info.versions, started=info.started, status=info.status,
                   evaluated=summary.evaluated, last_recorded=summary.last_recorded,
                   evaluations=evaluations, genomes=database.genomes(wanted),
                   selection=selection, jobs=(), rescores=tuple(database.rescores()))

    def rescore_summaries(self) -> list[RescoreSummary]:
        """The run's re-scorings per controller, with the fitness it recorded for the
        designs (:func:`~are_evo.evolution._rescore_summary.rescore_summary`)."""
        recorded = dict(zip(self.evaluations.ids.tolist(),
                            self.evaluations.fitness.tolist(), strict=True))
        return rescore_summary(self.rescores, recorded)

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


def load_run(directory: str | Path, *, name: str | None = None,
             training: bool = True) -> RunData:
    """Read one run directory: ``run.db``, and ``selection.json``/``train.db`` if there.

    Args:
        directory: the run directory.
        name: its label (default: the directory's name).
        training: read ``train.db`` too (False: no training jobs, as in a run record).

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
    missing = missing_pick(run)
    if missing is not None:
        pick, i, has_genome = missing
        raise ReportError(f"{directory / SELECTION_FILENAME}: pick {pick} is evaluation {i}, "
                          f"which is not " + ("among its designs" if has_genome
                                              else f"an evaluation of {path}"))
    return replace(run, jobs=_read_train(directory / TRAIN_FILENAME, run.method)) \
        if training else run


def run_method(config: Mapping[str, Any]) -> str:
    """A run's method as its stored configuration names it (``unknown`` if it does not)."""
    return str(config.get("method", "unknown"))


def missing_pick(run: RunData) -> tuple[str, int, bool] | None:
    """The first pick of a run's selection that the run cannot show: one whose genome it
    lacks or that is not among the selection's designs.

    Args:
        run: the run.

    Returns:
        (pick name, evaluation id, whether the run has its genome), or None when every
        pick (or the run has no selection) is fine.
    """
    selection = run.selection
    for pick, i in (selection.picks.items() if selection is not None else ()):
        if i not in run.genomes or (selection is not None and i not in selection.ids):
            return pick, i, i in run.genomes
    return None


def selection_from_document(doc: Any, *, source: str) -> SelectionData:
    """A selection read from its document: ``selection.json``'s (see
    :meth:`are_evo.downstream._selection.Selection.to_dict`; ``method`` and ``k`` are not needed).

    Args:
        doc: the parsed document: ``threshold``, ``front``, ``picks`` and ``designs``
            (``[{"id", "fitness", "sparsity"}, ...]``).
        source: where it comes from (:attr:`SelectionData.source`).

    Returns:
        the selection.

    Raises:
        KeyError, TypeError, ValueError, AttributeError: not such a document (a missing
            key, a value of another type, an unknown pick name).
    """
    designs = doc["designs"]
    return SelectionData(
        threshold=float(doc["threshold"]), front=tuple(int(i) for i in doc["front"]),
        picks=check_picks(doc["picks"]),  # fittest, middle, sparsest only
        ids=np.array([int(d["id"]) for d in designs], dtype=np.int64),
        fitness=np.array([float(d["fitness"]) for d in designs]),
        sparsity=np.array([float(d["sparsity"]) for d in designs]),
        source=source)


def _best(ev: Evaluations) -> int | None:
    if not ev.ok.any():
        return None
    return int(ev.ids[int(np.argmax(np.where(ev.ok, ev.fitness, -np.inf)))])


def _read_selection(directory: Path) -> SelectionData | None:
    path = directory / SELECTION_FILENAME
    if not path.is_file():
        return _computed_selection(directory)
    try:
        return selection_from_document(load_json(bounded_text(path)), source=SELECTION_FILENAME)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ReportError(f"{path}: cannot read ({exc})") from None
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ReportError(f"{path}: not a selection document (expected threshold, front, "
                          f"picks, designs; {type(exc).__name__}: {exc})") from None


def _computed_selection(directory: Path) -> SelectionData | None:
    """The selection :func:`are_evo.downstream.select_run` makes (None: no design is above
    the method's threshold)."""
    try:
        selection = select_run(directory)
    except DatabaseError as exc:
        raise ReportError(str(exc)) from None
    except ValueError:
        return None
    return selection_from_document(selection.to_dict(), source="computed")


def _read_train(path: Path, method: str) -> tuple[JobData, ...]:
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
                method=str(j.job.method or method), task=j.job.task, status=j.status,
                best_score=j.best_score, evaluations=int(j.evaluations or 0),
                wall_time_s=float(j.wall_time_s or 0.0),
                curve=np.array([(float(n), math.nan if b is None else float(b))
                                for n, b in j.curve], dtype=float).reshape(-1, 2))
        for j in jobs)
