"""Downstream training as one library call: NCMA-ES of an Elman controller per (robot,
task), recorded in ``TRAIN_DIR/train.db``.

:func:`train` is to training what :func:`are_evo.evolution.evolve` is to evolution. It trains
every job (one robot on one task) with :class:`~are_evo.downstream.NCMAES` on an executor of
:mod:`are_evo.executors`; a worker runs :func:`~are_evo.downstream.evaluate_controller`.
A job's generation goes to the executor all at once; once all its results are in, the
generation is committed to the training database (:mod:`are_evo.downstream._train_database`: its
candidates, its row of the learning curve, the job's progress; one transaction) before
its next ``ask``. While fewer candidates are in flight than the executor has workers,
the next job starts too, so a large cluster trains several jobs at a time; the results
do not depend on that order.

Resume without pickle: the NCMA-ES of a job is seeded from the training's seed and the
job's id, and every episode's seed from those and the candidate's (generation, k). On
resume each job's search is rebuilt by replaying its recorded generations (ask, then
tell the recorded scores and behaviours, which also redraws the archive's coin flips),
and checked against the recorded best. A training stopped at any moment therefore ends
with exactly the budget and the same rows as one never stopped; a generation in flight
when it stopped is evaluated again.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from are_design import decode
from are_evo.downstream._ncmaes import NCMAES, GenerationRecord, StopRules
from are_evo.downstream._selection import (
    SELECTION_FILENAME,
    read_picks,
    select_run,
    write_selection,
)
from are_evo.downstream._train_database import (
    FILENAME,
    JobResult,
    TrainConfig,
    TrainDatabase,
    TrainJob,
    write_trained,
)
from are_evo.downstream._train_evaluation import (
    HIDDEN,
    candidate_seed,
    controller_size,
    evaluate_controller,
    failed_evaluation,
)
from are_evo.evolution import RunDatabase
from are_evo.evolution._database import FILENAME as RUN_FILENAME
from are_evo.evolution._evaluation import unrecorded_physics
from are_evo.executors import Dispatcher, Executor, executor_name, opened_executor
from are_evo.run_log import TRAIN_LOG, RunLog
from are_evo.sqlite_store import DatabaseError


@dataclass(frozen=True)
class TrainProgress:
    """Where a training stands, given to :func:`train`'s ``on_record`` after each result.

    Attributes:
        evaluations: evaluations done over all jobs (committed, plus this session's
            results of generations still in flight).
        total: the evaluations of all jobs (jobs times budget; a failed job, and one a
            stop rule ended, count their whole budget as done).
        jobs_done: jobs done or failed.
        jobs: all jobs.
        best: ``robot/task`` -> best score so far, for the jobs that have one.
        config: the training's configuration.
        generation: on the call that follows a job's committed generation, the job
            (``robot/task``) and that generation's record (its number, best and mean
            score, best so far...); None on the other calls.
    """

    evaluations: int
    total: int
    jobs_done: int
    jobs: int
    best: dict[str, float]
    config: TrainConfig | None = None
    generation: tuple[str, GenerationRecord] | None = None


def job_search(config: TrainConfig, job_id: int, n_params: int) -> NCMAES:
    """The NCMA-ES of a job, seeded from the training's seed and the job's id.

    Args:
        config: the training's configuration.
        job_id: the job's id (1, 2, ...).
        n_params: its controller's parameter count.

    Returns:
        the search, before its first generation.
    """
    rng = np.random.default_rng(np.random.SeedSequence([config.seed, job_id]))
    return NCMAES(n_params, rng, population=config.population, budget=config.budget,
                  novelty_step=config.novelty_step, k=config.k, rules=StopRules.of(config))


def _replay(database: TrainDatabase, config: TrainConfig, job: JobResult) -> NCMAES:
    """A job's search as it stood after its last committed generation."""
    search = job_search(config, job.id, database.n_params(job.id))
    for scores, behaviours in database.recorded(job.id):
        search.ask()
        search.tell(scores, behaviours)
    stored = None if job.best_params is None else np.asarray(job.best_params)
    replayed = search.best_params
    same = (stored is None and replayed is None) or (
        stored is not None and replayed is not None and np.array_equal(stored, replayed))
    if search.evaluations != job.evaluations or not same:
        raise DatabaseError(f"{database.path}: job {job.id} does not replay to its recorded "
                            "state (another toolkit or numpy version?); start a new training")
    return search


