"""The run database: one SQLite file (WAL mode) per run directory, ``RUN_DIR/run.db``.

Written by the driver only (it holds an exclusive lock on ``run.db.lock`` while the
database is open for writing, released when the driver ends, however it ends), readable
by anyone while the run goes on. Tables:

* ``run``: one row: the full configuration (JSON), the seed, the package versions,
  start and end times, the status (``running``, ``interrupted``, ``finished``), the
  executor and workers of the latest session;
* ``evaluation``: one row per finished evaluation, ``id`` = the candidate's id: parent,
  genome JSON, fitness, status, whether it counted against the budget, wall and
  simulated time, worker, the design's traits (voxel count, extents, organ counts) and
  sparse descriptor, the episode summary, the error, when it was recorded;
* ``state``: the loop's state (:meth:`are_evo.ame.AME.state`), saved in the same
  transaction as each evaluation, so that a run killed at any instant resumes from its
  last committed result.
"""

from __future__ import annotations

import fcntl
import importlib.metadata
import json
import os
import platform
import sqlite3
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from are_design import ORGAN_TYPES, Genome
from are_evo.ame import Candidate

FILENAME = "run.db"
APPLICATION_ID = 0x41524531  # "ARE1": marks the file as an ARE run database
SCHEMA_VERSION = 1

_SCHEMA = """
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

#: The evaluation table's organ count columns, by organ type.
ORGAN_COLUMNS = {"wheel": "wheels", "limb": "limbs", "sensor": "sensors", "castor": "castors"}
assert set(ORGAN_COLUMNS) == set(ORGAN_TYPES)


class DatabaseError(Exception):
    """A file that is not a readable ARE run database, or one that another driver holds;
    the message says why."""


@dataclass(frozen=True)
class RunInfo:
    """The ``run`` row.

    Attributes:
        config: the configuration as stored (see :meth:`are_evo.ame.RunConfig.to_dict`).
        seed: the run's seed.
        versions: package name -> version.
        started, ended: Unix times (ended None while not finished or interrupted).
        status: ``running`` (or killed), ``interrupted`` or ``finished``.
        executor, workers: those of the latest session.
    """

    config: dict[str, Any]
    seed: int
    versions: dict[str, str]
    started: float
    ended: float | None
    status: str
    executor: str | None
    workers: int | None


def package_versions() -> dict[str, str]:
    """The versions that decide a run's numbers: Python, numpy, MuJoCo, the toolkit."""
    import mujoco
    import numpy

    try:
        toolkit = importlib.metadata.version("are-toolkit")
    except importlib.metadata.PackageNotFoundError:
        toolkit = "unknown"
    return {"python": platform.python_version(), "numpy": numpy.__version__,
            "mujoco": mujoco.__version__, "are-toolkit": toolkit}


def _connect(path: Path, *, readonly: bool = False) -> sqlite3.Connection:
    uri = f"{path.resolve().as_uri()}?mode={'ro' if readonly else 'rw'}"
    conn = sqlite3.connect(uri, uri=True, timeout=30.0)
    conn.execute("PRAGMA busy_timeout = 30000")
    if not readonly:
        conn.execute("PRAGMA synchronous = FULL")  # a commit survives a power cut
    return conn


def _lock_path(path: Path) -> Path:
    return path.with_name(f"{path.name}.lock")


