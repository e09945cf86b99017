"""A run of morpho-evolution as one library call: create, resume, interrupt, summarise.

:func:`evolve` is to evolution what :func:`are_evo.downstream.train` is to training: it
checks the run directory, opens (or creates) ``RUN_DIR/run.db``, drives the loop to the
end of its budget on an executor (:func:`drive`) and returns the run's
:class:`~are_evo.evolution.RunSummary`. ``are evolve``, ``are quickstart``,
``are campaign`` and the examples all go through it.

A run stopped in any way (Ctrl-C, a kill, a power cut) continues with ``resume=True``:
every finished evaluation was committed together with the loop's state, so the resumed
run ends exactly where the uninterrupted one would have.
"""

from __future__ import annotations

import contextlib
import re
import sqlite3
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from are_design import Catalogue, Printer, decode
from are_design.grid import DEFAULT_VOXEL_SIZE
from are_evo.bundle_folders import check_out, prune_stale
from are_evo.evolution._ame import AME, Candidate, RunConfig, is_custom_task
from are_evo.evolution._budget import check_budget
from are_evo.evolution._database import (
    FILENAME,
    DatabaseError,
    EvaluationRow,
    RunDatabase,
    RunInfo,
    RunSummary,
    only_leftovers,
)
from are_evo.evolution._evaluation import (
    controller_params,
    episode_seed,
    evaluate,
    failed_result,
    unrecorded_physics,
)
from are_evo.evolution._kept import check_kept
from are_evo.executors import Dispatcher, Executor, executor_name, opened_executor
from are_evo.run_log import RUN_LOG, RunLog
from are_evo.version import commit, version
from exports.bundle import Bundle, export_bundle


@dataclass(frozen=True)
class RunProgress:
    """Where a run stands, given to :func:`evolve`'s ``on_record``.

    Attributes:
        config: the run's configuration.
        counted: evaluations counted against the budget so far.
        evaluated: every evaluation told so far, counted or not.
        best, median: the population's best and median fitness (None while empty).
        workers: evaluations at once in this session.
        resumed: whether this session continues a stored run.
        last: the evaluation just recorded, as (candidate, result, counted); None in the
            call made once when the session starts, before any result.
    """

    config: RunConfig
    counted: int
    evaluated: int
    best: float | None
    median: float | None
    workers: int
    resumed: bool
    last: tuple[Candidate, dict[str, Any], bool] | None = None

    @property
    def budget(self) -> int:
        """The run's budget of counted evaluations."""
        return self.config.budget

    @property
    def done(self) -> bool:
        """Whether the whole budget is counted."""
        return self.counted >= self.config.budget


def run_config(run_dir: str | Path) -> RunConfig:
    """The configuration a run was started with, read without importing anything: a
    custom task (``package.module:factory``) is checked for its form only, not imported
    (see :func:`evolve`'s ``trust_task``).

    Raises:
        DatabaseError: no run database in ``run_dir``, or one that cannot be read.
    """
    path = Path(run_dir) / FILENAME
    with RunDatabase.open(path, readonly=True) as database:
        return stored_config(database)


def stored_config(database: RunDatabase) -> RunConfig:
    """The run's stored configuration; a custom task is not imported."""
    try:
        return RunConfig.from_dict(database.run_info().config, import_task=False)
    except (ValueError, KeyError, TypeError, AttributeError, sqlite3.DatabaseError) as exc:
        raise DatabaseError(f"{database.path}: corrupt run configuration ({exc})") from None


def _untrusted_task(path: str | Path, task: str) -> str:
    """The refusal to resume a run whose task is code nobody vouched for (one line)."""
    return (f"{path}: the run's task {task!r} is code (a Python module); resuming imports "
            f"it: pass task={task!r} again in the configuration, or trust_task=True, if you "
            "trust it")


