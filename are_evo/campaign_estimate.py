"""What a campaign will cost before it starts: its runs' and its trainings' evaluations,
a few of each timed, the rest projected.

:func:`estimate_campaign` times a few random designs of each method's runs
(:func:`are_evo.evolution.time_evaluations`) and, on the viable ones, a random Elman
controller's episode on each downstream task, on one executor; it writes nothing.
:func:`project_campaign` is the arithmetic (``benchmarks/bench_train.py`` projects the
paper's protocol with it): per run, ``budget`` evaluations of the method's mean time,
and for each of its 3 picks and each task ``train.budget`` training evaluations of the
task's mean time, the lot scaled by a share the stop rules spend (1 by default: every
job to its whole budget, an upper bound); replicates times that, over the workers.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from are_evo.campaign import CampaignConfig
from are_evo.downstream._selection import PICK_NAMES
from are_evo.downstream._training import in_flight_limit
from are_evo.evolution import RunConfig
from are_evo.evolution._estimate import (
    RunEstimate,
    Timings,
    cpu_hours,
    estimate_run,
    span,
    time_evaluations,
)
from are_evo.executors import Executor, executor_name, opened_executor

__all__ = ["CampaignEstimate", "estimate", "estimate_campaign", "project_campaign"]


@dataclass(frozen=True)
class CampaignEstimate:
    """A campaign's cost, projected (:func:`project_campaign`, :func:`estimate_campaign`).

    Attributes:
        config: the campaign's configuration.
        evolution: method -> the CPU hours of one of its runs' evolution.
        training: task -> the CPU hours of one run's training on it (its picks).
        workers: evaluations at once.
        rescoring: method -> the CPU hours of one of its runs' re-scorings (empty: none),
            at the time of one of its evolution's evaluations.
        timed: what was timed, as lines (empty for a projection of given times).
    """

    config: CampaignConfig
    evolution: dict[str, float]
    training: dict[str, float]
    workers: int = 1
    timed: tuple[str, ...] = field(default=())
    rescoring: dict[str, float] = field(default_factory=dict)

    @property
    def run_training_hours(self) -> float:
        """The CPU hours of one run's training (every task)."""
        return sum(self.training.values())

    @property
    def cpu_hours(self) -> float:
        """The whole campaign's CPU hours."""
        runs = (sum(self.evolution.values()) + sum(self.rescoring.values())
                + len(self.evolution) * self.run_training_hours)
        return self.config.replicates * runs

    @property
    def wall_hours(self) -> float:
        """The whole campaign's wall hours on :attr:`workers` (perfect scaling): a run's
        evolution uses at most its budget of them, a training at most its largest
        generations (:func:`~are_evo.downstream._training.in_flight_limit`)."""
        c = self.config
        evolve = min(self.workers, c.run.budget)
        train = min(self.workers, in_flight_limit(c.train, len(PICK_NAMES) * len(c.tasks)))
        rescore = min(self.workers, c.rescore_top * c.rescore_seeds)  # one controller's
        per_run = [hours / evolve + self.run_training_hours / train
                   + self.rescoring.get(m, 0.0) / rescore for m, hours in self.evolution.items()]
        return c.replicates * sum(per_run)

    def lines(self) -> list[str]:
        """The estimate as lines of text: what was timed, per run, the whole campaign."""
        c = self.config
        return [*self.timed,
                "projected per run: evolution " + ", ".join(
                    f"{m} {h:.3g} CPU h" for m, h in self.evolution.items())
                + f" ({c.run.budget} counted evaluations); "
                + ("".join(f"re-scoring {m} {h:.3g} CPU h ({c.rescore_episodes(m)} "
                           "episodes); " for m, h in self.rescoring.items()))
                + "training "
                f"{self.run_training_hours:.3g} CPU h ({len(PICK_NAMES)} picks x "
                f"{len(c.tasks)} tasks x {c.train.budget} evaluations, every job to its "
                "whole budget: the stop rules end most jobs sooner)",
                f"projected campaign ({c.replicates} replicates x {len(c.methods)} methods): "
                f"{self.cpu_hours:.4g} CPU h; {span(self.wall_hours)} on {self.workers} "
                "worker(s) (perfect scaling assumed)"]