def _take_lock(path: Path) -> int:
    """Hold the driver's lock of the database at ``path``: its file descriptor.

    Raises:
        DatabaseError: another process holds it.
    """
    fd = os.open(_lock_path(path), os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise DatabaseError(f"{path}: another 'are evolve' is driving this run") from None
    return fd


def driver_running(path: str | Path) -> bool:
    """Whether a driver holds the run database at ``path`` open for writing now."""
    path = Path(path)
    if not _lock_path(path).exists():
        return False
    try:
        os.close(_take_lock(path))
    except DatabaseError:
        return True
    return False


def only_leftovers(run_dir: str | Path) -> bool:
    """Whether a directory holds nothing but what a :meth:`RunDatabase.create` killed
    before it finished leaves behind (its lock, its temporary file), or nothing at all."""
    return all(p.name == _lock_path(Path(FILENAME)).name or p.name.startswith(f".{FILENAME}.")
               for p in Path(run_dir).iterdir())


class RunDatabase:
    """A run's database, open for the driver (read-write) or a reader (read-only).

    Open one with :meth:`create` or :meth:`open`; close it with :meth:`close` (or use
    it as a context manager).
    """

    def __init__(self, conn: sqlite3.Connection, path: Path, lock: int | None) -> None:
        self._conn = conn
        self._lock = lock
        self.path = path

    # -- opening --------------------------------------------------------------------------

    @classmethod
    def create(cls, path: str | Path, config: Mapping[str, Any], state: Mapping[str, Any],
               *, executor: str, workers: int) -> RunDatabase:
        """Create the database of a new run, atomically, with its initial loop state.

        Args:
            path: the database file (``RUN_DIR/run.db``); must not exist.
            config: the full configuration (with a ``seed``).
            state: the loop's initial state.
            executor, workers: where this session evaluates.

        Raises:
            FileExistsError: the file exists.
            DatabaseError: another driver holds its lock.
        """
        path = Path(path)
        if path.exists():
            raise FileExistsError(f"{path} exists")
        path.parent.mkdir(parents=True, exist_ok=True)
        lock = _take_lock(path)
        temp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        temp.unlink(missing_ok=True)
        try:
            conn = sqlite3.connect(temp)
            try:
                conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
                conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
                conn.execute("PRAGMA journal_mode = WAL")  # stored in the file
                conn.executescript(_SCHEMA)
                now = time.time()
                with conn:
                    conn.execute("INSERT INTO run (id, config, seed, versions, started, "
                                 "status, executor, workers) "
                                 "VALUES (1, ?, ?, ?, ?, 'running', ?, ?)",
                                 (json.dumps(dict(config)), int(config["seed"]),
                                  json.dumps(package_versions()), now, executor, workers))
                    conn.execute("INSERT INTO state (id, ame, saved_at) VALUES (1, ?, ?)",
                                 (json.dumps(dict(state)), now))
            finally:
                conn.close()  # the last connection: the WAL is checkpointed and removed
            os.replace(temp, path)
        except BaseException:
            os.close(lock)
            raise
        finally:
            for leftover in (temp, Path(f"{temp}-wal"), Path(f"{temp}-shm")):
                leftover.unlink(missing_ok=True)
        return cls(_connect(path), path, lock)

    @classmethod
    def open(cls, path: str | Path, *, readonly: bool = False) -> RunDatabase:
        """Open an existing run database.

        Args:
            path: the database file.
            readonly: open for reading only (a report while the run goes on); else take
                the driver's lock.

        Raises:
            DatabaseError: no such file, not an SQLite file, not an ARE run database, or
                (for writing) another driver holds it.
        """
        path = Path(path)
        if not path.is_file():
            raise DatabaseError(f"{path}: no run database here")
        lock = None if readonly else _take_lock(path)
        conn = None
        try:
            conn = _connect(path, readonly=readonly)
            _check(conn, path)
        except BaseException as exc:
            if conn is not None:
                conn.close()
            if lock is not None:
                os.close(lock)
            if isinstance(exc, sqlite3.DatabaseError):
                raise DatabaseError(f"{path}: corrupt or not a run database ({exc})") from None
            raise
        return cls(conn, path, lock)

    def close(self) -> None:
        """Close the connection (the last one checkpoints the WAL) and free the lock."""
        self._conn.close()
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

    def __enter__(self) -> RunDatabase:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    # -- writing (the driver) -----------------------------------------------------------

    def record(self, candidate: Candidate, result: Mapping[str, Any], counted: bool,
               state: Mapping[str, Any]) -> None:
        """Commit one finished evaluation and the loop's state after it, together.

        Args:
            candidate: the candidate evaluated.
            result: its result (:func:`are_evo.evaluation.evaluate`'s dict).
            counted: whether it counted against the budget.
            state: the loop's state once told (:meth:`are_evo.ame.AME.state`).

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
            "extents": _json_or_null(result.get("extents")),
            **{column: organs.get(kind) for kind, column in ORGAN_COLUMNS.items()},
            "descriptor": _json_or_null(result.get("descriptor")),
            "summary": _json_or_null(result.get("summary")),
            "error": result.get("error") or "", "recorded_at": time.time(),
        }
        names = ", ".join(row)
        marks = ", ".join(f":{name}" for name in row)
        with self._conn:
            self._conn.execute(f"INSERT INTO evaluation ({names}) VALUES ({marks})", row)
            self._conn.execute("UPDATE state SET ame = ?, saved_at = ? WHERE id = 1",
                               (json.dumps(dict(state)), row["recorded_at"]))

    def set_status(self, status: str, *, executor: str | None = None,
                   workers: int | None = None) -> None:
        """Mark the run ``running`` (a session starts), ``interrupted`` or ``finished``.

        Args:
            status: the new status; ``interrupted`` and ``finished`` set the end time.
            executor, workers: the session's, when it starts.
        """
        ended = None if status == "running" else time.time()
        with self._conn:
            self._conn.execute("UPDATE run SET status = ?, ended = ?, "
                               "executor = coalesce(?, executor), "
                               "workers = coalesce(?, workers) WHERE id = 1",
                               (status, ended, executor, workers))

    # -- reading --------------------------------------------------------------------------

    def run_info(self) -> RunInfo:
        """The ``run`` row."""
        config, seed, versions, started, ended, status, executor, workers = \
            self._conn.execute("SELECT config, seed, versions, started, ended, status, "
                               "executor, workers FROM run WHERE id = 1").fetchone()
        return RunInfo(json.loads(config), seed, json.loads(versions), started, ended,
                       status, executor, workers)

    def state(self) -> dict[str, Any]:
        """The loop's last committed state."""
        (text,) = self._conn.execute("SELECT ame FROM state WHERE id = 1").fetchone()
        return json.loads(text)

    def genomes(self, ids: Iterable[int]) -> dict[int, Genome]:
        """The genomes of recorded evaluations, by id (missing ids are left out)."""
        wanted = [int(i) for i in ids]
        rows = self._conn.execute(
            "SELECT id, genome FROM evaluation WHERE id IN (SELECT value FROM json_each(?))",
            (json.dumps(wanted),))
        return {i: Genome.from_json(text) for i, text in rows}

    def query(self, sql: str, parameters: Iterable[Any] = ()) -> list[sqlite3.Row]:
        """Rows of a read query, addressable by column name."""
        cursor = self._conn.cursor()
        cursor.row_factory = sqlite3.Row
        return cursor.execute(sql, tuple(parameters)).fetchall()

    def journal_mode(self) -> str:
        """SQLite's journal mode of the file (``wal``)."""
        return self._conn.execute("PRAGMA journal_mode").fetchone()[0]


def _check(conn: sqlite3.Connection, path: Path) -> None:
    """Raise DatabaseError unless ``conn`` is on an ARE run database of this version."""
    (app,), (version,) = (conn.execute(f"PRAGMA {p}").fetchone()
                          for p in ("application_id", "user_version"))
    if app != APPLICATION_ID:
        raise DatabaseError(f"{path}: not an ARE run database")
    if version != SCHEMA_VERSION:
        raise DatabaseError(f"{path}: run database version {version}; this toolkit "
                            f"reads version {SCHEMA_VERSION}")
    if conn.execute("SELECT count(*) FROM run").fetchone()[0] != 1:
        raise DatabaseError(f"{path}: the run database has no run")
    if conn.execute("SELECT count(*) FROM state").fetchone()[0] != 1:
        raise DatabaseError(f"{path}: the run database has no saved state")


def _json_or_null(value: Any) -> str | None:
    return None if value is None else json.dumps(value)
