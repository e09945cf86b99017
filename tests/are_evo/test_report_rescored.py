"""The cross-evaluation figure of ``are report`` (are_evo.report.rescored): each run's
re-scored designs under each controller, from hand-made runs whose numbers are known."""

from pathlib import Path

import numpy as np
import pytest

from are_evo.evolution import Evaluations, RescoreRow, RunConfig
from are_evo.report import (
    RunData,
    figure_cross_evaluation,
    permutation_test,
    permutation_text,
    rescored_means,
)
from are_evo.report.groups import grouped


def rescored_run(name: str, method: str, scores: dict[str, tuple[float, ...]], *,
                 duration: float = 30.0) -> RunData:
    """A run of two evaluations whose designs were re-scored: ``scores[controller]`` the
    re-evaluations under it, alternately of evaluation 1 and 2."""
    evaluations = Evaluations(
        ids=np.array([1, 2]), fitness=np.array([0.9, 0.8]), ok=np.ones(2, dtype=bool),
        wall_time_s=np.full(2, 2.0), voxel_count=np.full(2, 50.0),
        extents=np.full((2, 3), 0.1), organs={k: np.zeros(2) for k in
                                              ("wheels", "limbs", "sensors", "castors")})
    rescores = tuple(RescoreRow(evaluation_id=1 + k % 2, controller=controller,
                                seed_index=k // 2, seed=100 + k, fitness=f, status="ok",
                                wall_time_s=1.0)
                     for controller, values in scores.items() for k, f in enumerate(values))
    config = RunConfig(method=method, budget=10, population=4, duration=duration).to_dict()
    return RunData(name=name, directory=Path(name), method=method, config=config,
                   versions={}, started=0.0, status="finished", evaluated=2,
                   last_recorded=10.0, evaluations=evaluations, genomes={}, selection=None,
                   jobs=(), rescores=rescores)


RUNS = [rescored_run("h1", "mehk", {"hk": (0.5, 0.5), "scripted": (0.7, 0.9)}),
        rescored_run("h2", "mehk", {"hk": (0.6, 0.6), "scripted": (0.6, 0.6)}),
        rescored_run("f1", "mefc", {"fixed": (0.3, 0.3), "hk": (0.1, 0.1)}),
        rescored_run("f2", "mefc", {"fixed": (0.2, 0.4), "hk": (0.2, 0.2)}),
        rescored_run("a1", "mefc-are", {"fixed-are": (0.25, 0.25), "hk": (0.4, 0.8)})]


def test_each_run_s_mean_per_controller_and_method():
    means = rescored_means(grouped(RUNS))
    assert means["hk"] == {"mehk": [0.5, 0.6], "mefc": [pytest.approx(0.1), 0.2],
                           "mefc-are": [pytest.approx(0.6)]}
    assert means["scripted"] == {"mehk": [0.8, 0.6]}
    assert means["fixed"] == {"mefc": [0.3, pytest.approx(0.3)]}
    assert means["fixed-are"] == {"mefc-are": [0.25]}


def test_a_panel_per_controller_with_its_tests():
    fig = figure_cross_evaluation(RUNS)
    assert fig.figure is not None and fig.name == "cross_evaluation"
    titles = [ax.get_title() for ax in fig.figure.axes]
    # 2 against 2: 6 splits, two of them (the observed and its mirror) as far apart
    assert permutation_test([0.5, 0.6], [0.1, 0.2]) == pytest.approx(1 / 3)
    assert titles[0].splitlines() == ["hk (own of MEHK)",
                                      "exact permutation p = 0.333 (MEHK vs MEFC)"]
    assert [t.splitlines()[0] for t in titles[1:]] == ["fixed (own of MEFC)",
                                                       "fixed-are (own of MEFC-ARE)",
                                                       "scripted"]
    assert "hk: MEHK n = 2 median 0.55, MEFC n = 2 median 0.15, MEFC-ARE n = 1 median 0.6; " \
           "exact permutation p = 0.333 (MEHK vs MEFC); fixed: MEFC n = 2" in fig.caption
    assert "scripted: MEHK n = 2 median 0.7." in fig.caption


def test_methods_at_different_settings_are_not_tested():
    runs = [*RUNS[:2], *(rescored_run(r.name, r.method, {"hk": (0.1, 0.2)}, duration=15.0)
                         for r in RUNS[2:4])]
    fig = figure_cross_evaluation(runs)
    assert "permutation p" not in fig.caption
    assert fig.caption.endswith("Not tested: MEHK and MEFC were run at different settings: "
                                "duration 30 s against 15 s.")


def test_left_out_without_re_scorings():
    run = rescored_run("h1", "mehk", {})
    fig = figure_cross_evaluation([run])
    assert fig.figure is None and "no run has re-scored designs" in fig.caption


def test_the_permutation_text_says_why_no_test_is_made():
    assert permutation_text([0.1], [0.2, 0.3]) == \
        "n/a (n = 1 vs 2; the test needs 2 per method)"
    assert permutation_text(np.arange(12.0), np.arange(12.0)) == \
        "n/a (12 against 12: too many splits to enumerate)"
    assert permutation_text([0.5, 0.6], [0.1, 0.2]) == "exact permutation p = 0.333"
