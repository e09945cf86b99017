"""The 45 degree support rule that lets the repaired voxel chassis print without support.

The repress rule (docs/method/design-space.md, step 5) keeps a voxel when any of the 9
cells below it is filled, so a voxel may sit over an empty cell: a horizontal underside
one voxel wide. Every such empty cell gets *support material*, part of the printed solid.

**The rule.** A support cell is an empty cell whose upper neighbour is filled (in layer k,
``B_k = F_{k+1} & ~F_k``, F the filled voxels). In its layer, the support fills the part
of the cell that lies on or above the 45 degree surface rising from the filled voxels of
that layer: a point at height ``w`` above the layer's floor (in voxels, 0..1) and at
horizontal Chebyshev (L-infinity) distance ``d`` from the layer's filled voxels is
support when ``d <= w``. In a cell backed by a face neighbour this is a wedge (triangular
prism, volume 1/2 voxel); backed only by a diagonal neighbour, a square pyramid standing
on the shared vertical edge (volume 1/3); several neighbours give the union. At the top
of the layer (``w = 1``) the support fills the whole cell, because the repress rule puts a
filled voxel among its 8 neighbours, so no horizontal underside is left. The underside is
made of planes at exactly 45 degrees from vertical (their gradient is a unit step along x
or y), and every side of the support is vertical or lies against a voxel.

**No cascade is needed.** Each support piece rises from the side of a voxel *in its own
layer* at 45 degrees, so it never needs support below it; a grid that breaks the repress
rule (a support cell with no filled neighbour in its layer) is refused with a
``ValueError`` rather than patched. Support stays inside its cells: inside the grid, and
out of the head column (a support cell lies under a voxel, and voxels never enter the
column).

**Why it stays 2-manifold.** The support's underside is the graph of
``D = min(1, Chebyshev distance to the layer's voxels)``, a continuous function, so
neighbouring support cells meet without seams. A pyramid standing on a diagonal voxel's
vertical edge alone would touch it along that edge only, but the repaired grid's 2x2x2
rule never leaves it alone: the voxel above the support cell and the diagonal voxel must
be face-connected inside their 2x2x2 block, which puts a voxel over one of the two cells
beside the edge; that cell is a support cell too, and its wedge, backed by the diagonal
voxel's face, fills the third quadrant around the edge. The tests check watertightness,
vertex links and genus on decoded designs and on repaired noise grids.

**Discretisation.** ``D`` is linear on each of the 8 triangles that split a cell's square
through its centre, corners and edge midpoints, with values that are multiples of half a
voxel. :func:`underside` gives ``D`` on that half-voxel lattice; the mesh builder
(:mod:`are_design.chassis`) and the volumes below use nothing else.
"""

from __future__ import annotations

import numpy as np

from are_design.grid import N

LATTICE = 2 * N + 1
"""Half-voxel lattice points along x and y: point X is at cell coordinate X / 2."""
TOP = 2
"""Underside height meaning "no support material here" (the layer's top, half-voxels)."""
RING = ((0, 0), (1, 0), (2, 0), (2, 1), (2, 2), (1, 2), (0, 2), (0, 1))
"""Lattice offsets (half-voxels) of a cell's boundary points, counter-clockwise from above."""


def support_cells(voxels: np.ndarray) -> np.ndarray:
    """Every empty cell that receives support material: empty, with a voxel above it.

    Conservative for organ tests: the whole cell is marked, though the support fills at
    most its upper part.

    Args:
        voxels: bool (11, 11, 11) repaired grid, indexed ``[x+5, y+5, z+5]``.

    Returns:
        bool (11, 11, 11).
    """
    cells = np.zeros(voxels.shape, dtype=bool)
    cells[:, :, :-1] = voxels[:, :, 1:] & ~voxels[:, :, :-1]
    return cells


def underside(voxels: np.ndarray) -> np.ndarray:
    """Height of the support's underside above each layer's floor, on the half-voxel lattice.

    Lattice point (X, Y) of layer k is at cell coordinates (X/2, Y/2) of that layer (even
    X: a cell boundary, odd X: a cell's middle). The value is
    ``min(2, 2 * Chebyshev distance to the layer's voxels)`` in half-voxels: 0 on a voxel,
    1 at half a voxel, 2 (:data:`TOP`) from one voxel away on. Inside a support cell the
    support fills the points at or above this height, interpolated linearly on the 8
    triangles (centre, corner, edge midpoint) of the cell.

    Args:
        voxels: bool (11, 11, 11) repaired grid.

    Returns:
        int8 (23, 23, 11), indexed [X, Y, k].

    Raises:
        ValueError: a support cell has no voxel among its 8 neighbours in its layer (the
            grid breaks the repress rule's support condition).
    """
    voxels = np.asarray(voxels, dtype=bool)
    if voxels.shape != (N, N, N):
        raise ValueError(f"voxels must have shape {(N, N, N)}, got {voxels.shape}")
    on = np.zeros((LATTICE, LATTICE, N), dtype=bool)  # lattice points on a closed voxel
    for a in range(3):
        for b in range(3):
            on[a:a + 2 * N - 1:2, b:b + 2 * N - 1:2] |= voxels
    padded = np.pad(on, ((1, 1), (1, 1), (0, 0)))
    near = np.zeros_like(on)  # within half a voxel of a voxel
    for a in range(3):
        for b in range(3):
            near |= padded[a:a + LATTICE, b:b + LATTICE]
    heights = (TOP - on.astype(np.int8) - near.astype(np.int8)).astype(np.int8)
    cells = support_cells(voxels)
    orphans = cells & (heights[1::2, 1::2] == TOP)
    if orphans.any():
        bad = (np.argwhere(orphans) - N // 2).tolist()
        raise ValueError(f"support cells {bad} have no voxel beside them in their layer: "
                         "the grid breaks the repress rule (step 5)")
    return heights


def ring_heights(heights: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """The underside heights on the boundary of each support cell, in ring order.

    Ring order, counter-clockwise seen from above from the cell's (-x, -y) corner: corner,
    midpoint of the -y edge, corner (+x, -y), midpoint of the +x edge, corner (+x, +y),
    midpoint of the +y edge, corner (-x, +y), midpoint of the -x edge. The centre's
    height is always 1.

    Args:
        heights: int8 (23, 23, 11) from :func:`underside`.
        cells: int (m, 3) grid indices of support cells.

    Returns:
        int8 (m, 8), half-voxels.
    """
    x, y, k = 2 * cells[:, 0], 2 * cells[:, 1], cells[:, 2]
    return np.stack([heights[x + dx, y + dy, k] for dx, dy in RING], axis=1)


def cell_volumes(ring: np.ndarray) -> np.ndarray:
    """Support volume of each support cell, in cubic voxels (exact for the rule).

    The support over each of the cell's 8 triangles (area 1/8) is ``1 - mean height`` of
    its three corners (the centre's height is 1/2 voxel), so the cell holds
    ``5/6 - (sum of the 8 ring heights in voxels) / 12``: 1/2 for a wedge, 1/3 for a
    pyramid.

    Args:
        ring: int (m, 8) ring heights in half-voxels (:func:`ring_heights`).

    Returns:
        float (m,).
    """
    return 5.0 / 6.0 - ring.sum(axis=1) / 24.0
