"""Importing a simulating module of ``are_sim``: MuJoCo's warnings go to logging, not to
MUJOCO_LOG.TXT."""

import logging

import mujoco
import numpy as np

import are_sim.scene  # noqa: F401  (installs the warning handler: are_sim.mujoco_log)


def test_mujoco_warning_is_logged_and_writes_no_log_file(tmp_path, monkeypatch, caplog):
    monkeypatch.chdir(tmp_path)
    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='0.1'/></body></worldbody></mujoco>")
    data = mujoco.MjData(model)
    data.qvel[:] = np.nan
    with caplog.at_level(logging.INFO, logger="are_sim.mujoco"):
        mujoco.mj_step(model, data)
    assert data.warning[mujoco.mjtWarning.mjWARN_BADQVEL].number == 1
    assert any("QVEL" in r.getMessage() for r in caplog.records)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_the_light_names_are_the_registries():
    from are_sim import CONTROLLERS, DEFAULT_PROFILE, PROFILES, TASKS, names

    assert tuple(TASKS) == names.TASK_NAMES and tuple(PROFILES) == names.PROFILE_NAMES
    assert CONTROLLERS == names.CONTROLLER_NAMES
    assert DEFAULT_PROFILE == names.DEFAULT_PROFILE in PROFILES


def test_importing_are_sim_loads_no_simulator(loaded_after):
    assert loaded_after("import are_sim, are_sim.names", ("mujoco", "trimesh", "scipy")) == []


def test_the_kernels_compile_where_numba_can_cache_nothing(tmp_path):
    """An install and a home the user cannot write: numba finds no cache folder, so the
    kernels compile in the process, with one warning (not an import that fails)."""
    import subprocess
    import sys

    code = ("import numba.core.caching as caching\n"
            "caching.CacheImpl._locator_classes = []  # no folder numba may write\n"
            "from are_sim import _kernels\n"
            "print(_kernels._clip(2.0, 1.0), _kernels._uncached)\n")
    done = subprocess.run([sys.executable, "-W", "always", "-c", code], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["1.0", "True"]
    assert done.stderr.count("set NUMBA_CACHE_DIR") == 1, done.stderr
