"""Add your own task (an arena and a score) and evolve robots for it.

    python examples/08_custom_task.py [--budget 40] [--population 8] [--duration 120]
        [-o DIR]

A task is made of separate pieces (are_sim/tasks.py): an arena that builds itself into
the robot's MuJoCo model (are_sim/arenas.py), a start pose, a duration and a scorer that
turns the recorded trajectory into a score in [0, 1]. Here: a 2 x 2 m arena split by a
wall with a gap in the middle, and a score for getting close to a goal on the far side
of the wall (1 - closest distance / starting distance).

Evolution takes the task by name: ``RunConfig(task="08_custom_task:goal_task")`` here,
``are evolve RUN_DIR --task my_package.my_tasks:goal_task`` on the command line. The
name is "module:factory", and every worker process imports the module (this folder is
on the workers' import path because this script runs from it; elsewhere, install your
module or put it on PYTHONPATH). The run goes to DIR/run/run.db like any other run
(example 04's evolve(), resumable); this script then replays the best design to draw its
path (DIR/best_path.png) and writes its genome (DIR/best_genome.json).
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from matplotlib.figure import Figure

from are_design import Genome, build, decode
from are_evo.evolution import RunConfig, RunDatabase, episode_seed
from are_evo.executors import make_executor
from are_sim import Task, Trajectory, draw_top, run_episode  # draw_top: any task's arena
from are_sim.arenas import WALL_THICKNESS, Arena, Extent, Wall  # not re-exported by are_sim
from exports.files import write_text_atomic

local = importlib.import_module("04_local_experiment")  # its evolve(): run or resume


@dataclass(frozen=True, kw_only=True)
class SplitArena(Arena):
    """A walled square of side ``size`` (m), centred on the origin, split along x = 0 by
    a wall with a ``gap`` (m) in its middle."""

    size: float = 2.0
    gap: float = 0.5

    @property
    def extent(self) -> Extent:
        half = self.size / 2
        return Extent(-half, half, -half, half)

    def walls(self) -> tuple[Wall, ...]:
        half, t, side = self.size / 2, WALL_THICKNESS, self.size + 2 * WALL_THICKNESS
        piece = (self.size - self.gap) / 2
        # names: arena_wall_* for the outer walls, arena_obstacle_* for the rest
        return (Wall("arena_wall_east", (half + t / 2, 0.0), side, math.pi / 2),
                Wall("arena_wall_north", (0.0, half + t / 2), side, 0.0),
                Wall("arena_wall_west", (-half - t / 2, 0.0), side, math.pi / 2),
                Wall("arena_wall_south", (0.0, -half - t / 2), side, 0.0),
                Wall("arena_obstacle_0", (0.0, half - piece / 2), piece, math.pi / 2),
                Wall("arena_obstacle_1", (0.0, -half + piece / 2), piece, math.pi / 2))


@dataclass(frozen=True, kw_only=True)
class ReachGoal:
    """Score: 1 - (closest distance of the base to ``goal``) / (its starting distance)."""

    goal: tuple[float, float] = (0.6, 0.0)
    tracked: ClassVar[tuple[str, ...]] = ()  # no body besides the robot's base

    def __call__(self, trajectory: Trajectory, extent: Extent) -> tuple[float, dict[str, Any]]:
        distance = np.linalg.norm(trajectory.base[:, :2] - np.asarray(self.goal), axis=1)
        return 1.0 - distance.min() / distance[0], {"closest_m": float(distance.min())}


def goal_task(*, duration: float = 120.0) -> Task:
    """The task: start 0.6 m left of the wall facing +x, the goal 0.6 m right of it.

    The factory evolution calls by name (``08_custom_task:goal_task``): keywords only,
    with defaults, as the shipped factories of ``are_sim.tasks``.
    """
    return Task(name="goal", arena=SplitArena(), start=(-0.6, 0.0), yaw=0.0,
                duration=duration, scorer=ReachGoal())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=40,
                        help="counted evaluations (default 40)")
    parser.add_argument("--population", type=int, default=8, help="population (default 8)")
    parser.add_argument("--duration", type=float, default=120.0,
                        help="simulated seconds per episode (default 120)")
    parser.add_argument("--seed", type=int, default=0, help="the run's seed (default 0)")
    parser.add_argument("-o", "--output", type=Path, default=Path("08_custom_task"),
                        help="output directory (default ./08_custom_task)")
    parser.add_argument("--workers", type=int, help="evaluations at once (default: per core)")
    parser.add_argument("--quick", action="store_true",
                        help="3 evaluations of 3 s, population 2")
    args = parser.parse_args(argv)
    budget, population, duration = (3, 2, 3.0) if args.quick else (
        args.budget, args.population, args.duration)

    config = RunConfig(method="mehk", budget=budget, population=population,
                       duration=duration, seed=args.seed, task="08_custom_task:goal_task")
    run_dir = args.output / "run"
    with make_executor("process", args.workers) as executor:
        local.run(run_dir, config, executor)
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        (row,) = database.best(1)
        genome = database.genomes([row.id])[row.id]
    task = goal_task(duration=duration)
    replay = run_episode(build(decode(genome)), task, "hk", duration,
                         seed=episode_seed(args.seed, row.id), keep_trajectory=True)
    print(f"best: design {row.id}, score {row.fitness:.4f} in the run, "
          f"{replay.score:.4f} replayed; closest {replay.summary['closest_m']:.3f} m")
    save_best(args.output, genome, task, replay.trajectory, row.id, replay.score)
    return 0


def save_best(out: Path, genome: Genome, task: Task, trajectory: Trajectory | None,
              design_id: int, score: float) -> None:
    """Write the best genome and a picture of its path from above."""
    genome_file = write_text_atomic(out / "best_genome.json", genome.to_json())
    figure = Figure(figsize=(6.5, 6.0), layout="constrained")
    ax = figure.subplots()
    draw_top(ax, task)
    ax.plot(*task.scorer.goal, "*", color="gold", ms=16, mec="k", label="goal")
    if trajectory is not None:
        ax.plot(trajectory.base[:, 0], trajectory.base[:, 1], color="crimson", lw=1.5,
                label="best robot's path")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"goal task, best design {design_id}: score {score:.3f}", fontsize=10)
    picture = out / "best_path.png"
    figure.savefig(picture, dpi=110)
    print(f"wrote {genome_file} and {picture}")


if __name__ == "__main__":
    sys.exit(main())
