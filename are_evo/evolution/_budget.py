"""A run's budget, raised: the check of a new budget and the history of a run's extensions.

:func:`~are_evo.evolution.evolve` with ``resume=True, budget=N`` extends a run (finished
or stopped) to ``N`` counted evaluations. The run database records it in the transaction
that saves the loop's state with its new budget: the ``run`` row's configuration takes
the new ``budget`` and, under :data:`EXTENSIONS`, one entry per extension (the budget
before and after, the counted evaluations then, the time). :meth:`RunDatabase.run_info
<are_evo.evolution.RunDatabase.run_info>` reads that history into
:attr:`RunInfo.extensions <are_evo.evolution.RunInfo.extensions>` and leaves the
configuration as :meth:`RunConfig.to_dict <are_evo.evolution.RunConfig.to_dict>` writes
it: a run never extended stores exactly what it stored before.
"""

from __future__ import annotations

import datetime
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

from are_evo.evolution._kept import KeptConfigError

#: The key of the stored configuration (the ``run`` row's JSON) that holds the history.
EXTENSIONS = "extensions"


@dataclass(frozen=True)
class BudgetExtension:
    """One raise of a run's budget.

    Attributes:
        previous: the budget before.
        budget: the budget after.
        counted: the counted evaluations when it was raised.
        at: when, as a Unix time.
    """

    previous: int
    budget: int
    counted: int
    at: float

    def text(self) -> str:
        """``extended from 300 on 2025-06-01 14:02`` (local time)."""
        when = datetime.datetime.fromtimestamp(self.at).strftime("%Y-%m-%d %H:%M")
        return f"extended from {self.previous} on {when}"


def split_extensions(config: Mapping[str, Any]
                     ) -> tuple[dict[str, Any], tuple[BudgetExtension, ...]]:
    """A stored configuration (the ``run`` row's JSON, decoded) without its history of
    extensions, and that history, oldest first.

    Raises:
        TypeError, KeyError: a history that is not a list of extensions.
    """
    plain = dict(config)
    history = plain.pop(EXTENSIONS, [])
    return plain, tuple(BudgetExtension(**entry) for entry in history)


def extended(config: Mapping[str, Any], budget: int, counted: int, at: float
             ) -> dict[str, Any]:
    """A stored configuration with its budget raised to ``budget``, the extension
    appended to its history (``counted`` evaluations counted, at Unix time ``at``)."""
    plain, history = split_extensions(config)
    entry = BudgetExtension(int(plain["budget"]), budget, counted, at)
    return {**plain, "budget": budget,
            EXTENSIONS: [asdict(e) for e in (*history, entry)]}


def check_budget(budget: object, stored: int) -> int:
    """A resumed run's new budget, checked: a whole number, the stored budget or more (a
    run's budget can only grow; the counted evaluations are never above it).

    Args:
        budget: the budget asked.
        stored: the run's budget.

    Returns:
        ``budget``.

    Raises:
        KeptConfigError: a number below the stored budget (``budget=3: the run's budget
            is 4, and a resumed run's budget can only grow: give 4 or more``).
        ValueError: a budget that is not a whole number.
    """
    if isinstance(budget, bool) or not isinstance(budget, int):
        raise ValueError(f"budget must be a whole number of counted evaluations, got "
                         f"{budget!r}")
    if budget < stored:
        raise KeptConfigError("budget", budget, stored,
                              f"the run's budget is {stored}, and a resumed run's budget "
                              f"can only grow: give {stored} or more")
    return budget


def budget_text(budget: int, history: Sequence[BudgetExtension]) -> str:
    """``budget 500`` with where it came from when the run was extended:
    ``budget 500 (extended from 300 on DATE)``, every extension, oldest first."""
    return f"budget {budget}" + (
        f" ({', '.join(e.text() for e in history)})" if history else "")
