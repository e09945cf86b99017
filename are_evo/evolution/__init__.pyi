"""Names re-exported by are_evo.evolution, for type checkers; ``__init__.py`` loads them
lazily."""

from ._ame import AME, METHODS, Candidate, RunConfig
from ._budget import BudgetExtension
from ._database import (
    DatabaseError,
    EvaluationRow,
    Evaluations,
    RescoreRow,
    RunDatabase,
    RunInfo,
    RunSummary,
)
from ._estimate import RunEstimate, Timings, estimate_run, time_evaluations
from ._evaluation import episode_seed, evaluate
from ._kept import KeptConfigError, changed_field, check_kept
from ._replay import RecordedEpisode, recorded_episode, replay
from ._rescore import Rescoring, rescore
from ._run import RunProgress, evolve, export_best, plan_run, run_config

__all__ = [
    "AME",
    "METHODS",
    "BudgetExtension",
    "Candidate",
    "DatabaseError",
    "EvaluationRow",
    "Evaluations",
    "KeptConfigError",
    "RecordedEpisode",
    "RescoreRow",
    "Rescoring",
    "RunConfig",
    "RunDatabase",
    "RunEstimate",
    "RunInfo",
    "RunProgress",
    "RunSummary",
    "Timings",
    "changed_field",
    "check_kept",
    "episode_seed",
    "estimate_run",
    "evaluate",
    "evolve",
    "export_best",
    "plan_run",
    "recorded_episode",
    "replay",
    "rescore",
    "run_config",
    "time_evaluations",
]
