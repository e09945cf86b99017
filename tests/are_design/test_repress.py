"""The voxel repress rules on hand-made grids."""

import numpy as np

from are_design.grid import BASE_RING, HEAD_COLUMN
from are_design.repress import (
    MANIFOLD_BLOCK,
    apply_base,
    connected_to_base,
    fill_cavities,
    non_manifold_points,
    repair_manifold,
    repress,
    supported,
)

N = 11


def grid(*cells):
    g = np.zeros((N, N, N), dtype=bool)
    for x, y, z in cells:
        g[x + 5, y + 5, z + 5] = True
    return g


def test_ring_has_24_voxels_around_an_empty_head_column():
    assert BASE_RING.sum() == 24
    assert not (BASE_RING & HEAD_COLUMN).any()
    assert HEAD_COLUMN.sum() == 25 * 11


def test_chassis_that_misses_the_ring_is_replaced_by_the_ring():
    floating = grid((5, 5, -5), (5, 5, -4))  # bottom layer, but not next to the ring
    out, replaced = apply_base(floating)
    assert replaced and (out == BASE_RING).all()
    touching = grid((4, 0, -5), (4, 0, -4))
    out, replaced = apply_base(touching)
    assert not replaced and out[9, 5, 0] and out[9, 5, 1] and (out & BASE_RING).sum() == 24


def test_connectivity_is_by_faces_only():
    g = BASE_RING | grid((4, 0, -5), (5, 1, -5))  # (5,1) touches (4,0) by an edge only
    kept = connected_to_base(g)
    assert kept[9, 5, 0] and not kept[10, 6, 0]


def test_overhang_removal_cascades_upwards():
    g = BASE_RING | grid((3, 0, -4), (3, 0, -3), (5, 0, -3), (5, 0, -2))
    out = supported(g)
    assert out[8, 5, 1] and out[8, 5, 2]
    assert not out[10, 5, 2] and not out[10, 5, 3]  # nothing below (5, 0, -3): both go
    diagonal = BASE_RING | grid((4, 0, -4))  # rests on (3, +-1, -5) diagonally: allowed
    assert supported(diagonal)[9, 5, 1]


def test_block_table():
    assert MANIFOLD_BLOCK[0] and MANIFOLD_BLOCK[255]
    assert MANIFOLD_BLOCK[0b00000001]  # one cell
    assert not MANIFOLD_BLOCK[0b10000001]  # opposite corners: corner contact
    assert not MANIFOLD_BLOCK[0b00000110]  # cells 1 (0,0,1) and 2 (0,1,0): edge contact
    assert MANIFOLD_BLOCK[0b00000011]  # cells 0 and 1 share a face


def test_manifold_repair_fills_edge_contacts():
    g = BASE_RING | grid((3, 0, -4), (4, 1, -4))  # edge contact in layer -4 (z = -4)
    g = supported(g)
    assert len(non_manifold_points(g))
    out, added = repair_manifold(g)
    assert added >= 1 and (out & g).sum() == g.sum()  # fill only
    assert len(non_manifold_points(out)) == 0
    assert not (out & HEAD_COLUMN).any()


def test_cavities_are_filled():
    g = BASE_RING.copy()
    g[8:11, 2:5, 0:3] = True  # a 3x3x3 block with a hollow centre
    g[9, 3, 1] = False
    out, added = fill_cavities(g)
    assert added == 1 and out[9, 3, 1]


def test_repress_reports_what_it_did():
    cppn = np.ones((N, N, N), dtype=bool)
    voxels, report = repress(cppn)
    assert report.removed_head_column == 25 * 11
    assert voxels.sum() == N**3 - 25 * 11 and report.filled_cavity == 0
