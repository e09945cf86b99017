"""The episode runner on real robots."""

import numpy as np
import pytest

from are_design import Design, Genome, build, decode
from are_design.grid import BASE_RING, HEAD_COLUMN, N
from are_design.organs import make_organ
from are_sim.episode import run_episode
from are_sim.scene import SIM_TIMESTEP
from are_sim.tasks import get_task

S = 0.0198


def four_wheeler() -> Design:
    """A two-layer slab around the head with a wheel at each corner of the +-x faces."""
    voxels = np.zeros((N, N, N), dtype=bool)
    voxels[2:9, 2:9, 0:2] = True
    voxels &= ~HEAD_COLUMN
    voxels |= BASE_RING
    organs = tuple(make_organ("wheel", (sx * 3, sy * 3, -4), (sx, 0), S)
                   for sx in (1, -1) for sy in (1, -1))
    return Design(voxels, organs, (), S, True, "", {})


class Still:
    """A controller that commands nothing: every motor output is 0."""

    def __init__(self, n_outputs: int) -> None:
        self.n = n_outputs

    def reset(self) -> None:
        pass

    def step(self, inputs: np.ndarray) -> np.ndarray:
        return np.zeros(self.n)


@pytest.fixture(scope="module")
def wheeler():
    return build(four_wheeler())


@pytest.mark.slow
def test_homeokinesis_makes_a_four_wheeler_explore(wheeler):
    task = get_task("explore")
    moving = run_episode(wheeler, task, "hk", 300.0, seed=1)
    still = run_episode(wheeler, task, Still(4), 300.0, seed=1)
    assert moving.status == still.status == "ok"
    # the start is the corner of four cells: a still robot's jitter visits those four
    assert still.summary["cells_visited"] <= 4
    assert moving.summary["cells_visited"] >= 2 * still.summary["cells_visited"]
    assert moving.score > still.score


def test_same_seed_same_episode(wheeler):
    task = get_task("explore")
    a = run_episode(wheeler, task, "hk", 20.0, seed=3)
    b = run_episode(wheeler, task, "hk", 20.0, seed=3)
    assert a.score == b.score and a.summary == b.summary
    assert a.control_steps == 200 and a.sim_time_s == pytest.approx(20.0)
    assert a.physics_steps == 200 * round(0.1 / SIM_TIMESTEP)


@pytest.mark.parametrize("controller", ["hk", "fixed", "elman"])
@pytest.mark.parametrize("task", ["explore", "locomotion", "rough", "hill", "push"])
def test_every_task_and_controller_runs(task, controller):
    design = decode(Genome.random(np.random.default_rng(3)))
    result = run_episode(build(design), get_task(task), controller, 5.0, seed=0)
    assert result.status == "ok", result.error
    assert 0.0 <= result.score <= 1.0


def test_a_simulation_that_blows_up_is_unstable_not_an_exception(wheeler):
    result = run_episode(wheeler, get_task("explore"), "hk", 10.0, seed=0, timestep=0.1)
    assert result.status in ("ok", "unstable")
    if result.status == "unstable":
        assert result.score == 0.0
