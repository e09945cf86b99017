"""The 11 x 11 x 11 voxel grid: coordinates, frames and fixed regions.

Grid coordinates x, y, z run over -5..5; arrays are indexed ``[x + 5, y + 5, z + 5]``.
Robot frame (metres): a voxel's centre is ``(s*x, s*y, s*(z + 5) + s/2)`` for voxel edge
``s``, so the underside of the bottom layer is the floor plane z = 0.
"""

from __future__ import annotations

import numpy as np

N = 11
HALF = 5
DEFAULT_VOXEL_SIZE = 0.0198
HEAD_HALF_WIDTH = 2  # the head column is |x| <= 2, |y| <= 2
RING_HALF_WIDTH = 3  # the base ring is |x| <= 3, |y| <= 3 minus the head column
LENGTH_ROUNDING = 1e-12
"""Metres a length may miss a limit by through float rounding and still meet it (so an
18.4 mm voxel holds a pattern that needs exactly 18.4 mm)."""

_axis = np.arange(N) - HALF
GRID_X, GRID_Y, GRID_Z = np.meshgrid(_axis, _axis, _axis, indexing="ij")


def _column(half_width: int) -> np.ndarray:
    return (np.abs(GRID_X) <= half_width) & (np.abs(GRID_Y) <= half_width)


HEAD_COLUMN = _column(HEAD_HALF_WIDTH)
"""Boolean (11, 11, 11): the 5 x 5 column kept empty for the head, at every height."""

BASE_RING = _column(RING_HALF_WIDTH) & ~HEAD_COLUMN & (GRID_Z == -HALF)
"""Boolean (11, 11, 11): the 24 bottom-layer voxels around the head column."""


def normalised_inputs() -> np.ndarray:
    """CPPN inputs for every voxel, shape (4, 1331), in ravel order of the grid.

    x, y, z are divided by 5 (so in [-1, 1]); r is the distance to the grid centre in
    those units divided by sqrt(3) (so in [0, 1]).
    """
    xyz = np.stack([GRID_X, GRID_Y, GRID_Z]).reshape(3, -1) / HALF
    r = np.sqrt((xyz**2).sum(axis=0)) / np.sqrt(3.0)
    return np.vstack([xyz, r])


def voxel_centres(indices: np.ndarray, voxel_size: float) -> np.ndarray:
    """Robot-frame centres (metres) of voxels given as grid coordinates.

    Args:
        indices: integer array (k, 3) of grid coordinates x, y, z in -5..5.
        voxel_size: voxel edge in metres.

    Returns:
        float array (k, 3).
    """
    c = np.asarray(indices, dtype=float) * voxel_size
    c[:, 2] += HALF * voxel_size + voxel_size / 2
    return c


def grid_origin(voxel_size: float) -> np.ndarray:
    """Robot-frame corner (metres) of the grid's lowest cell, shape (3,)."""
    return np.array([-(HALF + 0.5) * voxel_size, -(HALF + 0.5) * voxel_size, 0.0])
