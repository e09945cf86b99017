"""Live progress of a run or a training on a console: a bar on a terminal, else a log
line now and then (and at the end).

:class:`RunProgressDisplay` is an ``on_record`` for :func:`are_evo.evolution.evolve`,
:class:`TrainProgressDisplay` one for :func:`are_evo.downstream.train`. The views around
them print what ``are evolve`` (:class:`RunView`), ``are train`` (:class:`TrainView`) and
``are campaign`` (:class:`CampaignView`) print while they work: a first line, the
progress and the last lines; :class:`RescoreView` what ``are rescore`` prints::

    from are_evo.evolution import evolve
    from are_evo.progress import RunProgressDisplay

    progress = RunProgressDisplay()
    evolve("runs/demo", config, on_record=progress)
    progress.close()
"""

from __future__ import annotations

import json
import logging
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from are_evo.run_status import format_duration

if TYPE_CHECKING:
    from are_evo.campaign import CampaignStep
    from are_evo.downstream import JobResult, Selection, TrainConfig, TrainProgress
    from are_evo.evolution import (
        EvaluationRow,
        RescoreRow,
        Rescoring,
        RunProgress,
        RunSummary,
    )
    from exports.bundle import Bundle


#: The toolkit's loggers, one per package.
LOGGERS = ("are_design", "are_sim", "exports", "are_evo")


def configure_logging(*, verbose: int = 0, quiet: bool = False, stream: TextIO | None = None,
                      prefix: str = "are: ") -> None:
    """Show the toolkit's log (:data:`LOGGERS`) on a console, as ``are`` does: warnings by
    default, INFO with ``verbose`` 1 (MuJoCo's warnings, logger ``are_sim.mujoco``; failed
    evaluations, ``are_evo``), DEBUG with 2, errors only with ``quiet``.

    Args:
        verbose: 0, 1 or 2 (or more: 2).
        quiet: errors only (wins over ``verbose``).
        stream: where the lines go (default: standard error).
        prefix: what each line begins with, before ``LEVEL: logger: message``.
    """
    if quiet:
        level = logging.ERROR
    else:
        level = (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)]
    handler = logging.StreamHandler(stream or sys.stderr)
    handler.setFormatter(logging.Formatter(f"{prefix}%(levelname)s: %(name)s: %(message)s"))
    for name in LOGGERS:
        logger = logging.getLogger(name)
        logger.handlers = [handler]
        logger.setLevel(level)
        logger.propagate = False


def fitness_line(best: float | None, median: float | None) -> str:
    """``best B, median M`` of a population (or that it is empty)."""
    if best is None:
        return "no population yet"
    return f"best {best:.4f}, median {median:.4f}"


def _bundle_line(bundle: Bundle) -> str:
    """``DIR/ (printable)``, or ``(NOT printable)``."""
    return f"{bundle.directory}/ ({'printable' if bundle.report.printable else 'NOT printable'})"


def best_exported(rank: int, row: EvaluationRow, bundle: Bundle) -> None:
    """Print a bundle :func:`are_evo.evolution.export_best` wrote, as ``are best`` does (an
    ``on_export``): ``1. evaluation 12: fitness 0.4321 -> DIR/ (printable)``."""
    print(f"{rank}. evaluation {row.id}: fitness {row.fitness:.4f} -> {_bundle_line(bundle)}")


def pick_exported(name: str, evaluation_id: int, bundle: Bundle) -> None:
    """Print a pick :func:`are_evo.downstream.select_and_export` exported, as ``are select``
    does (an ``on_export``): ``fittest: evaluation 12 -> DIR/ (printable)``."""
    print(f"{name}: evaluation {evaluation_id} -> {_bundle_line(bundle)}")


def selection_written(selection: Selection, path: Path) -> None:
    """Print a selection and the file it went to, as ``are select`` does
    (:func:`are_evo.downstream.select_and_export`'s ``on_select``)."""
    print(f"{selection.to_text()}wrote {path}")


