"""The repress rules (docs/method/design-space.md, steps 2-6) on boolean (11, 11, 11) grids.

Every function is pure: it takes a grid and returns a new one. ``repress`` chains them
in the method's order and repeats the fill-only repairs until nothing changes.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np
from scipy import ndimage

from are_design.grid import BASE_RING, HALF, HEAD_COLUMN, N
from are_design.tuples import int3

FACE_STRUCTURE = ndimage.generate_binary_structure(3, 1)
"""6-connectivity: voxels that share a face."""


@dataclass(frozen=True)
class RepressReport:
    """How many voxels each rule removed or added."""

    cppn_voxels: int
    base_replaced: bool
    removed_head_column: int
    removed_disconnected: int
    removed_overhang: int
    filled_manifold: int
    filled_cavity: int


def apply_base(cppn: np.ndarray) -> tuple[np.ndarray, bool]:
    """Step 2: add the base ring; keep the CPPN's chassis only if it touches the ring.

    "Touches" means a CPPN chassis voxel of the bottom layer on, or face-adjacent to, a
    ring voxel. Returns the grid and whether the CPPN's chassis was dropped.
    """
    ring_zone = ndimage.binary_dilation(BASE_RING, structure=FACE_STRUCTURE) & (
        BASE_RING | ~HEAD_COLUMN)
    bottom_touch = np.any(cppn & ring_zone & _bottom_layer())
    if bottom_touch:
        return cppn | BASE_RING, False
    return BASE_RING.copy(), True


def _bottom_layer() -> np.ndarray:
    layer = np.zeros((N, N, N), dtype=bool)
    layer[:, :, 0] = True
    return layer


def connected_to_base(grid: np.ndarray) -> np.ndarray:
    """Step 4: the voxels face-connected to the base ring (the ring must be in ``grid``)."""
    labels, _ = ndimage.label(grid, structure=FACE_STRUCTURE)
    keep = np.unique(labels[BASE_RING & grid])
    return np.isin(labels, keep[keep > 0])


def supported(grid: np.ndarray) -> np.ndarray:
    """Step 5: drop, layer by layer upwards, voxels with none of the 9 below filled."""
    out = grid.copy()
    square = np.ones((3, 3), dtype=bool)
    for k in range(1, N):
        below = ndimage.binary_dilation(out[:, :, k - 1], structure=square)
        out[:, :, k] &= below
    return out


def _block_table() -> np.ndarray:
    """For each of the 256 fillings of a 2x2x2 block: True where it is manifold.

    A block is manifold when its filled cells are face-connected and its empty cells are
    face-connected (each set may be empty).
    """
    cells = list(product((0, 1), repeat=3))
    neighbours = [[j for j, b in enumerate(cells) if sum(abs(p - q) for p, q in zip(a, b,
                  strict=True)) == 1] for a in cells]

    def connected(members: list[int]) -> bool:
        if not members:
            return True
        seen, stack = {members[0]}, [members[0]]
        while stack:
            for j in neighbours[stack.pop()]:
                if j in members and j not in seen:
                    seen.add(j)
                    stack.append(j)
        return len(seen) == len(members)

    table = np.zeros(256, dtype=bool)
    for code in range(256):
        filled = [i for i in range(8) if code >> i & 1]
        empty = [i for i in range(8) if not code >> i & 1]
        table[code] = connected(filled) and connected(empty)
    return table


MANIFOLD_BLOCK = _block_table()
_CELL_OFFSETS = np.array(list(product((0, 1), repeat=3)))


def block_codes(grid: np.ndarray) -> np.ndarray:
    """The 8-bit filling code of every 2x2x2 block around each grid point, (12, 12, 12).

    Cells outside the grid count as empty. Bit i is cell ``_CELL_OFFSETS[i]``.
    """
    padded = np.pad(grid, 1).astype(np.uint16)
    codes = np.zeros((N + 1,) * 3, dtype=np.uint16)
    for bit, (dx, dy, dz) in enumerate(_CELL_OFFSETS):
        codes |= padded[dx:dx + N + 1, dy:dy + N + 1, dz:dz + N + 1] << bit
    return codes


def non_manifold_points(grid: np.ndarray) -> np.ndarray:
    """Grid points (k, 3) where cells meet only along an edge or at a corner."""
    return np.argwhere(~MANIFOLD_BLOCK[block_codes(grid)])


def _fill_with_support(grid: np.ndarray, cell: tuple[int, int, int]) -> int:
    """Fill ``cell`` and, while it is unsupported, the cells straight below. Returns count."""
    x, y, z = cell
    added = 0
    while True:
        if not grid[x, y, z]:
            grid[x, y, z] = True
            added += 1
        if z == 0 or grid[max(x - 1, 0):x + 2, max(y - 1, 0):y + 2, z - 1].any():
            return added
        z -= 1


def repair_manifold(grid: np.ndarray) -> tuple[np.ndarray, int]:
    """Step 6a: fill voxels until every 2x2x2 block is manifold.

    For each bad block (in a fixed order) one empty cell of the block is filled: the
    lowest cell whose filling makes the block manifold, else the lowest empty cell next to
    a filled one. Cells of the head column and outside the grid are never filled; a
    filled cell gets support by filling straight down, so steps 3-5 stay true.

    Returns:
        the repaired grid and the number of voxels added.
    """
    out = grid.copy()
    added = 0
    while True:
        points = non_manifold_points(out)
        if len(points) == 0:
            return out, added
        for point in points:
            cell = _repair_cell(out, point)
            if cell is not None:
                added += _fill_with_support(out, cell)


def _repair_cell(grid: np.ndarray, point: np.ndarray) -> tuple[int, int, int] | None:
    cells = point - 1 + _CELL_OFFSETS  # grid indices of the block's 8 cells
    inside = np.all((cells >= 0) & (cells < N), axis=1)
    filled = np.zeros(8, dtype=bool)
    filled[inside] = grid[tuple(cells[inside].T)]
    code = int((filled * (1 << np.arange(8))).sum())
    if MANIFOLD_BLOCK[code]:
        return None  # fixed already by an earlier fill in this pass
    free = inside & ~filled
    free[inside] &= ~HEAD_COLUMN[tuple(cells[inside].T)]
    options = np.flatnonzero(free)
    if len(options) == 0:
        raise RuntimeError(f"cannot repair the block at grid point {point.tolist()}")
    options = options[np.argsort(cells[options, 2], kind="stable")]
    for i in options:
        if MANIFOLD_BLOCK[code | 1 << i]:
            return int3(cells[i])
    adjacent = np.abs(_CELL_OFFSETS[:, None] - _CELL_OFFSETS[None]).sum(axis=2) == 1
    touching = [i for i in options if (adjacent[i] & filled).any()]
    return int3(cells[(touching or list(options))[0]])


def fill_cavities(grid: np.ndarray) -> tuple[np.ndarray, int]:
    """Step 6b: fill empty regions that do not reach the outside of the grid.

    Returns:
        the filled grid and the number of voxels added.
    """
    padded = np.pad(~grid, 1, constant_values=True)
    labels, _ = ndimage.label(padded, structure=FACE_STRUCTURE)
    outside = labels == labels[0, 0, 0]
    cavity = ~outside[1:-1, 1:-1, 1:-1] & ~grid
    return grid | cavity, int(cavity.sum())


def repress(cppn: np.ndarray) -> tuple[np.ndarray, RepressReport]:
    """Steps 2-6 of docs/method/design-space.md on the CPPN's chassis grid.

    Args:
        cppn: boolean (11, 11, 11), True where the chassis output exceeds the threshold.

    Returns:
        the repaired grid and a report of what each rule changed.
    """
    grid, base_replaced = apply_base(cppn)
    removed_head = int((grid & HEAD_COLUMN).sum())
    grid = grid & ~HEAD_COLUMN
    removed_disconnected = removed_overhang = 0
    while True:  # overhang removal can disconnect, and disconnection can unsupport
        connected = connected_to_base(grid)
        removed_disconnected += int(grid.sum() - connected.sum())
        held = supported(connected)
        removed_overhang += int(connected.sum() - held.sum())
        if held.sum() == grid.sum():
            break
        grid = held
    filled_manifold = filled_cavity = 0
    while True:
        grid, n_manifold = repair_manifold(grid)
        grid, n_cavity = fill_cavities(grid)
        filled_manifold += n_manifold
        filled_cavity += n_cavity
        if n_cavity == 0:
            break
    report = RepressReport(int(cppn.sum()), base_replaced, removed_head, removed_disconnected,
                           removed_overhang, filled_manifold, filled_cavity)
    return grid, report


CHASSIS_RULES = ("base_ring", "head_column", "connected", "supported", "manifold",
                 "no_cavity")
"""The invariants every repaired chassis keeps (steps 2-6), in the order they are tested:
the base ring filled, the head column empty, every voxel face-connected to the ring, every
voxel above the bottom layer on one of the 9 below it, every 2 x 2 x 2 block manifold, no
enclosed cavity."""


def chassis_violation(grid: np.ndarray) -> tuple[str, str] | None:
    """The first invariant of :data:`CHASSIS_RULES` that ``grid`` breaks.

    A grid breaks none of them exactly when :func:`repress` leaves it unchanged, so this
    says whether a grid is one the decoder can produce, without the CPPN.

    Args:
        grid: boolean (11, 11, 11), indexed ``[x+5, y+5, z+5]``.

    Returns:
        None when the grid keeps every invariant, else (rule, what is wrong) where the
        text names a voxel in grid coordinates (x, y, z in -5..5).
    """
    grid = np.asarray(grid, dtype=bool)
    if not grid.any():
        return "base_ring", "no voxels: a chassis holds at least the 24 of the base ring"
    missing = BASE_RING & ~grid
    if missing.any():
        return "base_ring", f"base ring voxel {_cell(missing)} is empty"
    head = grid & HEAD_COLUMN
    if head.any():
        return "head_column", (f"voxel {_cell(head)} is in the head column (|x|, |y| <= "
                               "2), which stays empty")
    loose = grid & ~connected_to_base(grid)
    if loose.any():
        return "connected", f"voxel {_cell(loose)} is not face-connected to the base ring"
    hanging = grid & ~supported(grid)
    if hanging.any():
        return "supported", (f"voxel {_cell(hanging)} overhangs: none of the 9 cells below "
                             "it is filled")
    points = non_manifold_points(grid)
    if len(points):
        lo = tuple(int(v) for v in points[0] - 1 - HALF)
        hi = tuple(v + 1 for v in lo)
        return "manifold", (f"voxels meet only along an edge or at a corner in the 2 x 2 x 2 "
                            f"block from {lo} to {hi}")
    cavity = fill_cavities(grid)[0] & ~grid
    if cavity.any():
        return "no_cavity", f"empty cell {_cell(cavity)} is enclosed by the chassis"
    return None


def _cell(mask: np.ndarray) -> tuple[int, int, int]:
    """The lowest marked cell (then least x, y), in grid coordinates."""
    cells = np.argwhere(mask)
    first = cells[np.lexsort((cells[:, 1], cells[:, 0], cells[:, 2]))[0]]
    return int3(first - HALF)
