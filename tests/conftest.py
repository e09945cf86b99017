"""Suite-wide setup: choose MuJoCo's headless offscreen rendering (MUJOCO_GL=egl without a
display, :mod:`are_design.offscreen`) before any test imports MuJoCo."""

import json
import subprocess
import sys

import pytest

import are_design.offscreen  # noqa: F401


@pytest.fixture
def loaded_after():
    """``loaded_after(code, names)``: run ``code`` in a fresh interpreter and give the
    modules among ``names`` it left loaded (what an import or a reading pulls in)."""
    def loaded(code: str, names: tuple[str, ...]) -> list[str]:
        probe = (f"{code}\nimport json, sys\n"
                 f"print(json.dumps([m for m in {names!r} if m in sys.modules]))\n")
        done = subprocess.run([sys.executable, "-c", probe], capture_output=True,
                              text=True, timeout=120, check=True)
        return json.loads(done.stdout.splitlines()[-1])

    return loaded
