"""Setting the same episodes before and after a change of the simulation side by side."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import NoReturn

import numpy as np

from are_evo.report import brunner_munzel


def check_same(before: list[dict], after: list[dict], keys: Sequence[str], script: str) -> None:
    """Exit with a one-line message unless both files hold the same episodes, in order.

    Args:
        before, after: the records of the two files: dicts with ``keys``, ``score`` and
            ``wall_s`` among their fields.
        keys: the fields that name an episode.
        script: the benchmark's name, for the message.

    Raises:
        SystemExit: (status 2, the message on stderr) the records are not lists of such
            dicts, or name other episodes.
    """
    def names(records: list[dict]) -> list[tuple]:
        if not isinstance(records, list) or not all(
                isinstance(r, dict) and {*keys, "score", "wall_s"} <= r.keys()
                for r in records):
            _refuse(f"{script}: --compare needs files this benchmark's --json wrote")
        return [tuple(r[k] for k in keys) for r in records]

    if names(before) != names(after):
        _refuse(f"{script}: --compare needs the same episodes in both files")


def _refuse(message: str) -> NoReturn:
    print(message, file=sys.stderr)
    raise SystemExit(2)


def shift(before: Sequence[float], after: Sequence[float], digits: int = 3) -> str:
    """``median A -> median B (p = P)``: the Brunner-Munzel test of two samples of scores
    (chaotic episodes are compared as samples, not pairs), ``n/a (why)`` where undefined."""
    _, p = brunner_munzel(before, after) if list(before) != list(after) else (1.0, "p = 1")
    return f"{np.median(before):.{digits}f} -> {np.median(after):.{digits}f} ({p})"
