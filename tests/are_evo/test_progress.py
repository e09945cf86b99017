"""The live progress displays of a run and a training (:mod:`are_evo.progress`): a bar on
a terminal, log lines elsewhere."""

import io

import numpy as np
import pytest

from are_evo.downstream import TrainProgress
from are_evo.evolution import AME, RunConfig, RunProgress
from are_evo.progress import RunProgressDisplay, TrainProgressDisplay, fitness_line


class Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.mark.parametrize(("stream", "expected"), [
    (Terminal(), "eval/min"),  # a tqdm bar
    (io.StringIO(), "are evolve: 2/4 counted (2 evaluated, 0 not counted)"),  # log lines
])
def test_progress_on_a_terminal_and_elsewhere(stream, expected):
    ame = AME(np.random.default_rng(0), population_size=2, budget=4)
    config = RunConfig(budget=4, population=2)
    progress = RunProgressDisplay(stream, every_s=0.0, prefix="are evolve: ")

    def state(last):
        fitness = list(ame.population.values())
        return RunProgress(config, ame.counted, ame.told, max(fitness, default=None),
                           float(np.median(fitness)) if fitness else None, 1, False, last)

    progress(state(None))
    for fitness in (0.2, 0.4):
        candidate = ame.ask()
        result = {"status": "ok", "fitness": fitness}
        counted = ame.tell(candidate, result)
        progress(state((candidate, result, counted)))
    progress.close()
    assert expected in stream.getvalue() and "best 0.4000" in stream.getvalue()


@pytest.mark.parametrize(("stream", "expected"), [
    (Terminal(), "jobs 1/2, best score 0.5000"),  # a tqdm bar's postfix
    (io.StringIO(), "are train: 3/8 evaluations, jobs 1/2, best score 0.5000"),
])
def test_training_progress_on_a_terminal_and_elsewhere(stream, expected):
    progress = TrainProgressDisplay(stream, every_s=0.0, prefix="are train: ")
    assert progress.line() == "no evaluation yet"
    for evaluations, best in ((1, {}), (2, {"a/hill": 0.25}), (3, {"a/hill": 0.5, "b/hill": 0.1})):
        progress(TrainProgress(evaluations, 8, 1 if best else 0, 2, best))
    progress.close()
    assert expected in stream.getvalue()


def test_fitness_line():
    assert fitness_line(None, None) == "no population yet"
    assert fitness_line(0.5, 0.25) == "best 0.5000, median 0.2500"
