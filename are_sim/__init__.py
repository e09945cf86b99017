"""MuJoCo simulation of ARE robots: scenes (arena + robot), tasks, controllers, episodes.

The robot's MuJoCo model comes from :func:`are_design.mjspec.robot_mjspec`, the builder
the MJCF export uses, so what is simulated is what is exported and printed. Importing
the package registers the Gymnasium environments of :data:`GYM_ENV_IDS` where gymnasium
is installed. ``RobotTaskEnv`` (:mod:`are_sim.gym_env`), the video recorder and the live
viewer (:mod:`are_sim.render`) and the pictures (:mod:`are_sim.pictures`, matplotlib) are
imported on first use, so that evaluation workers load neither gymnasium nor matplotlib.
"""

import logging

import are_design.offscreen  # noqa: F401  (first: EGL where there is no display, before MuJoCo)
from are_sim.episode import CONTROLLERS, EpisodeResult, EpisodeSim, make_controller, run_episode
from are_sim.explorer import ScriptedExplorer
from are_sim.profiles import DEFAULT_PROFILE, PROFILES, Embodiment, Profile, get_profile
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


_LAZY = {"RobotTaskEnv": "are_sim.gym_env", "RenderError": "are_sim.render",
         "VideoRecorder": "are_sim.render", "LiveViewer": "are_sim.render",
         "ViewerClosed": "are_sim.render", "draw": "are_sim.pictures",
         "draw_top": "are_sim.pictures", "draw_trajectory": "are_sim.pictures"}
"""Public name -> the module it is imported from on first use."""


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'are_sim' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def _log_mujoco_warning(message: str) -> None:
    logging.getLogger("are_sim.mujoco").info("%s", message)


def _route_mujoco_warnings() -> None:
    """Send MuJoCo's warnings to Python's logging (logger ``are_sim.mujoco``).

    MuJoCo's own handler prints each warning and appends it to MUJOCO_LOG.TXT in the
    working directory; an episode reads the warning counters itself (status
    ``unstable``), so the message only reaches a user who asks for it (level INFO).
    """
    import mujoco

    mujoco.set_mju_user_warning(_log_mujoco_warning)


_route_mujoco_warnings()
register_gym_envs()
