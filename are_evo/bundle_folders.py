"""The output folders that run exports write robot bundles into: a folder is refused
when it holds something (unless overwriting), and the bundles of an earlier export that a
new one does not write are pruned. :func:`are_evo.evolution.export_best` and
:func:`are_evo.downstream.select_and_export` share it."""

from __future__ import annotations

import re
import shutil
from pathlib import Path


def check_out(out: str | Path, overwrite: bool) -> Path:
    """The folder bundles go to, refused when it holds something and ``overwrite`` is
    False."""
    target = Path(out)
    if target.exists() and any(target.iterdir()) and not overwrite:
        raise ValueError(f"{target}: exists and is not empty; pass overwrite=True to "
                         "replace it")
    return target


def prune_stale(directory: Path, pattern: re.Pattern[str], current: set[str]) -> list[Path]:
    """Remove the bundle folders of an earlier export that this one did not write.

    Args:
        directory: where the bundles are.
        pattern: the names of the folders an export writes (:data:`BEST_FOLDER`,
            :data:`PICK_FOLDER`); nothing else is touched.
        current: the folders this export wrote.

    Returns:
        the folders removed, in name order.
    """
    removed = []
    for stale in sorted(directory.iterdir()):
        if stale.is_dir() and pattern.fullmatch(stale.name) and stale.name not in current:
            shutil.rmtree(stale)
            removed.append(stale)
    return removed
