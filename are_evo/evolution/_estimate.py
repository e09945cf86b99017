"""What a run will cost before it starts: a few evaluations timed, the rest projected.

:func:`estimate_run` evaluates a few random designs of a run's configuration (its
method, task, duration, profile and physics step) on an executor, writes nothing, and
projects the CPU hours and the wall time of the whole budget (:class:`RunEstimate`).
``are evolve --dry-run`` prints it; :func:`are_evo.campaign.estimate_campaign` adds the
trainings of a campaign. The arithmetic is :func:`cpu_hours`, which
``benchmarks/bench_train.py`` uses too.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from are_evo.executors import Executor, WorkerLost, executor_name, opened_executor

if TYPE_CHECKING:  # the simulator stays out of a process that reads DRY_RUN_HELP
    from are_design import Genome
    from are_evo.evolution._ame import RunConfig

#: Random designs drawn at most per viable one asked for (most random designs are viable).
DRAWS_PER_SAMPLE = 10


def cpu_hours(evaluations: float, mean_s: float, *, non_viable_share: float = 0.0,
              non_viable_s: float = 0.0) -> float:
    """The CPU hours of ``evaluations`` counted evaluations of ``mean_s`` seconds each (one
    core each), with the non-viable designs a run also evaluates without counting them:
    for a share ``p`` of non-viable designs among those drawn, ``evaluations * p / (1 - p)``
    more, of ``non_viable_s`` each.

    Raises:
        ValueError: a share outside [0, 1).
    """
    if not 0 <= non_viable_share < 1:
        raise ValueError(f"non_viable_share must be in [0, 1), got {non_viable_share}")
    extra = non_viable_share / (1 - non_viable_share)
    return evaluations * (mean_s + extra * non_viable_s) / 3600


def span(hours: float) -> str:
    """Hours as ``42 s``, ``12.5 min`` or ``3.4 h`` (``1234 h`` from 1000 h)."""
    seconds = hours * 3600
    if seconds < 60:
        return f"{seconds:.0f} s"
    if seconds < 3600:
        return f"{seconds / 60:.1f} min"
    return f"{hours:.{0 if hours >= 1000 else 1}f} h"


@dataclass(frozen=True)
class Timings:
    """Evaluations timed on an executor (:func:`time_evaluations`).

    Attributes:
        seconds: the wall time of each viable design's evaluation, s (its episode).
        non_viable_seconds: that of each non-viable design's (decoding only), s.
        designs: the viable designs' genomes, in the order drawn.
        executor: the executor's name.
        workers: its evaluations at once.
    """

    seconds: tuple[float, ...]
    non_viable_seconds: tuple[float, ...]
    designs: tuple[Genome, ...]
    executor: str
    workers: int

    @property
    def mean_s(self) -> float:
        """The mean wall time of a viable evaluation, s (a run's throughput follows it)."""
        return statistics.fmean(self.seconds)

    @property
    def median_s(self) -> float:
        """The median wall time of a viable evaluation, s."""
        return statistics.median(self.seconds)

    @property
    def non_viable_share(self) -> float:
        """The share of non-viable designs among those drawn."""
        return len(self.non_viable_seconds) / (len(self.seconds) + len(self.non_viable_seconds))

    @property
    def non_viable_s(self) -> float:
        """The mean wall time of a non-viable evaluation, s (0 without any)."""
        return statistics.fmean(self.non_viable_seconds) if self.non_viable_seconds else 0.0


def time_evaluations(config: RunConfig, pool: Executor, *, samples: int,
                     rng: np.random.Generator,
                     evaluator: Callable[..., dict[str, Any]] | None = None) -> Timings:
    """Evaluate random designs of a run's configuration on an open executor until
    ``samples`` viable ones are timed (at most :data:`DRAWS_PER_SAMPLE` draws each), as
    many at once as the executor runs (up to the designs still wanted).

    Args:
        config: the run's configuration (method, task, duration, profile, physics step;
            the episodes' seeds are the run's for ids 0, 1, ...).
        pool: where the evaluations run.
        samples: viable designs to time (at least 1).
        rng: where the designs come from.
        evaluator: called as :func:`~are_evo.evolution.evaluate` (default: that).

    Returns:
        the timings.

    Raises:
        ValueError: ``samples`` below 1, or no viable design among those drawn.
    """
    from are_design import random_genome
    from are_evo.evolution._evaluation import controller_params, episode_seed, evaluate

    if samples < 1:
        raise ValueError(f"samples must be at least 1, got {samples}")
    evaluator = evaluator or evaluate
    params = controller_params(config.method, config.seed)
    viable: list[tuple[Genome, float]] = []
    non_viable: list[float] = []
    drawn = 0
    while len(viable) < samples and drawn < DRAWS_PER_SAMPLE * samples:
        batch = [random_genome(rng) for _ in range(min(pool.workers, samples - len(viable)))]
        futures = [pool.submit(evaluator, genome.to_json(), method=config.method,
                               duration=config.duration, task=config.task,
                               profile=config.profile, timestep=config.timestep,
                               params=params, seed=episode_seed(config.seed, drawn + k))
                   for k, genome in enumerate(batch)]
        drawn += len(batch)
        for genome, future in zip(batch, futures, strict=True):
            try:
                result = pool.result(future)
            except WorkerLost:  # a run evaluates such a design again: not timed here
                continue
            if result["status"] == "non-viable":
                non_viable.append(float(result["wall_time_s"]))
            else:
                viable.append((genome, float(result["wall_time_s"])))
    if not viable:
        raise ValueError(f"no viable design among the {drawn} random designs drawn; "
                         "nothing to time")
    return Timings(tuple(s for _, s in viable), tuple(non_viable),
                   tuple(g for g, _ in viable), executor_name(pool), pool.workers)


@dataclass(frozen=True)
class RunEstimate:
    """A run's cost, projected from a few evaluations timed (:func:`estimate_run`).

    Attributes:
        config: the run's configuration.
        evaluations: the counted evaluations projected (the budget, less those counted).
        timings: the evaluations timed.
        workers: the run's evaluations at once (the executor's, at most the budget).
    """

    config: RunConfig
    evaluations: int
    timings: Timings
    workers: int

    @property
    def mean_s(self) -> float:
        """The mean wall time of an evaluation timed, s."""
        return self.timings.mean_s

    @property
    def median_s(self) -> float:
        """The median wall time of an evaluation timed, s."""
        return self.timings.median_s

    @property
    def cpu_hours(self) -> float:
        """The projected CPU hours (:func:`cpu_hours`, with the non-viable share seen)."""
        t = self.timings
        return cpu_hours(self.evaluations, t.mean_s, non_viable_share=t.non_viable_share,
                         non_viable_s=t.non_viable_s)

    @property
    def wall_hours(self) -> float:
        """The projected wall hours: CPU hours over the workers (perfect scaling)."""
        return self.cpu_hours / self.workers

    def lines(self) -> list[str]:
        """The estimate as lines of text: what was timed, what is projected."""
        t, c = self.timings, self.config
        seen = f"{len(t.seconds)} viable"
        if t.non_viable_seconds:
            seen += f", {len(t.non_viable_seconds)} non-viable ({t.non_viable_s:.2f} s each)"
        return [
            f"timed: {len(t.seconds) + len(t.non_viable_seconds)} random {c.method} "
            f"designs ({seen}), {c.duration:g} s episodes of {c.task} on {t.workers} "
            f"{t.executor} worker(s): mean {t.mean_s:.2f} s, median {t.median_s:.2f} s "
            "per evaluation",
            f"projected: {self.evaluations} counted evaluations, {self.cpu_hours:.3g} CPU h; "
            f"{span(self.wall_hours)} on {self.workers} worker(s) (perfect scaling assumed; "
            "mutated designs may take longer than random ones)"]


def estimate_run(config: RunConfig, *, executor: Executor | str = "process",
                 workers: int | None = None, address: str | None = None,
                 samples: int = 3, counted: int = 0, rng: np.random.Generator | None = None,
                 evaluator: Callable[..., dict[str, Any]] | None = None) -> RunEstimate:
    """Time a few evaluations of a run's configuration and project the whole run's cost;
    nothing is written.

    Args:
        config: the run's configuration.
        executor: where the evaluations run, as for :func:`~are_evo.evolution.evolve` (a
            name is started with ``workers`` and ``address``, and closed).
        workers: the worker count, with an executor name (at most the budget).
        address: the Ray cluster to join, with ``executor="ray"``.
        samples: viable designs to time (:func:`time_evaluations`).
        counted: evaluations already counted (a resumed run's): the rest is projected.
        rng: where the random designs come from (default: seeded with the run's seed,
            so that they are the run's first designs).
        evaluator: called as :func:`~are_evo.evolution.evaluate` (default: that).

    Returns:
        the estimate.

    Raises:
        ValueError: ``samples`` below 1, ``counted`` outside [0, budget], a bad executor,
            or no viable design drawn.
    """
    if not 0 <= counted <= config.budget:
        raise ValueError(f"counted must be in [0, {config.budget}], got {counted}")
    if workers is not None:
        workers = min(workers, config.budget)
    rng = np.random.default_rng(config.seed) if rng is None else rng
    with opened_executor(executor, workers, address) as pool:
        timings = time_evaluations(config, pool, samples=samples, rng=rng,
                                   evaluator=evaluator)
    return RunEstimate(config, config.budget - counted, timings,
                       min(timings.workers, config.budget))



#: The help of ``are evolve``'s and ``are campaign``'s ``--dry-run`` (``{what}``: what is
#: projected).
DRY_RUN_HELP = ("time the evaluations of 3 random designs on the executor, "
                "print the projected CPU hours and wall time of the {what}, and stop: "
                "nothing is written")
