"""Writing files so that nothing half-written is ever left at the target path."""

from __future__ import annotations

import os
import secrets
from collections.abc import Callable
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
    path = Path(path)
    # a fresh name the writer creates itself, so the file gets the usual permissions
    temp = path.with_name(f".{path.stem}.{secrets.token_hex(6)}{path.suffix}")
    try:
        write(temp)
        check(temp)
        os.replace(temp, path)
    finally:
        temp.unlink(missing_ok=True)
    return path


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