def evolve(run_dir: str | Path, config: RunConfig | None = None, *,
           executor: Executor | str = "process", workers: int | None = None,
           address: str | None = None, resume: bool = False, trust_task: bool = False,
           budget: int | None = None,
           on_record: Callable[[RunProgress], None] | None = None) -> RunSummary:
    """Run an evolution to the end of its budget, recording every result in
    ``run_dir/run.db``; or continue a stopped one, or extend a run (``budget``).

    Ctrl-C (KeyboardInterrupt) abandons the evaluations in flight, marks the run
    ``interrupted`` and is passed on; everything told before it is committed.

    Args:
        run_dir: the run directory: new or empty for a new run (created if needed).
        config: the configuration of a new run (default :class:`RunConfig`'s); on
            resume, None keeps the stored one, and one given must equal it (with
            ``budget``, its budget may be the stored one or ``budget``).
        executor: where evaluations run: an :class:`~are_evo.executors.Executor` (left
            open), or a name for :func:`~are_evo.executors.make_executor` (started with
            ``workers`` and ``address`` once every check has passed, closed here).
        workers: the worker count, with an executor name (at most the budget).
        address: the Ray cluster to join, with ``executor="ray"``.
        resume: continue the run stored in ``run_dir``.
        trust_task: on resume, import the stored task even when it is your own
            (``package.module:factory``), which runs that module's code. Without it such
            a run resumes only when ``config`` is given with that task (you named it
            again); a shipped task (:data:`are_sim.TASKS`) needs no trust, nor does a
            finished run (nothing is evaluated, nothing imported). A run directory
            someone sent you may name any module: resume it only if you trust it.
        budget: on resume, the run's budget from now on: at least the stored one; a
            larger one extends the run (finished or stopped), recorded in its database
            with the loop's state (:attr:`RunInfo.extensions`). With one worker, a run
            extended from B to N evaluates exactly what a run started with N does.
        on_record: called once when the session starts (``last`` None) and after each
            committed result, with a :class:`RunProgress`.

    Returns:
        the run's summary once its budget is counted.

    Raises:
        ValueError: a new run in a directory that holds something (a run: pass
            ``resume=True``), a resume of another configuration, a resume of a run whose
            custom task is neither trusted nor named again (``PATH: the run's task
            'pkg.mod:factory' is code (a Python module); resuming imports it: ...``), a
            stored task that cannot be imported, a bad executor, a ``budget`` for a new
            run or below the stored one (a :class:`KeptConfigError`).
        DatabaseError: the run database cannot be read (resume), is corrupt, or another
            driver holds it.
        KeyboardInterrupt: passed on once the run is marked ``interrupted``.
    """
    run_dir = Path(run_dir)
    log = RunLog(run_dir / RUN_LOG)
    with contextlib.ExitStack() as stack:
        stack.callback(log.close)
        database: RunDatabase | None = None
        if resume:
            database, ame, config = _resumed(run_dir, config, trust_task, budget)
            stack.enter_context(database)
            if ame.done:  # nothing left to evaluate: no executor to start
                database.set_status("finished")
                _log_start(log, config, resume, "-", 0)
                _report(on_record, _progress(config, ame, 0, resume, None))
                _log_end(log, "finished", config, ame)
                return database.summary()
        else:
            if budget is not None:
                raise ValueError("budget: extends a resumed run (resume=True); a new run "
                                 "takes its budget from its configuration")
            config = config or RunConfig()
            check_new_run_dir(run_dir)
        if workers is not None:  # more workers than evaluations would only wait
            workers = min(workers, config.budget)
        pool = stack.enter_context(opened_executor(executor, workers, address))
        name = executor_name(pool)
        if database is None:
            ame = config.new_loop()
            try:  # made with its folders, or nothing is left of it
                database = stack.enter_context(RunDatabase.create(
                    run_dir / FILENAME, config.to_dict(), ame.state(), executor=name,
                    workers=pool.workers))
            except FileExistsError as exc:
                raise ValueError(f"{run_dir / FILENAME}: exists ({exc})") from None
        if ame.budget != database.state()["budget"]:  # extended: recorded once it starts
            database.extend_budget(ame.budget, ame.state())
        database.set_status("running", executor=name, workers=pool.workers)
        _log_start(log, config, resume, name, pool.workers)

        def recorded(*last: Any) -> None:
            progress = _progress(config, ame, pool.workers, resume, last)
            _log_evaluation(log, progress)
            _report(on_record, progress)

        _report(on_record, _progress(config, ame, pool.workers, resume, None))
        try:
            drive(ame, pool, database, config, on_record=recorded)
        except KeyboardInterrupt:
            pool.close(abandon=True)
            database.set_status("interrupted")
            _log_end(log, "interrupted", config, ame)
            raise
        except BaseException as exc:
            _log_end(log, "failed", config, ame, f"{type(exc).__name__}: {exc}")
            raise
        database.set_status("finished")
        _log_end(log, "finished", config, ame)
        return database.summary()


