"""The downstream figures of ``are report`` (are_evo.report.training): the trained robots'
scores against their number of components (the paper's Figure 6) and against their
exploration score, from hand-made runs whose numbers are known."""

import dataclasses
from pathlib import Path

import numpy as np

from are_evo.evolution import Evaluations, RunConfig
from are_evo.report import (
    JobData,
    RunData,
    figure_components,
    figure_exploration_downstream,
    report_figures,
)


def run_with_jobs(method: str, fitness, organs, scores, *, task: str = "hill") -> RunData:
    """A run of evaluations 1..n (``fitness``; ``organs``: wheels per evaluation, one limb
    each) and one done training job per evaluation on ``task``, of best score
    ``scores[i]``."""
    n = len(fitness)
    evaluations = Evaluations(
        ids=np.arange(1, n + 1), fitness=np.array(fitness, dtype=float),
        ok=np.ones(n, dtype=bool), wall_time_s=np.full(n, 2.0), voxel_count=np.full(n, 50.0),
        extents=np.full((n, 3), 0.1),
        organs={"wheels": np.array(organs, dtype=float), "limbs": np.ones(n),
                "sensors": np.zeros(n), "castors": np.zeros(n)})
    jobs = tuple(JobData(id=k, robot=f"r{k}", evaluation_id=k, method=method, task=task,
                         status="done", best_score=float(s), evaluations=10,
                         wall_time_s=1.0, curve=np.array([[10.0, s]]))
                 for k, s in enumerate(scores, 1))
    config = RunConfig(method=method, budget=10, population=4, duration=30.0).to_dict()
    return RunData(name=method, directory=Path(method), method=method, config=config,
                   versions={}, started=0.0, status="finished", evaluated=n,
                   last_recorded=10.0, evaluations=evaluations, genomes={}, selection=None,
                   jobs=jobs)


def test_scores_against_components_per_method_and_pooled():
    runs = [run_with_jobs("mehk", (0.9, 0.8, 0.7), organs=(1, 3, 5), scores=(0.1, 0.2, 0.3)),
            run_with_jobs("mefc", (0.2, 0.3, 0.4), organs=(2, 2, 2), scores=(0.5, 0.6, 0.4))]
    fig = figure_components(runs)
    assert fig.figure is not None and fig.name == "components"
    # components: wheels + one limb, so MEHK's are 2, 4, 6 and MEFC's all 3
    assert "hill: MEHK (n = 3) Spearman rho = 1.00; " in fig.caption
    assert "MEFC (n = 3) no correlation (a constant)" in fig.caption
    x, y = [2, 4, 6, 3, 3, 3], [0.1, 0.2, 0.3, 0.5, 0.6, 0.4]
    from scipy import stats
    rho = stats.spearmanr(x, y)[0]
    assert f"pooled (n = 6) Spearman rho = {rho:.2f}." in fig.caption


def test_scores_against_the_exploration_score():
    runs = [run_with_jobs("mehk", (0.9, 0.8, 0.7), organs=(1, 3, 5), scores=(0.1, 0.2, 0.3))]
    fig = figure_exploration_downstream(runs)
    assert fig.figure is not None
    assert "hill: MEHK (n = 3) Spearman rho = -1.00; pooled (n = 3)" in fig.caption


def test_left_out_without_done_jobs_or_robots_among_the_evaluations():
    bare = run_with_jobs("mehk", (0.9, 0.8), organs=(1, 3), scores=())
    assert figure_components([bare]).caption == "Left out: no run has a train.db."
    two = run_with_jobs("mehk", (0.9, 0.8), organs=(1, 3), scores=(0.1, 0.2))
    assert "(n = 2) too few for a correlation" in figure_components([two]).caption
    elsewhere = dataclasses.replace(two, jobs=tuple(
        dataclasses.replace(j, evaluation_id=99) for j in two.jobs))
    assert figure_exploration_downstream([elsewhere]).caption == (
        "Left out: no done job's robot is among its run's evaluations with a known "
        "exploration score.")
    unknown = dataclasses.replace(two, evaluations=dataclasses.replace(
        two.evaluations, organs={k: np.full(2, np.nan) for k in two.evaluations.organs}))
    assert figure_components([unknown]).caption.endswith("with a known number of "
                                                          "components.")
    assert "(n = 2) too few" in figure_exploration_downstream([unknown]).caption
    nan_score = dataclasses.replace(two, jobs=(dataclasses.replace(
        two.jobs[0], best_score=float("nan")), *two.jobs[1:]))
    assert "(n = 1) too few" in figure_components([nan_score]).caption
    running = dataclasses.replace(two, jobs=tuple(
        dataclasses.replace(j, status="running", best_score=None) for j in two.jobs))
    assert figure_components([running]).caption == "Left out: no training job is done yet."


def test_the_p_value_is_given_from_ten_points():
    fitness = np.linspace(0.9, 0.1, 10)
    scores = np.array([0.1, 0.3, 0.2, 0.4, 0.6, 0.5, 0.7, 0.9, 0.8, 1.0])
    caption = figure_exploration_downstream([run_with_jobs(
        "mehk", fitness, organs=np.arange(10), scores=scores)]).caption
    from scipy import stats
    rho, p = stats.spearmanr(fitness, scores)
    assert f"MEHK (n = 10) Spearman rho = {rho:.2f} (p = {p:.2g})" in caption


def test_the_report_draws_both():
    runs = [run_with_jobs("mehk", (0.9, 0.8, 0.7), organs=(1, 3, 5), scores=(0.1, 0.2, 0.3))]
    names = [f.name for f in report_figures(runs, gallery=0, rng=np.random.default_rng(0))]
    assert names.index("downstream") + 1 == names.index("components")
    assert "exploration_downstream" in names
