"""Suite-wide setup: import the toolkit's MuJoCo builder first, so that its choice of
headless offscreen rendering (MUJOCO_GL=egl without a display) precedes MuJoCo's import."""

import are_design.mjspec  # noqa: F401
