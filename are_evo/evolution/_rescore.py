"""A run's best designs evaluated again, on fresh episode seeds: :func:`rescore`.

A run's recorded best is the best of many single noisy episodes, an extreme value that
shrinks when the design is evaluated again, and more so where the controller itself is
drawn at random each episode (MEFC as the paper). Re-scoring gives each of the ``top``
fittest designs ``seeds`` new episodes, under the run's own controller or another (the
cross-evaluation: every design under the same yardstick), and stores each result in the
run's database (table ``rescore``) as it finishes, so that a re-scoring stopped in any way
continues where it stopped.

The fresh seeds (:func:`rescore_seeds`) come from the run's seed, the evaluation id and
the index, from a stream that evolution does not draw from, and none equals an episode
seed the run used; every controller gets the same seeds.
"""

from __future__ import annotations

from collections.abc import Callable, Collection
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from are_evo.evolution._ame import RunConfig, is_custom_task, rescore_drive
from are_evo.evolution._database import FILENAME, RescoreRow, RunDatabase
from are_evo.evolution._evaluation import (
    controller_params,
    episode_seed,
    evaluate_with,
    failed_result,
)
from are_evo.evolution._replay import _recorded_step
from are_evo.evolution._rescore_summary import RESCORE_CONTROLLERS
from are_evo.evolution._run import stored_config
from are_evo.executors import Dispatcher, Executor, opened_executor

_STREAM = 2
"""The spawn key of the re-scoring seeds' stream (``mefc-are``'s weights draw from 1)."""


@dataclass(frozen=True)
class RescoredDesign:
    """One design's re-evaluations under one controller.

    Attributes:
        evaluation_id: the design's evaluation in the run.
        recorded: the fitness evolution recorded for it.
        scores: the re-evaluations' scores, by seed index.
    """

    evaluation_id: int
    recorded: float
    scores: tuple[float, ...]

    @property
    def mean(self) -> float:
        """The mean of its re-evaluations."""
        return float(np.mean(self.scores))


@dataclass(frozen=True)
class Rescoring:
    """What :func:`rescore` gives: the designs re-scored, fittest (by record) first.

    Attributes:
        controller: the controller that drove them (``hk``, ``fixed``, ``fixed-are``,
            ``scripted``).
        designs: one per design.
    """

    controller: str
    designs: tuple[RescoredDesign, ...]

    @property
    def mean(self) -> float:
        """The mean over every design's re-evaluations (the confirmation's endpoint)."""
        return float(np.mean([s for d in self.designs for s in d.scores]))


def rescore_seeds(run_seed: int, evaluation_id: int, count: int, *,
                  taken: Collection[int] = frozenset()) -> list[int]:
    """The fresh episode seeds of one design: ``count`` seeds in [0, 2**32), none in
    ``taken`` (the run's own episode seeds), the same for every controller.

    Args:
        run_seed: the run's seed.
        evaluation_id: the design's evaluation id.
        count: how many.
        taken: seeds that must not be used.
    """
    seeds: list[int] = []
    draw = 0
    while len(seeds) < count:
        sequence = np.random.SeedSequence([run_seed, evaluation_id, draw],
                                          spawn_key=(_STREAM,))
        seed = int(sequence.generate_state(1)[0])
        if seed not in taken and seed not in seeds:
            seeds.append(seed)
        draw += 1
    return seeds


