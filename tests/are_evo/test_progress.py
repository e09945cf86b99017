"""The live progress displays of a run and a training (:mod:`are_evo.progress`): a bar on
a terminal, log lines elsewhere."""

import io
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from are_evo.campaign import CampaignStep
from are_evo.downstream import JobResult, TrainConfig, TrainJob, TrainProgress
from are_evo.evolution import AME, RunConfig, RunProgress
from are_evo.progress import (
    CampaignView,
    RescoreView,
    RunProgressDisplay,
    RunView,
    TrainProgressDisplay,
    TrainView,
    fitness_line,
)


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


def _summary(counted, evaluated):
    """What the views read of a :class:`~are_evo.evolution.RunSummary`."""
    return SimpleNamespace(counted=counted, evaluated=evaluated, budget=4)


def test_run_view_prints_the_first_line_the_progress_and_the_last():
    out, err = io.StringIO(), io.StringIO()
    view = RunView("runs/a", "serial", stream=out, errors=err, prefix="are evolve: ")
    config = RunConfig(budget=4, population=2)
    view(RunProgress(config, 1, 1, 0.5, 0.25, 1, True))
    view.finished(_summary(4, 5))
    assert out.getvalue().splitlines() == [
        "are evolve: runs/a: mehk, population 2, 1200 s episodes, seed 0; resumed at 1/4 "
        "counted evaluations on 1 serial worker(s)",
        "are evolve: 1/4 counted (1 evaluated, 0 not counted), 0.0 evaluations/min, best "
        "0.5000, median 0.2500, ETA unknown",
        "finished: 4 counted evaluations (5 evaluated), best 0.5000, median 0.2500; see "
        "'are runs runs/a'"]
    view.interrupted()
    assert err.getvalue() == ("are evolve: interrupted at 1/4 counted evaluations; every "
                              "finished evaluation is saved. Resume with: are evolve runs/a "
                              "--resume\n")


def test_run_view_of_a_finished_run_says_so():
    out = io.StringIO()
    view = RunView(Path("runs/a"), "process", stream=out)
    view(RunProgress(RunConfig(budget=4, population=2), 4, 4, 0.5, 0.25, 1, True))
    view.finished(_summary(4, 4))
    assert out.getvalue() == ("runs/a: the run is finished (4/4 counted evaluations); see "
                              "'are runs runs/a'\n")


def _result(status, score, stop_rule=None):
    return JobResult(1, TrainJob("fittest", "hill", "{}"), status, score, None, 8, 65.0,
                     stop_rule=stop_rule, stop_generation=3)


def test_train_view_prints_each_job():
    out, err = io.StringIO(), io.StringIO()
    view = TrainView("runs/a", "serial", stream=out, errors=err, prefix="are train: ")
    view.started(2, TrainConfig(budget=8, population=4), 1)
    view(TrainProgress(8, 16, 1, 2, {"fittest/hill": 0.5}))
    view.finished([_result("done", 0.5, "stagnation"), _result("failed", None)])
    lines = out.getvalue().splitlines()
    assert lines[0] == ("are train: runs/a: 2 job(s), budget 8 each, population 4, seed 0, "
                        "on 1 serial worker(s)")
    assert lines[2] == ("  fittest      hill       done    best 0.5000 after 8 evaluations "
                        "(stagnation at generation 3), 1 min 05 s of episodes")
    assert "failed  best - after 8 evaluations, " in lines[3]
    assert lines[4] == "done: results in runs/a/train.db, best controllers in runs/a/trained/"
    view.interrupted("are train runs/a --resume")
    assert err.getvalue().startswith("are train: interrupted; every finished generation is "
                                     "saved in runs/a/train.db. Resume with: are train")


