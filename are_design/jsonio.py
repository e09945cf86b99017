"""Reading JSON a user gave: one parser with a size and a nesting limit (and the layout
the toolkit writes its design documents in, :func:`document_json`).

Every JSON document the toolkit reads from a user (a genome, a design, a catalogue, the
printer profiles) goes through :func:`load_json`, so that hostile or broken text gives one
:class:`~are_design.errors.FormatError` line instead of a ``RecursionError`` (``"[" *
100000``), a ``MemoryError`` or a silently ambiguous document:

* text longer than :data:`MAX_JSON_CHARS` characters is refused before it is parsed;
* nesting deeper than :data:`MAX_JSON_DEPTH` levels of ``[`` / ``{`` is refused before it
  is parsed, by a linear scan that skips string literals (no recursion);
* ``NaN``, ``Infinity`` and numbers that overflow a float (``1e999``) are refused: the
  toolkit writes JSON with ``allow_nan=False``, so they are not its numbers (a reader
  that checks every number itself, naming the field, may let them through);
* an object with the same key twice is refused: which of the two a reader takes is not
  something a document should leave open.
"""

from __future__ import annotations

import json
import math
import re
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from are_design.errors import FormatError

__all__ = ["MAX_JSON_CHARS", "MAX_JSON_DEPTH", "bounded_text", "document_json", "json_depth",
           "load_json", "read_text"]

MAX_JSON_CHARS = 16 * 1024 * 1024
"""The longest JSON text read, in characters (16 Mi). A design the toolkit writes is well
under 100 k characters (86 k the largest of 300 random ones, with its rejected organ
candidates; 35 k with all 1331 voxels filled); a genome of a long run a few
hundred k. The limit leaves room for any real document and
keeps the parsed objects to a few hundred MB at worst."""

MAX_JSON_DEPTH = 64
"""The deepest nesting of arrays and objects read. The toolkit's documents nest at most
7 levels (a catalogue's shape centres); Python's parser recurses once per level and
fails near 1000."""

_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*(?:"|\Z)', re.DOTALL)
"""A JSON string literal (an unterminated one runs to the end of the text)."""
_OPEN, _CLOSE = np.frombuffer(b"[{", dtype=np.uint8), np.frombuffer(b"]}", dtype=np.uint8)


def bounded_text(path: str | Path) -> str:
    """A file's UTF-8 text, read with a bound: a file larger than any document the
    toolkit reads (:data:`MAX_JSON_CHARS`) is refused after at most that many characters
    and one, whatever the file is (a device, a pipe, a ``/proc`` file, whose size says 0).

    Raises:
        FormatError: ``PATH: larger than 16 MiB, ...``.
        OSError, UnicodeDecodeError: the file cannot be read.
    """
    too_large = FormatError(f"{path}: larger than {MAX_JSON_CHARS // 2**20} MiB, more "
                            "than any document the toolkit reads")
    if Path(path).stat().st_size > MAX_JSON_CHARS:
        raise too_large
    with open(path, encoding="utf-8") as file:
        text = file.read(MAX_JSON_CHARS + 1)
    if len(text) > MAX_JSON_CHARS:
        raise too_large
    return text


def read_text(path: str | Path) -> str:
    """A user's document file's text; a file larger than any document the toolkit reads
    (:data:`MAX_JSON_CHARS` bytes) is refused before it is read, and whatever the file is
    (a device, a pipe, a ``/proc`` file, whose size says 0), no more than that many
    characters and one are ever read.

    Args:
        path: the file.

    Returns:
        its text.

    Raises:
        FormatError: one line naming the file and the problem (missing, a directory,
            too large, unreadable).
    """
    try:
        return bounded_text(path)
    except FileNotFoundError:
        raise FormatError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise FormatError(f"{path}: is a directory, expected a file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise FormatError(f"{path}: cannot read ({exc})") from None


def json_depth(text: str) -> int:
    """The deepest nesting of ``[`` and ``{`` in ``text``, outside string literals.

    A linear scan (a regular expression drops the strings, numpy counts the brackets), so
    any depth is measured without recursion. Brackets need not balance: the result is
    the most that are open at once.

    Args:
        text: JSON text (valid or not).

    Returns:
        0 for a scalar, 1 for a flat array or object, and so on.
    """
    code = np.frombuffer(_STRING.sub('""', text).encode("utf-8", "surrogatepass"),
                         dtype=np.uint8)
    step = np.isin(code, _OPEN).astype(np.int32) - np.isin(code, _CLOSE).astype(np.int32)
    return int(np.cumsum(step).max(initial=0))


def load_json(text: str, *, allow_nan: bool = False) -> Any:
    """Parse a JSON document a user gave, within the limits of this module.

    Args:
        text: the document's text.
        allow_nan: accept ``NaN``, ``Infinity`` and overflowing numbers (as float nan and
            inf), for a caller whose own validation refuses them naming the field (the
            genome's); no document of the toolkit holds them.

    Returns:
        the parsed value.

    Raises:
        FormatError: one line: not text, longer than :data:`MAX_JSON_CHARS`, nested deeper
            than :data:`MAX_JSON_DEPTH`, not JSON (with the line of the error), a number
            that is not finite, or a key twice in one object.
    """
    if not isinstance(text, str):
        raise FormatError(f"expected JSON text, got {type(text).__name__}")
    if len(text) > MAX_JSON_CHARS:
        raise FormatError(f"{len(text)} characters: more than the {MAX_JSON_CHARS} "
                          "characters a JSON document may have")
    depth = json_depth(text)
    if depth > MAX_JSON_DEPTH:
        raise FormatError(f"nested deeper than {MAX_JSON_DEPTH} levels ({depth})")
    hooks: dict[str, Any] = {"object_pairs_hook": _unique_keys}
    if not allow_nan:
        hooks |= {"parse_constant": _no_constant, "parse_float": _finite_float}
    try:
        return json.loads(text, **hooks)
    except json.JSONDecodeError as exc:
        raise FormatError(f"not JSON ({exc.msg} at line {exc.lineno})") from None
    except FormatError:
        raise
    except (ValueError, RecursionError) as exc:  # an integer of over 4300 digits
        raise FormatError(f"not JSON we can read ({str(exc).split(':')[0]})") from None


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out = dict(pairs)
    if len(out) != len(pairs):
        twice = next(k for k, n in Counter(k for k, _ in pairs).items() if n > 1)
        raise FormatError(f"key {twice!r} appears twice in one object")
    return out


def _no_constant(name: str) -> float:
    raise FormatError(f"{name} is not a JSON number; write a finite number")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise FormatError(f"number {text[:40]} is too large for a float")
    return value


_COMPACT = json.JSONEncoder(allow_nan=False, separators=(", ", ": "))
"""One line per value, by the C encoder (``json.dumps`` with an indent takes the pure
Python one)."""


def document_json(doc: dict[str, Any]) -> str:
    """A document as JSON text: one line per key, and a list's items one per line.

    A design's voxels come out one ``[x, y, z]`` per line, where an indented dump would
    spend five lines on each, at twice the cost.

    Raises:
        ValueError: a NaN or infinite number (the toolkit writes none).
    """
    lines = []
    for key, value in doc.items():
        if isinstance(value, list) and value:
            items = ",\n".join(["  " + _COMPACT.encode(item) for item in value])
            lines.append(f" {_COMPACT.encode(key)}: [\n{items}\n ]")
        else:
            lines.append(f" {_COMPACT.encode(key)}: {_COMPACT.encode(value)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"
