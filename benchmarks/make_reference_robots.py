"""Write the reference robots (``are_design/data/robots/*.design.json``).

Run: ``python benchmarks/make_reference_robots.py``. Each robot is composed from its
layout below through the decoder's repress and organ rules (``compose_design``); every
organ must be accepted, else this stops with the rule that refused it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from are_design import compose_design
from are_design.grid import HALF, N
from are_design.reference_robots import REFERENCE_ROBOTS

OUT = Path(__file__).resolve().parents[1] / "are_design" / "data" / "robots"
RING = [(x, y) for x in range(-3, 4) for y in range(-3, 4) if max(abs(x), abs(y)) == 3]
"""The base ring around the head column, as (x, y)."""
Z = -4
"""The layer the organs sit on (the second): a wheel's rim there meets the floor."""
CAR = [("wheel", (0, 3, Z), (0, 1)), ("wheel", (0, -3, Z), (0, -1)),
       ("castor", (3, 0, Z), (1, 0)), ("castor", (-3, 0, Z), (-1, 0))]
LAYOUTS = {
    "car": CAR,
    "car_sensors": [*CAR, ("sensor", (3, 3, Z), (1, 0)), ("sensor", (3, -3, Z), (1, 0))],
    "four_wheeler": [("wheel", (x, y, Z), (0, y // 3)) for x in (2, -2) for y in (3, -3)],
    "walker": [("limb", (3, 0, Z), (1, 0)), ("limb", (0, 3, Z), (0, 1)),
               ("limb", (-3, 0, Z), (-1, 0)), ("limb", (0, -3, Z), (0, -1))],
    "hybrid": [("wheel", (0, 3, Z), (0, 1)), ("wheel", (0, -3, Z), (0, -1)),
               ("limb", (3, 0, Z), (1, 0)), ("limb", (-3, 0, Z), (-1, 0))],
}


def two_layer_ring() -> np.ndarray:
    """The base ring on the bottom two layers, as a boolean (11, 11, 11) grid."""
    grid = np.zeros((N, N, N), dtype=bool)
    for x, y in RING:
        grid[x + HALF, y + HALF, :2] = True
    return grid


def main() -> None:
    assert tuple(LAYOUTS) == REFERENCE_ROBOTS
    OUT.mkdir(parents=True, exist_ok=True)
    for name, placements in LAYOUTS.items():
        design = compose_design(two_layer_ring(), placements)
        if design.rejected:
            refused = ", ".join(f"{r.type} at {r.voxel}: {r.rule}" for r in design.rejected)
            raise SystemExit(f"{name}: organs refused ({refused})")
        (OUT / f"{name}.design.json").write_text(design.to_json())
        print(f"{name}: {design.traits.voxel_count} voxels, organs "
              f"{', '.join(o.type for o in design.organs)}")


if __name__ == "__main__":
    main()