def test_campaign_view_follows_the_steps():
    out, err = io.StringIO(), io.StringIO()
    view = CampaignView("c", "serial", stream=out, errors=err,
                        prefixes=("are campaign: ", "are evolve: ", "are train: "))
    view.interrupted()
    assert err.getvalue() == "are campaign: interrupted; continue with: are campaign c\n"
    view.step(CampaignStep("evolve", 1, 2, "mehk", 0, Path("c/mehk-00")))
    view(RunProgress(RunConfig(budget=4, population=2), 0, 0, None, None, 1, False))
    view.step(CampaignStep("train", 1, 2, "mehk", 0, Path("c/mehk-00"), jobs=3,
                           train_config=TrainConfig(), workers=1))
    view(TrainProgress(1, 3, 0, 3, {}))
    view.interrupted()
    assert out.getvalue().splitlines()[:2] == [
        "are campaign: run 1/2: mehk-00",
        "are evolve: c/mehk-00: mehk, population 2, 1200 s episodes, seed 0; starting 0/4 "
        "counted evaluations on 1 serial worker(s)"]
    assert "are train: c/mehk-00: 3 job(s)" in out.getvalue()
    assert err.getvalue().endswith("Resume with: are campaign c\n")


def test_campaign_view_prints_each_re_scoring():
    from are_evo.evolution import RescoreRow, Rescoring
    from are_evo.evolution._rescore import RescoredDesign

    out, err = io.StringIO(), io.StringIO()
    view = CampaignView("c", "serial", stream=out, errors=err, prefixes=("are campaign: ",
                                                                          "", ""))
    run = Path("c/mehk-06")
    view.step(CampaignStep("rescore", 1, 2, "mehk", 6, run, controller="scripted"))
    view.episode(RescoreRow(3, "scripted", 0, 99, 0.5, "ok", 1.0), 1, 2)
    done = Rescoring("scripted", (RescoredDesign(3, 0.8, (0.5, 0.7)),))
    view.step(CampaignStep("rescored", 1, 2, "mehk", 6, run, controller="scripted",
                           rescoring=done))
    view.interrupted()
    assert out.getvalue().splitlines() == [
        "are campaign: mehk-06: re-scoring its fittest designs under scripted",
        "are campaign: mehk-06: 1/2 episodes under scripted (evaluation 3: 0.5000)",
        "are campaign: mehk-06: scripted: mean of 1 designs' re-evaluations 0.6000"]
    assert err.getvalue() == "are campaign: interrupted; continue with: are campaign c\n"


def test_configure_logging_shows_the_toolkits_log():
    import logging

    from are_evo.progress import configure_logging

    stream = io.StringIO()
    try:
        configure_logging(verbose=1, stream=stream, prefix="x: ")
        logging.getLogger("are_evo.test").info("hello")
        logging.getLogger("are_sim.test").debug("not shown")
        configure_logging(quiet=True, stream=stream)
        logging.getLogger("exports.test").warning("not shown either")
        assert stream.getvalue() == "x: INFO: are_evo.test: hello\n"
        configure_logging(verbose=5)
        assert logging.getLogger("are_design").level == logging.DEBUG
    finally:
        configure_logging()


def test_rescore_view_prints_each_episode_and_each_design():
    from are_evo.evolution import RescoreRow, Rescoring
    from are_evo.evolution._rescore import RescoredDesign

    out, err = io.StringIO(), io.StringIO()
    view = RescoreView("runs/a", top=1, seeds=2, controller="own", stream=out, errors=err,
                       prefix="are rescore: ")
    view(RescoreRow(7, "hk", 0, 123, 0.25, "ok", 1.0), 1, 2)
    view.finished(Rescoring("hk", (RescoredDesign(7, 0.5, (0.25, 0.75)),)))
    assert out.getvalue().splitlines() == [
        "are rescore: 1/2 episodes (evaluation 7, seed 123: 0.2500)",
        "evaluation 7: recorded 0.5000, re-scored 0.5000 (0.2500, 0.7500)",
        "hk: mean of 1 designs x 2 seeds 0.5000"]
    view.interrupted()
    assert err.getvalue() == ("are rescore: interrupted; every finished episode is saved. "
                              "Continue with: are rescore runs/a --top 1 --seeds 2 "
                              "--controller own\n")
    quiet = io.StringIO()
    RescoreView("r", top=1, seeds=1, controller="hk", quiet=True, stream=quiet)(
        RescoreRow(7, "hk", 0, 1, 0.5, "ok", 1.0), 1, 1)
    assert quiet.getvalue() == ""
