"""Names re-exported by are_evo.evolution, for type checkers; ``__init__.py`` loads them
lazily."""

from ._ame import AME, Candidate, RunConfig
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
from ._evaluation import METHODS, episode_seed, evaluate
from ._kept import KeptConfigError, changed_field, check_kept
from ._rescore import Rescoring, replay, rescore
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
    "replay",
    "rescore",
    "run_config",
    "time_evaluations",
]
