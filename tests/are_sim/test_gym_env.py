"""The Gymnasium environments: the API checks, and the same episodes as run_episode."""

import json
import re
import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import are_sim
from are_design import Design, Genome, build, decode, random_genome
from are_design.grid import BASE_RING, HEAD_COLUMN, N
from are_sim import get_task, run_episode
from are_sim.controllers import Elman
from are_sim.gym_env import OBSERVATION_BOUND, RobotTaskEnv
from are_sim.render import RenderError

TASKS = ("locomotion", "rough", "hill", "push", "explore")
DURATION = 3.0


@pytest.fixture(scope="module")
def genome() -> Genome:
    """A viable robot with a wheel, a limb and three sensors: every kind of input."""
    return random_genome(np.random.default_rng(0))


@pytest.fixture(scope="module")
def robot(genome):
    return build(decode(genome))


def elman_for(env: RobotTaskEnv, seed: int) -> Elman:
    io = env.scene.io
    params = np.random.default_rng(seed).uniform(-1, 1, Elman.n_params(io.n_inputs,
                                                                       io.n_outputs))
    return Elman(io.n_inputs, io.n_outputs, params)


def drive(env, policy, seed: int) -> tuple[float, int, dict]:
    """Run one episode with ``policy(obs) -> action``: its return, steps and last info."""
    obs, info = env.reset(seed=seed)
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        assert env.observation_space.contains(obs)
        total, steps = total + reward, steps + 1
        if terminated or truncated:
            return total, steps, info


def test_every_id_is_registered_for_its_task():
    assert set(are_sim.GYM_ENV_IDS) == {"are/Locomotion-v0", "are/Rough-v0", "are/Hill-v0",
                                        "are/Push-v0", "are/Explore-v0"}
    for env_id, task in are_sim.GYM_ENV_IDS.items():
        assert gymnasium.spec(env_id).kwargs == {"task": task}
    assert are_sim.RobotTaskEnv is RobotTaskEnv


@pytest.mark.parametrize("task", TASKS)
def test_gymnasium_env_checker_passes(robot, task):
    env_id = next(k for k, v in are_sim.GYM_ENV_IDS.items() if v == task)
    env = gymnasium.make(env_id, robot=robot, duration=1.0, score_every=3)
    assert env.unwrapped.task.name == task
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # gymnasium's warnings fail the test too
        check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("task", TASKS)
def test_the_return_of_an_elman_episode_is_run_episodes_score(robot, task):
    env = RobotTaskEnv(robot, task, duration=DURATION)
    net = elman_for(env, 1)
    total, steps, info = drive(env, net.step, seed=5)
    ref = run_episode(robot, get_task(task), "elman", DURATION, seed=5, params=net.params)
    assert ref.status == info["status"] == "ok"
    assert steps == ref.control_steps == round(DURATION / 0.1)
    assert info["time"] == pytest.approx(ref.sim_time_s)
    assert total == pytest.approx(ref.score, abs=1e-9)
    assert info["score"] == ref.score and info["summary"] == ref.summary


def test_a_profile_gives_the_policy_that_profile_s_inputs(robot):
    """profile="are": ARE's inputs (distances, no IR, ARE's order), and the return is
    run_episode's score under the same profile."""
    from are_sim.profiles import get_profile

    env = RobotTaskEnv(robot, "locomotion", duration=DURATION, profile="are")
    assert env.embodiment == get_profile("are").embodiment_for("policy")
    assert env.embodiment != RobotTaskEnv(robot, "locomotion").embodiment
    n_in, n_out = env.observation_space.shape[0], env.action_space.shape[0]
    assert n_in < env.scene.io.n_inputs  # no IR bits
    net = Elman(n_in, n_out, np.random.default_rng(2).uniform(-1, 1, Elman.n_params(n_in,
                                                                                 n_out)))
    total, _, info = drive(env, net.step, seed=7)
    ref = run_episode(robot, get_task("locomotion"), "elman", DURATION, seed=7,
                      params=net.params, profile="are")
    assert total == pytest.approx(ref.score, abs=1e-9) and info["score"] == ref.score
    with pytest.raises(ValueError, match="unknown profile 'paper'"):
        RobotTaskEnv(robot, "locomotion", profile="paper")


class Linear:
    """A controller object for run_episode (its limb outputs are positions)."""

    def __init__(self, weights: np.ndarray) -> None:
        self.w = weights

    def reset(self) -> None:
        pass

    def step(self, inputs: np.ndarray) -> np.ndarray:
        return np.tanh(self.w @ inputs)


def test_position_joints_run_as_a_controller_object_does(robot):
    env = RobotTaskEnv(robot, "hill", duration=DURATION, joints="position")
    io = env.scene.io
    policy = Linear(np.random.default_rng(2).uniform(-1, 1, (io.n_outputs, io.n_inputs)))
    total, _, info = drive(env, policy.step, seed=9)
    ref = run_episode(robot, get_task("hill"), policy, DURATION, seed=9)
    assert total == pytest.approx(ref.score, abs=1e-9)
    assert info["summary"] == ref.summary
    # the other joint mapping moves the limb differently
    other, _, _ = drive(RobotTaskEnv(robot, "hill", duration=DURATION), policy.step, seed=9)
    assert other != total


