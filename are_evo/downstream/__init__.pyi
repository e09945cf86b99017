"""Names re-exported by are_evo.downstream, for type checkers; ``__init__.py`` loads them
lazily."""

from ._export import SelectionExport, select_and_export
from ._ncmaes import NCMAES, StopRules, novelty
from ._plan import TrainingPlan, parse_tasks, plan_training
from ._selection import (
    DEFAULT_THRESHOLDS,
    Selection,
    default_threshold,
    pareto_front,
    picks,
    select_run,
    sparsity,
    write_selection,
)
from ._train_database import DOWNSTREAM_TASKS, JobResult, TrainConfig, TrainDatabase, TrainJob
from ._train_evaluation import evaluate_controller
from ._training import TrainProgress, run_jobs, train

__all__ = [
    "DEFAULT_THRESHOLDS",
    "DOWNSTREAM_TASKS",
    "NCMAES",
    "JobResult",
    "Selection",
    "SelectionExport",
    "StopRules",
    "TrainConfig",
    "TrainDatabase",
    "TrainJob",
    "TrainProgress",
    "TrainingPlan",
    "default_threshold",
    "evaluate_controller",
    "novelty",
    "pareto_front",
    "parse_tasks",
    "picks",
    "plan_training",
    "run_jobs",
    "select_and_export",
    "select_run",
    "sparsity",
    "train",
    "write_selection",
]