#: Called after each recorded result: (candidate, result, counted).
OnRecord = Callable[[Candidate, dict, bool], None]


def drive(ame: AME, executor: Executor, database: RunDatabase, config: RunConfig, *,
          evaluator: Callable[..., dict] = evaluate, on_record: OnRecord | None = None,
          max_attempts: int = 3) -> None:
    """Run the loop to the end of its budget on an executor, recording every result.

    Keeps every worker busy while more results may still count; takes each result as
    soon as it is finished, tells the loop and commits the result with the loop's state
    (one transaction) before it decides anything else. A candidate whose worker died
    is evaluated again; after ``max_attempts`` deaths it is recorded as failed, as is
    one whose evaluator raised.

    Args:
        ame: the loop (fresh, or restored from the database's state).
        executor: where evaluations run.
        database: the run's database.
        config: the run's configuration (method, duration, seed of the episodes).
        evaluator: the evaluation function, called as :func:`~are_evo.evolution.evaluate`.
        on_record: called after each committed result.
        max_attempts: evaluations of one candidate lost to dead workers before it fails.

    Raises:
        KeyboardInterrupt: passed on as it comes; everything told is committed, and the
            candidates in flight are in the saved queue.
        RuntimeError: the loop has candidates in flight that were asked elsewhere.
    """
    dispatcher: Dispatcher[int] = Dispatcher(executor, failed_result, max_attempts=max_attempts)
    asked: dict[int, Candidate] = {}
    params = controller_params(config.method, config.seed)
    while not ame.done:
        while dispatcher.idle and ame.remaining > 0:
            candidate = ame.ask()
            asked[candidate.id] = candidate
            dispatcher.submit(candidate.id, evaluator, candidate.genome.to_json(),
                              method=config.method, duration=config.duration,
                              task=config.task, profile=config.profile,
                              timestep=config.timestep, params=params,
                              seed=episode_seed(config.seed, candidate.id))
        if not len(dispatcher):
            raise RuntimeError("the loop has candidates in flight that this driver did not "
                               "ask: drive a fresh or restored loop")
        for candidate_id, result in dispatcher.finished():
            candidate = asked.pop(candidate_id)
            counted = ame.tell(candidate, result)
            database.record(candidate, result, counted, ame.state())
            if on_record is not None:
                on_record(candidate, result, counted)


def provenance(run_dir: str | Path, info: RunInfo, row: EvaluationRow) -> dict[str, Any]:
    """Where an exported robot comes from, as a bundle's ``evaluation.json`` holds it:
    the run, the evaluation, its score and status, and everything that replays its
    episode (method, task, duration, profile, physics step, episode seed, the run's
    controller parameters), with the toolkit's version and commit."""
    config = info.config
    return {"format": "are-evaluation", "version": 1, "run": str(Path(run_dir).resolve()),
            "evaluation_id": row.id, "fitness": row.fitness, "status": row.status,
            "method": config["method"], "task": config["task"],
            "duration": config["duration"], "profile": config.get("profile"),
            "timestep": config.get("timestep"), "run_seed": info.seed,
            "episode_seed": episode_seed(info.seed, row.id),
            "controller_params": controller_params(config["method"], info.seed),
            "toolkit": {"version": version(), "commit": commit()}}


BEST_FOLDER = re.compile(r"[0-9]{2,}_id[0-9]+")
"""The names of the bundle folders :func:`export_best` writes: ``<rank>_id<evaluation id>``."""