def train(train_dir: str | Path, jobs: Sequence[TrainJob] | None,
          config: TrainConfig | None = None, *, executor: Executor | str = "process",
          workers: int | None = None, address: str | None = None, resume: bool = False,
          on_record: Callable[[TrainProgress], None] | None = None,
          evaluator: Callable[..., dict] = evaluate_controller,
          max_attempts: int = 3) -> list[JobResult]:
    """Train every job with NCMA-ES until a stop rule or its budget ends it, recording
    everything; or continue a stopped training.

    Results go to ``train_dir/train.db`` (:mod:`are_evo.downstream._train_database`); once every job
    is done, each job's best controller and each robot's design go to
    ``train_dir/trained/`` (:func:`~are_evo.downstream._train_database.write_trained`). Ctrl-C (or
    any exception) leaves every committed generation in the database and the training
    ``stopped``; ``resume=True`` then continues it exactly where it was committed.

    Args:
        train_dir: the training directory (a run directory, beside its ``run.db``, or
            any directory for robot files); created if needed.
        jobs: the robots and tasks to train (ids 1, 2, ... in this order). On resume,
            None takes the stored jobs; given, they must equal them.
        config: the configuration of a new training (default :class:`TrainConfig`'s:
            ARE's stop rules, the paper's budget and population); on resume, None keeps
            the stored one, and one given must equal it.
        executor: where evaluations run: an :class:`~are_evo.executors.Executor` (left
            open), or a name for :func:`~are_evo.executors.make_executor` (opened with
            ``workers`` and ``address`` and closed here).
        workers: the worker count, with an executor name.
        address: the Ray cluster to join, with ``executor="ray"``.
        resume: continue the training in ``train_dir``.
        on_record: called after each evaluation result with a :class:`TrainProgress`.
        evaluator: the evaluation function, called as
            :func:`~are_evo.downstream.evaluate_controller`.
        max_attempts: evaluations of one candidate lost to dead workers before it is
            recorded as failed.

    Returns:
        every job as finally recorded, in id order.

    Raises:
        ValueError: a ``config`` that is not a :class:`TrainConfig`, no jobs, a new
            training where ``train.db`` exists, a resume with none, or with another
            configuration or other jobs, or of a version-1 training that used
            ``restarts``, a robot name that cannot name the trained files.
        DatabaseError: ``train.db`` is not a training database, is driven by another
            process, or does not replay.
        KeyboardInterrupt: passed on once the training is marked ``stopped``.
    """
    if config is not None and not isinstance(config, TrainConfig):
        raise ValueError(f"config must be a TrainConfig (or None), got "
                         f"{type(config).__name__}")
    path = Path(train_dir) / FILENAME
    if not resume:
        if not jobs:
            raise ValueError("no jobs to train; pass at least one TrainJob")
        if path.exists():
            raise ValueError(f"{path} exists; pass resume=True to continue that training")
    elif not path.exists():
        raise ValueError(f"{path}: no training to resume")
    if workers is not None:  # more workers than evaluations in flight would only wait
        workers = min(workers, _useful_workers(path, config, jobs, resume=resume))
    # an executor made here is closed here, abandoning its calls on an exception
    with opened_executor(executor, workers, address) as pool, \
            RunLog(Path(train_dir) / TRAIN_LOG) as log:
        database, config = _open(path, config, jobs, pool, resume)
        with database:
            log.line("start", {"session": "resumed" if resume else "new",
                               "executor": executor_name(pool), "workers": pool.workers,
                               "jobs": len(database.jobs()), **config.to_dict()})
            results = _train(database, config, pool, on_record, evaluator, max_attempts,
                             log)
    write_trained(train_dir, results)
    return results


def in_flight_limit(config: TrainConfig, jobs: int) -> int:
    """The most evaluations a training of ``jobs`` jobs can have in flight at once: each
    job's largest generation (its population, or IPOP's maximum, at most its budget)."""
    largest = max(config.population, config.max_population) if config.ipop \
        else config.population
    return max(1, jobs * min(largest, config.budget))


def _useful_workers(path: Path, config: TrainConfig | None,
                    jobs: Sequence[TrainJob] | None, *, resume: bool) -> int:
    """:func:`in_flight_limit` of a new or resumed training (the stored jobs and
    configuration read where they are not given); with a database that cannot be read, a
    count that caps nothing (opening it for the training then says what is wrong)."""
    if resume and (config is None or jobs is None):
        try:
            with TrainDatabase.open(path, readonly=True) as database:
                config = config or TrainConfig.from_dict(database.config())
                count = len(database.jobs()) if jobs is None else len(jobs)
        except (DatabaseError, ValueError, TypeError, KeyError):
            return sys.maxsize
    else:
        count = len(jobs or ())
    return in_flight_limit(config or TrainConfig(), count)


