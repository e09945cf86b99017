"""Component shapes placed on a chassis face: the arrays the organ rules test for
overlaps and assembly corridors (pure geometry, numpy only)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

CORRIDOR_TOP = 10.0  # metres: "up to the top of the build volume", far above any robot


@dataclass(frozen=True)
class PlacedShapes:
    """Shapes of one component placed on a face with one normal, relative to the face centre.

    Arrays have one row per shape: ``kind`` (0 box, 1 cylinder, 2 sphere), ``centre``
    (k, 3), ``half`` (k, 3) the axis-aligned half extents, ``radius`` (k,), ``axis`` (k,)
    the robot-frame axis of a cylinder, ``floor_contact`` (k,).
    """

    kind: np.ndarray
    centre: np.ndarray
    half: np.ndarray
    radius: np.ndarray
    axis: np.ndarray
    floor_contact: np.ndarray

    FIELDS: ClassVar[tuple[str, ...]] = ("kind", "centre", "half", "radius", "axis",
                                         "floor_contact")

    def corridor(self) -> tuple[np.ndarray, np.ndarray]:
        """Assembly corridor boxes (lo, hi), each (k, 3), relative to the face centre.

        One box per shape: its footprint, from its top up to :data:`CORRIDOR_TOP`.
        """
        lo = self.centre - self.half
        hi = self.centre + self.half
        lo[:, 2] = hi[:, 2]
        hi[:, 2] = CORRIDOR_TOP
        return lo, hi

    def shifted(self, offset: np.ndarray) -> PlacedShapes:
        """The same shapes moved by ``offset`` (3,)."""
        return PlacedShapes(self.kind, self.centre + offset, self.half, self.radius, self.axis,
                            self.floor_contact)

    @staticmethod
    def stack(parts: list[PlacedShapes]) -> PlacedShapes:
        """All shapes of ``parts`` as one set."""
        return PlacedShapes(*(np.concatenate([getattr(p, f) for p in parts])
                              for f in PlacedShapes.FIELDS))

    def __len__(self) -> int:
        return len(self.kind)
