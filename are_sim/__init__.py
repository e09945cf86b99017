"""MuJoCo simulation of ARE robots: scenes (arena + robot), tasks, controllers, episodes.

The robot's MuJoCo model comes from :func:`are_design.mjspec.robot_mjspec`, the builder
the MJCF export uses, so what is simulated is what is exported and printed.
"""

from are_sim.episode import CONTROLLERS, EpisodeResult, make_controller, run_episode
from are_sim.scene import RobotIO, Scene, build_scene
from are_sim.tasks import TASKS, Task, TaskScore, Trajectory, arena_extent, get_task

__all__ = [
    "CONTROLLERS",
    "TASKS",
    "EpisodeResult",
    "RobotIO",
    "Scene",
    "Task",
    "TaskScore",
    "Trajectory",
    "arena_extent",
    "build_scene",
    "get_task",
    "make_controller",
    "run_episode",
]
