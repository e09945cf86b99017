"""The training database, ``train.db``: its schema and migration, the jobs and their
results, and the files a training leaves in ``TRAIN_DIR/trained/``.

This module imports no simulator: reading a training (the report, ``are runs``) loads
neither MuJoCo nor the mesh libraries. The driver is :func:`are_evo.downstream.train`, the
worker :mod:`are_evo.downstream._train_evaluation`.

``train.db`` (SQLite, WAL mode; written by the driver only, under an exclusive lock on
``train.db.lock``; readable while the training goes on):

* ``train``: one row (id 1): ``config`` (JSON), ``versions`` (JSON), ``seed``,
  ``started``, ``ended`` (NULL until done or stopped), ``status`` (``running``, ``done``,
  ``stopped``), and the latest session's ``executor`` and ``workers``;
* ``job``: one row per (robot, task): ``id``, ``robot`` (a pick name or the robot
  file's stem), ``evaluation_id`` and ``method`` (the run.db evaluation and method it
  came from; NULL for a robot file), ``task``, ``design`` (design JSON), ``status``
  (``pending``, ``running``, ``done``, ``failed``), ``best_score``, ``best_params`` (JSON
  list of the Elman parameters), ``evaluations`` (done so far), ``wall_time_s`` (the sum
  of its evaluations' wall times), ``n_params``, ``error``, and, once done,
  ``stop_rule`` (the rule that ended it: ``solved``, ``budget``, ``stagnation``,
  ``collapse`` or ``cma``; :data:`are_evo.downstream._ncmaes.STOP_RULES`) and ``stop_generation``
  (its last generation; its evaluations then are ``evaluations``);
* ``generation``: (``job_id``, ``generation``) -> ``evaluations`` (cumulative),
  ``novelty_weight``, ``best_score``, ``mean_score``, ``best_so_far``, ``population``,
  ``archive_size``, ``restarted``, ``recorded_at``: the learning curve; and ``rule``,
  the rule that fired after the generation (it restarted the search when ``restarted``
  is 1, else ended the job), NULL when none did;
* ``candidate``: (``job_id``, ``generation``, ``k``) -> ``score``, ``behaviour`` (JSON
  [x, y], the final position normalised by the arena's extent; NULL when the episode
  has none), ``status`` (``ok``, ``unstable``, ``failed``), ``novelty``, ``value``,
  ``archived``, ``seed``, ``wall_time_s``, ``worker``, ``error``.

Schema version 2 (this one) added the stop rules' columns. A version-1 file still opens:
the driver migrates it in place when it resumes it, a reader in a copy in memory. Its
jobs ran without the stop rules, so the migration records what they did: its finished
jobs' ``stop_rule`` is ``budget``, its restarts' ``rule`` is ``cma``, and its stored
configuration gets the rules off (:meth:`are_evo.downstream._ncmaes.StopRules.off`), so that its
unfinished jobs resume exactly as they would have gone on. Version 1's ``restarts``
option (a count of restarts that doubled the population) has no equivalent: a
version-1 training that used it is read, but not resumed.
"""

from __future__ import annotations

import json
import math
import re
import sqlite3
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from are_design.physics import TIMESTEP, TIMESTEP_HELP, control_substeps
from are_evo.downstream._ncmaes import GenerationRecord, StopRules
from are_evo.sqlite_store import DatabaseError, SQLiteStore, StoreFormat, json_or_null, reading
from are_evo.version import package_versions
from exports.files import write_text_atomic

FILENAME = "train.db"
APPLICATION_ID = 0x41525431  # "ART1": marks the file as an ARE training database
SCHEMA_VERSION = 2
DOWNSTREAM_TASKS = ("locomotion", "rough", "hill", "push")
"""The downstream tasks (``--task all``), in the order the report draws them."""
#: The statuses of a job.
JOB_STATUSES = ("pending", "running", "done", "failed")
#: A robot's name (a pick name, or a robot file's stem): it names the files of
#: ``TRAIN_DIR/trained/``, so it is a plain file name: letters, digits, ``_``, ``-`` and
#: ``.``, beginning with a letter, a digit or ``_``, at most 64 characters.
ROBOT_NAME = re.compile(r"\w[\w.-]{0,63}")

