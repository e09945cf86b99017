"""The scripted explorer: it drives the wheels it has, turns, and repeats with its seed."""

from __future__ import annotations

import numpy as np
import pytest

from are_design import build, reference_design
from are_sim import build_scene, get_task, run_episode
from are_sim.explorer import ScriptedExplorer


def scripted(name: str, seed: int, duration: float = 60.0):
    task = get_task("explore")
    scene = build_scene(build(reference_design(name)), task)
    explorer = ScriptedExplorer(scene, rng=np.random.default_rng(seed))
    result = run_episode(scene, task, explorer, duration, seed=seed,
                         on_control_step=explorer.observe, keep_trajectory=True)
    return explorer, result


def test_a_differential_car_drives_along_its_wheels_and_turns_in_place() -> None:
    explorer, result = scripted("car", 0)
    assert np.allclose(np.abs(explorer.direction), [1.0, 0.0])  # the axles are along y
    # the two wheels face opposite ways: forward spins them opposite, turning alike
    assert explorer.forward.tolist() in ([1.0, -1.0], [-1.0, 1.0])
    assert np.allclose(np.abs(explorer.turn), 1.0) and explorer.turn[0] == explorer.turn[1]
    path = np.linalg.norm(np.diff(result.trajectory.base[:, :2], axis=0), axis=1).sum()
    assert result.status == "ok" and path > 3.0  # of at most 0.18 m/s x 60 s, with turns


def test_a_car_in_the_open_keeps_driving() -> None:
    # its speed is read in the base's frame: the car's principal axes of inertia are not
    # the base's axes, and read in them its forward speed was 0 and it "reversed" at 1 s
    task = get_task("explore")
    scene = build_scene(build(reference_design("car")), task)
    explorer = ScriptedExplorer(scene, rng=np.random.default_rng(0))
    modes: list[str] = []

    def observe(model, data) -> None:
        explorer.observe(model, data)
        modes.append(explorer.mode)

    run_episode(scene, task, explorer, 4.0, seed=0, on_control_step=observe)
    assert modes == ["drive"] * len(modes) and len(modes) == 40


def test_the_same_seed_gives_the_same_exploration() -> None:
    assert scripted("four_wheeler", 4, 30.0)[1].summary == \
        scripted("four_wheeler", 4, 30.0)[1].summary


def test_a_walker_gets_a_gait_and_no_wheel_commands() -> None:
    explorer, result = scripted("walker", 0, 10.0)
    assert explorer.forward.size == 0 and result.status == "ok"
    out = explorer.step(np.zeros(8))
    assert out.shape == (8,) and np.all(np.abs(out) <= 0.8)


def test_the_explorer_wants_a_generator() -> None:
    task = get_task("explore")
    scene = build_scene(build(reference_design("car")), task)
    with pytest.raises(TypeError, match="default_rng"):
        ScriptedExplorer(scene, rng=0)
