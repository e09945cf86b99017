"""Evolution, runs and the command line of the ARE toolkit."""

from are_evo.ame import AME, Candidate, RunConfig, drive
from are_evo.database import DatabaseError, RunDatabase, RunInfo
from are_evo.evaluation import METHODS, episode_seed, evaluate
from are_evo.executors import (
    EXECUTORS,
    Executor,
    ProcessExecutor,
    RayExecutor,
    SerialExecutor,
    WorkerLost,
    make_executor,
)

__all__ = [
    "AME",
    "EXECUTORS",
    "METHODS",
    "Candidate",
    "DatabaseError",
    "Executor",
    "ProcessExecutor",
    "RayExecutor",
    "RunConfig",
    "RunDatabase",
    "RunInfo",
    "SerialExecutor",
    "WorkerLost",
    "drive",
    "episode_seed",
    "evaluate",
    "make_executor",
]
