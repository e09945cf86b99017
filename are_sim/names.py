"""The names of the shipped tasks, controllers and controller profiles, without the
simulator: what help texts and the checks of a name need (``are sim --help`` loads no
MuJoCo). :data:`are_sim.TASKS` and :data:`are_sim.PROFILES` hold these names in this order
(``tests/are_sim/test_package.py``); :data:`are_sim.CONTROLLERS` and
:data:`are_sim.DEFAULT_PROFILE` are the ones here."""

from __future__ import annotations

__all__ = ["CONTROLLER_NAMES", "DEFAULT_PROFILE", "PROFILE_NAMES", "TASK_NAMES"]

TASK_NAMES = ("explore", "locomotion", "rough", "hill", "push")
"""The shipped tasks (:data:`are_sim.tasks.TASKS`), the paper's exploration first."""
CONTROLLER_NAMES = ("hk", "fixed", "fixed-are", "elman")
"""Controller names of :func:`are_sim.episode.make_controller` and ``run_episode``."""
PROFILE_NAMES = ("toolkit", "are")
"""The controller profiles (:data:`are_sim.profiles.PROFILES`)."""
DEFAULT_PROFILE = "toolkit"
"""The profile an episode uses unless told otherwise."""