def test_rewards_are_the_score_increments_and_the_seed_fixes_the_episode(robot):
    env = RobotTaskEnv(robot, "explore", duration=2.0)
    first, _ = env.reset(seed=3)
    again, _ = env.reset(seed=3)
    assert np.array_equal(first, again)
    other, _ = env.reset(seed=4)
    assert not np.array_equal(first, other)  # the noise comes from the seed
    assert np.abs(first).max() <= OBSERVATION_BOUND
    env.reset(seed=3)
    scores, rewards = [0.0], []
    action = np.full(env.action_space.shape, 0.8)
    for _ in range(20):
        _, reward, terminated, truncated, info = env.step(action)
        rewards.append(reward)
        scores.append(info["score"])
    assert truncated and not terminated
    assert rewards == pytest.approx(np.diff(scores), abs=1e-15)
    assert rewards[0] >= 1 / 64  # the start cell counts in the first reward
    with pytest.raises(RuntimeError, match="reset"):
        env.step(action)


def test_scoring_every_k_steps_gives_the_same_return(robot):
    rewards = {}
    for k in (1, 7):
        # through gymnasium's passive checker, whose warnings (e.g. two steps' infos
        # sharing an object) become errors
        env = gymnasium.make("are/Explore-v0", robot=robot, duration=2.0, score_every=k)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            env.reset(seed=1)
            steps = [env.step(np.full(env.action_space.shape, 0.5)) for _ in range(20)]
        rewards[k] = [step[1] for step in steps]
        assert ["summary" in step[4] for step in steps] == [
            (i + 1) % k == 0 or i == 19 for i in range(20)]
    assert sum(rewards[7]) == pytest.approx(sum(rewards[1]), abs=1e-12)
    scored = [i + 1 for i, r in enumerate(rewards[7]) if r != 0.0]
    assert set(scored) <= {7, 14, 20} and 7 in scored
    assert sum(rewards[7][:7]) == pytest.approx(sum(rewards[1][:7]), abs=1e-12)


def test_an_unstable_step_terminates_and_takes_the_score_back(robot, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its warning to MUJOCO_LOG.TXT here
    env = RobotTaskEnv(robot, "explore", duration=2.0)
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape)
    _, gained, _, _, _ = env.step(action)
    assert gained > 0.0
    env.data.qvel[:] = np.nan  # what a blown-up simulation leaves
    obs, reward, terminated, truncated, info = env.step(action)
    assert terminated and not truncated
    assert info["status"] == "unstable" and info["score"] == 0.0
    assert reward == -gained
    assert np.array_equal(obs, np.zeros(env.observation_space.shape))


def test_a_genome_or_design_file_is_a_robot(tmp_path, genome, robot):
    genome_path = tmp_path / "genome.json"
    genome_path.write_text(genome.to_json())
    design_path = tmp_path / "design.json"
    design_path.write_text(decode(genome).to_json())
    spaces = []
    for path in (genome_path, str(design_path)):
        env = gymnasium.make("are/Push-v0", robot=path, duration=1.0)
        spaces.append((env.observation_space.shape, env.action_space.shape))
    io = RobotTaskEnv(robot, "push", duration=1.0).scene.io
    assert spaces == [((io.n_inputs,), (io.n_outputs,))] * 2


def test_bad_inputs_are_value_errors_naming_them(tmp_path, robot):
    missing = tmp_path / "nope.json"
    with pytest.raises(ValueError, match=re.escape(f"{missing}: no such file")):
        RobotTaskEnv(missing, "locomotion")
    broken = tmp_path / "broken.json"
    broken.write_text(json.dumps({"format": "are-design", "version": 99}))
    with pytest.raises(ValueError, match=re.escape(f"{broken}: unsupported design version")):
        gymnasium.make("are/Locomotion-v0", robot=str(broken))
    with pytest.raises(ValueError, match="unknown task 'swim'"):
        RobotTaskEnv(robot, "swim")
    with pytest.raises(ValueError, match="duration"):
        RobotTaskEnv(robot, "hill", duration=0.01)
    with pytest.raises(ValueError, match="duration inf s is not a finite number"):
        RobotTaskEnv(robot, "hill", duration=float("inf"))
    with pytest.raises(ValueError, match="joints"):
        RobotTaskEnv(robot, "hill", joints="torque")
    with pytest.raises(ValueError, match="score_every"):
        RobotTaskEnv(robot, "hill", score_every=0)
    with pytest.raises(ValueError, match="render_mode"):
        RobotTaskEnv(robot, "hill", render_mode="human")
    with pytest.raises(ValueError, match=r"divide the control period: got 0\.03 and 0\.1"):
        RobotTaskEnv(robot, "hill", timestep=0.03)
    assert RobotTaskEnv(robot, "hill", timestep=0.01).scene.model.opt.timestep == 0.01
    env = RobotTaskEnv(robot, "hill", duration=1.0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(env.action_space.shape[0] + 1))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(env.action_space.shape, np.nan))


def test_a_robot_without_motors_has_nothing_to_control():
    voxels = np.zeros((N, N, N), dtype=bool)
    voxels[2:9, 2:9, 0:2] = True
    voxels = (voxels & ~HEAD_COLUMN) | BASE_RING
    bare = Design(voxels, (), (), 0.0198, True, "", {})
    with pytest.raises(ValueError, match="no motors"):
        RobotTaskEnv(bare, "locomotion")


def test_rgb_array_rendering_follows_the_robot(robot):
    env = RobotTaskEnv(robot, "push", duration=1.0, render_mode="rgb_array", width=96,
                       height=64)
    env.reset(seed=0)
    try:
        frame = env.render()
    except RenderError as exc:
        pytest.skip(str(exc))
    assert frame.shape == (64, 96, 3) and frame.dtype == np.uint8
    assert frame.std() > 0.0  # a picture, not a blank
    env.close()
    assert RobotTaskEnv(robot, "push", duration=1.0).render() is None


def test_importing_are_sim_without_gymnasium_registers_nothing():
    code = ("import sys; sys.modules['gymnasium'] = None; import are_sim; "
            "print(are_sim.register_gym_envs())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.strip() == "False"
