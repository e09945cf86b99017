"""The SQLite machinery shared by the toolkit's databases (``run.db``, ``train.db``).

A database is one SQLite file in WAL mode, written by one driver only: the driver holds
an exclusive ``flock`` on ``FILE.lock`` while the database is open for writing (released
when the driver ends, however it ends); anyone may read it meanwhile, and a finished one
can be read where its directory cannot be written (opened ``immutable``, see
:meth:`SQLiteStore.open`). A new database is built in a temporary file beside it (format
marks, schema, initial rows) and moved into place, so that it exists complete or not at
all. Its ``application_id`` marks its kind, its ``user_version`` the schema version;
:meth:`SQLiteStore.open` checks both, and that its schema (``sqlite_master``) is one this
toolkit writes at that version (:func:`are_evo.sqlite_schema.schemas`), before
anything else is read. A file of an older version that the kind knows how to migrate
(:attr:`StoreFormat.migrations`) is brought to the current version when it is opened:
in place, in one transaction, by the driver; in a copy in memory for a reader, which
leaves the file as it is.

Every statement on an open database has a time bound (:data:`MAX_QUERY_SECONDS`) and
every query a row bound (:data:`MAX_ROWS`): past either, the read is one
:class:`DatabaseError` naming the file.
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import json
import math
import os
import re
import sqlite3
import textwrap
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, ClassVar, Self, cast

from are_evo.sqlite_schema import StoreFormat, schema_difference, schema_of

#: How long one statement on a database may run, s: SQLite's progress handler looks at
#: the clock every :data:`_PROGRESS_STEPS` steps of its machine and stops a statement that
#: began longer ago (its rows read since included). The toolkit's statements on a
#: database it wrote take milliseconds; a crafted one (billions of rows to count) is
#: stopped, and the read refused, instead of hanging the reader.
MAX_QUERY_SECONDS = 60.0
#: The most rows one query on a database may give (its cursor counts them as they are
#: fetched; beyond it the read is refused): ten million, a thousand times the paper's
#: runs (10000 evaluations) and far beyond what a run or a training job records in
#: days; a crafted table of billions of rows is refused before it fills the memory.
MAX_ROWS = 10_000_000
#: Steps of SQLite's machine between two looks at the clock.
_PROGRESS_STEPS = 10_000
#: Rows fetched at a time by :meth:`BoundedCursor.fetchall`.
_FETCH = 1000


class DatabaseError(Exception):
    """A file that is not a readable ARE database of the kind expected, or one that
    another driver holds; the message says why."""


class _Deadline:
    """The time bound of the statement a connection runs (:data:`MAX_QUERY_SECONDS`),
    armed as each statement starts; :meth:`expired` is the connection's progress handler
    (kept apart from the connection, so that the two hold no cycle)."""

    __slots__ = ("at", "overran")

    def __init__(self) -> None:
        self.at = math.inf
        self.overran = False

    def start(self) -> None:
        self.at = time.monotonic() + MAX_QUERY_SECONDS
        self.overran = False

    def expired(self) -> bool:
        """Whether the statement runs past its bound (True stops it)."""
        if time.monotonic() > self.at:
            self.overran = True
        return self.overran


class BoundedConnection(sqlite3.Connection):
    """A connection to a store's file (:func:`connect`): every statement gets
    :data:`MAX_QUERY_SECONDS`, every query :data:`MAX_ROWS` rows; past either, a
    :class:`DatabaseError` naming the file (``execute`` and ``cursor`` give a
    :class:`BoundedCursor`).

    Attributes:
        path: the database file, for the messages.
        kind: the kind of database, for the messages (e.g. ``run database``).
    """

    path: Path
    kind: str
    deadline: _Deadline

    def bound(self, path: Path, kind: str) -> Self:
        """Arm the bounds of this new connection, whose messages name ``path``."""
        self.path, self.kind, self.deadline = path, kind, _Deadline()
        self.set_progress_handler(self.deadline.expired, _PROGRESS_STEPS)
        return self

    def cursor(self, factory: Any = None) -> BoundedCursor:  # type: ignore[override]
        """A :class:`BoundedCursor` (whatever ``factory`` says)."""
        return super().cursor(BoundedCursor)

    def execute(self, sql: str, parameters: Any = (), /) -> BoundedCursor:
        return self.cursor().execute(sql, parameters)

    def executemany(self, sql: str, parameters: Any, /) -> BoundedCursor:
        return self.cursor().executemany(sql, parameters)

    def executescript(self, script: str, /) -> BoundedCursor:
        return self.cursor().executescript(script)


class BoundedCursor(sqlite3.Cursor):
    """A cursor of a :class:`BoundedConnection`: each statement it runs is stopped past
    :data:`MAX_QUERY_SECONDS`, and the rows of each beyond :data:`MAX_ROWS` refused."""

    _rows = 0

    def _bounded(self) -> BoundedConnection:
        return cast(BoundedConnection, self.connection)

    def _run(self, call: Callable[..., Any], *args: Any) -> Any:
        try:
            return call(*args)
        except sqlite3.OperationalError:
            conn = self._bounded()
            if conn.deadline.overran:  # "interrupted", by the progress handler
                raise DatabaseError(f"{conn.path}: a query of the {conn.kind} ran past "
                                    f"{MAX_QUERY_SECONDS:g} s (are_evo.sqlite_store."
                                    "MAX_QUERY_SECONDS): stopped") from None
            raise

    def _count(self, rows: int) -> None:
        self._rows += rows
        if self._rows > MAX_ROWS:
            conn = self._bounded()
            raise DatabaseError(f"{conn.path}: a query of the {conn.kind} gives more than "
                                f"{MAX_ROWS} rows (are_evo.sqlite_store.MAX_ROWS): refused")

    def execute(self, sql: str, parameters: Any = (), /) -> Self:
        self._rows = 0
        self._bounded().deadline.start()
        return cast(Self, self._run(super().execute, sql, parameters))

    def executemany(self, sql: str, parameters: Any, /) -> Self:
        self._rows = 0
        self._bounded().deadline.start()
        return cast(Self, self._run(super().executemany, sql, parameters))

    def executescript(self, script: str, /) -> Self:
        self._rows = 0
        self._bounded().deadline.start()
        return cast(Self, self._run(super().executescript, script))

    def fetchone(self) -> Any:
        row = self._run(super().fetchone)
        if row is not None:
            self._count(1)
        return row

    def fetchmany(self, size: int | None = None) -> list[Any]:
        rows = self._run(super().fetchmany, self.arraysize if size is None else size)
        self._count(len(rows))
        return cast(list[Any], rows)

    def fetchall(self) -> list[Any]:
        rows: list[Any] = []
        while part := self.fetchmany(_FETCH):  # refused before all are in memory
            rows.extend(part)
        return rows

    def __next__(self) -> Any:
        row = self._run(super().__next__)
        self._count(1)
        return row


def connect(path: Path, *, readonly: bool, immutable: bool = False,
            kind: str = "database") -> BoundedConnection:
    """A connection to an existing database file, waiting up to 30 s on a busy one, with
    the time and row bounds of :class:`BoundedConnection`.

    Args:
        path: the file.
        readonly: open it for reading only; else for writing, with every commit
            synchronous (it survives a power cut).
        immutable: (read-only) SQLite's ``immutable=1``: no lock, no ``-wal`` or ``-shm``
            file read or made; only for a file nothing writes and whose write-ahead log
            is empty (see :meth:`SQLiteStore.open`).
        kind: the kind of database, for the messages of the bounds.

    Raises:
        sqlite3.OperationalError: the file cannot be opened.
    """
    query = f"mode={'ro' if readonly or immutable else 'rw'}" + (
        "&immutable=1" if immutable else "")
    uri = f"{path.resolve().as_uri()}?{query}"
    conn = sqlite3.connect(uri, uri=True, timeout=30.0, factory=BoundedConnection)
    conn.bound(path, kind)
    conn.execute("PRAGMA busy_timeout = 30000")
    conn.execute("PRAGMA trusted_schema = OFF")  # no function with side effects in its SQL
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
    lock = lock_path(path)
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise DatabaseError(f"{path}: cannot take the driver's lock {lock.name} "
                                f"({exc.strerror}); a run or training is written only where "
                                "its directory can be written") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise DatabaseError(f"{path}: another {driver}") from None
        try:
            current = os.stat(lock)
        except FileNotFoundError:
            current = None
        if current is not None and os.path.samestat(os.fstat(fd), current):
            return fd
        os.close(fd)  # a failed creation removed the file we locked: lock the one in place


def lock_held(path: Path) -> bool:
    """Whether a driver holds the lock of the database at ``path`` now.

    Probes the lock file read-only, creating nothing, so that it works where the caller
    cannot write (a missing lock file: no driver).

    Raises:
        OSError: the lock file exists but cannot be opened for reading.
    """
    try:
        fd = os.open(lock_path(path), os.O_RDONLY)
    except FileNotFoundError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)  # frees the probe's shared lock too
    return False


def driver_running(path: str | Path) -> bool:
    """Whether a driver holds the database at ``path`` open for writing now (False
    where its lock file cannot be read: nobody can tell)."""
    try:
        return lock_held(Path(path))
    except OSError:
        return False


def _at_rest(path: Path) -> bool:
    """Whether no driver holds ``path`` and its write-ahead log holds nothing: a reader
    may then open it ``immutable``, which makes no ``-wal`` or ``-shm`` file beside it (a
    driver that starts while such a reader reads may give it an error, never wrong data
    written)."""
    try:
        if lock_held(path):
            return False
    except OSError:
        return False
    wal = Path(f"{path}-wal")
    return not wal.exists() or wal.stat().st_size == 0


def _writable_beside(path: Path) -> bool:
    """Whether SQLite can make and write the ``-wal`` and ``-shm`` files of ``path``."""
    if not os.access(path.parent, os.W_OK | os.X_OK):
        return False
    return all(os.access(f, os.W_OK) for f in (Path(f"{path}-wal"), Path(f"{path}-shm"))
               if f.exists())


def reading(method: Callable[..., Any]) -> Callable[..., Any]:
    """Mark a reading method of a store: SQLite's errors and undecodable values in what it
    reads become one :class:`DatabaseError` naming the file (``corrupt KIND``)."""
    @functools.wraps(method)
    def read(self: SQLiteStore, *args: Any, **kwargs: Any) -> Any:
        try:
            return method(self, *args, **kwargs)
        except DatabaseError:
            raise
        except (sqlite3.DatabaseError, UnicodeDecodeError, ValueError, TypeError,
                KeyError) as exc:
            # SQLite quotes a column's text that is not UTF-8, newlines and all: one line
            detail = textwrap.shorten(str(exc), 200, placeholder="...")
            raise DatabaseError(f"{self.path}: corrupt {self.FORMAT.kind} "
                                f"({type(exc).__name__}: {detail})") from None
    return read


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
        """Create the database file atomically, with the folders it needs, open for the
        driver; a creation that fails leaves nothing it made (folders, lock file,
        temporaries).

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
        made = [p for p in (path.parent, *path.parent.parents) if not p.exists()]
        temp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        leftovers = (temp, Path(f"{temp}-wal"), Path(f"{temp}-shm"))
        left = re.compile(rf"\.{re.escape(path.name)}\.[0-9]+\.tmp(-wal|-shm)?")
        lock: int | None = None
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            lock = take_lock(path, cls.FORMAT.driver)
            if path.exists():  # made by another creator since the check above
                raise FileExistsError(f"{path} exists")
            for entry in path.parent.iterdir():  # a killed creation's, ours under the lock
                if left.fullmatch(entry.name) and not entry.is_symlink() and entry.is_file():
                    entry.unlink(missing_ok=True)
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
            # what this creation made goes: temporaries, the lock file (ours while we hold
            # it: take_lock tells a removed one from the file in place), new folders
            ours = (lock_path(path),) if lock is not None and not path.exists() else ()
            for file in (*leftovers, *ours):
                file.unlink(missing_ok=True)
            for folder in made:  # the deepest first; a folder holding anything stays
                with contextlib.suppress(OSError):
                    folder.rmdir()
            if lock is not None:
                os.close(lock)
            raise
        for leftover in leftovers:
            leftover.unlink(missing_ok=True)
        try:
            return cls(connect(path, readonly=False, kind=cls.FORMAT.kind), path, lock)
        except BaseException:
            os.close(lock)
            raise

    @classmethod
    def open(cls, path: str | Path, *, readonly: bool = False) -> Self:
        """Open an existing database.

        A reader works while the driver goes on, and on a database in a directory it
        cannot write (an archive, a shared or read-only folder). Where no driver holds
        the lock and the write-ahead log is empty, the file is opened ``immutable``
        (nothing made beside it, nothing locked: reading leaves no trace); else as a
        WAL reader, which needs the ``-shm`` file: where SQLite cannot make it, the read
        is refused with the reason (a driver writing, or commits left in the log by a
        driver that was killed, which only a writer can fold in).

        Args:
            path: the database file.
            readonly: open for reading only (while its driver goes on); else take the
                driver's lock.

        Raises:
            DatabaseError: no such file, not an SQLite file, not a database of this kind
                or version, (for writing) another driver holds it or its lock cannot be
                made, or (for reading, in a directory that cannot be written) its
                write-ahead log holds commits, or its driver is writing it.
        """
        path = Path(path)
        kind = cls.FORMAT.kind
        if not path.is_file():
            raise DatabaseError(f"{path}: no {kind} here")
        lock = None if readonly else take_lock(path, cls.FORMAT.driver)
        conn = None
        try:
            if readonly and _at_rest(path):  # nothing writes it: read it as it is
                conn = connect(path, readonly=True, immutable=True, kind=kind)
                cls._check(conn, path)
            else:
                conn = connect(path, readonly=readonly, kind=kind)
                try:
                    cls._check(conn, path)
                except sqlite3.OperationalError as exc:
                    if not readonly or _writable_beside(path):
                        raise
                    conn.close()
                    conn = None
                    conn = cls._immutable_reader(path, exc)
            conn = cls._migrated(conn, in_place=not readonly)
        except BaseException as exc:
            if conn is not None:
                conn.close()
            if lock is not None:
                os.close(lock)
            if isinstance(exc, sqlite3.DatabaseError):
                detail = textwrap.shorten(str(exc), 200, placeholder="...")
                raise DatabaseError(f"{path}: corrupt or not a {kind} ({detail})") from None
            raise
        return cls(conn, path, lock)

    @classmethod
    def _immutable_reader(cls, path: Path, refused: sqlite3.OperationalError
                          ) -> BoundedConnection:
        """An ``immutable`` connection to a database whose directory cannot be written,
        once it is sure that nothing writes it and its write-ahead log is empty.

        Args:
            path: the database file.
            refused: why the ordinary read-only connection failed.

        Raises:
            DatabaseError: a driver holds the lock (or its lock file cannot be read), or
                the write-ahead log holds commits not yet in the file.
            sqlite3.DatabaseError: the file cannot be read even so.
        """
        try:
            driving = lock_held(path)
        except OSError as exc:
            raise DatabaseError(f"{path}: cannot be read here: its directory cannot be "
                                "written, and its lock file cannot be read to tell whether "
                                f"a driver is writing it ({exc.strerror})") from None
        if driving:
            raise DatabaseError(f"{path}: cannot be read while {cls.FORMAT.driver}: its "
                                f"directory cannot be written ({refused}); read it once "
                                "the driver has ended") from None
        wal = Path(f"{path}-wal")
        size = wal.stat().st_size if wal.exists() else 0
        if size:
            raise DatabaseError(f"{path}: its write-ahead log {wal.name} holds {size} bytes "
                                "of commits not yet in the file (its driver was stopped "
                                "before it could fold them in), and its directory cannot "
                                "be written to fold them in now; copy the directory "
                                "somewhere writable and read the copy")
        conn = connect(path, readonly=True, immutable=True, kind=cls.FORMAT.kind)
        try:
            cls._check(conn, path)
        except BaseException:
            conn.close()
            raise
        return conn

    @classmethod
    def _migrated(cls, conn: BoundedConnection, *, in_place: bool) -> BoundedConnection:
        """``conn``, on a database of the current version: an older file is migrated in
        place (one transaction; ``in_place``, by the driver) or copied into memory and
        migrated there (a reader's; ``conn`` is closed then).

        Raises:
            sqlite3.DatabaseError: the migration fails (nothing is changed then).
        """
        form = cls.FORMAT
        (version,) = conn.execute("PRAGMA user_version").fetchone()
        if version == form.version:
            return conn
        if not in_place:
            copy = sqlite3.connect(":memory:", factory=BoundedConnection).bound(
                conn.path, conn.kind)
            try:
                conn.backup(copy)
            except BaseException:
                copy.close()
                raise
            conn.close()
            conn = copy
        try:
            conn.execute("BEGIN IMMEDIATE")
            for step in form.migrations[version - form.oldest:]:
                step(conn)
            conn.execute(f"PRAGMA user_version = {form.version}")
            conn.commit()
        except BaseException:
            conn.rollback()
            if not in_place:
                conn.close()
            raise
        return conn

    @classmethod
    def _check(cls, conn: sqlite3.Connection, path: Path) -> None:
        """Raise DatabaseError unless ``conn`` is on a database of this kind, of a version
        this toolkit reads (the current one, or one it migrates), whose schema is one the
        toolkit writes at that version (:func:`~are_evo.sqlite_schema.schema_difference`),
        with its one-row tables' rows."""
        form = cls.FORMAT
        (app,), (version,) = (conn.execute(f"PRAGMA {p}").fetchone()
                              for p in ("application_id", "user_version"))
        if app != form.application_id:
            raise DatabaseError(f"{path}: not an ARE {form.kind}")
        if not form.oldest <= version <= form.version:
            versions = f"version {form.version}" if not form.migrations else \
                f"versions {form.oldest} to {form.version}"
            raise DatabaseError(f"{path}: {form.kind} version {version}; this toolkit "
                                f"reads {versions}")
        why = schema_difference(form, version, schema_of(conn))
        if why is not None:
            raise DatabaseError(f"{path}: {why}")
        for table, what in form.rows:
            if conn.execute(f"SELECT count(*) FROM (SELECT 1 FROM {table} LIMIT 2)"
                            ).fetchone()[0] != 1:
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

    @reading
    def query(self, sql: str, parameters: Iterable[Any] = ()) -> list[sqlite3.Row]:
        """Rows of a read query, addressable by column name."""
        cursor = self._conn.cursor()
        cursor.row_factory = sqlite3.Row
        return cursor.execute(sql, tuple(parameters)).fetchall()

    def journal_mode(self) -> str:
        """The file's journal mode (``wal``), as its header records it (bytes 18 and 19
        are 2 in WAL mode): an ``immutable`` reader's connection would say ``delete``."""
        with open(self.path, "rb") as file:
            header = file.read(20)
        if len(header) == 20 and header[18] == header[19] == 2:
            return "wal"
        return self._conn.execute("PRAGMA journal_mode").fetchone()[0]
