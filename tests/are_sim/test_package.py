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