class _ProgressDisplay:
    """What the progress displays share: the stream, the bar (made on the first update,
    on a terminal only), the log lines every ``every_s`` seconds, each after ``prefix``.

    Args:
        stream: where to write (default: standard output).
        every_s: seconds between log lines off a terminal.
        prefix: what each log line begins with (``are evolve: ``).
    """

    def __init__(self, stream: TextIO | None = None, every_s: float = 30.0, *,
                 prefix: str = "") -> None:
        self._clock = time.monotonic
        self._stream, self._every_s, self._prefix = stream or sys.stdout, every_s, prefix
        self._last_line = self._clock()
        self._bar: Any = None  # a tqdm bar
        self.state: Any = None
        """The latest progress given (None before any)."""

    def line(self) -> str:
        """The progress as one line."""
        raise NotImplementedError

    def _bar_of(self, **options: Any) -> Any:
        """A tqdm bar on the stream, counting evaluations."""
        from tqdm import tqdm

        return tqdm(file=self._stream, unit="eval", dynamic_ncols=True, **options)

    def _log(self) -> None:
        """Write a log line if ``every_s`` have passed since the last one."""
        if self._clock() - self._last_line >= self._every_s:
            self._last_line = self._clock()
            print(f"{self._prefix}{self.line()}", file=self._stream, flush=True)

    def close(self) -> None:
        """End the bar (or write the last log line)."""
        if self._bar is not None:
            self._bar.close()
        elif self.state is not None:
            print(f"{self._prefix}{self.line()}", file=self._stream, flush=True)


class RunProgressDisplay(_ProgressDisplay):
    """A run's progress: counted evaluations against the budget, their rate in this
    session, the population's fitness, the time left. Call it with each
    :class:`~are_evo.evolution.RunProgress` (:func:`are_evo.evolution.evolve`'s ``on_record``)."""

    def __init__(self, stream: TextIO | None = None, every_s: float = 30.0, *,
                 prefix: str = "") -> None:
        super().__init__(stream, every_s, prefix=prefix)
        self._start = self._last_line
        self._start_counted = 0
        self.state: RunProgress | None = None

    def __call__(self, state: RunProgress) -> None:
        if self.state is None:
            self._start, self._start_counted = self._clock(), state.counted
            self._last_line = self._start
            if self._stream.isatty():
                self._bar = self._bar_of(
                    total=state.budget, initial=state.counted,
                    bar_format="{n_fmt}/{total_fmt} |{bar}| {percentage:3.0f}% "
                               "[{elapsed}<{remaining}{postfix}]")
        self.state = state
        if state.last is None:
            return
        if self._bar is not None:
            self._bar.update(int(state.last[2]))
            self._bar.set_postfix_str(f"{self.rate_per_minute():.1f} eval/min, "
                                      f"{fitness_line(state.best, state.median)}")
        else:
            self._log()

    def rate_per_minute(self) -> float:
        """Counted evaluations per minute in this session."""
        elapsed = self._clock() - self._start
        counted = self.state.counted - self._start_counted if self.state else 0
        return 60.0 * counted / elapsed if elapsed else 0.0

    def line(self) -> str:
        """The progress as one line: counts, rate, fitness, ETA.

        Raises:
            RuntimeError: before any progress was given.
        """
        state, rate = self.state, self.rate_per_minute()
        if state is None:
            raise RuntimeError("no progress given yet")
        left = state.budget - state.counted
        eta = f"{format_duration(60.0 * left / rate)}" if rate > 0 else "unknown"
        return (f"{state.counted}/{state.budget} counted ({state.evaluated} evaluated, "
                f"{state.evaluated - state.counted} not counted), {rate:.1f} evaluations/min, "
                f"{fitness_line(state.best, state.median)}, ETA {eta}")


class TrainProgressDisplay(_ProgressDisplay):
    """A training's progress: the evaluations of all its jobs, the jobs done, the best
    score. Call it with each :class:`~are_evo.downstream.TrainProgress`
    (:func:`are_evo.downstream.train`'s ``on_record``)."""

    state: TrainProgress | None

    def __call__(self, state: TrainProgress) -> None:
        self.state = state
        if self._stream.isatty():
            if self._bar is None:
                self._bar = self._bar_of(total=state.total, initial=state.evaluations - 1)
            self._bar.update(state.evaluations - self._bar.n)
            self._bar.set_postfix_str(self._best(state))
        else:
            self._log()

    @staticmethod
    def _best(state: TrainProgress) -> str:
        top = max(state.best.values(), default=None)
        return f"jobs {state.jobs_done}/{state.jobs}" + (
            "" if top is None else f", best score {top:.4f}")

    def line(self) -> str:
        """The progress as one line: evaluations, jobs done, best score."""
        state = self.state
        if state is None:
            return "no evaluation yet"
        return f"{state.evaluations}/{state.total} evaluations, {self._best(state)}"


