"""A run's re-scorings summarised per controller, for its status (``are runs``) and its
report: a light module (no simulator), unlike :mod:`are_evo.evolution._rescore`."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from are_evo.evolution._database import RescoreRow

RESCORE_CONTROLLERS = ("own", "hk", "fixed", "scripted")
"""What :func:`~are_evo.evolution.rescore` may drive the designs with: ``own`` (the run's
method's controller, with the run's parameters for ``mefc-are``), homeokinesis, the
paper's fixed random controller, or the scripted explorer (here, where ``are rescore
--help`` finds it without the simulator)."""


@dataclass(frozen=True)
class RescoreSummary:
    """One controller's re-evaluations of a run's designs.

    Attributes:
        controller: what drove them.
        designs: how many designs were re-evaluated.
        episodes: how many re-evaluations.
        recorded: the mean fitness evolution recorded for those designs (None where none
            is known).
        rescored: the mean of the re-evaluations.
    """

    controller: str
    designs: int
    episodes: int
    recorded: float | None
    rescored: float


def rescore_summary(rescores: Iterable[RescoreRow],
                    recorded: Mapping[int, float | None]) -> list[RescoreSummary]:
    """The re-scorings per controller, in controller order.

    Args:
        rescores: the run's re-evaluations (:meth:`RunDatabase.rescores`).
        recorded: evaluation id -> the fitness the run recorded for it.
    """
    rows = list(rescores)
    summaries = []
    for controller in sorted({r.controller for r in rows}):
        mine = [r for r in rows if r.controller == controller]
        ids = sorted({r.evaluation_id for r in mine})
        known = [f for f in (recorded.get(i) for i in ids) if f is not None]
        summaries.append(RescoreSummary(controller, len(ids), len(mine),
                                        float(np.mean(known)) if known else None,
                                        float(np.mean([r.fitness for r in mine]))))
    return summaries
