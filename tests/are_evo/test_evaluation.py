"""One evaluation: non-viable designs are not simulated, errors become ``failed``."""

import json
import pickle

import numpy as np
import pytest

from are_design import decode, random_genome
from are_evo.evolution import episode_seed, evaluate
from are_evo.evolution._evaluation import controller_params


def _genome(viable):
    rng = np.random.default_rng(0)
    while True:
        genome = random_genome(rng)
        if decode(genome).viable == viable:
            return genome


@pytest.mark.parametrize("method", ["mehk", "mefc", "mefc-are"])
def test_viable_design_is_simulated(method):
    genome = _genome(True)
    params = controller_params(method, 5)
    result = evaluate(genome.to_json(), method=method, duration=2.0, seed=1, params=params)
    assert result["status"] == "ok" and 0 <= result["fitness"] <= 1
    assert result["sim_time_s"] == pytest.approx(2.0) and result["wall_time_s"] > 0
    design = decode(genome)
    assert result["voxel_count"] == design.traits.voxel_count
    assert result["organ_counts"] == design.traits.organ_counts
    assert result["descriptor"] == [list(p) for p in design.descriptor]
    assert result == pickle.loads(pickle.dumps(result))
    json.dumps(result)  # plain data, as the database stores it
    again = evaluate(genome.to_json(), method=method, duration=2.0, seed=1, params=params)
    assert again["fitness"] == result["fitness"]


def test_non_viable_design_is_not_simulated():
    result = evaluate(_genome(False).to_json(), method="mehk", duration=1200.0, seed=0)
    assert result["status"] == "non-viable" and result["fitness"] is None
    assert result["sim_time_s"] == 0.0 and result["summary"]["reason"]
    assert result["voxel_count"] > 0


@pytest.mark.parametrize(("genome_json", "method", "error"), [
    ("{not json", "mehk", "FormatError"),
    (None, "sideways", "unknown method"),
])
def test_errors_become_failed(genome_json, method, error):
    text = genome_json if genome_json is not None else _genome(True).to_json()
    result = evaluate(text, method=method, duration=2.0, seed=0)
    assert result["status"] == "failed" and result["fitness"] == 0.0
    assert error in result["error"]


def test_episode_seed_depends_on_run_seed_and_id_only():
    assert episode_seed(3, 10) == episode_seed(3, 10)
    assert len({episode_seed(s, i) for s in range(3) for i in range(50)}) == 150


def test_controller_params_are_the_runs_weight_and_bias():
    """mefc-are's runs share one (weight, bias) per run seed, in ARE's range; the other
    methods draw nothing; evaluate refuses the wrong params."""
    assert controller_params("mehk", 3) is None and controller_params("mefc", 3) is None
    params = {seed: controller_params("mefc-are", seed) for seed in range(30)}
    assert params[3] == controller_params("mefc-are", 3)
    assert len({tuple(p) for p in params.values()}) == 30
    assert all(len(p) == 2 and max(map(abs, p)) <= 0.2 for p in params.values())
    with pytest.raises(ValueError, match="unknown method"):
        controller_params("mefx", 3)
    genome = _genome(True).to_json()
    missing = evaluate(genome, method="mefc-are", duration=2.0, seed=0)
    extra = evaluate(genome, method="mefc", duration=2.0, seed=0, params=params[3])
    assert missing["status"] == extra["status"] == "failed"
    assert "controller_params" in missing["error"] and "None" in extra["error"]