def _open(path: Path, config: TrainConfig | None, jobs: Sequence[TrainJob] | None,
          executor: Executor, resume: bool) -> tuple[TrainDatabase, TrainConfig]:
    """The training's database, open for the driver, and its configuration."""
    name = executor_name(executor)
    if not resume:
        assert jobs is not None  # train() refuses a new training without jobs
        config = config or TrainConfig()
        sizes: list[int | None] = []
        errors: list[str] = []
        for job in jobs:
            try:
                sizes.append(controller_size(job.design, job.task)[2])
                errors.append("")
            except Exception as exc:  # a job that cannot train fails; the others go on
                sizes.append(None)
                errors.append(f"{type(exc).__name__}: {exc}")
        doc = {**config.to_dict(), "tasks": sorted({j.task for j in jobs}),
               "robots": list(dict.fromkeys(j.robot for j in jobs)), "hidden": HIDDEN,
               "executor": name, "workers": executor.workers}
        return TrainDatabase.create(path, doc, jobs, sizes, errors, executor=name,
                                    workers=executor.workers), config
    database = TrainDatabase.open(path)
    try:
        doc = database.config()
        if doc.get("restarts") and database.status() != "done":
            raise ValueError(f"{path}: a training of schema version 1 with restarts="
                             f"{doc['restarts']}, which this toolkit replaces by IPOP up to "
                             "a maximum population; it can be read, not resumed")
        stored = TrainConfig.from_dict(doc)
        if stored.timestep is None and database.status() != "done":
            raise ValueError(unrecorded_physics(path, "training"))  # read, not resumed
        kept = stored if stored.timestep is not None or config is None \
            else replace(stored, timestep=config.timestep)  # a finished one needs nothing
        if config is not None and kept != config:
            differ = [f"{k} {v!r} (stored {getattr(kept, k)!r})"
                      for k, v in config.to_dict().items() if getattr(kept, k) != v]
            raise ValueError(f"{path}: a resumed training keeps its configuration; "
                             f"given {', '.join(differ)}")
        if jobs is not None and ([_job_key(j.job) for j in database.jobs()]
                                 != [_job_key(j) for j in jobs]):
            raise ValueError(f"{path}: the training was started for other robots or tasks")
        if database.status() != "done":
            database.set_status("running", executor=name, workers=executor.workers)
    except BaseException:
        database.close()
        raise
    return database, kept


def _job_key(job: TrainJob) -> tuple:
    """What makes two jobs the same: their fields, the design read as JSON (a training
    started before design.json's layout changed resumes with the same designs)."""
    return (job.robot, job.task, json.loads(job.design), job.evaluation_id, job.method)


class _Job:
    """A job being trained: its search and its generation in flight."""

    def __init__(self, result: JobResult, search: NCMAES) -> None:
        self.id, self.name = result.id, f"{result.job.robot}/{result.job.task}"
        self.job, self.search = result.job, search
        self.asked: np.ndarray | None = None
        self.results: list[dict | None] = []
        self.seeds: list[int] = []