class _View:
    """What the views of a run and a training share: the directory, the executor's name,
    the streams, the prefix and the progress display (of class ``_display``)."""

    _display: type[_ProgressDisplay]

    def __init__(self, directory: str | Path, executor: str, *, stream: TextIO | None = None,
                 errors: TextIO | None = None, prefix: str = "", quiet: bool = False) -> None:
        self._directory, self._executor, self._prefix = Path(directory), executor, prefix
        self._quiet = quiet
        self._stream, self._errors = stream or sys.stdout, errors or sys.stderr
        self._progress = self._display(self._stream, prefix=prefix)


class RunView(_View):
    """What ``are evolve`` prints of a run: its first line, its progress (a
    :class:`RunProgressDisplay`) and its last line. Call it with each
    :class:`~are_evo.evolution.RunProgress` (:func:`are_evo.evolution.evolve`'s
    ``on_record``), then :meth:`finished` with the summary, or :meth:`interrupted`::

        view = RunView("runs/demo", "process")
        try:
            summary = evolve("runs/demo", config, on_record=view)
        except KeyboardInterrupt:
            view.interrupted()
        else:
            view.finished(summary)

    Args:
        directory: the run directory.
        executor: the executor's name, for the first line.
        stream: where the lines and the progress go (default: standard output).
        errors: where :meth:`interrupted` writes (default: standard error).
        prefix: what the first line and the log lines begin with (``are evolve: ``).
        quiet: neither the first line nor the progress (``are -q evolve``): the last
            line only, and :meth:`interrupted`'s.
    """

    _display = RunProgressDisplay
    _progress: RunProgressDisplay
    _first: RunProgress | None = None

    def __call__(self, state: RunProgress) -> None:
        if self._quiet:  # the last line needs the state; nothing is shown
            self._first, self._progress.state = self._first or state, state
            return
        if self._first is None:
            self._first = state
            if state.done:  # a finished run: nothing to drive
                return
            print(f"{self._prefix}{self._directory}: {state.config.method}, population "
                  f"{state.config.population}, {state.config.duration:g} s episodes, seed "
                  f"{state.config.seed}; {'resumed at' if state.resumed else 'starting'} "
                  f"{state.counted}/{state.budget} counted evaluations on {state.workers} "
                  f"{self._executor} worker(s)", file=self._stream, flush=True)
        self._progress(state)

    def interrupted(self, resume_hint: str | None = None) -> None:
        """After Ctrl-C: end the progress and say how to resume.

        Args:
            resume_hint: the command that resumes (default ``are evolve RUN_DIR --resume``).
        """
        progress = self._progress
        if not self._quiet:
            progress.close()
        where = f"{progress.state.counted}/{progress.state.budget}" if progress.state else "0"
        hint = resume_hint or f"are evolve {self._directory} --resume"
        print(f"{self._prefix}interrupted at {where} counted evaluations; every finished "
              f"evaluation is saved. Resume with: {hint}", file=self._errors)

    def finished(self, summary: RunSummary) -> None:
        """Once the budget is counted: the run's last line.

        Args:
            summary: what :func:`~are_evo.evolution.evolve` returned.
        """
        run_dir = self._directory
        if self._first is not None and self._first.done:
            print(f"{run_dir}: the run is finished ({summary.counted}/{summary.budget} "
                  f"counted evaluations); see 'are runs {run_dir}'", file=self._stream)
            return
        if not self._quiet:
            self._progress.close()
        state = self._progress.state
        assert state is not None  # evolve reports when the session starts
        print(f"finished: {summary.counted} counted evaluations ({summary.evaluated} "
              f"evaluated), {fitness_line(state.best, state.median)}; see 'are runs {run_dir}'",
              file=self._stream)


