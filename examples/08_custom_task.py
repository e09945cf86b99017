"""Add your own task (an arena and a score) and evolve robots for it.

    python examples/08_custom_task.py [--budget 40] [--population 8] [--duration 120]
        [-o DIR]

A task is made of separate pieces (are_sim/tasks.py): an arena that builds itself into
the robot's MuJoCo model (are_sim/arenas.py), a start pose, a duration and a scorer that
turns the recorded trajectory into a score in [0, 1]. Here: a 2 x 2 m arena split by a
wall with a gap in the middle, and a score for getting close to a goal on the far side
of the wall (1 - closest distance / starting distance).

`are evolve` and are_evo.drive evaluate the exploration task only (RunConfig refuses
another), so this example writes the steady-state loop itself with are_evo.AME's
ask/tell and evaluates each design with are_sim.run_episode, one at a time, without a
run database. It writes the best genome to DIR/best_genome.json and its path to
DIR/best_path.png.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from matplotlib.figure import Figure

from are_design import build, decode
from are_evo import AME, episode_seed
from are_sim import Task, Trajectory, run_episode
from are_sim.arenas import WALL_THICKNESS, Arena, Extent, Wall  # not re-exported by are_sim
from are_sim.pictures import draw_top  # draw_trajectory knows only the shipped tasks
from exports.files import write_text_atomic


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


def goal_task(duration: float) -> Task:
    """The task: start 0.6 m left of the wall facing +x, the goal 0.6 m right of it."""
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
    parser.add_argument("--quick", action="store_true",
                        help="3 evaluations of 3 s, population 2")
    args = parser.parse_args(argv)
    budget, population, duration = (3, 2, 3.0) if args.quick else (
        args.budget, args.population, args.duration)

    task = goal_task(duration)
    ame = AME(np.random.default_rng(args.seed), population_size=population, budget=budget)
    best = None  # (fitness, candidate, trajectory)
    print(f"evolving for the goal task: budget {budget}, population {population}, "
          f"{duration:g} s episodes under homeokinesis")
    while not ame.done:
        candidate = ame.ask()
        design = decode(candidate.genome)
        if not design.viable:  # does not count; a new random genome takes its place
            ame.tell(candidate, {"status": "non-viable"})
            continue
        result = run_episode(build(design), task, "hk", duration,
                             seed=episode_seed(args.seed, candidate.id),
                             keep_trajectory=True)
        ame.tell(candidate, {"status": result.status, "fitness": result.score})
        if best is None or result.score > best[0]:
            best = (result.score, candidate, result.trajectory)
        print(f"  {ame.counted}/{budget}: design {candidate.id} score {result.score:.4f} "
              f"({result.status}), closest {result.summary.get('closest_m', math.nan):.3f} m",
              flush=True)

    score, candidate, trajectory = best
    genome_file = write_text_atomic(args.output / "best_genome.json",
                                    candidate.genome.to_json())
    figure = Figure(figsize=(6.5, 6.0), layout="constrained")
    ax = figure.subplots()
    draw_top(ax, task)
    ax.plot(*task.scorer.goal, "*", color="gold", ms=16, mec="k", label="goal")
    if trajectory is not None:
        ax.plot(trajectory.base[:, 0], trajectory.base[:, 1], color="crimson", lw=1.5,
                label="best robot's path")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"goal task, best design {candidate.id}: score {score:.3f}", fontsize=10)
    picture = args.output / "best_path.png"
    figure.savefig(picture, dpi=110)
    print(f"best: design {candidate.id}, score {score:.4f}; wrote {genome_file} and {picture}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
