"""The fixing holes of a mount in its voxel face: their pattern and the least voxel it
fits, pure geometry (numpy only), so that the catalogue can check a voxel size without
the mesh libraries :mod:`are_design.chassis` cuts the holes with."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from are_design.grid import LENGTH_ROUNDING


@dataclass(frozen=True)
class MountHoles:
    """The fixing holes of one mount, in its voxel face (metres).

    Attributes:
        diameter: hole diameter (4.0 mm: M3 heat-set insert).
        depth: depth into the voxel, from the face.
        spacing: distance between the two holes along the mount frame's x.
        wall: the least material to keep between a hole and its face's edges.
        extension: how far each cutter starts outside the face.
        segments: polygon segments of the full circle (a multiple of 8, so the teardrop's
            tangent points at 45 and 135 degrees are vertices).
    """

    diameter: float = 0.004
    depth: float = 0.006
    spacing: float = 0.012
    wall: float = 0.0012
    extension: float = 0.0005
    segments: int = 32

    @property
    def profile(self) -> np.ndarray:
        """The teardrop section (k, 2) in the mount frame's (x, y), counter-clockwise.

        The circle's lower 270 degrees (from 135 to 405 degrees) then the apex at
        ``(0, r*sqrt(2))``, where the tangents at 45 and 135 degrees meet.
        """
        r = self.diameter / 2
        steps = 3 * self.segments // 4
        angles = np.deg2rad(135.0) + np.arange(steps + 1) * (2 * np.pi / self.segments)
        arc = r * np.column_stack([np.cos(angles), np.sin(angles)])
        return np.vstack([arc, [[0.0, r * np.sqrt(2.0)]]])

    @property
    def area(self) -> float:
        """Area of :attr:`profile` (m^2): 3n/8 r^2 sin(2 pi / n) for the arc, r^2 for the
        kite between the tangent points and the apex."""
        r, n = self.diameter / 2, self.segments
        return 3 * n / 8 * r**2 * np.sin(2 * np.pi / n) + r**2

    @property
    def volume(self) -> float:
        """Solid volume one hole removes (m^3)."""
        return self.area * self.depth

    @property
    def offsets(self) -> np.ndarray:
        """Hole axes' positions (2,) along the mount frame's x."""
        return np.array([-self.spacing / 2, self.spacing / 2])

    @property
    def smallest_voxel(self) -> float:
        """The least voxel edge (m) whose face holds the pattern with ``wall`` to spare at
        the sides (beside the outer holes), above (over the teardrop's apex) and behind
        (past the holes' depth): what :meth:`check` accepts."""
        r = self.diameter / 2
        return max(2 * (self.spacing / 2 + r + self.wall), 2 * (r * np.sqrt(2.0) + self.wall),
                   self.depth + self.wall)

    def check(self, voxel_size: float) -> None:
        """Refuse a hole pattern that leaves less than ``wall`` to the voxel face's edges.

        Raises:
            ValueError: the pattern does not fit the face, or the holes meet.
        """
        r, half = self.diameter / 2, voxel_size / 2
        if self.segments % 8 or self.segments < 8:
            raise ValueError(f"segments must be a multiple of 8, got {self.segments}")
        side = half - (self.spacing / 2 + r)
        top = half - r * np.sqrt(2.0)
        back = voxel_size - self.depth
        if (not min(side, top, back) >= self.wall - LENGTH_ROUNDING
                or self.spacing < 2 * r + self.wall):
            raise ValueError(
                f"mount holes (diameter {self.diameter * 1e3:.1f} mm, {self.spacing * 1e3:.1f}"
                f" mm apart, {self.depth * 1e3:.1f} mm deep) leave walls of "
                f"{min(side, top, back) * 1e3:.2f} mm in a {voxel_size * 1e3:.1f} mm voxel; "
                f"need {self.wall * 1e3:.1f} mm")
