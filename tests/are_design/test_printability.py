"""The printability report on real chassis."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from are_design import build, decode, random_genome
from are_design.print_profiles import load_profiles
from are_design.printability import MIN_WALL, report


def _report(seed, printer=None):
    design = decode(random_genome(np.random.default_rng(seed)))
    return design, report(build(design), printer=printer)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1))
def test_printable_designs_need_no_support(seed):
    _, rep = _report(seed)
    assert rep.orientation == "+z up"
    assert rep.check("overhang area").value == 0
    assert rep.check("support volume").value == 0
    if rep.printable:
        assert rep.check("minimum wall").value >= MIN_WALL * 1000


@pytest.mark.parametrize("seed", [0, 4, 9])
def test_report_fields(seed):
    _, rep = _report(seed)
    names = [c.name for c in rep.checks]
    assert names == ["single body", "watertight", "fits printer", "overhang area",
                     "support volume", "minimum wall", "bed contact", "mass", "assembly"]
    assert rep.check("single body").passed and rep.check("watertight").passed
    assert rep.check("bed contact").value > 0
    doc = rep.to_dict()
    assert doc["printable"] == rep.printable and len(doc["checks"]) == len(names)
    assert "| check |" in rep.to_markdown()


def test_a_full_width_chassis_does_not_fit_a_small_printer():
    profiles = load_profiles()
    for seed in range(40):
        design, rep = _report(seed, profiles.printer("mk4"))
        extents = sorted(design.traits.extents)
        if extents[0] > 0.211:  # wider than the MK4's 210 mm in every direction
            assert not rep.check("fits printer").passed and not rep.printable
            assert rep.check("fits printer").detail
            return
    pytest.fail("no full-size design among the seeds")
