"""Suite-wide setup: choose MuJoCo's headless offscreen rendering (MUJOCO_GL=egl without a
display, :mod:`are_design.offscreen`) before any test imports MuJoCo."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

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


CHROMIUM_FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu",
                  "--enable-unsafe-swiftshader", "--hide-scrollbars",
                  "--host-resolver-rules=MAP * ~NOTFOUND", "--virtual-time-budget=10000")
"""Headless Chromium with software WebGL (``--enable-unsafe-swiftshader``: the automatic
fallback to it is deprecated) and no name resolution, so no network."""


@pytest.fixture
def chromium(tmp_path):
    """``chromium(page, *args)``: load the HTML file ``page`` in headless Chromium
    (:data:`CHROMIUM_FLAGS` and ``args``, a fresh profile) and give its standard output
    (``--dump-dom``: the page once its scripts ran). Skips where no chromium is on PATH,
    except in CI (``.ci/run`` installs Debian's chromium), where that fails."""
    program = shutil.which("chromium") or shutil.which("chromium-browser")
    if program is None:
        if os.environ.get("CI"):
            pytest.fail("no chromium on PATH in CI (.ci/run installs it)")
        pytest.skip("no chromium on PATH (.ci/run installs Debian's chromium; "
                    "apt-get install chromium)")

    def run(page: Path, *args: str) -> str:
        done = subprocess.run([program, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path}/chromium",
                               *args, Path(page).absolute().as_uri()], capture_output=True,
                              text=True, timeout=120, check=True)
        return done.stdout

    return run
