"""The output folders that run exports write robot bundles into: a folder is refused
when it holds something (unless overwriting), and the bundles of an earlier export that a
new one does not write are pruned (only bundles: :func:`exports.bundle.remove_bundle`).
:func:`are_evo.evolution.export_best` and :func:`are_evo.downstream.select_and_export`
share it."""

from __future__ import annotations

import re
from pathlib import Path

from exports.bundle import remove_bundle
from exports.files import holds_anything


def check_out(out: str | Path, overwrite: bool) -> Path:
    """The folder bundles go to, refused when it holds something (staging folders a
    killed export left do not count: :func:`exports.files.holds_anything`) and
    ``overwrite`` is False."""
    target = Path(out)
    if target.is_dir() and holds_anything(target) and not overwrite:
        raise ValueError(f"{target}: exists and is not empty; pass overwrite=True to "
                         "replace it")
    return target


def prune_stale(directory: Path, pattern: re.Pattern[str], current: set[str]) -> list[Path]:
    """Remove the bundle folders of an earlier export that this one did not write.

    Args:
        directory: where the bundles are.
        pattern: the names of the folders an export writes (:data:`BEST_FOLDER`,
            :data:`PICK_FOLDER`); nothing else is touched, nor such a folder that is not
            a bundle (holding anything an export does not write, or a symbolic link).
        current: the folders this export wrote.

    Returns:
        the folders removed, in name order.
    """
    return [stale for stale in sorted(directory.iterdir())
            if pattern.fullmatch(stale.name) and stale.name not in current
            and not stale.is_symlink() and stale.is_dir() and remove_bundle(stale)]
