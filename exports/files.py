"""Writing files so that nothing half-written is ever left at the target path."""

from __future__ import annotations

import os
import secrets
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from PIL import Image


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


def write_png(path: str | Path, pixels: np.ndarray) -> Path:
    """Write uint8 RGB or RGBA pixels (h, w, 3 or 4) as a PNG, atomically (fast
    compression: the pictures are written once and size matters less)."""
    return atomic_write(path, lambda temp: Image.fromarray(pixels).save(
        temp, format="PNG", compress_level=1), lambda temp: None)