class TrainView(_View):
    """What ``are train`` prints of a training: its first line (:meth:`started`), its
    progress (a :class:`TrainProgressDisplay`; call the view with each
    :class:`~are_evo.downstream.TrainProgress`, :func:`are_evo.downstream.train`'s
    ``on_record``) and each job's result (:meth:`finished`).

    Args:
        directory: the training directory.
        executor: the executor's name, for the first line.
        stream: where the lines and the progress go (default: standard output).
        errors: where :meth:`interrupted` writes (default: standard error).
        prefix: what the first line and the log lines begin with (``are train: ``).
    """

    _display = TrainProgressDisplay
    _progress: TrainProgressDisplay

    def started(self, jobs: int, config: TrainConfig, workers: int) -> None:
        """The first line.

        Args:
            jobs: the training's jobs.
            config: its configuration.
            workers: evaluations at once.
        """
        print(f"{self._prefix}{self._directory}: {jobs} job(s), budget {config.budget} each, "
              f"population {config.population}, seed {config.seed}, on {workers} "
              f"{self._executor} worker(s)", file=self._stream, flush=True)

    def __call__(self, state: TrainProgress) -> None:
        self._progress(state)

    def interrupted(self, resume_hint: str) -> None:
        """After Ctrl-C: end the progress and say how to resume.

        Args:
            resume_hint: the command that resumes.
        """
        from are_evo.downstream._train_database import FILENAME as TRAIN_FILENAME

        self._progress.close()
        print(f"{self._prefix}interrupted; every finished generation is saved in "
              f"{self._directory / TRAIN_FILENAME}. Resume with: {resume_hint}", file=self._errors)

    def finished(self, results: Sequence[JobResult]) -> None:
        """Once every job is done: each job's result, and where the results are.

        Args:
            results: what :func:`~are_evo.downstream.train` returned.
        """
        from are_evo.downstream._train_database import FILENAME as TRAIN_FILENAME

        self._progress.close()
        for result in results:
            score = "-" if result.best_score is None else f"{result.best_score:.4f}"
            extra = f" ({result.error})" if result.error else ""
            stopped = "" if result.stop_rule in (None, "budget") else \
                f" ({result.stop_rule} at generation {result.stop_generation})"
            print(f"  {result.job.robot:<12} {result.job.task:<10} {result.status:<7} best "
                  f"{score} after {result.evaluations} evaluations{stopped}, "
                  f"{format_duration(result.wall_time_s)} of episodes{extra}",
                  file=self._stream)
        print(f"done: results in {self._directory / TRAIN_FILENAME}, best controllers in "
              f"{self._directory / 'trained'}/", file=self._stream)


class CampaignView:
    """What ``are campaign`` prints: each run's steps (:meth:`step`,
    :func:`are_evo.campaign.run_campaign`'s ``on_step``), as a :class:`RunView` and a
    :class:`TrainView` print them (call the view with their progress, ``run_campaign``'s
    ``on_record``), and a line per re-scoring episode (:meth:`episode`, its
    ``on_rescore``).

    Args:
        directory: the campaign directory.
        executor: the executor's name.
        stream: where the lines and the progress go (default: standard output).
        errors: where :meth:`interrupted` writes (default: standard error).
        prefixes: what the campaign's, its runs' and its trainings' lines begin with
            (``are campaign: ``, ``are evolve: ``, ``are train: ``).
    """

    def __init__(self, directory: str | Path, executor: str, *, stream: TextIO | None = None,
                 errors: TextIO | None = None, prefixes: tuple[str, str, str] = ("", "", "")
                 ) -> None:
        self._directory, self._executor = Path(directory), executor
        self._stream, self._errors = stream or sys.stdout, errors or sys.stderr
        self._prefix, self._run_prefix, self._train_prefix = prefixes
        self._step: CampaignStep | None = None
        self._evolution: RunView | None = None
        self._training: TrainView | None = None

    def step(self, step: CampaignStep) -> None:
        """A step of a run: what it prints.

        Args:
            step: where the campaign stands.
        """
        self._step = step
        name = step.run_dir.name
        views: dict[str, Any] = {"stream": self._stream, "errors": self._errors}
        if step.phase == "evolve":
            print(f"{self._prefix}run {step.number}/{step.total}: {name}", file=self._stream,
                  flush=True)
            self._evolution = RunView(step.run_dir, self._executor, prefix=self._run_prefix,
                                      **views)
        elif step.phase == "evolved":
            assert self._evolution is not None and step.summary is not None
            self._evolution.finished(step.summary)
        elif step.phase == "rescore":
            print(f"{self._prefix}{name}: re-scoring its fittest designs under "
                  f"{step.controller}", file=self._stream, flush=True)
        elif step.phase == "rescored":
            assert step.rescoring is not None
            done = step.rescoring
            print(f"{self._prefix}{name}: {done.controller}: mean of {len(done.designs)} "
                  f"designs' re-evaluations {done.mean:.4f}", file=self._stream, flush=True)
        elif step.phase == "selected":
            assert step.selection is not None
            print(f"{self._prefix}{name}: picks " + json.dumps(step.selection.picks),
                  file=self._stream, flush=True)
        elif step.phase == "train":
            assert step.train_config is not None
            self._training = TrainView(step.run_dir, self._executor,
                                       prefix=self._train_prefix, **views)
            self._training.started(step.jobs, step.train_config, step.workers)
        elif step.phase == "trained":
            assert self._training is not None
            self._training.finished(step.results)

    def __call__(self, state: RunProgress | TrainProgress) -> None:
        from are_evo.evolution import RunProgress

        if isinstance(state, RunProgress):
            assert self._evolution is not None
            self._evolution(state)
        else:
            assert self._training is not None
            self._training(state)

    def episode(self, row: RescoreRow, done: int, total: int) -> None:
        """A re-scoring episode of the current run: one line."""
        name = self._step.run_dir.name if self._step else ""
        print(f"{self._prefix}{name}: {done}/{total} episodes under {row.controller} "
              f"(evaluation {row.evaluation_id}: {row.fitness:.4f})", file=self._stream,
              flush=True)

    def finished(self, done: Sequence[CampaignStep]) -> None:
        """Once every run is trained: the campaign's last line.

        Args:
            done: what :func:`~are_evo.campaign.run_campaign` returned.
        """
        print(f"{self._prefix}{self._directory}: all {len(done)} runs evolved, selected and "
              f"trained; draw the figures with: are report {self._directory} -o "
              f"{self._directory}/report", file=self._stream)

    def interrupted(self) -> None:
        """After Ctrl-C: end the progress of the step it stopped and say how to go on."""
        phase = self._step.phase if self._step else None
        if phase == "evolve" and self._evolution is not None:
            self._evolution.interrupted()
        elif phase == "train" and self._training is not None:
            self._training.interrupted(f"are campaign {self._directory}")
        else:
            print(f"{self._prefix}interrupted; continue with: are campaign {self._directory}",
                  file=self._errors)


