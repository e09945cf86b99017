"""Diversity, measured (are_evo.report.diversity): the organ-combination entropy and the
chassis spread of a run's final population and its Pareto front's sparsity, on hand-made
runs whose numbers are known."""

import math
from pathlib import Path

import numpy as np
import pytest

from are_evo.evolution import Evaluations, RunConfig
from are_evo.report import RunData, SelectionData, figure_diversity, run_diversity
from are_evo.report.diversity import final_population
from are_evo.report.evolution import evolution_curve


def run_of(method: str, fitness, wheels, voxels, *, population: int = 4,
           selection: SelectionData | None = None) -> RunData:
    n = len(fitness)
    evaluations = Evaluations(
        ids=np.arange(n), fitness=np.array(fitness, dtype=float), ok=np.ones(n, dtype=bool),
        wall_time_s=np.ones(n), voxel_count=np.array(voxels, dtype=float),
        extents=np.tile([0.1, 0.2, 0.3], (n, 1)),
        organs={"wheels": np.array(wheels, dtype=float), "limbs": np.zeros(n),
                "sensors": np.zeros(n), "castors": np.zeros(n)})
    config = RunConfig(method=method, budget=10, population=population).to_dict()
    return RunData(name=method, directory=Path(method), method=method, config=config,
                   versions={}, started=0.0, status="finished", evaluated=n,
                   last_recorded=1.0, evaluations=evaluations, genomes={},
                   selection=selection, jobs=())


def test_the_final_population_and_its_measures():
    # the final population: the four fittest, the newer of the two at 0.5 (id 4, not 1)
    selection = SelectionData(threshold=0.2, front=(5, 3), picks={}, ids=np.array([3, 5, 4]),
                              fitness=np.array([0.9, 0.8, 0.5]),
                              sparsity=np.array([0.25, 0.75, 0.1]), source="computed")
    run = run_of("mehk", fitness=(0.1, 0.5, 0.7, 0.9, 0.5, 0.8),
                 wheels=(9, 9, 2, 2, 4, 6), voxels=(1, 1, 10, 20, 30, 40),
                 selection=selection)
    measured = run_diversity(run)
    # wheels 2, 2, 4, 6: shares 1/2, 1/4, 1/4
    assert measured.organ_entropy == pytest.approx(1.5) and measured.combinations == 3
    assert measured.front_sparsity == (0.75, 0.25)
    assert measured.voxel_median == 25.0 and measured.voxel_iqr == pytest.approx(15.0)
    assert measured.extents_mean == pytest.approx((0.1, 0.2, 0.3))


def test_one_combination_has_no_entropy_and_unknown_organs_none_at_all():
    same = run_of("mefc", fitness=(0.1, 0.2), wheels=(3, 3), voxels=(5, 5), population=2)
    assert run_diversity(same).organ_entropy == 0.0
    assert math.copysign(1.0, run_diversity(same).organ_entropy) == 1.0
    unknown = run_of("mefc", fitness=(0.1, 0.2), wheels=(np.nan, np.nan), voxels=(5, 5),
                     population=2)
    assert math.isnan(run_diversity(unknown).organ_entropy)
    assert run_diversity(unknown).combinations is None
    caption = figure_diversity([same, unknown, unknown]).caption
    assert "median entropy 0 bits (median 1 combinations)" in caption
    assert run_diversity(unknown).front_sparsity == ()


def test_the_figure_says_each_methods_numbers():
    runs = [run_of("mehk", fitness=(0.1, 0.5, 0.7, 0.9), wheels=(1, 2, 3, 4),
                   voxels=(10, 20, 30, 40)),
            run_of("mefc", fitness=(0.1, 0.5, 0.7, 0.9), wheels=(0, 0, 0, 0),
                   voxels=(10, 10, 10, 10))]
    fig = figure_diversity(runs)
    assert fig.figure is not None and fig.name == "diversity"
    assert "MEHK: 1 run(s), median entropy 2 bits (median 4 combinations)" in fig.caption
    assert "MEFC: 1 run(s), median entropy 0 bits (median 1 combinations)" in fig.caption
    assert "median voxel count 25 (median IQR 15)" in fig.caption
    assert "0 front designs" in fig.caption
    empty = run_of("mehk", fitness=(), wheels=(), voxels=())
    assert figure_diversity([empty]).caption == (
        "Left out: no run has a counted evaluation yet.")


def test_the_final_population_is_the_one_the_evolution_curve_replays():
    rng = np.random.default_rng(0)
    fitness = rng.integers(0, 20, 300) / 64  # many equal scores: the tie rule matters
    ev = run_of("mehk", fitness, wheels=np.zeros(300), voxels=np.ones(300)).evaluations
    final = final_population(ev, 50)
    assert len(final) == 50
    assert np.median(fitness[final]) == evolution_curve(ev, 50).median[-1]
    threshold = np.sort(fitness)[-50]
    assert (fitness[final] >= threshold).all()
    ties = np.flatnonzero(fitness == threshold)
    kept = sorted(set(final) & set(ties))
    assert kept == sorted(ties)[len(ties) - len(kept):]  # the newest of equals stay
