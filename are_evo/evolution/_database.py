"""The run database: one SQLite file (WAL mode) per run directory, ``RUN_DIR/run.db``.

Written by the driver only (it holds an exclusive lock on ``run.db.lock`` while the
database is open for writing, released when the driver ends, however it ends), readable
by anyone while the run goes on. Tables:

* ``run``: one row: the full configuration (JSON, with the history of the budget's
  extensions, :mod:`._budget`), the seed, the package versions,
  start and end times, the status (``running``, ``interrupted``, ``finished``), the
  executor and workers of the latest session;
* ``evaluation``: one row per finished evaluation, ``id`` = the candidate's id: parent,
  genome JSON, fitness, status, whether it counted against the budget, wall and
  simulated time, worker, the design's traits (voxel count, extents, organ counts) and
  sparse descriptor, the episode summary, the error, when it was recorded;
* ``state``: the loop's state (:meth:`are_evo.evolution._ame.AME.state`), saved in the same
  transaction as each evaluation, so that a run killed at any instant resumes from its
  last committed result;
* ``rescore``: the re-evaluations of a run's designs on fresh episode seeds
  (:func:`are_evo.evolution.rescore`), one row per (evaluation, controller, seed index):
  the seed, the score, the status, times, worker, episode summary, error (version 2).

Readers go through :class:`RunDatabase`'s reading methods (``docs/guide/reading-runs.md``
lists the flat table's columns and this schema).
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Collection, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from are_design.errors import FormatError
from are_design.genome import Genome
from are_evo.evolution._budget import BudgetExtension, extended, split_extensions
from are_evo.evolution._table import AXES, Evaluations, EvaluationTable, summary_columns
from are_evo.sqlite_store import (
    DatabaseError,
    SQLiteStore,
    StoreFormat,
    json_or_null,
    lock_path,
    reading,
)
from are_evo.version import package_versions

if TYPE_CHECKING:  # the loop (and the simulator it imports) stays out of a reader's process
    from are_evo.evolution._ame import Candidate

FILENAME = "run.db"
APPLICATION_ID = 0x41524531  # "ARE1": marks the file as an ARE run database
SCHEMA_VERSION = 2

_RESCORE_TABLE = """
CREATE TABLE rescore (
    evaluation_id INTEGER NOT NULL REFERENCES evaluation (id),
    controller TEXT NOT NULL,
    seed_index INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    fitness REAL NOT NULL,
    status TEXT NOT NULL,
    wall_time_s REAL NOT NULL,
    sim_time_s REAL NOT NULL,
    worker TEXT,
    summary TEXT,
    error TEXT NOT NULL,
    recorded_at REAL NOT NULL,
    PRIMARY KEY (evaluation_id, controller, seed_index)
);
"""

_SCHEMA_1 = """
CREATE TABLE run (
    id INTEGER PRIMARY KEY CHECK (id = 1),
    config TEXT NOT NULL,
    seed INTEGER NOT NULL,
    versions TEXT NOT NULL,
    started REAL NOT NULL,
    ended REAL,
    status TEXT NOT NULL,
    executor TEXT,
    workers INTEGER
);
CREATE TABLE evaluation (
    id INTEGER PRIMARY KEY,
    parent_id INTEGER,
    genome TEXT NOT NULL,
    fitness REAL,
    status TEXT NOT NULL,
    counted INTEGER NOT NULL,
    wall_time_s REAL NOT NULL,
    sim_time_s REAL NOT NULL,
    worker TEXT,
    voxel_count INTEGER,
    extents TEXT,
    wheels INTEGER,
    limbs INTEGER,
    sensors INTEGER,
    castors INTEGER,
    descriptor TEXT,
    summary TEXT,
    error TEXT NOT NULL,
    recorded_at REAL NOT NULL
);
CREATE INDEX evaluation_fitness ON evaluation (counted, fitness);
CREATE TABLE state (
    id INTEGER PRIMARY KEY CHECK (id = 1),
    ame TEXT NOT NULL,
    saved_at REAL NOT NULL
);
"""
_SCHEMA = _SCHEMA_1 + _RESCORE_TABLE


def _from_version_1(conn: sqlite3.Connection) -> None:
    """Version 1 had no re-scoring: add its (empty) table."""
    conn.execute(_RESCORE_TABLE)


#: The evaluation table's organ count columns, by organ type (one per
#: :data:`are_design.ORGAN_TYPES`, which tests/are_evo/test_database.py checks: importing
#: the catalogue here would load the mesh libraries into every reader of a run).
ORGAN_COLUMNS = {"wheel": "wheels", "limb": "limbs", "sensor": "sensors", "castor": "castors"}
#: The evaluation table's columns that :meth:`RunDatabase.evaluation_table` copies as
#: they are (``counted`` as a boolean), in its order.
PLAIN_COLUMNS = ("id", "parent_id", "status", "counted", "fitness", "wall_time_s",
                 "sim_time_s", "worker", "voxel_count", *ORGAN_COLUMNS.values(), "error",
                 "recorded_at")


@dataclass(frozen=True)
class RunInfo:
    """The ``run`` row.

    Attributes:
        config: the configuration as stored (see :meth:`are_evo.evolution._ame.RunConfig.to_dict`).
        seed: the run's seed.
        versions: package name -> version.
        started, ended: Unix times (ended None while not finished or interrupted).
        status: ``running`` (or killed), ``interrupted`` or ``finished``.
        executor, workers: those of the latest session.
        extensions: the raises of its budget, oldest first (:mod:`._budget`; ``config``
            holds the budget after the last, and not this history).
    """

    config: dict[str, Any]
    seed: int
    versions: dict[str, str]
    started: float
    ended: float | None
    status: str
    executor: str | None
    workers: int | None
    extensions: tuple[BudgetExtension, ...] = ()


@dataclass(frozen=True)
class EvaluationRow:
    """One recorded evaluation, without its genome and its JSON columns.

    Attributes:
        id: the candidate's id; parent_id: its parent's (None for a random genome).
        fitness: the score (None for a non-viable design).
        status: ``ok``, ``unstable``, ``failed`` or ``non-viable``.
        counted: whether it counted against the budget.
        voxel_count, wheels, limbs, sensors, castors: the design's traits (None where
            the design was never decoded that far).
    """

    id: int
    parent_id: int | None
    fitness: float | None
    status: str
    counted: bool
    voxel_count: int | None
    wheels: int | None
    limbs: int | None
    sensors: int | None
    castors: int | None


@dataclass(frozen=True)
class RescoreRow:
    """One re-evaluation of a recorded design (:func:`are_evo.evolution.rescore`).

    Attributes:
        evaluation_id: the evaluation whose design was re-evaluated.
        controller: what drove it (``hk``, ``fixed``, ``fixed-are``, ``scripted``).
        seed_index: which of the design's fresh seeds (0, 1, ...).
        seed: the episode seed.
        fitness: the score (0 for an episode that failed).
        status: the episode's status (``ok``, ``unstable``, ``failed``).
        wall_time_s: the wall time of the episode, s.
    """

    evaluation_id: int
    controller: str
    seed_index: int
    seed: int
    fitness: float
    status: str
    wall_time_s: float


@dataclass(frozen=True)
class RunSummary:
    """A run at a glance, as its database holds it (:meth:`RunDatabase.summary`).

    Attributes:
        info: the ``run`` row (configuration, status, versions, times).
        counted: evaluations counted against the budget.
        by_status: evaluation status -> how many were recorded.
        wall_time_median_s, wall_time_total_s: wall time of the simulated evaluations
            (every status but ``non-viable``); None without any.
        first_recorded, last_recorded: Unix times of the first and last result (None
            without any).
        best: the fittest counted evaluation (None without any).
    """

    info: RunInfo
    counted: int
    by_status: dict[str, int]
    wall_time_median_s: float | None
    wall_time_total_s: float
    first_recorded: float | None
    last_recorded: float | None
    best: EvaluationRow | None

    @property
    def evaluated(self) -> int:
        """Every recorded evaluation, counted or not."""
        return sum(self.by_status.values())

    @property
    def budget(self) -> int:
        """The run's budget of counted evaluations."""
        return int(self.info.config["budget"])

    @property
    def finished(self) -> bool:
        """Whether the whole budget is counted."""
        return self.counted >= self.budget