def project_campaign(config: CampaignConfig, evolve_s: Mapping[str, float],
                     train_s: Mapping[str, float], *, spent_share: float = 1.0,
                     non_viable: Mapping[str, tuple[float, float]] | None = None,
                     workers: int = 1) -> CampaignEstimate:
    """A campaign's cost from the mean wall time of one evaluation of each kind.

    Args:
        config: the campaign's configuration.
        evolve_s: method -> the mean wall time of one of its runs' evaluations, s.
        train_s: task -> the mean wall time of one training evaluation on it, s.
        spent_share: the share of each training job's budget spent (the stop rules end
            jobs early; ``benchmarks/bench_stop_rules.py`` measures it), in (0, 1].
        non_viable: method -> (share of non-viable designs, their mean wall time, s):
            evaluated without counting (:func:`~are_evo.evolution._estimate.cpu_hours`).
        workers: evaluations at once.

    Returns:
        the estimate.

    Raises:
        ValueError: a method or task of the configuration without a time, a share
            outside (0, 1], fewer than 1 worker.
    """
    missing = [n for n in (*config.methods, *config.tasks) if n not in {**evolve_s, **train_s}]
    if missing:
        raise ValueError(f"no evaluation time for {', '.join(missing)}")
    if not 0 < spent_share <= 1:
        raise ValueError(f"spent_share must be in (0, 1], got {spent_share}")
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    share = dict(non_viable or {})
    evolution = {m: cpu_hours(config.run.budget, evolve_s[m],
                              non_viable_share=share.get(m, (0.0, 0.0))[0],
                              non_viable_s=share.get(m, (0.0, 0.0))[1])
                 for m in config.methods}
    jobs = len(PICK_NAMES) * config.train.budget * spent_share
    training = {t: cpu_hours(jobs, train_s[t]) for t in config.tasks}
    rescoring = {m: cpu_hours(config.rescore_episodes(m), evolve_s[m])
                 for m in config.methods if config.rescore}
    return CampaignEstimate(config, evolution, training, workers, rescoring=rescoring)


def train_evaluation(design_json: str, *, task: str, duration: float | None,
                     timestep: float, seed: int) -> dict[str, Any] | None:
    """One training episode of a design on a task under a random Elman controller
    (parameters uniform in [-1, 1], from ``seed``), as
    :func:`~are_evo.downstream._train_evaluation.evaluate_controller` returns it; None for
    a design with nothing to train (no motor or no sensor)."""
    from are_evo.downstream._train_evaluation import controller_size, evaluate_controller

    try:
        n_params = controller_size(design_json, task)[2]
    except ValueError:
        return None
    params = np.random.default_rng(seed).uniform(-1, 1, n_params).tolist()
    return evaluate_controller(design_json, params, task=task, duration=duration,
                               seed=seed, timestep=timestep)