_SCHEMA = """
CREATE TABLE train (
    id INTEGER PRIMARY KEY CHECK (id = 1),
    config TEXT NOT NULL,
    versions TEXT NOT NULL,
    seed INTEGER NOT NULL,
    started REAL NOT NULL,
    ended REAL,
    status TEXT NOT NULL,
    executor TEXT,
    workers INTEGER
);
CREATE TABLE job (
    id INTEGER PRIMARY KEY,
    robot TEXT NOT NULL,
    evaluation_id INTEGER,
    method TEXT,
    task TEXT NOT NULL,
    design TEXT NOT NULL,
    status TEXT NOT NULL,
    best_score REAL,
    best_params TEXT,
    evaluations INTEGER NOT NULL,
    wall_time_s REAL NOT NULL,
    n_params INTEGER,
    error TEXT NOT NULL,
    stop_rule TEXT,
    stop_generation INTEGER
);
CREATE TABLE generation (
    job_id INTEGER NOT NULL REFERENCES job (id),
    generation INTEGER NOT NULL,
    evaluations INTEGER NOT NULL,
    novelty_weight REAL NOT NULL,
    best_score REAL NOT NULL,
    mean_score REAL NOT NULL,
    best_so_far REAL NOT NULL,
    population INTEGER NOT NULL,
    archive_size INTEGER NOT NULL,
    restarted INTEGER NOT NULL,
    recorded_at REAL NOT NULL,
    rule TEXT,
    PRIMARY KEY (job_id, generation)
);
CREATE TABLE candidate (
    job_id INTEGER NOT NULL REFERENCES job (id),
    generation INTEGER NOT NULL,
    k INTEGER NOT NULL,
    score REAL NOT NULL,
    behaviour TEXT,
    status TEXT NOT NULL,
    novelty REAL NOT NULL,
    value REAL NOT NULL,
    archived INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    wall_time_s REAL NOT NULL,
    worker TEXT,
    error TEXT NOT NULL,
    PRIMARY KEY (job_id, generation, k)
);
"""
#: Schema version 1 (before the stop rules), as the toolkits of that version wrote it.
_SCHEMA_1 = _SCHEMA.replace(",\n    stop_rule TEXT,\n    stop_generation INTEGER\n",
                            "\n").replace("    rule TEXT,\n", "")


def _from_version_1(conn: sqlite3.Connection) -> None:
    """Schema 1 -> 2: the stop rules' columns, filled with what version 1 did (every job
    ran to its budget; a restart was CMA-ES's own), and the rules off in the stored
    configuration."""
    conn.execute("ALTER TABLE job ADD COLUMN stop_rule TEXT")
    conn.execute("ALTER TABLE job ADD COLUMN stop_generation INTEGER")
    conn.execute("ALTER TABLE generation ADD COLUMN rule TEXT")
    conn.execute("UPDATE generation SET rule = 'cma' WHERE restarted = 1")
    conn.execute("UPDATE job SET stop_rule = 'budget', stop_generation = (SELECT "
                 "max(generation) FROM generation WHERE job_id = job.id) "
                 "WHERE status = 'done'")
    conn.execute("UPDATE generation SET rule = 'budget' WHERE EXISTS (SELECT 1 FROM job "
                 "WHERE job.id = generation.job_id AND job.stop_generation = "
                 "generation.generation)")
    for (text,) in conn.execute("SELECT config FROM train WHERE id = 1").fetchall():
        conn.execute("UPDATE train SET config = ? WHERE id = 1",
                     (json.dumps({**json.loads(text), **StopRules.off().stop_rules()}),))


def check_robot_name(name: Any) -> str:
    """A robot's name, checked against :data:`ROBOT_NAME`.

    Raises:
        ValueError: a name that is not a plain file name of that form (a path, a name
            beginning with ``.`` or ``-``, spaces, more than 64 characters).
    """
    if not isinstance(name, str) or not ROBOT_NAME.fullmatch(name):
        raise ValueError(f"robot name {str(name)[:80]!r}: expected at most 64 letters, "
                         "digits, '_', '-' or '.', beginning with a letter, a digit or '_' "
                         "(it names files)")
    return name


