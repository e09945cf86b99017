"""The plain text log beside a run's or a training's database: ``RUN_DIR/run.log``
(written by :func:`are_evo.evolution.evolve`) and ``TRAIN_DIR/train.log`` (by
:func:`are_evo.downstream.train`).

One line per event, each starting with its local ISO time, its values as ``key=value``::

    2026-05-09T07:35:25+02:00 start new executor=process workers=2 method=mehk ...
    2026-05-09T07:35:27+02:00 evaluation id=0 parent=- status=ok fitness=0.0412 ...
    2026-05-09T07:41:02+02:00 end finished counted=4/4 evaluated=4 best=0.0412

The file is opened in append mode (a resumed run adds its sessions to the lines of the
earlier ones), UTF-8, and every line is flushed as it is written, so ``tail -f`` follows
a run. Text that comes from a configuration or a result (a task name, an error) has its
control characters escaped (``\\x1b``): the log never holds a terminal escape.

The log is a convenience, never the record (that is the database): writing it does not
touch anything the run computes, and a log that cannot be written (a full disk, a file
that is not writable) warns once (:class:`RunLogWarning`) and is skipped for the rest of
the session; the run goes on. This module imports nothing of the toolkit (the floor
both evolution and training stand on).
"""

from __future__ import annotations

import datetime
import math
import warnings
from collections.abc import Mapping
from pathlib import Path
from types import TracebackType
from typing import IO, Any

RUN_LOG = "run.log"
"""The log of a run, in its run directory."""
TRAIN_LOG = "train.log"
"""The log of a training, in its training directory."""


class RunLogWarning(UserWarning):
    """A run's or a training's log could not be written; the run goes on without it."""


def terminal_safe(text: str) -> str:
    """``text`` with every character a terminal would act on (escapes, carriage returns,
    newlines, other control and format characters) written as its Python escape, so that
    one event stays one line and the log can be printed safely."""
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii")
                   for c in text)


def value_text(value: Any) -> str:
    """A value as a log shows it: ``-`` for None, floats with 6 significant digits,
    text escaped (:func:`terminal_safe`) with spaces kept out (``_``), so that a line splits
    on spaces into its ``key=value`` fields."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.6g}" if math.isfinite(value) else str(value)
    return terminal_safe(str(value)).replace(" ", "_")


def fields(values: Mapping[str, Any]) -> str:
    """``key=value`` pairs, space separated (:func:`value_text` for each value)."""
    return " ".join(f"{key}={value_text(value)}" for key, value in values.items())


def now_iso() -> str:
    """The local time now, ISO 8601 with its UTC offset, to the second."""
    return datetime.datetime.now().astimezone().isoformat(timespec="seconds")


class RunLog:
    """A log file that lines are appended to, one per event, each flushed at once.

    The file is opened on the first line (so a start refused before it leaves no file)
    and closed by :meth:`close` (or at the end of a ``with`` block). Writing never
    raises: the first :class:`OSError` warns with :class:`RunLogWarning` and the log
    stays silent afterwards.

    Args:
        path: the log file (``RUN_DIR/run.log``); its directory must exist.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._file: IO[str] | None = None
        self._failed = False

    def line(self, event: str, values: Mapping[str, Any] | None = None,
             tail: str | None = None) -> None:
        """Append one line: the time, the event, its ``key=value`` fields, then ``tail``
        (free text, escaped, e.g. an error message).

        Args:
            event: the event's name (``start``, ``evaluation``, ``end``...).
            values: the event's fields, in order.
            tail: free text after the fields.
        """
        if self._failed:
            return
        parts = [now_iso(), terminal_safe(event)]
        if values:
            parts.append(fields(values))
        if tail:
            parts.append(terminal_safe(tail))
        try:
            if self._file is None:
                self._file = open(self.path, "a", encoding="utf-8", newline="\n",
                                  buffering=1)
            self._file.write(" ".join(parts) + "\n")
            self._file.flush()
        except OSError as exc:
            self._failed = True
            warnings.warn(f"{self.path}: cannot write the log ({exc}); the run goes on "
                          "without it", RunLogWarning, stacklevel=2)
            self._close_quietly()

    def close(self) -> None:
        """Close the file (a later :meth:`line` opens it again)."""
        self._close_quietly()

    def _close_quietly(self) -> None:
        if self._file is not None:
            try:
                self._file.close()
            except OSError:
                pass
            self._file = None

    def __enter__(self) -> RunLog:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.close()
