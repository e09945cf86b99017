"""What a training's worker runs: one episode under an Elman controller, never an
exception, the scene built once per process."""

import json

import numpy as np
import pytest

from are_evo.downstream._train_evaluation import _scene, controller_size, evaluate_controller

# columns that depend on timing or the machine
TIMED = {"wall_time_s", "worker"}


def test_the_worker_runs_one_episode_and_caches_the_scene(design_json):
    n_in, n_out, n_params = controller_size(design_json, "locomotion")
    assert (n_in, n_out, n_params) == (4, 4, 6 * (4 + 6 + 1) + 4 * 7)
    params = np.random.default_rng(0).uniform(-1, 1, n_params).tolist()
    hits = _scene.cache_info().hits
    a = evaluate_controller(design_json, params, task="locomotion", duration=2.0, seed=3)
    b = evaluate_controller(design_json, params, task="locomotion", duration=2.0, seed=3)
    assert _scene.cache_info().hits >= hits + 2  # built by controller_size, reused since
    assert a["status"] == "ok" and a["error"] == "" and 0.0 <= a["score"] <= 1.0
    assert {k: v for k, v in a.items() if k not in TIMED} == \
        {k: v for k, v in b.items() if k not in TIMED}
    assert len(a["behaviour"]) == 2 and all(0.0 <= v <= 1.0 for v in a["behaviour"])
    assert a["sim_time_s"] == pytest.approx(2.0) and a["wall_time_s"] > 0
    json.dumps(a)  # plain data


@pytest.mark.parametrize(("design", "params", "task"), [
    ("not json", [0.0] * 94, "locomotion"), (None, [0.0] * 3, "locomotion"),
    (None, [0.0] * 94, "nowhere")])
def test_the_worker_never_raises(design_json, design, params, task):
    result = evaluate_controller(design or design_json, params, task=task, duration=1.0,
                                 seed=0)
    assert result["status"] == "failed" and result["score"] == 0.0
    assert result["behaviour"] is None and result["error"]


def test_a_robot_without_motors_cannot_train(bare_design_json):
    with pytest.raises(ValueError, match="outputs"):
        controller_size(bare_design_json, "locomotion")
