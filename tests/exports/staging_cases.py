"""What a killed export leaves: shared by the tests of exports.files and exports.bundle."""

import os
import subprocess
import sys
from pathlib import Path


def killed_staging(parent: Path) -> Path:
    """A staging folder as a killed export leaves it: made by a process that then died
    without removing it (its lock released by the kernel)."""
    code = ("import os, sys; from exports.files import Staging; s = Staging(sys.argv[1]); "
            "(s.new / 'robot.urdf').write_text('half'); print(s.path); os._exit(9)")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[2])}
    done = subprocess.run([sys.executable, "-c", code, str(parent)], capture_output=True,
                          text=True, env=env)
    assert done.returncode == 9, done.stderr
    return Path(done.stdout.strip())


def killed_write(folder: Path, name: str) -> Path:
    """The temporary file a write killed half-way leaves beside its target ``name``."""
    code = ("import os, sys\nfrom pathlib import Path\nfrom exports.files import atomic_write\n"
            "def half(temp):\n    temp.write_text('half')\n    print(temp, flush=True)\n"
            "    os._exit(9)\n"
            "atomic_write(Path(sys.argv[1]) / sys.argv[2], half, lambda temp: None)")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[2])}
    done = subprocess.run([sys.executable, "-c", code, str(folder), name],
                          capture_output=True, text=True, env=env)
    assert done.returncode == 9, done.stderr
    return Path(done.stdout.strip())