def export_best(run_dir: str | Path, out: str | Path, n: int = 3, *,
                printer: Printer | None = None, catalogue: Catalogue | None = None,
                voxel_size: float = DEFAULT_VOXEL_SIZE, overwrite: bool = False,
                on_export: Callable[[int, EvaluationRow, Bundle], None] | None = None
                ) -> list[tuple[EvaluationRow, Bundle]]:
    """Export the ``n`` fittest designs of a run (counted, episode ``ok``) as bundles
    ``out/<rank>_id<evaluation id>/``, fittest first.

    Args:
        run_dir: the run directory (also while the run goes on).
        out: where the bundles go.
        n: how many designs (at least 1).
        printer: the printer profile the bundles are checked for (default: the shipped
            default).
        catalogue: the components the genomes are decoded with (default: the shipped ones).
        voxel_size: the voxel edge (m) the genomes are decoded with.
        overwrite: replace bundles in a non-empty ``out``; the bundles of an earlier
            export there (folders named as :data:`BEST_FOLDER`) that this one does not
            write are removed, so that ``out`` holds this run's best only.
        on_export: called with (rank, evaluation, bundle) after each bundle.

    Returns:
        (evaluation, bundle) per design, fittest first.

    Raises:
        ValueError: ``n`` below 1, a run without an evaluated design, or a non-empty
            ``out`` without ``overwrite``.
        DatabaseError: the run database cannot be read.
        exports.bundle.ExportError: a bundle cannot be written.
    """
    if n < 1:
        raise ValueError(f"n must be at least 1, got {n}")
    with RunDatabase.open(Path(run_dir) / FILENAME, readonly=True) as database:
        rows = database.best(n)
        genomes = database.genomes(row.id for row in rows)
        info = database.run_info()
        if any(isinstance(row.id, bool) or not isinstance(row.id, int) for row in rows):
            # the folder names hold only the rank and the id: digits, nothing from a path
            raise DatabaseError(f"{database.path}: an evaluation id that is not a number")
    if not rows:
        raise ValueError(f"{run_dir}: the run has no evaluated design yet")
    target = check_out(out, overwrite)
    exported = []
    for rank, row in enumerate(rows, 1):
        genome = genomes[row.id]
        design = decode(genome, voxel_size=voxel_size, catalogue=catalogue)
        bundle = export_bundle(design, target / f"{rank:02d}_id{row.id}", genome=genome,
                               catalogue=catalogue, printer=printer, overwrite=overwrite,
                               evaluation=provenance(run_dir, info, row))
        exported.append((row, bundle))
        if on_export is not None:
            on_export(rank, row, bundle)
    prune_stale(target, BEST_FOLDER, {bundle.directory.name for _, bundle in exported})
    return exported


def _progress(config: RunConfig, ame: AME, workers: int, resumed: bool,
              last: tuple | None) -> RunProgress:
    fitness = list(ame.population.values())
    return RunProgress(config, ame.counted, ame.told, max(fitness) if fitness else None,
                       float(np.median(fitness)) if fitness else None, workers, resumed,
                       last)


def _report(on_record: Callable[[RunProgress], None] | None, progress: RunProgress) -> None:
    if on_record is not None:
        on_record(progress)


# -- RUN_DIR/run.log (are_evo.run_log): one line per session start, evaluation and end --


def _log_start(log: RunLog, config: RunConfig, resumed: bool, executor: str,
               workers: int) -> None:
    log.line("start", {"session": "resumed" if resumed else "new", "executor": executor,
                       "workers": workers, **config.to_dict()})


def _log_evaluation(log: RunLog, progress: RunProgress) -> None:
    assert progress.last is not None
    candidate, result, counted = progress.last
    wall = result.get("wall_time_s")
    log.line("evaluation", {
        "id": candidate.id, "parent": candidate.parent_id, "status": result.get("status"),
        "fitness": result.get("fitness"), "counts": counted,
        "counted": f"{progress.counted}/{progress.budget}", "best": progress.best,
        "median": progress.median,
        "wall_s": round(wall, 3) if isinstance(wall, int | float) else None})


def _log_end(log: RunLog, how: str, config: RunConfig, ame: AME,
             error: str | None = None) -> None:
    fitness = list(ame.population.values())
    log.line("end", {"session": how, "counted": f"{ame.counted}/{config.budget}",
                     "evaluated": ame.told, "best": max(fitness) if fitness else None},
             None if error is None else f"error: {error}")


def check_new_run_dir(run_dir: str | Path) -> None:
    """Refuse a directory a new run cannot go in.

    Raises:
        ValueError: ``run_dir`` is a file, or holds anything but what a creation killed
            before it finished leaves behind, or a ``run.log`` without its ``run.db`` (a
            run: the message says to resume it).
    """
    run_dir = Path(run_dir)
    if run_dir.exists() and not run_dir.is_dir():
        raise ValueError(f"{run_dir}: is a file, expected a run directory")
    if run_dir.exists() and not only_leftovers(run_dir, also=(RUN_LOG,)):
        hint = " (it holds a run: pass resume=True to continue it)" if (
            run_dir / FILENAME).exists() else ""
        raise ValueError(f"{run_dir}: exists and is not empty{hint}; choose a new RUN_DIR")


