"""Writing files so that nothing half-written is ever left at the target path, the checks
of an output file or folder made before any work starts, and CSV cells no spreadsheet
runs."""

from __future__ import annotations

import os
import secrets
import struct
import zlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np


def atomic_write(path: str | Path, write: Callable[[Path], object],
                 check: Callable[[Path], None]) -> Path:
    """Write a file through a temporary sibling that replaces ``path`` only once checked.

    The temporary file sits in the target's folder (same suffix), so relative references
    from it (mesh files) resolve as they will from ``path``.

    Args:
        path: the file to write.
        write: writes the content to the temporary path it is given.
        check: validates the temporary file; raises to refuse it.

    Returns:
        ``path`` as a Path.

    Raises:
        Exception: whatever ``write`` or ``check`` raise; ``path`` is then left untouched.
    """
    return atomic_write_all([path], lambda _, temp: write(temp),
                            lambda temps: check(temps[0]))[0]


def atomic_write_all(paths: Sequence[str | Path], write: Callable[[int, Path], object],
                     check: Callable[[list[Path]], None]) -> list[Path]:
    """Write several files through temporary siblings, checked together; each replaces
    its path only once all of them pass (a batch of small files is checked at once).

    Args:
        paths: the files to write.
        write: writes the content of ``paths[i]`` to the temporary path it is given, as
            ``write(i, temp)``.
        check: validates the temporary files (in the order of ``paths``); raises to refuse
            them.

    Returns:
        ``paths`` as Paths.

    Raises:
        Exception: whatever ``write`` or ``check`` raise; every path is then left untouched.
    """
    targets = [Path(path) for path in paths]
    # fresh names the writer creates itself, so the files get the usual permissions
    temps = [t.with_name(f".{t.stem}.{secrets.token_hex(6)}{t.suffix}") for t in targets]
    try:
        for i, temp in enumerate(temps):
            write(i, temp)
        check(temps)
        for temp, target in zip(temps, targets, strict=True):
            os.replace(temp, target)
    finally:
        for temp in temps:
            temp.unlink(missing_ok=True)
    return targets


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (creating the parent folder)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write(path, lambda temp: temp.write_text(text), lambda temp: None)


def write_npy(path: str | Path, array: np.ndarray) -> Path:
    """Write ``array`` as a ``.npy`` file atomically (creating the parent folder)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write(path, lambda temp: np.save(temp, array), lambda temp: None)


def _writable_place(target: Path) -> None:
    """Refuse a path whose nearest existing ancestor is a file or cannot be written."""
    ancestor = target.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise ValueError(f"{target}: {ancestor} is a file, not a folder")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise ValueError(f"{target}: cannot write in {ancestor} (permission denied)")


def check_output_file(path: str | Path) -> Path:
    """Refuse, before any work, a file that cannot be written: an existing directory, a
    path under a file, a folder without write permission.

    Args:
        path: the file to write.

    Returns:
        ``path`` as a Path.

    Raises:
        ValueError: naming the path and the problem.
    """
    target = Path(path)
    if target.is_dir():
        raise ValueError(f"{target}: is a directory, expected a file")
    if target.exists() and not os.access(target, os.W_OK):
        raise ValueError(f"{target}: cannot write it (permission denied)")
    _writable_place(target)
    return target


def check_output_dir(path: str | Path, *, overwrite: bool = False, replaces: bool = True
                     ) -> Path:
    """Refuse, before any work, a directory that cannot be filled: a file, a place without
    write permission; for a directory the work ``replaces``, also a non-empty one without
    ``overwrite`` and the current directory (or one holding it).

    Args:
        path: the directory to fill.
        overwrite: whether a non-empty directory may be replaced.
        replaces: whether the work replaces the directory (an export bundle), rather than
            adding to it (a run, a report).

    Returns:
        ``path`` as a Path.

    Raises:
        ValueError: naming the path and the problem.
    """
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise ValueError(f"{target}: is a file, expected a directory")
    if replaces and target.exists() and any(target.iterdir()):
        if not overwrite:
            raise ValueError(f"{target}: exists and is not empty; pass overwrite=True to "
                             "replace it")
        if Path.cwd().resolve().is_relative_to(target.resolve()):
            raise ValueError(f"{target}: is the current directory or holds it, which "
                             "overwrite=True would replace; choose another directory")
    if target.exists() and not os.access(target, os.W_OK | os.X_OK):
        raise ValueError(f"{target}: cannot write in it (permission denied)")
    _writable_place(target)
    return target


def write_png(path: str | Path, pixels: np.ndarray) -> Path:
    """Write uint8 RGB or RGBA pixels (h, w, 3 or 4) as a PNG, atomically (:func:`png_bytes`).

    Raises:
        ValueError: pixels of another type or shape.
    """
    data = png_bytes(pixels)
    return atomic_write(path, lambda temp: temp.write_bytes(data), lambda temp: None)


PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_bytes(pixels: np.ndarray, *, level: int = 3) -> bytes:
    """uint8 RGB or RGBA pixels (h, w, 3 or 4) as the bytes of a PNG file.

    Every row is left unfiltered (PNG filter type 0) and the rows deflated at ``level``.
    The pictures written here, flat-shaded solids on white, come out as small as Pillow
    makes them at its fastest level, in a third of the time: Pillow tries every filter on
    every row, which costs more than the compression on such pictures.

    Raises:
        ValueError: pixels of another type or shape.
    """
    pixels = np.asarray(pixels)
    if pixels.dtype != np.uint8 or pixels.ndim != 3 or pixels.shape[2] not in (3, 4) \
            or not pixels.size:
        raise ValueError(f"pixels of {pixels.dtype} {pixels.shape}: pass uint8 (h, w, 3) "
                         "RGB or (h, w, 4) RGBA, h and w at least 1")
    height, width, channels = pixels.shape
    rows = np.zeros((height, 1 + width * channels), dtype=np.uint8)  # column 0: filter type
    rows[:, 1:] = pixels.reshape(height, -1)
    header = struct.pack(">IIBBBBB", width, height, 8, 2 if channels == 3 else 6, 0, 0, 0)
    return PNG_SIGNATURE + b"".join(_png_chunk(kind, data) for kind, data in (
        (b"IHDR", header), (b"IDAT", zlib.compress(rows.tobytes(), level)), (b"IEND", b"")))


def _png_chunk(kind: bytes, data: bytes) -> bytes:
    """A PNG chunk: length, type, data and the CRC-32 of type and data."""
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
"""The first characters that make a spreadsheet read a cell as a formula."""


def spreadsheet_cell(value: Any) -> Any:
    """A CSV cell that no spreadsheet runs: a text beginning with a formula character
    (:data:`FORMULA_START`, such as ``=HYPERLINK(...)`` or ``@SUM(...)``) gets a leading
    ``'``, as OWASP advises against CSV injection; numbers and other texts are unchanged.

    Args:
        value: the cell's value.

    Returns:
        the value to write.
    """
    if isinstance(value, str) and value.startswith(FORMULA_START):
        return "'" + value
    return value
