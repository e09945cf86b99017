"""Live progress of a run or a training on a console: a bar on a terminal, else a log
line now and then (and at the end).

:class:`RunProgressDisplay` is an ``on_record`` for :func:`are_evo.evolution.evolve`,
:class:`TrainProgressDisplay` one for :func:`are_evo.downstream.train`; ``are evolve`` and
``are train`` print their progress with them::

    from are_evo.evolution import evolve
    from are_evo.progress import RunProgressDisplay

    progress = RunProgressDisplay()
    evolve("runs/demo", config, on_record=progress)
    progress.close()
"""

from __future__ import annotations

import sys
import time
from typing import TYPE_CHECKING, Any, TextIO

from are_evo.run_status import format_duration

if TYPE_CHECKING:
    from are_evo.downstream import TrainProgress
    from are_evo.evolution import RunProgress


def fitness_line(best: float | None, median: float | None) -> str:
    """``best B, median M`` of a population (or that it is empty)."""
    if best is None:
        return "no population yet"
    return f"best {best:.4f}, median {median:.4f}"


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
