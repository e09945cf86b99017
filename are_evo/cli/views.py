"""What the long commands print while they work: the first line of a run or a training,
its progress (a bar on a terminal, else a log line now and then) and its last lines.

``are evolve`` and ``are quickstart`` print a run through :class:`EvolutionView`,
``are train`` a training through :class:`TrainingView`, ``are campaign`` each step of
each run through :class:`CampaignView`, which uses both."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from are_evo.downstream._train_database import FILENAME as TRAIN_FILENAME
from are_evo.progress import RunProgressDisplay, TrainProgressDisplay, fitness_line
from are_evo.run_status import format_duration

if TYPE_CHECKING:
    from are_evo.campaign import CampaignStep
    from are_evo.downstream import TrainConfig, TrainProgress
    from are_evo.evolution import RunProgress, RunSummary


class EvolutionView:
    """What ``are evolve`` (and ``are campaign``) print of a run: its first line, its
    progress (:class:`~are_evo.progress.RunProgressDisplay`) and its last line.

    Args:
        run_dir: the run directory.
        executor: the executor's name, for the first line.
    """

    def __init__(self, run_dir: Path, executor: str) -> None:
        self._run_dir, self._executor = run_dir, executor
        self._progress = RunProgressDisplay(prefix="are evolve: ")
        self._first: RunProgress | None = None

    def update(self, state: RunProgress) -> None:
        """:func:`are_evo.evolution.evolve`'s ``on_record``."""
        if self._first is None:
            self._first = state
            if state.done:  # a finished run: nothing to drive
                return
            print(f"are evolve: {self._run_dir}: {state.config.method}, population "
                  f"{state.config.population}, {state.config.duration:g} s episodes, seed "
                  f"{state.config.seed}; {'resumed at' if state.resumed else 'starting'} "
                  f"{state.counted}/{state.budget} counted evaluations on {state.workers} "
                  f"{self._executor} worker(s)", flush=True)
        self._progress(state)

    def interrupted(self) -> None:
        """After Ctrl-C: end the progress and say how to resume."""
        progress = self._progress
        progress.close()
        where = f"{progress.state.counted}/{progress.state.budget}" if progress.state else "0"
        print(f"are evolve: interrupted at {where} counted evaluations; every finished "
              f"evaluation is saved. Resume with: are evolve {self._run_dir} --resume",
              file=sys.stderr)

    def finished(self, summary: RunSummary) -> None:
        """Once the budget is counted: the run's last line."""
        run_dir = self._run_dir
        if self._first is not None and self._first.done:
            print(f"{run_dir}: the run is finished ({summary.counted}/{summary.budget} "
                  f"counted evaluations); see 'are runs {run_dir}'")
            return
        self._progress.close()
        state = self._progress.state
        assert state is not None  # evolve reports when the session starts
        print(f"finished: {summary.counted} counted evaluations ({summary.evaluated} "
              f"evaluated), {fitness_line(state.best, state.median)}; see 'are runs {run_dir}'")


class TrainingView:
    """What ``are train`` (and ``are campaign``) print of a training: its first line, its
    progress (:class:`~are_evo.progress.TrainProgressDisplay`) and each job's result.

    Args:
        train_dir: the training directory.
        executor: the executor's name, for the first line.
    """

    def __init__(self, train_dir: Path, executor: str) -> None:
        self._train_dir, self._executor = train_dir, executor
        self._progress = TrainProgressDisplay(prefix="are train: ")

    def started(self, jobs: int, config: TrainConfig, workers: int) -> None:
        """The first line: the jobs, the configuration, the workers."""
        print(f"are train: {self._train_dir}: {jobs} job(s), budget {config.budget} each, "
              f"population {config.population}, seed {config.seed}, on {workers} "
              f"{self._executor} worker(s)", flush=True)

    def update(self, state: TrainProgress) -> None:
        """:func:`are_evo.downstream.train`'s ``on_record``."""
        self._progress(state)

    def interrupted(self, resume_hint: str) -> None:
        """After Ctrl-C: end the progress and say how to resume."""
        self._progress.close()
        print(f"are train: interrupted; every finished generation is saved in "
              f"{self._train_dir / TRAIN_FILENAME}. Resume with: {resume_hint}", file=sys.stderr)

    def finished(self, results) -> None:
        """Once every job is done: each job's result, and where the results are."""
        self._progress.close()
        for result in results:
            score = "-" if result.best_score is None else f"{result.best_score:.4f}"
            extra = f" ({result.error})" if result.error else ""
            print(f"  {result.job.robot:<12} {result.job.task:<10} {result.status:<7} best "
                  f"{score} after {result.evaluations} evaluations{_stopped(result)}, "
                  f"{format_duration(result.wall_time_s)} of episodes{extra}")
        print(f"done: results in {self._train_dir / TRAIN_FILENAME}, best controllers in "
              f"{self._train_dir / 'trained'}/")


def _stopped(result) -> str:
    """`` (stagnation at generation 39)``: the rule that ended a job before its budget."""
    if result.stop_rule in (None, "budget"):
        return ""
    return f" ({result.stop_rule} at generation {result.stop_generation})"


class CampaignView:
    """What ``are campaign`` prints: each run's steps, as ``are evolve`` and ``are train``
    print them (:func:`are_evo.campaign.run_campaign`'s ``on_step`` and ``on_record``).

    Args:
        directory: the campaign directory.
        executor: the executor's name.
    """

    def __init__(self, directory: Path, executor: str) -> None:
        self._directory, self._executor = directory, executor
        self._step: CampaignStep | None = None
        self._evolution: EvolutionView | None = None
        self._training: TrainingView | None = None

    def step(self, step: CampaignStep) -> None:
        """A step of a run."""
        self._step = step
        name = step.run_dir.name
        if step.phase == "evolve":
            print(f"are campaign: run {step.number}/{step.total}: {name}", flush=True)
            self._evolution = EvolutionView(step.run_dir, self._executor)
        elif step.phase == "evolved":
            assert self._evolution is not None and step.summary is not None
            self._evolution.finished(step.summary)
        elif step.phase == "selected":
            assert step.selection is not None
            print(f"are campaign: {name}: picks " + json.dumps(step.selection.picks),
                  flush=True)
        elif step.phase == "train":
            assert step.train_config is not None
            self._training = TrainingView(step.run_dir, self._executor)
            self._training.started(step.jobs, step.train_config, step.workers)
        elif step.phase == "trained":
            assert self._training is not None
            self._training.finished(step.results)

    def update(self, state) -> None:
        """A run's or a training's progress."""
        from are_evo.evolution import RunProgress

        if isinstance(state, RunProgress):
            assert self._evolution is not None
            self._evolution.update(state)
        else:
            assert self._training is not None
            self._training.update(state)

    def interrupted(self) -> None:
        """After Ctrl-C: end the progress of the step it stopped and say how to go on."""
        phase = self._step.phase if self._step else None
        if phase == "evolve" and self._evolution is not None:
            self._evolution.interrupted()
        elif phase == "train" and self._training is not None:
            self._training.interrupted(f"are campaign {self._directory}")
        else:
            print(f"are campaign: interrupted; continue with: are campaign {self._directory}",
                  file=sys.stderr)