_ROW_COLUMNS = ("id, parent_id, fitness, status, counted, voxel_count, wheels, limbs, "
                "sensors, castors")


def _row(row: sqlite3.Row) -> EvaluationRow:
    return EvaluationRow(row["id"], row["parent_id"], row["fitness"], row["status"],
                         bool(row["counted"]), row["voxel_count"], row["wheels"],
                         row["limbs"], row["sensors"], row["castors"])


def only_leftovers(run_dir: str | Path, also: Collection[str] = ()) -> bool:
    """Whether a directory holds nothing but what a :meth:`RunDatabase.create` killed
    before it finished leaves behind (its lock, its temporary file), files named ``also``."""
    return all(p.name == lock_path(Path(FILENAME)).name or p.name.startswith(f".{FILENAME}.")
               or p.name in also for p in Path(run_dir).iterdir())


class RunDatabase(SQLiteStore):
    """A run's database, open for the driver (read-write) or a reader (read-only).

    Open one with :meth:`create` or :meth:`open`; close it with :meth:`close` (or use
    it as a context manager).
    """

    FORMAT = StoreFormat(APPLICATION_ID, SCHEMA_VERSION, _SCHEMA, kind="run database",
                         driver="'are evolve' is driving this run",
                         rows=(("run", "run"), ("state", "saved state")),
                         migrations=(_from_version_1,), old_schemas=(_SCHEMA_1,))

    # -- opening --------------------------------------------------------------------------

    @classmethod
    def create(cls, path: str | Path, config: Mapping[str, Any], state: Mapping[str, Any],
               *, executor: str, workers: int) -> RunDatabase:
        """Create the database of a new run, atomically, with its initial loop state.

        Args:
            path: the database file (``RUN_DIR/run.db``); must not exist.
            config: the full configuration (with a ``seed``).
            state: the loop's initial state.
            executor: where this session evaluates (the executor's name).
            workers: how many evaluations this session runs at once.

        Raises:
            FileExistsError: the file exists.
            DatabaseError: another driver holds its lock.
        """
        def fill(conn: sqlite3.Connection) -> None:
            now = time.time()
            conn.execute("INSERT INTO run (id, config, seed, versions, started, "
                         "status, executor, workers) "
                         "VALUES (1, ?, ?, ?, ?, 'running', ?, ?)",
                         (json.dumps(dict(config)), int(config["seed"]),
                          json.dumps(package_versions()), now, executor, workers))
            conn.execute("INSERT INTO state (id, ame, saved_at) VALUES (1, ?, ?)",
                         (json.dumps(dict(state)), now))

        return cls._create(path, fill)

    # -- writing (the driver) -----------------------------------------------------------

    def record(self, candidate: Candidate, result: Mapping[str, Any], counted: bool,
               state: Mapping[str, Any]) -> None:
        """Commit one finished evaluation and the loop's state after it, together.

        Args:
            candidate: the candidate evaluated.
            result: its result (:func:`are_evo.evolution.evaluate`'s dict).
            counted: whether it counted against the budget.
            state: the loop's state once told (:meth:`are_evo.evolution._ame.AME.state`).

        Raises:
            sqlite3.IntegrityError: the candidate was recorded before (the transaction
                is rolled back).
        """
        organs = result.get("organ_counts") or {}
        row = {
            "id": candidate.id, "parent_id": candidate.parent_id,
            "genome": candidate.genome.to_json(), "fitness": result["fitness"],
            "status": result["status"], "counted": int(counted),
            "wall_time_s": result["wall_time_s"], "sim_time_s": result["sim_time_s"],
            "worker": result.get("worker"), "voxel_count": result.get("voxel_count"),
            "extents": json_or_null(result.get("extents")),
            **{column: organs.get(kind) for kind, column in ORGAN_COLUMNS.items()},
            "descriptor": json_or_null(result.get("descriptor")),
            "summary": json_or_null(result.get("summary")),
            "error": result.get("error") or "", "recorded_at": time.time(),
        }
        names = ", ".join(row)
        marks = ", ".join(f":{name}" for name in row)
        with self._conn:
            self._conn.execute(f"INSERT INTO evaluation ({names}) VALUES ({marks})", row)
            self._conn.execute("UPDATE state SET ame = ?, saved_at = ? WHERE id = 1",
                               (json.dumps(dict(state)), row["recorded_at"]))

    def record_rescore(self, evaluation_id: int, controller: str, seed_index: int, seed: int,
                       result: Mapping[str, Any]) -> None:
        """Commit one re-evaluation of a recorded design.

        Args:
            evaluation_id: the evaluation whose design was re-evaluated.
            controller: what drove it.
            seed_index: which of its fresh seeds.
            seed: the episode seed.
            result: the evaluation's result (:func:`are_evo.evolution.evaluate`'s dict).

        Raises:
            sqlite3.IntegrityError: that re-evaluation was recorded before, or there is no
                such evaluation (the transaction is rolled back).
        """
        with self._conn:
            self._conn.execute(
                "INSERT INTO rescore (evaluation_id, controller, seed_index, seed, fitness, "
                "status, wall_time_s, sim_time_s, worker, summary, error, recorded_at) "
                "SELECT ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ? WHERE EXISTS "
                "(SELECT 1 FROM evaluation WHERE id = ?)",
                (evaluation_id, controller, seed_index, seed, result["fitness"] or 0.0,
                 result["status"], result["wall_time_s"], result["sim_time_s"],
                 result.get("worker"), json_or_null(result.get("summary")),
                 result.get("error") or "", time.time(), evaluation_id))
            if self._conn.execute("SELECT changes()").fetchone()[0] != 1:
                raise sqlite3.IntegrityError(f"no evaluation {evaluation_id} to re-score")

    def extend_budget(self, budget: int, state: Mapping[str, Any]) -> None:
        """Commit a raise of the run's budget (:mod:`._budget`): the stored configuration's
        budget, with the extension in its history, and the loop's state, together.

        Args:
            budget: the new budget (:func:`._budget.check_budget` checked it).
            state: the loop's state with that budget.
        """
        with self._conn:
            (text,) = self._conn.execute("SELECT config FROM run WHERE id = 1").fetchone()
            now = time.time()
            config = extended(json.loads(text), budget, int(state["counted"]), now)
            self._conn.execute("UPDATE run SET config = ? WHERE id = 1", (json.dumps(config),))
            self._conn.execute("UPDATE state SET ame = ?, saved_at = ? WHERE id = 1",
                               (json.dumps(dict(state)), now))

    def set_status(self, status: str, *, executor: str | None = None,
                   workers: int | None = None) -> None:
        """Mark the run ``running`` (a session starts), ``interrupted`` or ``finished``.

        Args:
            status: the new status; ``interrupted`` and ``finished`` set the end time.
            executor: the session's executor, when it starts.
            workers: the session's worker count, when it starts.
        """
        ended = None if status == "running" else time.time()
        with self._conn:
            self._conn.execute("UPDATE run SET status = ?, ended = ?, "
                               "executor = coalesce(?, executor), "
                               "workers = coalesce(?, workers) WHERE id = 1",
                               (status, ended, executor, workers))

    # -- reading --------------------------------------------------------------------------

    @reading
    def run_info(self) -> RunInfo:
        """The ``run`` row."""
        config, seed, versions, started, ended, status, executor, workers = \
            self._conn.execute("SELECT config, seed, versions, started, ended, status, "
                               "executor, workers FROM run WHERE id = 1").fetchone()
        try:
            plain, extensions = split_extensions(json.loads(config))
        except (TypeError, KeyError) as exc:
            raise DatabaseError(f"{self.path}: corrupt budget history ({exc})") from None
        return RunInfo(plain, seed, json.loads(versions), started, ended, status, executor,
                       workers, extensions)

    @reading
    def state(self) -> dict[str, Any]:
        """The loop's last committed state."""
        (text,) = self._conn.execute("SELECT ame FROM state WHERE id = 1").fetchone()
        return json.loads(text)

    @reading
    def genomes(self, ids: Iterable[int]) -> dict[int, Genome]:
        """The genomes of recorded evaluations, by id (missing ids are left out).

        Raises:
            DatabaseError: a stored genome that this toolkit cannot read (of another
                version, or malformed); the message names the file and the evaluation.
        """
        wanted = [int(i) for i in ids]
        rows = self._conn.execute(
            "SELECT id, genome FROM evaluation WHERE id IN (SELECT value FROM json_each(?))",
            (json.dumps(wanted),))
        genomes = {}
        for i, text in rows:
            try:
                genomes[i] = Genome.from_json(text)
            except (FormatError, TypeError, RecursionError) as exc:
                raise DatabaseError(f"{self.path}: the genome of evaluation {i} cannot be "
                                    f"read ({exc})") from None
        return genomes

    @reading
    def counted(self) -> int:
        """How many evaluations counted against the budget."""
        return self._conn.execute("SELECT count(*) FROM evaluation WHERE counted = 1"
                                  ).fetchone()[0]

    @reading
    def rows(self, ids: Iterable[int]) -> dict[int, EvaluationRow]:
        """The recorded evaluations of ``ids``, by id (missing ids are left out)."""
        rows = self.query(f"SELECT {_ROW_COLUMNS} FROM evaluation WHERE id IN (SELECT value "
                          "FROM json_each(?))", (json.dumps([int(i) for i in ids]),))
        return {row["id"]: _row(row) for row in rows}

    @reading
    def best(self, n: int, *, ok_only: bool = True) -> list[EvaluationRow]:
        """The ``n`` fittest counted evaluations, fittest first (the lower id of equals).

        Args:
            n: how many (at least 0).
            ok_only: only episodes that ended ``ok`` (an unstable episode's score is not
                trusted); False: every status.
        """
        status = "AND status = 'ok' " if ok_only else ""
        rows = self.query(f"SELECT {_ROW_COLUMNS} FROM evaluation WHERE counted = 1 {status}"
                          "ORDER BY fitness DESC, id LIMIT ?", (int(n),))
        return [_row(row) for row in rows]

    @reading
    def evaluation_ids(self) -> list[int]:
        """Every recorded evaluation's id (each had an episode seed of its own), in order."""
        return [i for (i,) in self._conn.execute("SELECT id FROM evaluation ORDER BY id")]

    @reading
    def rescores(self, controller: str | None = None) -> list[RescoreRow]:
        """The recorded re-evaluations (of one controller, or all), by evaluation id,
        controller and seed index."""
        where, args = ("WHERE controller = ? ", (controller,)) if controller else ("", ())
        rows = self.query("SELECT evaluation_id, controller, seed_index, seed, fitness, "
                          f"status, wall_time_s FROM rescore {where}"
                          "ORDER BY evaluation_id, controller, seed_index", args)
        return [RescoreRow(*row) for row in rows]

    @reading
    def counted_times(self, n: int) -> list[float]:
        """The recorded times of the run's latest counted results.

        Args:
            n: how many, at least 1.

        Returns:
            their Unix times, oldest first (fewer where fewer are counted).

        Raises:
            ValueError: ``n`` below 1.
        """
        if n < 1:
            raise ValueError(f"n must be at least 1, got {n}")
        rows = self._conn.execute("SELECT recorded_at FROM evaluation WHERE counted = 1 "
                                  "ORDER BY recorded_at DESC LIMIT ?", (n,)).fetchall()
        return [t for (t,) in reversed(rows)]

    @reading
    def last_rescored(self) -> float | None:
        """The Unix time of the latest re-evaluation (None without any)."""
        return self._conn.execute("SELECT max(recorded_at) FROM rescore").fetchone()[0]

    @reading
    def summary(self) -> RunSummary:
        """The run at a glance: its ``run`` row, budget used, timings, the fittest design."""
        by_status = dict(self._conn.execute(
            "SELECT status, count(*) FROM evaluation GROUP BY status").fetchall())
        walls = [w for (w,) in self._conn.execute(
            "SELECT wall_time_s FROM evaluation WHERE status != 'non-viable'")]
        first, last = self._conn.execute(
            "SELECT min(recorded_at), max(recorded_at) FROM evaluation").fetchone()
        best = self.best(1, ok_only=False)
        return RunSummary(self.run_info(), self.counted(), by_status,
                          float(np.median(walls)) if walls else None, float(sum(walls)),
                          first, last, best[0] if best else None)

    @reading
    def counted_evaluations(self) -> Evaluations:
        """Every counted evaluation that has a score, as arrays (see :class:`Evaluations`)."""
        organ_columns = tuple(ORGAN_COLUMNS.values())
        rows = self.query("SELECT id, fitness, status, wall_time_s, voxel_count, extents, "
                          f"{', '.join(organ_columns)} FROM evaluation "
                          "WHERE counted = 1 AND fitness IS NOT NULL ORDER BY id")

        def column(key: str) -> np.ndarray:
            return np.array([np.nan if r[key] is None else r[key] for r in rows], dtype=float)

        extents = np.full((len(rows), 3), np.nan)
        for k, row in enumerate(rows):
            if row["extents"] is not None:
                extents[k] = json.loads(row["extents"])
        return Evaluations(
            ids=np.array([r["id"] for r in rows], dtype=np.int64), fitness=column("fitness"),
            ok=np.array([r["status"] == "ok" for r in rows], dtype=bool),
            wall_time_s=column("wall_time_s"), voxel_count=column("voxel_count"),
            extents=extents, organs={key: column(key) for key in organ_columns})

    @reading
    def evaluation_table(self) -> EvaluationTable:
        """Every recorded evaluation, counted or not, as one flat table: a row each, in id
        order (:class:`EvaluationTable`; ``are runs RUN --csv/--json`` writes it).

        The columns, in order: the evaluation table's own (:data:`PLAIN_COLUMNS`, with
        ``counted`` a boolean); ``extents.x``, ``extents.y``, ``extents.z`` (the chassis
        extents, m); ``summary.KEY`` for each entry of the episode summaries that is a
        number, a text or a boolean (``summary.cells_visited``, a non-viable design's
        ``summary.reason``), ``summary.KEY.x``, ``.y`` (, ``.z``) for each that is a point of
        2 or 3 numbers (``summary.final_position_m.x``), sorted by name and empty in a row
        without that entry; ``descriptor`` (the sparse descriptor). The genome and the
        other summary entries (grids, longer lists) are kept beside the rows.

        Raises:
            DatabaseError: a JSON column that does not hold what the run wrote there.
        """
        rows: list[dict[str, Any]] = []
        genomes: list[dict[str, Any]] = []
        summaries: list[dict[str, Any]] = []
        for record in self.query("SELECT * FROM evaluation ORDER BY id"):
            decoded: dict[str, Any] = {key: None if record[key] is None else json.loads(record[key])
                       for key in ("genome", "extents", "summary", "descriptor")}
            summary = dict(decoded["summary"] or {})
            rows.append({**{name: record[name] for name in PLAIN_COLUMNS},
                         "counted": bool(record["counted"]),
                         **dict(zip((f"extents.{axis}" for axis in AXES),
                                    decoded["extents"] or [None] * len(AXES), strict=True)),
                         **summary_columns(summary), "descriptor": decoded["descriptor"]})
            genomes.append(decoded["genome"])
            summaries.append(summary)
        names = sorted({name for row in rows for name in row if name.startswith("summary.")})
        columns = (*PLAIN_COLUMNS, *(f"extents.{axis}" for axis in AXES), *names, "descriptor")
        return EvaluationTable(columns, tuple({name: row.get(name) for name in columns}
                                              for row in rows), tuple(genomes), tuple(summaries))

    @reading
    def descriptors(self, statuses: Iterable[str]) -> list[tuple[int, float | None, str, Any]]:
        """The evaluations of the given statuses that have a descriptor, counted or not,
        in id order, as (id, fitness, status, descriptor decoded from JSON).

        Raises:
            DatabaseError: a descriptor that is not JSON.
        """
        wanted = list(statuses)
        marks = ", ".join("?" * len(wanted))
        rows = self.query(f"SELECT id, fitness, status, descriptor FROM evaluation WHERE "
                          f"status IN ({marks}) AND descriptor IS NOT NULL ORDER BY id", wanted)
        try:
            return [(r["id"], r["fitness"], r["status"], json.loads(r["descriptor"]))
                    for r in rows]
        except json.JSONDecodeError as exc:
            raise DatabaseError(f"{self.path}: malformed descriptor in the evaluation table "
                                f"({exc})") from None
