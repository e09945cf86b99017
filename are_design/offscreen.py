"""MuJoCo's OpenGL backend where there is no display: EGL, chosen before MuJoCo is imported.

MuJoCo reads the environment variable ``MUJOCO_GL`` once, when it is first imported, to
pick the OpenGL backend its renderer (``mujoco.Renderer``: ``are sim --video``, the
Gymnasium environments' ``rgb_array``) will use. Without a display (no ``DISPLAY``: a
server, CI, an evaluation worker) its default, GLFW, cannot open a window, so importing
this module sets ``MUJOCO_GL=egl``: offscreen rendering with Mesa's EGL (Debian
``libegl1 libegl-mesa0 libgl1-mesa-dri``; no GPU needed). A ``MUJOCO_GL`` already set
(``egl``, ``osmesa``, ``glfw``) or a display is left alone.

Importing it is its only effect, and it must come before the first ``import mujoco`` of
the process: ``are_sim`` and ``exports`` import it first thing in their ``__init__``
(``exports`` renders nothing, but it imports MuJoCo to check the files it writes, which
would fix the backend before ``are_sim`` could choose it), and so does the test suite's
``tests/conftest.py``. ``are_design`` itself never imports MuJoCo except through
:mod:`are_design.mjspec`, which does not choose a backend.
"""

from __future__ import annotations

import os
from collections.abc import MutableMapping

DEFAULT_BACKEND = "egl"
"""The ``MUJOCO_GL`` value chosen where there is no display and none is set."""


def choose_backend(environ: MutableMapping[str, str] = os.environ) -> str | None:
    """Set ``MUJOCO_GL`` to :data:`DEFAULT_BACKEND` when it is unset and there is no display.

    Args:
        environ: the environment to read and change (the process' own by default).

    Returns:
        the backend now in ``environ["MUJOCO_GL"]``, or None where it is unset because a
        display (``DISPLAY``) is there for MuJoCo's default.
    """
    if "MUJOCO_GL" not in environ and not environ.get("DISPLAY"):
        environ["MUJOCO_GL"] = DEFAULT_BACKEND
    return environ.get("MUJOCO_GL")


choose_backend()