# -- configuration and jobs -----------------------------------------------------------


MAX_TRAIN_POPULATION = 10_000
"""The largest NCMA-ES population (and IPOP maximum) a training may have: CMA-ES keeps a
generation's candidates in memory and the database stores each one; the paper's is 50."""
MAX_TRAIN_BUDGET = 1_000_000
"""The largest budget of one job: its candidates are rows of the training database, read
in bounded queries (:data:`are_evo.sqlite_store.MAX_ROWS`); the paper's is 10000."""
MAX_TRAIN_HELP = "are_evo.downstream._train_database.MAX_TRAIN_POPULATION and MAX_TRAIN_BUDGET"


@dataclass(frozen=True)
class TrainConfig(StopRules):
    """Everything that decides a training's results (stored in ``train.config``).

    Attributes:
        budget: evaluations per job (the paper: 10000); a stop rule may end a job before.
        population: NCMA-ES population (the paper: 50).
        duration: simulated seconds per episode; None: each task's own (240 s, hill 120).
        seed: seeds every job's search and episodes.
        novelty_step: weight moved from novelty to score per generation (0.05).
        k: neighbours of the novelty (15).
        timestep: the physics step of the episodes, s (a divisor of the 0.1 s control
            period). None only for a training made before trainings recorded their step
            (:meth:`from_dict`): it can be read, not resumed.

    The stop rules' fields (``target``, ``stagnation_generations``...) are those of
    :class:`are_evo.downstream.StopRules`, ARE's values by default;
    ``StopRules.of(config)`` gives them as a plain :class:`~are_evo.downstream.StopRules`.

    Raises:
        ValueError: a budget below 1, a population below 2, a duration that is not a
            positive number, a negative step, k below 1, a rule out of range.
    """

    # the help sentences of the fields' options (``{default}``: ``default VALUE``;
    # are_evo.cli.common.field_help); k has no option
    budget: int = field(default=10000, metadata={
        "help": "evaluations per robot and task ({default})"})
    population: int = field(default=50, metadata={"help": "NCMA-ES population ({default})"})
    duration: float | None = field(default=None, metadata={
        "help": "simulated seconds per episode (default: the task's, 240 s; hill 120 s)"})
    seed: int = field(default=0, metadata={"help": "the training's seed ({default})"})
    novelty_step: float = field(default=0.05, metadata={
        "help": "weight moved from novelty to the task score per generation ({default}: pure "
                "score from generation {generations})"})
    k: int = 15
    timestep: float | None = field(default=TIMESTEP, metadata={"help": TIMESTEP_HELP})

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.timestep is not None:
            control_substeps(self.timestep)
        for name, least in (("budget", 1), ("population", 2), ("k", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise ValueError(f"{name} must be an integer of at least {least}, got "
                                 f"{value!r}")
        for name, most in (("budget", MAX_TRAIN_BUDGET), ("population", MAX_TRAIN_POPULATION),
                           ("max_population", MAX_TRAIN_POPULATION)):
            if getattr(self, name) > most:
                raise ValueError(f"{name} {getattr(self, name)} is above {most}, the most a "
                                 f"training holds ({MAX_TRAIN_HELP})")
        if self.duration is not None and not (math.isfinite(self.duration)
                                              and self.duration > 0):
            raise ValueError(f"duration must be positive seconds (or None for the task's), "
                             f"got {self.duration}")
        if not (math.isfinite(self.novelty_step) and self.novelty_step >= 0):
            raise ValueError(f"novelty_step must be a number of at least 0, got "
                             f"{self.novelty_step}")

    def to_dict(self) -> dict[str, Any]:
        """The configuration as plain JSON data."""
        return asdict(self)

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any]) -> TrainConfig:
        """A configuration from :meth:`to_dict`'s data (extra keys, such as the tasks and
        the executor stored beside it, are ignored).

        A configuration stored before trainings recorded their step has ``timestep``
        None.

        Raises:
            ValueError: values refused as by the constructor.
        """
        return cls(**{"timestep": None,
                      **{k: doc[k] for k in cls.__dataclass_fields__ if k in doc}})


