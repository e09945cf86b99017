"""What a run or a campaign will cost: are_evo.evolution.estimate_run and
are_evo.campaign_estimate (the arithmetic with fake evaluators, one real tiny dry run)."""

import dataclasses
import os

import pytest

from are_evo.campaign import CampaignConfig
from are_evo.campaign_estimate import estimate, estimate_campaign, project_campaign
from are_evo.downstream import TrainConfig
from are_evo.evolution import RunConfig, episode_seed, estimate_run
from are_evo.evolution._estimate import cpu_hours, span
from are_evo.executors import SerialExecutor

CONFIG = RunConfig(budget=100, population=10, duration=5.0, seed=7)


class Wide(SerialExecutor):
    """A serial executor that says it has 4 workers (each batch is 4 designs)."""

    workers = 4


def fake(times):
    """An evaluator whose wall times (None: a non-viable design) come from ``times`` in
    turn; it records each call's keyword arguments."""
    times, calls = list(times), []

    def evaluator(genome_json, **kwargs):
        calls.append({"genome": genome_json, **kwargs})
        wall = times.pop(0)
        return {"status": "non-viable" if wall is None else "ok",
                "wall_time_s": 0.5 if wall is None else wall}

    evaluator.calls = calls
    return evaluator


def test_the_arithmetic():
    assert cpu_hours(100, 36.0) == pytest.approx(1.0)
    # half the designs non-viable: as many more evaluations, of 3.6 s each
    assert cpu_hours(100, 36.0, non_viable_share=0.5, non_viable_s=3.6) == pytest.approx(1.1)
    with pytest.raises(ValueError, match=r"in \[0, 1\)"):
        cpu_hours(100, 1.0, non_viable_share=1.0)
    assert [span(h) for h in (0.01, 0.5, 2.25, 1500)] == ["36 s", "30.0 min", "2.2 h",
                                                         "1500 h"]


def test_a_run_estimate_from_fake_evaluations():
    evaluator = fake([2.0, None, 4.0, 6.0])
    done = estimate_run(CONFIG, executor=SerialExecutor(), samples=3, evaluator=evaluator)
    assert done.timings.seconds == (2.0, 4.0, 6.0) and done.timings.non_viable_seconds == (0.5,)
    assert done.mean_s == 4.0 and done.median_s == 4.0 and done.workers == 1
    assert done.timings.non_viable_share == 0.25
    # 100 counted of 4 s, and 100 / 3 non-viable ones of 0.5 s
    assert done.cpu_hours == pytest.approx(100 * (4.0 + 0.5 / 3) / 3600)
    assert done.wall_hours == done.cpu_hours
    # the designs are the run's first ones, with their episode seeds and the run's settings
    loop = CONFIG.new_loop()
    first = [loop.ask() for _ in range(4)]
    assert [c["genome"] for c in evaluator.calls] == [c.genome.to_json() for c in first]
    assert [c["seed"] for c in evaluator.calls] == [episode_seed(7, i) for i in range(4)]
    assert {(c["method"], c["duration"], c["task"], c["profile"], c["timestep"])
            for c in evaluator.calls} == {("mehk", 5.0, CONFIG.task, CONFIG.profile,
                                          CONFIG.timestep)}
    timed, projected = done.lines()
    assert "4 random mehk designs (3 viable, 1 non-viable (0.50 s each))" in timed
    assert "mean 4.00 s, median 4.00 s" in timed
    assert projected.startswith("projected: 100 counted evaluations, 0.116 CPU h; 6.9 min on 1 ")


def test_the_wall_time_divides_by_the_workers_and_a_resumed_run_projects_the_rest():
    done = estimate_run(CONFIG, executor=Wide(), samples=2, counted=40,
                        evaluator=fake([3.0, 3.0]))
    assert len(done.timings.seconds) == 2  # a batch: the designs still wanted
    assert done.evaluations == 60 and done.workers == 4
    assert done.wall_hours == pytest.approx(60 * 3.0 / 3600 / 4)
    tiny = RunConfig(budget=2, population=2, duration=1.0)
    assert estimate_run(tiny, executor=Wide(), samples=1, evaluator=fake([1.0])).workers == 2


def test_refusals():
    with pytest.raises(ValueError, match="samples must be at least 1"):
        estimate_run(CONFIG, executor="serial", samples=0)
    with pytest.raises(ValueError, match=r"counted must be in \[0, 100\]"):
        estimate_run(CONFIG, executor="serial", counted=101)
    with pytest.raises(ValueError, match="no viable design among the 20 random designs"):
        estimate_run(CONFIG, executor="serial", samples=2, evaluator=fake([None] * 20))
    with pytest.raises(TypeError, match="expected a RunConfig or a CampaignConfig"):
        estimate(TrainConfig())


