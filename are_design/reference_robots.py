"""The reference robots: hand-built designs shipped as data, for benchmarks and examples.

Each is a design document (``are_design/data/robots/NAME.design.json``, the format of
:meth:`Design.to_json`) that any command taking a design file reads. They were composed
by ``benchmarks/make_reference_robots.py`` through the same repress and organ rules as a
decoded genome (:func:`are_design.compose_design`), on the 24-voxel base ring raised to
two layers, organs on the upper layer (a wheel there just reaches the floor):

============== ============================================================
name           body
============== ============================================================
``car``        differential drive: 2 wheels on the +-y sides, castors front and back
``car_sensors`` the car with 2 proximity/IR sensors at its front corners, facing +x
``four_wheeler`` 4 wheels, 2 on each side (skid steering)
``walker``     4 limbs, one on each side
``hybrid``     2 wheels on the +-y sides and 2 limbs front and back
============== ============================================================

The front of every reference robot is +x of its frame.
"""

from __future__ import annotations

from importlib import resources

from are_design.design import Design

__all__ = ["REFERENCE_ROBOTS", "reference_design"]

REFERENCE_ROBOTS = ("car", "car_sensors", "four_wheeler", "walker", "hybrid")
"""Names of the reference robots, in the order the benchmarks list them."""


def reference_design(name: str) -> Design:
    """The reference robot ``name`` (one of :data:`REFERENCE_ROBOTS`).

    Raises:
        ValueError: for an unknown name (the message lists the known ones).
    """
    if name not in REFERENCE_ROBOTS:
        raise ValueError(f"unknown reference robot {name!r}; use one of "
                         f"{', '.join(REFERENCE_ROBOTS)}")
    text = resources.files("are_design").joinpath("data", "robots",
                                                  f"{name}.design.json").read_text()
    return Design.from_json(text)