def _train(database: TrainDatabase, config: TrainConfig, executor: Executor,
           on_record: Callable[[TrainProgress], None] | None,
           evaluator: Callable[..., dict], max_attempts: int, log: RunLog) -> list[JobResult]:
    stored = database.jobs()
    for j in stored:
        if j.status == "failed" and not j.evaluations:  # a job that could not train
            log.line("job", {"id": j.id, "job": f"{j.job.robot}/{j.job.task}",
                             "status": "failed"}, f"error: {j.error}")
    waiting = [_Job(j, _replay(database, config, j)) for j in stored
               if j.status in ("pending", "running")]
    finished = len(stored) - len(waiting)
    best = {f"{j.job.robot}/{j.job.task}": j.best_score for j in stored
            if j.best_score is not None}
    done_evaluations = sum(config.budget if j.status in ("failed", "done")
                           else j.evaluations for j in stored)
    total = config.budget * len(stored)
    dispatcher: Dispatcher[tuple[int, int]] = Dispatcher(executor, failed_evaluation,
                                                         max_attempts=max_attempts)
    in_flight: dict[int, _Job] = {}

    def start(job: _Job) -> None:
        job.asked = job.search.ask()
        g = job.search.generation
        job.seeds = [candidate_seed(config.seed, job.id, g, k) for k in range(len(job.asked))]
        job.results = [None] * len(job.asked)
        in_flight[job.id] = job
        for k in range(len(job.asked)):
            dispatcher.submit((job.id, k), evaluator, job.job.design, job.asked[k].tolist(),
                              task=job.job.task, duration=config.duration, seed=job.seeds[k],
                              timestep=config.timestep)

    def finish(job: _Job) -> bool:
        """Tell and commit a complete generation; whether the job is done."""
        results = [r for r in job.results if r is not None]
        if len(results) != len(job.results):
            raise RuntimeError(f"job {job.id}: a generation was told with results missing")
        behaviours = [[math.nan, math.nan] if r["behaviour"] is None else r["behaviour"]
                      for r in results]
        nonlocal done_evaluations
        record = job.search.tell([r["score"] for r in results], behaviours)
        done = job.search.done
        database.commit_generation(job.id, record, results, job.seeds,
                                   best_params=job.search.best_params, done=done)
        best[job.name] = record.best_so_far
        job.asked = None
        log.line("generation", {
            "job": job.id, "name": job.name, "generation": record.generation,
            "evaluations": f"{record.evaluations}/{config.budget}",
            "best": record.best_score, "mean": record.mean_score,
            "best_so_far": record.best_so_far, "population": record.population,
            "rule": record.rule, "done": done})
        if done:  # a job a rule ended leaves the rest of its budget: counted as done
            done_evaluations += config.budget - record.evaluations
        committed.append((job.name, record))
        return done

    committed: list[tuple[str, GenerationRecord]] = []  # by finish(), for on_record
    try:
        while waiting or len(dispatcher):
            while waiting and dispatcher.idle:
                job = waiting.pop(0)
                database.set_job_status(job.id, "running")
                log.line("job", {"id": job.id, "job": job.name, "status": "running",
                                 "evaluations": f"{job.search.evaluations}/{config.budget}"})
                start(job)
            for (job_id, k), result in dispatcher.finished():
                job = in_flight[job_id]
                job.results[k] = result
                done_evaluations += 1
                if all(r is not None for r in job.results):
                    del in_flight[job_id]
                    if finish(job):
                        finished += 1
                    else:
                        start(job)
                if on_record is not None:
                    on_record(TrainProgress(done_evaluations, total, finished, len(stored),
                                            dict(best), config,
                                            committed[-1] if committed else None))
                committed.clear()
    except BaseException as exc:
        database.set_status("stopped")
        log.line("end", {"session": "stopped", "jobs_done": f"{finished}/{len(stored)}",
                         "evaluations": f"{done_evaluations}/{total}"},
                 None if isinstance(exc, KeyboardInterrupt)
                 else f"error: {type(exc).__name__}: {exc}")
        raise
    if database.status() != "done":
        database.set_status("done")
    log.line("end", {"session": "done", "jobs_done": f"{finished}/{len(stored)}",
                     "evaluations": f"{done_evaluations}/{total}"})
    return database.jobs()


# -- the jobs of a run --------------------------------------------------------------


def run_jobs(run_dir: str | Path, tasks: Sequence[str]) -> list[TrainJob]:
    """The jobs of a run's three picks on ``tasks``, in pick then task order.

    The picks are those of ``RUN_DIR/selection.json`` (read by
    :func:`are_evo.downstream._selection.read_picks`: only the pick names ``fittest``,
    ``middle`` and ``sparsest``, which name the trained files); without one, the run's selection
    (:func:`are_evo.downstream.select_run`) is made and written first.

    Raises:
        ValueError: a selection that cannot be read or made (the message names the file),
            an unknown pick name, or a pick that is not an evaluation of the run.
        DatabaseError: the run database cannot be read (or a pick's genome).
    """
    run_dir = Path(run_dir)
    selection_path = run_dir / SELECTION_FILENAME
    if selection_path.exists():
        picks, method = read_picks(run_dir)
    else:
        try:
            selection = select_run(run_dir)
        except ValueError as exc:
            raise ValueError(f"{run_dir}: cannot select the designs to train ({exc})") \
                from None
        write_selection(run_dir, selection)
        picks, method = selection.picks, selection.method
    with RunDatabase.open(run_dir / RUN_FILENAME, readonly=True) as database:
        genomes = database.genomes(picks.values())
    missing = sorted(set(picks.values()) - set(genomes))
    if missing:
        raise ValueError(f"{selection_path}: evaluation {missing[0]} is not in "
                         f"{run_dir / RUN_FILENAME}")
    designs = {name: decode(genomes[i]).to_json() for name, i in picks.items()}
    return [TrainJob(name, task, designs[name], picks[name], method)
            for name in picks for task in tasks]