def estimate_campaign(config: CampaignConfig, *, executor: Executor | str = "process",
                      workers: int | None = None, address: str | None = None,
                      samples: int = 3, rng: np.random.Generator | None = None,
                      evaluator: Callable[..., dict[str, Any]] | None = None,
                      trainer: Callable[..., dict[str, Any] | None] = train_evaluation
                      ) -> CampaignEstimate:
    """Time a few evaluations of a campaign's runs and trainings and project its cost
    (:func:`project_campaign`); nothing is written.

    Args:
        config: the campaign's configuration.
        executor: where the evaluations run, as for :func:`~are_evo.campaign.run_campaign`.
        workers: the worker count, with an executor name.
        address: the Ray cluster to join, with ``executor="ray"``.
        samples: viable designs timed per method, and training episodes per task.
        rng: where the random designs come from (default: seeded with the first
            replicate's seed).
        evaluator: called as :func:`~are_evo.evolution.evaluate` (default: that).
        trainer: called as :func:`train_evaluation`.

    Returns:
        the estimate.

    Raises:
        ValueError: ``samples`` below 1, a bad executor, no viable design drawn, or none
            with a motor and a sensor to train.
    """
    rng = np.random.default_rng(config.first_seed) if rng is None else rng
    with opened_executor(executor, workers, address) as pool:
        timings: dict[str, Timings] = {
            m: time_evaluations(config.run_config(m, config.first_seed), pool,
                                samples=samples, rng=rng, evaluator=evaluator)
            for m in config.methods}
        train_s = _time_training(config, pool, [g for t in timings.values()
                                                for g in t.designs], samples, trainer)
        name, count = executor_name(pool), pool.workers
    estimate = project_campaign(
        config, {m: t.mean_s for m, t in timings.items()}, train_s, workers=count,
        non_viable={m: (t.non_viable_share, t.non_viable_s) for m, t in timings.items()})
    timed = [f"timed on {count} {name} worker(s): evolution " + ", ".join(
        f"{m} mean {t.mean_s:.2f} s ({len(t.seconds)} viable of "
        f"{len(t.seconds) + len(t.non_viable_seconds)} random designs)"
        for m, t in timings.items()) + "; training " + ", ".join(
        f"{task} mean {s:.2f} s" for task, s in train_s.items()) + " per evaluation"]
    return CampaignEstimate(config, estimate.evolution, estimate.training, count,
                            tuple(timed), rescoring=estimate.rescoring)


def estimate(config: RunConfig | CampaignConfig, *, executor: Executor | str = "process",
             workers: int | None = None, address: str | None = None, samples: int = 3
             ) -> RunEstimate | CampaignEstimate:
    """A run's or a campaign's projected cost: :func:`~are_evo.evolution.estimate_run` of a
    :class:`~are_evo.evolution.RunConfig`, :func:`estimate_campaign` of a
    :class:`~are_evo.campaign.CampaignConfig` (``are evolve --dry-run``, ``are campaign
    --dry-run``); nothing is written.

    Args:
        config: the run's or the campaign's configuration.
        executor: where the evaluations run (as for :func:`estimate_campaign`).
        workers: the worker count, with an executor name.
        address: the Ray cluster to join, with ``executor="ray"``.
        samples: viable designs timed (per method for a campaign).

    Returns:
        the estimate (its ``lines()`` say it).

    Raises:
        ValueError: what they refuse.
        TypeError: another kind of configuration.
    """
    options: dict[str, Any] = {"executor": executor, "workers": workers, "address": address,
                               "samples": samples}
    if isinstance(config, RunConfig):
        return estimate_run(config, **options)
    if isinstance(config, CampaignConfig):
        return estimate_campaign(config, **options)
    raise TypeError(f"expected a RunConfig or a CampaignConfig, got {type(config).__name__}")


def _time_training(config: CampaignConfig, pool: Executor, genomes: list, samples: int,
                   trainer: Callable[..., dict[str, Any] | None]) -> dict[str, float]:
    """Task -> the mean wall time of up to ``samples`` training episodes of the designs
    that have something to train."""
    from are_design import decode

    designs = [decode(g).to_json() for g in genomes]
    seconds: dict[str, list[float]] = {t: [] for t in config.tasks}
    for task in config.tasks:
        futures = [pool.submit(trainer, design, task=task, duration=config.train.duration,
                               timestep=config.train.timestep, seed=k)
                   for k, design in enumerate(designs[:max(samples, pool.workers)])]
        results = [pool.result(f) for f in futures]
        seconds[task] = [r["wall_time_s"] for r in results if r is not None][:samples]
        if not seconds[task]:
            raise ValueError(f"none of the {len(designs)} viable designs timed has a motor "
                             f"and a sensor to train on {task}; time more designs")
    return {t: float(np.mean(s)) for t, s in seconds.items()}
