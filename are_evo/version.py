"""Which build of the toolkit is running: the installed distribution's version and, when
run from a git checkout, its commit; with the versions of the packages that decide a
run's numbers, every run and training database records them."""

from __future__ import annotations

import functools
import importlib.metadata
import platform
import subprocess
from pathlib import Path

DISTRIBUTION = "are-toolkit"


def version() -> str:
    """The installed distribution's version (``unknown`` when not installed)."""
    try:
        return importlib.metadata.version(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


@functools.cache
def commit() -> str | None:
    """The git commit of the checkout the toolkit runs from (``+`` when it has changes
    not committed), or None where it is not run from a checkout (an installed wheel)."""
    source = Path(__file__).resolve().parents[1]
    if not (source / ".git").exists():
        return None
    try:
        head = subprocess.run(["git", "-C", str(source), "rev-parse", "--short=12", "HEAD"],
                              capture_output=True, text=True, timeout=10, check=True)
        dirty = subprocess.run(["git", "-C", str(source), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+" if dirty.stdout.strip() else "")


def version_line() -> str:
    """``are-toolkit VERSION`` and, from a checkout, ``(commit C)``."""
    built = commit()
    return f"{DISTRIBUTION} {version()}" + (f" (commit {built})" if built else "")


def package_versions() -> dict[str, str]:
    """The versions that decide a run's numbers: Python, numpy, MuJoCo, the toolkit (and
    its git commit, when it runs from a checkout)."""
    import mujoco
    import numpy

    versions = {"python": platform.python_version(), "numpy": numpy.__version__,
                "mujoco": mujoco.__version__, "are-toolkit": version()}
    built = commit()
    return versions | ({"are-toolkit commit": built} if built else {})