def rescore(run_dir: str | Path, *, top: int = 5, seeds: int = 5, controller: str = "own",
            executor: Executor | str = "process", workers: int | None = None,
            address: str | None = None, trust_task: bool = False,
            on_record: Callable[[RescoreRow, int, int], None] | None = None) -> Rescoring:
    """Evaluate a run's ``top`` fittest designs again on ``seeds`` fresh seeds each.

    The designs are the run's fittest counted evaluations whose episode ended ``ok``
    (:meth:`RunDatabase.best`); each is evaluated as the run evaluated it (its task,
    duration, profile and physics step) under ``controller``. Re-evaluations recorded
    before (same controller and seed index) are kept, not run again: calling it again
    continues a re-scoring that was stopped, and asking for more seeds or designs adds
    only the new ones.

    Args:
        run_dir: the run directory; no driver may hold it (a run going on cannot be
            re-scored).
        top: how many designs (at least 1).
        seeds: fresh seeds per design (at least 1).
        controller: one of :data:`RESCORE_CONTROLLERS`.
        executor: where the episodes run (an executor, left open, or a name for
            :func:`~are_evo.executors.make_executor`, with ``workers`` and ``address``).
        workers: the worker count, with an executor name.
        address: the Ray cluster to join, with ``executor="ray"``.
        trust_task: import the run's task when it is code (``package.module:factory``).
        on_record: called after each committed re-evaluation with (its row, how many are
            done, how many there are).

    Returns:
        the designs' re-evaluations, fittest first.

    Raises:
        ValueError: ``top`` or ``seeds`` below 1, an unknown controller, a run without
            an ``ok`` design, a run whose task is code without ``trust_task``.
        DatabaseError: the run database cannot be read, or a driver holds it.
        KeyboardInterrupt: passed on; every re-evaluation finished before is committed.
    """
    for name, value in (("top", top), ("seeds", seeds)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be a whole number of at least 1, got {value!r}")
    if controller not in RESCORE_CONTROLLERS:
        raise ValueError(f"controller {controller!r}: expected one of "
                         f"{', '.join(RESCORE_CONTROLLERS)}")
    path = Path(run_dir) / FILENAME
    with RunDatabase.open(path) as database:
        config = stored_config(database)
        timestep = _recorded_step(path, config)
        if is_custom_task(config.task) and not trust_task:
            raise ValueError(f"{path}: the run's task {config.task!r} is code (a Python "
                             "module); re-scoring imports it: pass trust_task=True if you "
                             "trust it")
        best = database.best(top)
        if not best:
            raise ValueError(f"{run_dir}: the run has no design whose episode ended ok")
        genomes = database.genomes(row.id for row in best)
        drive, params = _controller(controller, config)
        done = {(r.evaluation_id, r.seed_index): r for r in database.rescores(drive)}
        taken = {episode_seed(config.seed, i) for i in database.evaluation_ids()}
        jobs = {(row.id, k): seed for row in best
                for k, seed in enumerate(rescore_seeds(config.seed, row.id, seeds,
                                                       taken=taken))}
        missing = [key for key in jobs if key not in done]
        if missing:
            with opened_executor(executor, workers, address) as pool:
                dispatcher: Dispatcher[tuple[int, int]] = Dispatcher(pool, failed_result)
                while missing or len(dispatcher):
                    while missing and dispatcher.idle:
                        key = missing.pop(0)
                        dispatcher.submit(key, evaluate_with, genomes[key[0]].to_json(),
                                          controller=drive, duration=config.duration,
                                          seed=jobs[key], task=config.task,
                                          profile=config.profile, timestep=timestep,
                                          params=params)
                    for (i, k), result in dispatcher.finished():
                        database.record_rescore(i, drive, k, jobs[(i, k)], result)
                        done[(i, k)] = RescoreRow(i, drive, k, jobs[(i, k)],
                                                  result["fitness"] or 0.0, result["status"],
                                                  result["wall_time_s"])
                        if on_record is not None:
                            on_record(done[(i, k)], len(jobs) - len(missing)
                                      - len(dispatcher), len(jobs))
    return Rescoring(drive, tuple(
        RescoredDesign(row.id, float(row.fitness or 0.0),
                       tuple(done[(row.id, k)].fitness for k in range(seeds)))
        for row in best))


def _controller(controller: str, config: RunConfig) -> tuple[str, list[float] | None]:
    """What drives the designs, and its parameters, for a :data:`RESCORE_CONTROLLERS`
    name and the run's configuration."""
    params = controller_params(config.method, config.seed) if controller == "own" else None
    return rescore_drive(controller, config.method), params
