"""Train a policy for one ARE task with Stable-Baselines3 PPO, and score it (docs/rl.md).

    pip install ".[rl]"                      # stable-baselines3 and torch
    are random --seed 0 -o genome.json
    python benchmarks/train_sb3.py genome.json --task locomotion --timesteps 20000

The policy is trained on short episodes (``--train-duration``) and scored, as NCMA-ES
scores an Elman network, on one episode of the task's full duration: the return of an
``are/...-v0`` episode is the task's score.
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

import are_sim  # registers the are/...-v0 environments


def episode_score(env_id: str, robot: str, policy, *, seed: int) -> tuple[float, str]:
    """Run one full-length episode with ``policy(obs) -> action``: its return and status."""
    env = gymnasium.make(env_id, robot=robot, score_every=10)
    obs, _ = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total, done = total + reward, terminated or truncated
    env.close()
    return total, info["status"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robot", help="genome or design JSON file")
    parser.add_argument("--task", default="locomotion", choices=sorted(are_sim.TASKS))
    parser.add_argument("--timesteps", type=int, default=20_000, help="PPO's budget")
    parser.add_argument("--train-duration", type=float, default=20.0,
                        help="training episode length, simulated s")
    parser.add_argument("--envs", type=int, default=2, help="environments stepped together")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    env_id = next(k for k, v in are_sim.GYM_ENV_IDS.items() if v == args.task)
    venv = make_vec_env(env_id, n_envs=args.envs, seed=args.seed,
                        env_kwargs={"robot": args.robot, "duration": args.train_duration})
    model = PPO("MlpPolicy", venv, n_steps=512, batch_size=128, seed=args.seed, verbose=0)
    print(f"{env_id}: {venv.observation_space.shape[0]} inputs, "
          f"{venv.action_space.shape[0]} motors; PPO for {args.timesteps} steps "
          f"({args.envs} envs, {args.train_duration:g} s episodes)", flush=True)
    started = time.perf_counter()
    model.learn(total_timesteps=args.timesteps)
    took = time.perf_counter() - started
    print(f"trained in {took:.1f} s ({model.num_timesteps / took:.0f} env steps/s with "
          "the updates)")
    rng = np.random.default_rng(args.seed)
    shape = venv.action_space.shape
    for name, policy in (("random actions", lambda obs: rng.uniform(-1, 1, shape)),
                         ("PPO policy", lambda obs: model.predict(obs, deterministic=True)[0])):
        score, status = episode_score(env_id, args.robot, policy, seed=args.seed)
        print(f"{name:15s} score {score:.4f} ({status}) over the task's full episode")


if __name__ == "__main__":
    main()
