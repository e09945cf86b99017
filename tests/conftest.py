"""Suite-wide setup: choose MuJoCo's headless offscreen rendering (MUJOCO_GL=egl without a
display, :mod:`are_design.offscreen`) before any test imports MuJoCo."""

import are_design.offscreen  # noqa: F401
