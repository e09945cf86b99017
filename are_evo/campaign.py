"""A campaign: the paper's whole protocol over replicates of MEHK and MEFC.

For every method and replicate: evolve a run (``DIR/<method>-<rr>/run.db``), select its
three picks (``selection.json``), train each pick on every downstream task with NCMA-ES
(``train.db`` beside the run). ``DIR/campaign.json`` holds the configuration; every step
resumes where it stopped, so the same command line continues a stopped campaign.

``campaign.json`` version 2 added NCMA-ES's stop rules (ARE's by default). A version-1
file, written before them, reads with the rules off, as its runs were trained: a
campaign continues as it started. Version 3 (this one) added the physics step; a file
written before it reads with ``timestep`` None, and such a campaign can be read, not
continued (its runs ran on the former physics).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from typing import Any

from are_design.jsonio import load_json
from are_design.physics import TIMESTEP, control_substeps
from are_evo.evaluation import METHODS
from are_evo.ncmaes import StopRules
from are_evo.selection import DEFAULT_THRESHOLDS
from are_evo.train_database import DOWNSTREAM_TASKS

#: The campaign's configuration file in its directory.
FILENAME = "campaign.json"
FORMAT = "are-campaign"
VERSION = 3


@dataclass(frozen=True)
class CampaignConfig(StopRules):
    """What decides a campaign's results.

    Attributes:
        replicates: runs per method (the paper: 30); replicate r is seeded with r.
        methods: the evolution methods, in order (``mehk``, ``mefc``).
        budget: counted evaluations per run (the paper: 10000).
        population: evolution population (100).
        duration: simulated seconds per evolution episode (1200).
        thresholds: the selection's fitness threshold per method; None: the paper's (0.4
            MEHK, 0.2 MEFC), scaled by ``duration / 1200`` when episodes are shorter,
            since a shorter episode explores less of the arena (see :meth:`threshold`).
        tasks: the downstream tasks every pick is trained on.
        train_budget: NCMA-ES evaluations per pick and task (the paper: 10000).
        train_population: NCMA-ES population (50).
        novelty_step: weight moved from novelty to score per NCMA-ES generation (0.05).
        timestep: the physics step of every episode, evolution's and training's, s (None
            for a campaign written before campaigns recorded it).

    NCMA-ES's stop rules (``target``, ``stagnation_generations``..., ``max_population``)
    are the fields of :class:`are_evo.ncmaes.StopRules`, ARE's values by default.

    Raises:
        ValueError: a count below 1, an unknown method or task, repeated names, a stop
            rule out of range, a physics step that does not divide the control period.
    """

    replicates: int = 30
    methods: tuple[str, ...] = ("mehk", "mefc")
    budget: int = 10000
    population: int = 100
    duration: float = 1200.0
    thresholds: dict[str, float] | None = None
    tasks: tuple[str, ...] = DOWNSTREAM_TASKS
    train_budget: int = 10000
    train_population: int = 50
    novelty_step: float = 0.05
    timestep: float | None = TIMESTEP

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.timestep is not None:
            control_substeps(self.timestep)
        for name in ("replicates", "budget", "population", "train_budget",
                     "train_population"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a whole number of at least 1, got {value!r}")
        for name, known in (("methods", tuple(METHODS)), ("tasks", DOWNSTREAM_TASKS)):
            values = getattr(self, name)
            unknown = [v for v in values if v not in known]
            if unknown or not values or len(set(values)) != len(values):
                raise ValueError(f"{name} {','.join(values)}: expected distinct names among "
                                 f"{', '.join(known)}")
        if not self.duration > 0:
            raise ValueError(f"duration must be positive seconds, got {self.duration}")
        if not self.novelty_step >= 0:
            raise ValueError(f"novelty_step must be at least 0, got {self.novelty_step}")
        if self.thresholds is not None and (
                set(self.thresholds) != set(self.methods)
                or not all(0 <= t <= 1 for t in self.thresholds.values())):
            raise ValueError(f"thresholds {self.thresholds}: give one value in [0, 1] for "
                             f"each method ({', '.join(self.methods)})")

    def threshold(self, method: str) -> float:
        """The selection's fitness threshold for a method's runs."""
        if self.thresholds is not None:
            return self.thresholds[method]
        return DEFAULT_THRESHOLDS[method] * min(1.0, self.duration / 1200.0)

    def runs(self) -> list[tuple[str, int, str]]:
        """Every run of the campaign as (method, replicate, folder name), replicate-major.

        Replicates come first so that a campaign stopped half-way has as many finished
        runs of each method.
        """
        return [(method, r, f"{method}-{r:02d}")
                for r in range(1, self.replicates + 1) for method in self.methods]

    def to_json(self) -> str:
        """The configuration document of ``campaign.json``."""
        return json.dumps({"format": FORMAT, "version": VERSION, **asdict(self)},
                          indent=1) + "\n"

    @classmethod
    def from_json(cls, text: str) -> CampaignConfig:
        """The configuration of a ``campaign.json`` document.

        Raises:
            ValueError: not a campaign document, or values the constructor refuses.
        """
        doc: dict[str, Any] = load_json(text)  # its FormatError is a ValueError
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            raise ValueError(f"not a campaign file (format {FORMAT!r} expected)")
        fields = {"timestep": None, **{k: doc[k] for k in cls.__dataclass_fields__ if k in doc}}
        if doc.get("version") == 1:  # before the stop rules: trained without them
            fields = {**StopRules.off().stop_rules(), **fields}
        for name in ("methods", "tasks"):
            if name in fields:
                fields[name] = tuple(fields[name])
        try:
            return cls(**fields)
        except TypeError as exc:
            raise ValueError(str(exc)) from None