class RescoreView:
    """What ``are rescore`` prints of a re-scoring (:func:`are_evo.evolution.rescore`): a
    line per episode (call the view with each of ``rescore``'s ``on_record`` calls: the
    row, the episodes done, their total), after Ctrl-C how to continue
    (:meth:`interrupted`), at the end each design's scores (:meth:`finished`).

    Args:
        run_dir: the run directory.
        top: how many of the fittest designs are re-scored.
        seeds: fresh seeds per design.
        controller: the controller asked for (``own``, ``hk``, ``fixed``, ``scripted``).
        quiet: no line per episode.
        stream: where the lines go (default: standard output).
        errors: where :meth:`interrupted` writes (default: standard error).
        prefix: what the episodes' lines and the interruption's begin with
            (``are rescore: ``).
    """

    def __init__(self, run_dir: str | Path, *, top: int, seeds: int, controller: str,
                 quiet: bool = False, stream: TextIO | None = None,
                 errors: TextIO | None = None, prefix: str = "") -> None:
        self._run_dir, self._top, self._seeds = run_dir, top, seeds
        self._controller, self._quiet, self._prefix = controller, quiet, prefix
        self._stream, self._errors = stream or sys.stdout, errors or sys.stderr

    def __call__(self, row: RescoreRow, done: int, total: int) -> None:
        if not self._quiet:
            print(f"{self._prefix}{done}/{total} episodes (evaluation {row.evaluation_id}, "
                  f"seed {row.seed}: {row.fitness:.4f})", file=self._stream, flush=True)

    def interrupted(self) -> None:
        """After Ctrl-C: say that every finished episode is saved, and how to continue."""
        print(f"{self._prefix}interrupted; every finished episode is saved. Continue with: "
              f"are rescore {self._run_dir} --top {self._top} --seeds {self._seeds} "
              f"--controller {self._controller}", file=self._errors)

    def finished(self, done: Rescoring) -> None:
        """Each design's recorded and re-scored fitness, then the mean of them all.

        Args:
            done: what :func:`~are_evo.evolution.rescore` returned.
        """
        for design in done.designs:
            print(f"evaluation {design.evaluation_id}: recorded {design.recorded:.4f}, "
                  f"re-scored {design.mean:.4f} ("
                  + ", ".join(f"{s:.4f}" for s in design.scores) + ")", file=self._stream)
        print(f"{done.controller}: mean of {len(done.designs)} designs x {self._seeds} seeds "
              f"{done.mean:.4f}", file=self._stream)
