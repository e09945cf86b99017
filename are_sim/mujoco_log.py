"""MuJoCo's warnings sent to Python's logging (logger ``are_sim.mujoco``), installed when
this module is imported: by the modules of :mod:`are_sim` that load MuJoCo
(:mod:`~are_sim.arenas`, :mod:`~are_sim.scene`, :mod:`~are_sim.render`), before they
simulate anything. Importing ``are_sim`` alone loads no MuJoCo.

MuJoCo's own handler prints each warning and appends it to MUJOCO_LOG.TXT in the working
directory; an episode reads the warning counters itself (status ``unstable``), so the
message only reaches a user who asks for it (level INFO).
"""

from __future__ import annotations

import logging

import mujoco

__all__ = ["log_mujoco_warning"]


def log_mujoco_warning(message: str) -> None:
    """MuJoCo's warning handler: the message logged at INFO on ``are_sim.mujoco``.

    Args:
        message: MuJoCo's warning text.
    """
    logging.getLogger("are_sim.mujoco").info("%s", message)


mujoco.set_mju_user_warning(log_mujoco_warning)