@dataclass(frozen=True)
class TrainJob:
    """One robot to train on one task.

    Attributes:
        robot: its name: ``fittest``, ``middle``, ``sparsest`` or a robot file's stem
            (:data:`ROBOT_NAME`: it names the files :func:`write_trained` writes).
        task: a downstream task (:data:`DOWNSTREAM_TASKS`).
        design: the design document (JSON text).
        evaluation_id: the run.db evaluation it came from (None for a robot file).
        method: that run's method, ``mehk`` or ``mefc`` (None for a robot file).

    Raises:
        ValueError: a robot name that is not a plain file name, an unknown task.
    """

    robot: str
    task: str
    design: str
    evaluation_id: int | None = None
    method: str | None = None

    def __post_init__(self) -> None:
        check_robot_name(self.robot)
        if self.task not in DOWNSTREAM_TASKS:
            raise ValueError(f"unknown downstream task {self.task!r}; expected one of "
                             f"{', '.join(DOWNSTREAM_TASKS)}")


@dataclass(frozen=True)
class JobResult:
    """A job as the training database holds it.

    Attributes:
        id: the job's id in ``train.db``.
        job: what it trains.
        status: ``pending``, ``running``, ``done`` or ``failed``.
        best_score: the best task score found (None before any).
        best_params: the parameters that scored it.
        evaluations: evaluations done.
        wall_time_s: the sum of their wall times.
        error: why it failed (empty otherwise).
        curve: (evaluations, best_so_far) after each generation.
        stop_rule: the rule that ended it (:data:`are_evo.downstream._ncmaes.STOP_RULES`; None
            until it is done).
        stop_generation: its last generation then.
    """

    id: int
    job: TrainJob
    status: str
    best_score: float | None
    best_params: tuple[float, ...] | None
    evaluations: int
    wall_time_s: float
    error: str = ""
    curve: tuple[tuple[int, float], ...] = field(default=(), repr=False)
    stop_rule: str | None = None
    stop_generation: int | None = None


# -- the database ---------------------------------------------------------------------


