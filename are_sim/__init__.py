"""MuJoCo simulation of ARE robots: scenes (arena + robot), tasks, controllers, episodes.

The robot's MuJoCo model comes from :func:`are_design.mjspec.robot_mjspec`, the builder
the MJCF export uses, so what is simulated is what is exported and printed. Importing
the package registers the Gymnasium environments of :data:`GYM_ENV_IDS` where gymnasium
is installed, and loads nothing else: every public name is imported on first use (its
module in :data:`_LAZY`), so that ``are sim --help`` loads no MuJoCo and evaluation workers
no matplotlib. The first module that loads MuJoCo sends its warnings to logging
(:mod:`are_sim.mujoco_log`).
"""

from typing import TYPE_CHECKING

import are_design.offscreen  # noqa: F401  (first: EGL where there is no display, before MuJoCo)

if TYPE_CHECKING:
    from are_sim.episode import (
        CONTROLLERS,
        EpisodeResult,
        EpisodeSim,
        make_controller,
        run_episode,
    )
    from are_sim.explorer import ScriptedExplorer
    from are_sim.gym_env import RobotTaskEnv
    from are_sim.pictures import draw, draw_top, draw_trajectory
    from are_sim.profiles import DEFAULT_PROFILE, PROFILES, Embodiment, Profile, get_profile
    from are_sim.render import LiveViewer, RenderError, VideoRecorder, ViewerClosed
    from are_sim.scene import RobotIO, Scene, build_scene
    from are_sim.tasks import TASKS, Task, TaskScore, Trajectory, arena_extent, get_task

__all__ = [
    "CONTROLLERS",
    "DEFAULT_PROFILE",
    "GYM_ENV_IDS",
    "PROFILES",
    "TASKS",
    "Embodiment",
    "EpisodeResult",
    "EpisodeSim",
    "LiveViewer",
    "Profile",
    "RenderError",
    "RobotIO",
    "RobotTaskEnv",
    "Scene",
    "ScriptedExplorer",
    "Task",
    "TaskScore",
    "Trajectory",
    "VideoRecorder",
    "ViewerClosed",
    "arena_extent",
    "build_scene",
    "draw",
    "draw_top",
    "draw_trajectory",
    "get_profile",
    "get_task",
    "make_controller",
    "register_gym_envs",
    "run_episode",
]

GYM_ENV_IDS = {
    "are/Locomotion-v0": "locomotion",
    "are/Rough-v0": "rough",
    "are/Hill-v0": "hill",
    "are/Push-v0": "push",
    "are/Explore-v0": "explore",
}
"""Gymnasium id -> task of :class:`are_sim.gym_env.RobotTaskEnv`
(``gymnasium.make(id, robot=...)``)."""


def register_gym_envs() -> bool:
    """Register the environments of :data:`GYM_ENV_IDS` with gymnasium (done on import).

    Ids already registered are left as they are. gymnasium is imported only here, and
    :mod:`are_sim.gym_env` only when an environment is made.

    Returns:
        True, or False when gymnasium is not installed (nothing is registered).
    """
    try:
        import gymnasium
    except ImportError:
        return False
    for env_id, task in GYM_ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point="are_sim.gym_env:RobotTaskEnv",
                               kwargs={"task": task})
    return True


_LAZY = {name: module for module, names in (
    ("are_sim.episode", "CONTROLLERS EpisodeResult EpisodeSim make_controller run_episode"),
    ("are_sim.explorer", "ScriptedExplorer"),
    ("are_sim.profiles", "DEFAULT_PROFILE PROFILES Embodiment Profile get_profile"),
    ("are_sim.scene", "RobotIO Scene build_scene"),
    ("are_sim.tasks", "TASKS Task TaskScore Trajectory arena_extent get_task"),
    ("are_sim.gym_env", "RobotTaskEnv"),
    ("are_sim.render", "RenderError VideoRecorder LiveViewer ViewerClosed"),
    ("are_sim.pictures", "draw draw_top draw_trajectory"),
) for name in names.split()}
"""Public name -> the module it is imported from on first use: importing ``are_sim`` loads
no MuJoCo (``are sim --help`` does not simulate)."""


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'are_sim' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


register_gym_envs()