def plan_run(run_dir: str | Path, config: Mapping[str, Any], *, resume: bool
             ) -> RunConfig | None:
    """The configuration to pass :func:`evolve`, checked before any work: for a new run
    a :class:`RunConfig` of the values given (the directory checked by
    :func:`check_new_run_dir`); for a resumed run None, once the values given are
    checked against its stored configuration (:func:`~are_evo.evolution.check_kept`),
    but a ``budget``, which may be larger: pass it on as :func:`evolve`'s ``budget``,
    which extends the run.

    Args:
        run_dir: the run directory.
        config: :class:`RunConfig` values by field (a resumed run's must be its own, but
            a budget that grows).
        resume: whether the run continues.

    Returns:
        the new run's configuration, or None for a resumed run.

    Raises:
        DatabaseError: a resumed run's database cannot be read.
        ValueError: a value differing from the stored one, a budget below it
            (:class:`~are_evo.evolution.KeptConfigError`), a directory a new run cannot
            go in, values the configuration refuses (``argument config: ...``).
    """
    if resume:
        stored, given = run_config(run_dir), dict(config)
        if "budget" in given:  # a larger one extends the run: evolve(budget=...)
            check_budget(given.pop("budget"), stored.budget)
        check_kept(given, stored, "run")
        return None
    check_new_run_dir(run_dir)
    try:
        return RunConfig(**config)
    except ValueError as exc:
        raise ValueError(f"argument config: {exc}") from None


def _resumed(run_dir: Path, config: RunConfig | None, trust_task: bool,
             budget: int | None = None) -> tuple[RunDatabase, AME, RunConfig]:
    """A stored run's database (open for the driver), its loop as last committed and its
    configuration, with ``budget`` when given (the loop's too; :func:`evolve` records the
    raise); its task is imported only when evaluations are left, once trusted (see
    :func:`evolve`)."""
    database = RunDatabase.open(run_dir / FILENAME)
    try:
        stored = original = stored_config(database)  # imports nothing
        ame = _stored_loop(database)
        if budget is not None and budget != stored.budget:
            ame.budget = check_budget(budget, stored.budget)
            stored = RunConfig.from_dict({**stored.to_dict(), "budget": budget},
                                         import_task=False)
        if config is not None and config not in (stored, original):  # before or after
            differ = [k for k, v in config.to_dict().items() if getattr(stored, k) != v]
            hint = f"; pass budget={config.budget} to extend it" if differ == ["budget"] else ""
            raise ValueError(f"{database.path}: a resumed run keeps its configuration; "
                             "given " + ", ".join(f"{k} {getattr(config, k)!r} (stored "
                                                  f"{getattr(stored, k)!r})" for k in differ)
                             + hint)
        if not ame.done and not stored.recorded_physics:
            raise ValueError(unrecorded_physics(database.path, "run"))
        if not ame.done:  # evaluations to come: the task is needed, and so trust in it
            named = config is not None and config.task_built  # not one read from a file
            if is_custom_task(stored.task) and not named and not trust_task:
                raise ValueError(_untrusted_task(database.path, stored.task))
            try:
                stored = RunConfig.from_dict(stored.to_dict())  # trusted: build the task
            except ValueError as exc:
                raise ValueError(f"{database.path}: {exc}") from None
    except BaseException:
        database.close()
        raise
    return database, ame, stored


def _stored_loop(database: RunDatabase) -> AME:
    """The loop as last committed, checked against the evaluations recorded."""
    try:
        state = database.state()
        ame = AME.from_state(state, database.genomes(i for i, _ in state["population"]))
    except (ValueError, KeyError, TypeError, sqlite3.DatabaseError) as exc:
        raise DatabaseError(f"{database.path}: corrupt run state ({exc})") from None
    if database.counted() != ame.counted:
        raise DatabaseError(f"{database.path}: corrupt run state ({database.counted()} "
                            f"counted evaluations recorded, {ame.counted} in the saved state)")
    return ame
