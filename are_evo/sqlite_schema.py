"""What a kind of database file holds, and the check that a file holds it: a kind's
:class:`StoreFormat` (its marks, its schema script, the migrations from older versions and
their scripts), and the schemas a file of that kind may hold at a version
(:func:`schemas`), compared token by token with the file's ``sqlite_master``
(:func:`schema_difference`), so that a file whose tables, indexes, triggers or views are
not exactly what this toolkit writes is refused before anything else is read
(:class:`are_evo.sqlite_store.SQLiteStore` opens files through it).
"""

from __future__ import annotations

import functools
import re
import sqlite3
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any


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
        migrations: the steps from older versions, oldest first: ``migrations[i]``
            brings a file of version ``version - len(migrations) + i`` to the next (it
            runs inside the transaction that then sets the new ``user_version``). The
            oldest version read is ``version - len(migrations)``.
        old_schemas: the schema script of each older version, oldest first (one per
            migration): what the toolkits of that version created. A file of an older
            version must hold that schema, or one migrated from an older still.
    """

    application_id: int
    version: int
    schema: str
    kind: str
    driver: str
    rows: tuple[tuple[str, str], ...]
    migrations: tuple[Callable[[sqlite3.Connection], None], ...] = ()
    old_schemas: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if len(self.old_schemas) != len(self.migrations):
            raise ValueError(f"{self.kind}: one old schema per migration, got "
                             f"{len(self.old_schemas)} for {len(self.migrations)}")

    @property
    def oldest(self) -> int:
        """The oldest schema version this toolkit reads (and migrates)."""
        return self.version - len(self.migrations)


#: SQL text as SQLite splits it into tokens, for :func:`sql_tokens`: a quoted string or
#: name (``'...'``, ``"..."``, `` `...` ``, ``[...]``), a comment, a run of the characters
#: of names, numbers and keywords (SQLite's: letters, digits, ``_``, ``$`` and every
#: character beyond ASCII), or any other single character (an operator, a parenthesis),
#: with SQLite's white space (space, tab, newline, form feed, carriage return) between.
_TOKEN = re.compile(r"""'(?:[^']|'')*'?|"(?:[^"]|"")*"?|`(?:[^`]|``)*`?|\[[^\]]*\]?"""
                    r"|--[^\n]*|/\*.*?(?:\*/|\Z)|[\w$\x80-\U0010ffff]+|[^ \t\n\f\r]", re.S)

#: One object of a schema, as :func:`schema_of` compares it: sqlite_master's type, name
#: and table, and its SQL's tokens (None for an index SQLite makes for a constraint).
SchemaObject = tuple[str, str, str, tuple[str, ...] | None]


def sql_tokens(sql: Any) -> tuple[str, ...] | None:
    """The tokens of an object's SQL text in sqlite_master (None for none).

    Two texts with the same tokens are the same statement to SQLite: only the white space
    between tokens is dropped, which SQLite ignores. That is all that tells a file's
    schema from this toolkit's script: SQLite stores each ``CREATE`` statement as it was
    written, and its ``ALTER TABLE ... ADD COLUMN`` splices the new column into that text
    (``error TEXT NOT NULL, stop_rule TEXT)``). Keywords are compared as written too
    (``not null`` is not ``NOT NULL``): the toolkit always writes them one way.
    """
    return None if sql is None else tuple(_TOKEN.findall(str(sql)))


def _text(value: Any) -> str:
    """A text of sqlite_master as it is stored (read as bytes: text that is not UTF-8
    keeps its bytes as surrogates, which no SQL of the toolkit's holds)."""
    return value.decode("utf-8", "surrogateescape") if isinstance(value, bytes) else str(value)


def schema_of(conn: sqlite3.Connection) -> frozenset[SchemaObject]:
    """Every object in the schema of ``conn``'s database (:data:`SchemaObject`)."""
    rows = conn.execute("SELECT CAST(type AS BLOB), CAST(name AS BLOB), "
                        "CAST(tbl_name AS BLOB), CAST(sql AS BLOB) FROM sqlite_master")
    return frozenset((_text(kind), _text(name), _text(table),
                      None if sql is None else sql_tokens(_text(sql)))
                     for kind, name, table, sql in rows)


@functools.cache
def schemas(form: StoreFormat, version: int) -> tuple[frozenset[SchemaObject], ...]:
    """The schemas that a file of ``form``'s kind at ``version`` holds when this toolkit
    wrote it: created at ``version``, or created at an older version (its script in
    :attr:`StoreFormat.old_schemas`) and migrated to ``version`` by the steps of
    :attr:`StoreFormat.migrations`, each made in memory the way the toolkit makes them."""
    found: dict[frozenset[SchemaObject], None] = {}
    for old in range(form.oldest, version + 1):
        conn = sqlite3.connect(":memory:")
        try:
            conn.executescript(form.schema if old == form.version
                               else form.old_schemas[old - form.oldest])
            for step in form.migrations[old - form.oldest:version - form.oldest]:
                step(conn)
            found[schema_of(conn)] = None
        finally:
            conn.close()
    return tuple(found)


def _named(objects: Iterable[SchemaObject]) -> dict[str, SchemaObject]:
    return {obj[1]: obj for obj in objects}


def _listed(objects: Iterable[SchemaObject]) -> str:
    names = sorted(f"{kind} {name!r}" for kind, name, _, _ in objects)
    return ", ".join(names[:3]) + (", ..." if len(names) > 3 else "")


def schema_difference(form: StoreFormat, version: int, found: frozenset[SchemaObject]
                      ) -> str | None:
    """Why ``found``, the schema of a file of ``form``'s kind at ``version``, is none that
    this toolkit writes (:func:`schemas`), in words after the file's name; None if it is
    one. Objects the toolkit never writes come first (a trigger, a view), then objects it
    writes otherwise (a table with other columns or constraints), then those missing (a
    corrupt file)."""
    if found in (choices := schemas(form, version)):
        return None
    nearest: frozenset[SchemaObject] = min(choices, key=lambda choice: len(choice ^ found))
    want = _named(nearest)
    have = _named(found)
    foreign = [obj for name, obj in have.items() if name not in want]
    other = [obj for name, obj in have.items() if name in want and obj != want[name]]
    missing = [obj for name, obj in want.items() if name not in have]
    if other:  # SQLite names the index of a UNIQUE constraint sqlite_autoindex_TABLE_N:
        # its table's SQL differs, which says more
        foreign = [obj for obj in foreign if not obj[1].startswith("sqlite_autoindex_")]
    if foreign:  # a trigger or a view is SQL that would run in this process
        return (f"the {form.kind} holds what this toolkit never writes ({_listed(foreign)}): "
                "refused unread, since its SQL would run here")
    if other:  # a CHECK that fails the toolkit's writes, a GENERATED column that forges
        return (f"the {form.kind}'s {_listed(other)} is not as this toolkit writes it at "
                f"version {version} (its SQL differs): refused unread, since its SQL "
                "would run here")
    missing = [obj for obj in missing if not obj[1].startswith("sqlite_autoindex_")] or missing
    return (f"corrupt {form.kind}: it lacks {_listed(missing)}, which this toolkit writes "
            f"at version {version}")