class TrainDatabase(SQLiteStore):
    """A training's database, open for the driver (read-write) or a reader (read-only).

    Open one with :meth:`create` or :meth:`open`; close it with :meth:`close` (or use it
    as a context manager).
    """

    FORMAT = StoreFormat(APPLICATION_ID, SCHEMA_VERSION, _SCHEMA, kind="training database",
                         driver="'are train' is driving this training",
                         rows=(("train", "train row"),), migrations=(_from_version_1,),
                         old_schemas=(_SCHEMA_1,))

    @classmethod
    def create(cls, path: str | Path, config: Mapping[str, Any], jobs: Sequence[TrainJob],
               n_params: Sequence[int | None], errors: Sequence[str], *, executor: str,
               workers: int) -> TrainDatabase:
        """Create the database of a new training, atomically, with its jobs.

        Args:
            path: the database file (``DIR/train.db``); must not exist.
            config: the full configuration (with a ``seed``).
            jobs: the jobs, in id order (ids 1, 2, ...).
            n_params: each job's parameter count (None for a job that cannot train).
            errors: each job's reason it cannot train ("" for the others; those jobs
                are created ``failed``).
            executor: where this session evaluates (the executor's name).
            workers: how many evaluations this session runs at once.

        Raises:
            FileExistsError: the file exists.
            DatabaseError: another driver holds its lock.
        """
        def fill(conn: sqlite3.Connection) -> None:
            conn.execute("INSERT INTO train (id, config, versions, seed, started, "
                         "status, executor, workers) "
                         "VALUES (1, ?, ?, ?, ?, 'running', ?, ?)",
                         (json.dumps(dict(config)), json.dumps(package_versions()),
                          int(config["seed"]), time.time(), executor, workers))
            conn.executemany(
                "INSERT INTO job (id, robot, evaluation_id, method, task, design, "
                "status, evaluations, wall_time_s, n_params, error) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, 0, 0.0, ?, ?)",
                [(i, j.robot, j.evaluation_id, j.method, j.task, j.design,
                  "failed" if e else "pending", p, e)
                 for i, (j, p, e) in enumerate(zip(jobs, n_params, errors, strict=True), 1)])

        return cls._create(path, fill)

    # -- writing ------------------------------------------------------------------------

    def set_status(self, status: str, *, executor: str | None = None,
                   workers: int | None = None) -> None:
        """Mark the training ``running`` (a session starts), ``done`` or ``stopped``."""
        ended = None if status == "running" else time.time()
        with self._conn:
            self._conn.execute("UPDATE train SET status = ?, ended = ?, "
                               "executor = coalesce(?, executor), "
                               "workers = coalesce(?, workers) WHERE id = 1",
                               (status, ended, executor, workers))

    def set_job_status(self, job_id: int, status: str, error: str = "") -> None:
        """Set a job's status (and its error, for ``failed``)."""
        with self._conn:
            self._conn.execute("UPDATE job SET status = ?, error = ? WHERE id = ?",
                               (status, error, job_id))

    def commit_generation(self, job_id: int, record: GenerationRecord,
                          results: Sequence[Mapping[str, Any]], seeds: Sequence[int], *,
                          best_params: np.ndarray | None, done: bool) -> None:
        """Commit one generation: its candidates, its curve row and the job's progress.

        Args:
            job_id: the job.
            record: what :meth:`~are_evo.downstream._ncmaes.NCMAES.tell` returned for it.
            results: each candidate's result (the dict of
                :func:`~are_evo.downstream.evaluate_controller`).
            seeds: each candidate's episode seed.
            best_params: the job's best parameters so far.
            done: whether the job is done with this generation.
        """
        g = record.generation
        rows = [(job_id, g, k, float(record.scores[k]), json_or_null(r["behaviour"]),
                 r["status"], float(record.novelty[k]), float(record.values[k]),
                 int(record.archived[k]), int(seeds[k]), float(r["wall_time_s"]),
                 r.get("worker"), r.get("error") or "") for k, r in enumerate(results)]
        wall = sum(row[10] for row in rows)
        with self._conn:
            self._conn.executemany("INSERT INTO candidate (job_id, generation, k, score, "
                                   "behaviour, status, novelty, value, archived, seed, "
                                   "wall_time_s, worker, error) "
                                   "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", rows)
            self._conn.execute("INSERT INTO generation (job_id, generation, evaluations, "
                               "novelty_weight, best_score, mean_score, best_so_far, "
                               "population, archive_size, restarted, recorded_at, rule) "
                               "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                               (job_id, g, record.evaluations, record.novelty_weight,
                                record.best_score, record.mean_score, record.best_so_far,
                                record.population, record.archive_size,
                                int(record.restarted), time.time(), record.rule))
            self._conn.execute("UPDATE job SET status = ?, best_score = ?, best_params = ?, "
                               "evaluations = ?, wall_time_s = wall_time_s + ?, "
                               "stop_rule = ?, stop_generation = ? WHERE id = ?",
                               ("done" if done else "running", record.best_so_far,
                                json_or_null(None if best_params is None
                                             else [float(v) for v in best_params]),
                                record.evaluations, wall, record.rule if done else None,
                                g if done else None, job_id))

    # -- reading ------------------------------------------------------------------------

    @reading
    def config(self) -> dict[str, Any]:
        """The stored configuration (``train.config``)."""
        (text,) = self._conn.execute("SELECT config FROM train WHERE id = 1").fetchone()
        return json.loads(text)

    @reading
    def status(self) -> str:
        """The training's status."""
        return self._conn.execute("SELECT status FROM train WHERE id = 1").fetchone()[0]

    @reading
    def last_recorded(self) -> float | None:
        """The Unix time of the latest generation recorded (None before any)."""
        return self._conn.execute("SELECT max(recorded_at) FROM generation").fetchone()[0]

    @reading
    def jobs(self) -> list[JobResult]:
        """Every job with its progress and learning curve, in id order.

        Raises:
            DatabaseError: a job that :class:`TrainJob` refuses (a robot name that is not
                a plain file name, an unknown task), or malformed parameters.
        """
        curves: dict[int, list[tuple[int, float]]] = {}
        for job_id, evaluations, best in self._conn.execute(
                "SELECT job_id, evaluations, best_so_far FROM generation "
                "ORDER BY job_id, generation"):
            curves.setdefault(job_id, []).append((evaluations, best))
        jobs = []
        for i, robot, evaluation_id, method, task, design, status, best, params, \
                evaluations, wall, error, stop_rule, stop_generation in self._conn.execute(
                    "SELECT id, robot, evaluation_id, method, task, design, status, "
                    "best_score, best_params, evaluations, wall_time_s, error, stop_rule, "
                    "stop_generation FROM job ORDER BY id"):
            try:
                job = TrainJob(robot, task, design, evaluation_id, method)
                stored = None if params is None else tuple(json.loads(params))
            except (ValueError, TypeError, RecursionError) as exc:
                raise DatabaseError(f"{self.path}: job {i} cannot be read ({exc})") from None
            jobs.append(JobResult(i, job, status, best, stored, evaluations, wall, error,
                                  tuple(curves.get(i, ())), stop_rule, stop_generation))
        return jobs

    @reading
    def n_params(self, job_id: int) -> int | None:
        """A job's parameter count (None for a job that could not train)."""
        return self._conn.execute("SELECT n_params FROM job WHERE id = ?",
                                  (job_id,)).fetchone()[0]

    @reading
    def recorded(self, job_id: int) -> list[tuple[np.ndarray, np.ndarray]]:
        """A job's committed generations: (scores, behaviours with NaN rows for none)."""
        generations: dict[int, list[tuple[float, Any]]] = {}
        for g, score, behaviour in self._conn.execute(
                "SELECT generation, score, behaviour FROM candidate WHERE job_id = ? "
                "ORDER BY generation, k", (job_id,)):
            generations.setdefault(g, []).append(
                (score, [math.nan, math.nan] if behaviour is None else json.loads(behaviour)))
        if sorted(generations) != list(range(len(generations))):
            raise DatabaseError(f"{self.path}: job {job_id} has gaps in its generations")
        return [(np.array([s for s, _ in rows]), np.array([b for _, b in rows], dtype=float))
                for _, rows in sorted(generations.items())]