CAMPAIGN = CampaignConfig(replicates=2, methods=("mehk", "mefc"), tasks=("locomotion", "push"),
                          run=RunConfig(budget=100, population=10, duration=5.0),
                          train=TrainConfig(budget=50, population=10))


def test_a_campaign_projection():
    done = project_campaign(CAMPAIGN, {"mehk": 36.0, "mefc": 18.0},
                            {"locomotion": 2.4, "push": 4.8}, workers=4)
    assert done.evolution == pytest.approx({"mehk": 1.0, "mefc": 0.5})
    # 3 picks x 50 evaluations per task
    assert done.training == pytest.approx({"locomotion": 0.1, "push": 0.2})
    assert done.cpu_hours == pytest.approx(2 * (1.5 + 2 * 0.3))
    assert done.wall_hours == pytest.approx(done.cpu_hours / 4)
    half = project_campaign(CAMPAIGN, {"mehk": 36.0, "mefc": 18.0},
                            {"locomotion": 2.4, "push": 4.8}, spent_share=0.5)
    assert half.run_training_hours == pytest.approx(0.15)
    # re-scored: 2 designs x 3 seeds under own and hk (one for MEHK) and scripted
    rescored = dataclasses.replace(CAMPAIGN, rescore=("own", "hk", "scripted"), rescore_top=2,
                                   rescore_seeds=3)
    more = project_campaign(rescored, {"mehk": 36.0, "mefc": 18.0},
                            {"locomotion": 2.4, "push": 4.8}, workers=4)
    assert more.rescoring == pytest.approx({"mehk": 12 * 36 / 3600, "mefc": 18 * 18 / 3600})
    assert more.cpu_hours == pytest.approx(done.cpu_hours + 2 * (0.12 + 0.09))
    assert "re-scoring mehk 0.12 CPU h (12 episodes); re-scoring mefc 0.09 CPU h (18 " \
           "episodes); training" in more.lines()[0]
    with pytest.raises(ValueError, match="no evaluation time for mefc, push"):
        project_campaign(CAMPAIGN, {"mehk": 1.0}, {"locomotion": 1.0})
    with pytest.raises(ValueError, match=r"spent_share must be in \(0, 1\]"):
        project_campaign(CAMPAIGN, {"mehk": 1, "mefc": 1}, {"locomotion": 1, "push": 1},
                         spent_share=0)


def test_a_campaign_estimate_from_fake_evaluations():
    trained = []

    def trainer(design_json, **kwargs):
        trained.append(kwargs["task"])
        return {"wall_time_s": {"locomotion": 2.4, "push": 4.8}[kwargs["task"]]}

    done = estimate_campaign(CAMPAIGN, executor=SerialExecutor(), samples=2,
                             evaluator=fake([36.0, 36.0, None, 18.0, 18.0]), trainer=trainer)
    assert done.evolution["mehk"] == pytest.approx(1.0)
    assert done.evolution["mefc"] == pytest.approx(0.5 + 100 * (1 / 2) * 0.5 / 3600)
    assert done.training == pytest.approx({"locomotion": 0.1, "push": 0.2})
    assert trained == ["locomotion"] * 2 + ["push"] * 2
    timed, per_run, whole = done.lines()
    assert "mefc mean 18.00 s (2 viable of 3 random designs)" in timed
    assert "training locomotion mean 2.40 s, push mean 4.80 s per evaluation" in timed
    assert "3 picks x 2 tasks x 50 evaluations" in per_run
    assert whole.startswith("projected campaign (2 replicates x 2 methods): ")
    with pytest.raises(ValueError, match="has a motor and a sensor to train on locomotion"):
        estimate_campaign(CAMPAIGN, executor=SerialExecutor(), samples=1,
                          evaluator=fake([1.0, 1.0]), trainer=lambda *a, **k: None)


def test_a_real_tiny_dry_run_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    done = estimate(RunConfig(budget=4, population=2, duration=1.0), executor="serial",
                    samples=2)
    assert len(done.timings.seconds) == 2 and all(s > 0 for s in done.timings.seconds)
    assert done.cpu_hours > 0 and done.lines()[1].startswith("projected: 4 counted ")
    assert os.listdir(tmp_path) == []
