"""A design as readable text: what ``are design`` prints of a decoded genome."""

from __future__ import annotations

from collections import Counter

from are_design.design import Design


def design_summary(design: Design) -> str:
    """A design's summary: voxels, extents, organs by type, viability, what the repress
    rules repaired and refused, then each organ with its voxel and normal.

    Args:
        design: the design.

    Returns:
        the summary, several lines (lengths in millimetres).

    Raises:
        KeyError: a design whose ``repairs`` lack a rule's count (a decoded design has
            them all).
    """
    traits = design.traits
    extents = " x ".join(f"{v * 1000:.1f}" for v in traits.extents)
    organs = ", ".join(f"{n} {t}" for t, n in traits.organ_counts.items())
    repairs = design.repairs
    base = " (did not touch the base ring: ring only)" if repairs.get("base_replaced") else ""
    rejected = Counter(rejection.rule for rejection in design.rejected)
    lines = [
        f"voxels:    {traits.voxel_count} (edge {design.voxel_size * 1000:.1f} mm)",
        f"extents:   {extents} mm (x, y, z)",
        f"organs:    {len(design.organs)}: {organs}",
        "viable:    " + ("yes" if design.viable else f"no ({design.reason})"),
        "repress:   CPPN chassis {cppn_voxels} voxels{base}; removed {removed_head_column} in "
        "the head column, {removed_disconnected} disconnected, {removed_overhang} "
        "overhanging; filled {filled_manifold} for manifold contact, {filled_cavity} "
        "cavity".format(**repairs, base=base),
        f"rejected:  {len(design.rejected)} organ candidates ("
        + (", ".join(f"{n} {rule}" for rule, n in sorted(rejected.items())) or "none") + ")",
    ]
    for k, organ in enumerate(design.organs):
        x, y, z = organ.voxel
        lines.append(f"  organ {k}: {organ.type:<6} voxel ({x:+d}, {y:+d}, {z:+d}) "
                     f"normal ({organ.normal[0]:+d}, {organ.normal[1]:+d}, 0)")
    return "\n".join(lines)
