"""The SQLite machinery shared by the toolkit's databases (``run.db``, ``train.db``).

A database is one SQLite file in WAL mode, written by one driver only: the driver holds
an exclusive ``flock`` on ``FILE.lock`` while the database is open for writing (released
when the driver ends, however it ends); anyone may read it meanwhile. A new database is
built in a temporary file beside it (format marks, schema, initial rows) and moved into
place, so that it exists complete or not at all. Its ``application_id`` marks its kind,
its ``user_version`` the schema version; :meth:`SQLiteStore.open` checks both.
"""

from __future__ import annotations

import fcntl
import json
import os
import sqlite3
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Self


class DatabaseError(Exception):
    """A file that is not a readable ARE database of the kind expected, or one that
    another driver holds; the message says why."""


@dataclass(frozen=True)
class StoreFormat:
    """One kind of database file: what marks it and how messages name it.

    Attributes:
        application_id: SQLite's ``application_id`` of the kind.
        version: the schema version (``user_version``) this toolkit reads and writes.
        schema: the SQL script that creates the tables.
        kind: the kind's name in messages, e.g. ``run database``.
        driver: who holds the lock, for the message when another does, e.g.
            ``'are evolve' is driving this run``.
        rows: (table, what it holds) for each table that must have exactly one row;
            opening a file without it says ``the KIND has no WHAT``.
    """

    application_id: int
    version: int
    schema: str
    kind: str
    driver: str
    rows: tuple[tuple[str, str], ...]


def connect(path: Path, *, readonly: bool) -> sqlite3.Connection:
    """A connection to an existing database file, waiting up to 30 s on a busy one.

    Args:
        path: the file.
        readonly: open it for reading only; else for writing, with every commit
            synchronous (it survives a power cut).

    Raises:
        sqlite3.OperationalError: the file cannot be opened.
    """
    uri = f"{path.resolve().as_uri()}?mode={'ro' if readonly else 'rw'}"
    conn = sqlite3.connect(uri, uri=True, timeout=30.0)
    conn.execute("PRAGMA busy_timeout = 30000")
    if not readonly:
        conn.execute("PRAGMA synchronous = FULL")  # a commit survives a power cut
    return conn


def lock_path(path: Path) -> Path:
    """The driver's lock file of the database at ``path``: ``FILE.lock`` beside it."""
    return path.with_name(f"{path.name}.lock")


def take_lock(path: Path, driver: str) -> int:
    """Hold the driver's lock of the database at ``path``: its file descriptor.

    Args:
        path: the database file.
        driver: who holds it, for the message, e.g. ``'are evolve' is driving this run``.

    Raises:
        DatabaseError: another process holds it (``PATH: another DRIVER``).
    """
    fd = os.open(lock_path(path), os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise DatabaseError(f"{path}: another {driver}") from None
    return fd


def json_or_null(value: Any) -> str | None:
    """``value`` as JSON text, or None (SQL NULL) for None."""
    return None if value is None else json.dumps(value)


class SQLiteStore:
    """A database of the kind :attr:`FORMAT`, open for the driver (read-write, holding
    the lock) or a reader (read-only).

    Subclasses set :attr:`FORMAT` and open a new file with :meth:`_create`; close one
    with :meth:`close` (or use it as a context manager).
    """

    FORMAT: ClassVar[StoreFormat]

    def __init__(self, conn: sqlite3.Connection, path: Path, lock: int | None) -> None:
        self._conn = conn
        self._lock = lock
        self.path = path

    @classmethod
    def _create(cls, path: str | Path, fill: Callable[[sqlite3.Connection], None]) -> Self:
        """Create the database file atomically, open for the driver.

        Args:
            path: the file; must not exist.
            fill: writes the initial rows (called in one transaction on the new file).

        Raises:
            FileExistsError: the file exists.
            DatabaseError: another driver holds its lock.
        """
        path = Path(path)
        if path.exists():
            raise FileExistsError(f"{path} exists")
        path.parent.mkdir(parents=True, exist_ok=True)
        lock = take_lock(path, cls.FORMAT.driver)
        temp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        temp.unlink(missing_ok=True)
        try:
            conn = sqlite3.connect(temp)
            try:
                conn.execute(f"PRAGMA application_id = {cls.FORMAT.application_id}")
                conn.execute(f"PRAGMA user_version = {cls.FORMAT.version}")
                conn.execute("PRAGMA journal_mode = WAL")  # stored in the file
                conn.executescript(cls.FORMAT.schema)
                with conn:
                    fill(conn)
            finally:
                conn.close()  # the last connection: the WAL is checkpointed and removed
            os.replace(temp, path)
        except BaseException:
            os.close(lock)
            raise
        finally:
            for leftover in (temp, Path(f"{temp}-wal"), Path(f"{temp}-shm")):
                leftover.unlink(missing_ok=True)
        return cls(connect(path, readonly=False), path, lock)

    @classmethod
    def open(cls, path: str | Path, *, readonly: bool = False) -> Self:
        """Open an existing database.

        Args:
            path: the database file.
            readonly: open for reading only (while its driver goes on); else take the
                driver's lock.

        Raises:
            DatabaseError: no such file, not an SQLite file, not a database of this kind
                or version, or (for writing) another driver holds it.
        """
        path = Path(path)
        kind = cls.FORMAT.kind
        if not path.is_file():
            raise DatabaseError(f"{path}: no {kind} here")
        lock = None if readonly else take_lock(path, cls.FORMAT.driver)
        conn = None
        try:
            conn = connect(path, readonly=readonly)
            cls._check(conn, path)
        except BaseException as exc:
            if conn is not None:
                conn.close()
            if lock is not None:
                os.close(lock)
            if isinstance(exc, sqlite3.DatabaseError):
                raise DatabaseError(f"{path}: corrupt or not a {kind} ({exc})") from None
            raise
        return cls(conn, path, lock)

    @classmethod
    def _check(cls, conn: sqlite3.Connection, path: Path) -> None:
        """Raise DatabaseError unless ``conn`` is on a database of this kind and version."""
        form = cls.FORMAT
        (app,), (version,) = (conn.execute(f"PRAGMA {p}").fetchone()
                              for p in ("application_id", "user_version"))
        if app != form.application_id:
            raise DatabaseError(f"{path}: not an ARE {form.kind}")
        if version != form.version:
            raise DatabaseError(f"{path}: {form.kind} version {version}; this toolkit "
                                f"reads version {form.version}")
        for table, what in form.rows:
            if conn.execute(f"SELECT count(*) FROM {table}").fetchone()[0] != 1:
                raise DatabaseError(f"{path}: the {form.kind} has no {what}")

    def close(self) -> None:
        """Close the connection (the last one checkpoints the WAL) and free the lock."""
        self._conn.close()
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    def query(self, sql: str, parameters: Iterable[Any] = ()) -> list[sqlite3.Row]:
        """Rows of a read query, addressable by column name."""
        cursor = self._conn.cursor()
        cursor.row_factory = sqlite3.Row
        return cursor.execute(sql, tuple(parameters)).fetchall()

    def journal_mode(self) -> str:
        """SQLite's journal mode of the file (``wal``)."""
        return self._conn.execute("PRAGMA journal_mode").fetchone()[0]
