"""MJCF text at full precision: the private MuJoCo hook it needs, pinned, and its fallback.

:func:`are_design.mjspec.spec_to_xml` raises MuJoCo's XML precision through a private test
hook of its C library (:data:`are_design.mjspec.PRECISION_HOOK`). A MuJoCo release may drop
or change it; the first test then fails with what to do, and the fallback (the public
``spec.to_xml()``, rounded, with a warning) is what the library does meanwhile.
"""

from __future__ import annotations

import logging

import mujoco
import numpy as np
import pytest

from are_design import build, decode, mjspec, random_genome
from are_design.mjspec import MUJOCO_XML_PRECISION, PRECISION_HOOK, XML_PRECISION, spec_to_xml
from are_design.robot_model import ModelError

MASS = 0.123456789012345678
"""A mass whose 17 significant digits MuJoCo's own writer would round away."""


def _spec() -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.worldbody.add_body(name="b").add_geom(size=[0.1, 0, 0], mass=MASS)
    return spec


def _mass(xml: str) -> float:
    return float(mujoco.MjModel.from_xml_string(xml).body("b").mass[0])


def test_mujoco_still_has_the_precision_hook() -> None:
    hook = mjspec._precision_hook()
    assert hook is not None, (
        f"MuJoCo {mujoco.__version__} has no {' / '.join(PRECISION_HOOK)} in its library, or "
        f"its default precision is outside 1..{XML_PRECISION}: spec_to_xml now falls back to "
        "the rounded spec.to_xml() (robot.xml and --scene-out lose digits). Find the new way "
        "to set the XML writer's precision in this MuJoCo (a public option, or the renamed "
        "hook) and change are_design/mjspec.py (PRECISION_HOOK, _precision_hook, "
        "spec_to_xml), or bound mujoco below this release in pyproject.toml.")
    get, _ = hook
    assert get() == MUJOCO_XML_PRECISION, (
        f"MuJoCo {mujoco.__version__} writes XML with {get()} significant digits, not "
        f"{MUJOCO_XML_PRECISION}: change MUJOCO_XML_PRECISION in are_design/mjspec.py (the "
        "fallback's tolerance in exports/mjcf.py follows it)")


def test_the_hook_writes_full_precision_and_restores_the_default() -> None:
    spec = _spec()
    assert _mass(spec_to_xml(spec)) == MASS, (
        f"spec_to_xml no longer round-trips a mass with MuJoCo {mujoco.__version__}: the "
        f"private hook {PRECISION_HOOK[1]} exists but has no effect; see are_design/mjspec.py")
    rounded = _mass(spec.to_xml())
    assert rounded != MASS
    assert rounded == pytest.approx(MASS, rel=0.5 * 10.0 ** (1 - MUJOCO_XML_PRECISION))
    get, _ = mjspec._precision_hook()
    assert get() == MUJOCO_XML_PRECISION  # put back after saving


@pytest.fixture
def hook_removed(monkeypatch):
    """MuJoCo as a release without the hook would be: the library lacks its functions."""
    monkeypatch.setattr(mjspec, "PRECISION_HOOK", ("_mjPRIVATE__gone_get",
                                                   "_mjPRIVATE__gone_set"))
    mjspec._precision_hook.cache_clear()
    yield
    mjspec._precision_hook.cache_clear()


def test_without_the_hook_the_public_writer_is_used_with_a_warning(hook_removed,
                                                                   caplog) -> None:
    spec = _spec()
    with caplog.at_level(logging.WARNING, logger="are_design.mjspec"):
        xml = spec_to_xml(spec)
    assert xml == spec.to_xml() and _mass(xml) != MASS
    assert not mjspec.full_precision()
    (record,) = caplog.records
    assert record.levelno == logging.WARNING
    assert mjspec.PRECISION_HOOK[1] in record.getMessage()
    assert f"its {MUJOCO_XML_PRECISION} significant digits" in record.getMessage()


def test_the_mjcf_export_falls_back_to_rounded_masses(hook_removed, tmp_path, caplog) -> None:
    """Without the hook robot.xml is still written and checked, to the rounding's tolerance
    (which a check at full precision would refuse)."""
    from exports.mjcf import ROUNDED_RTOL, check_mjcf, write_mjcf

    robot = build(decode(random_genome(np.random.default_rng(3))))
    with caplog.at_level(logging.WARNING, logger="are_design.mjspec"):
        path = write_mjcf(robot, tmp_path / "robot.xml", mesh_files=None)
    assert "masses and inertias are rounded" in caplog.text
    compiled = mujoco.MjModel.from_xml_path(str(path))
    errors = np.array([abs(float(compiled.body(link.name).mass[0]) - link.inertial.mass)
                       / link.inertial.mass for link in robot.links])
    assert errors.max() <= ROUNDED_RTOL
    with pytest.raises(ModelError, match="has mass"):
        check_mjcf(robot, path)  # to full precision's tolerance, exports.urdf.MASS_ATOL
