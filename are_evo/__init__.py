"""Evolution, runs, downstream training, reports and the command line of the ARE toolkit.

The public names below are imported on first use (PEP 562), so that ``are`` and its
worker processes load only the modules a command needs (the report alone pulls in
matplotlib and scipy.stats).
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> the module that defines it.
_EXPORTS = {
    "are_evo.ame": ("AME", "Candidate", "RunConfig", "drive"),
    "are_evo.campaign": ("CampaignConfig",),
    "are_evo.database": ("DatabaseError", "EvaluationRow", "Evaluations", "RunDatabase",
                         "RunInfo", "RunSummary"),
    "are_evo.evaluation": ("METHODS", "episode_seed", "evaluate"),
    "are_evo.executors": ("EXECUTORS", "Dispatcher", "Executor", "ProcessExecutor",
                          "RayExecutor", "SerialExecutor", "WorkerLost", "executor_name",
                          "make_executor"),
    "are_evo.ncmaes": ("NCMAES", "GenerationRecord", "novelty", "novelty_weight"),
    "are_evo.report": ("ReportError", "ReportFigure", "RunData", "brunner_munzel",
                       "load_run", "load_runs", "report_figures", "write_report"),
    "are_evo.run": ("RunProgress", "check_new_run_dir", "evolve", "export_best",
                    "run_config"),
    "are_evo.selection": ("Selection", "pareto_front", "picks", "select_run", "sparsity",
                          "write_selection"),
    "are_evo.training": ("DOWNSTREAM_TASKS", "JobResult", "TrainConfig", "TrainDatabase",
                         "TrainJob", "TrainProgress", "evaluate_controller", "run_jobs",
                         "train", "write_trained"),
}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = sorted(_MODULE_OF)


def __getattr__(name: str) -> Any:
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'are_evo' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))

