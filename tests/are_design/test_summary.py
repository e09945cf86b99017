"""A design's readable summary (:func:`are_design.summary.design_summary`)."""

from __future__ import annotations

import numpy as np

from are_design import decode, random_genome
from are_design.summary import design_summary


def test_the_summary_names_every_organ_and_what_repress_did():
    design = decode(random_genome(np.random.default_rng(3)))
    lines = design_summary(design).splitlines()
    assert lines[0] == (f"voxels:    {design.traits.voxel_count} "
                        f"(edge {design.voxel_size * 1000:.1f} mm)")
    assert lines[3] == "viable:    " + ("yes" if design.viable else f"no ({design.reason})")
    assert lines[4].startswith(
        f"repress:   CPPN chassis {design.repairs['cppn_voxels']} voxels")
    assert lines[5].startswith(f"rejected:  {len(design.rejected)} organ candidates (")
    assert len(lines) == 6 + len(design.organs)
    for k, organ in enumerate(design.organs):
        assert lines[6 + k].startswith(f"  organ {k}: {organ.type:<6} voxel (")