def write_trained(train_dir: str | Path, results: Sequence[JobResult]) -> list[Path]:
    """Write the best controller of each job that has one, and each robot's design, to
    ``TRAIN_DIR/trained/``: ``<robot>-<task>.params.json`` (for ``are sim --controller
    elman --params``) beside ``<robot>.design.json``.

    Every path is checked before anything is written: each file lies directly in
    ``TRAIN_DIR/trained`` (resolved; ``trained`` may not be a link out of ``TRAIN_DIR``).

    Returns:
        the files written.

    Raises:
        ValueError: a robot name that is not a plain file name (:data:`ROBOT_NAME`), or
            a path that would leave ``TRAIN_DIR/trained``; nothing is written then.
    """
    out = Path(train_dir) / "trained"
    root = Path(train_dir).resolve() / "trained"
    if out.resolve() != root:
        raise ValueError(f"{out}: leads out of {train_dir} (a link?); refusing to write "
                         "the trained controllers there")
    planned = []
    for result in results:
        if result.best_params is None:
            continue
        robot = check_robot_name(result.job.robot)
        for name, text in ((f"{robot}.design.json", result.job.design),
                           (f"{robot}-{result.job.task}.params.json",
                            json.dumps(list(result.best_params)) + "\n")):
            planned.append((file_in(out, name, root), text))
    return [write_text_atomic(path, text) for path, text in planned]


def file_in(directory: Path, name: str, root: Path | None = None) -> Path:
    """``directory / name``, proven to be a file directly in ``directory``.

    Args:
        directory: where the file goes.
        name: the file's name, from data.
        root: ``directory`` resolved, if known.

    Raises:
        ValueError: a name that is a path (a separator, absolute, ``..``) or whose folder
            resolves elsewhere.
    """
    path = directory / name
    if name in ("", ".", "..") or path.name != name or \
            path.parent.resolve() != (root or directory.resolve()):
        raise ValueError(f"{path}: not a file of {directory}; refusing to write it")
    return path
