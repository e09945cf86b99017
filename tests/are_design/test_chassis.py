"""The printed chassis solid, its 45 degree support and its collision pieces.

The rules are those of docs/method/fabrication.md ("The chassis solid").
"""

from functools import cache

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull

from are_design import decode, random_genome
from are_design.chassis import (
    VOLUME_TOLERANCE,
    ChassisSolid,
    CollisionBox,
    CollisionConvex,
    chassis_solid,
    collision_volume,
    expected_euler_number,
)
from are_design.grid import BASE_RING, DEFAULT_VOXEL_SIZE, HEAD_COLUMN, N, grid_origin
from are_design.mount_holes import MountHoles
from are_design.repress import repress
from are_design.support import support_cells

S = DEFAULT_VOXEL_SIZE
SEEDS = (0, 1, 2, 3, 4, 7, 11, 42)
OVERHANG = np.cos(np.deg2rad(45.0 - 1e-6))
"""A face overhangs beyond 45 degrees when -n_z exceeds this (1e-6 degree of rounding)."""
SETTINGS = settings(max_examples=40, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def grid(*cells: tuple[int, int, int]) -> np.ndarray:
    """The base ring plus the given voxels (grid coordinates)."""
    g = BASE_RING.copy()
    for x, y, z in cells:
        g[x + 5, y + 5, z + 5] = True
    return g


@cache
def design(seed: int):
    return decode(random_genome(np.random.default_rng(seed)))


def mounts(d) -> list[tuple[np.ndarray, np.ndarray]]:
    return [(np.array(o.position), np.array(o.rotation)) for o in d.organs]


# -- independent measures ----------------------------------------------------------------


def vertex_links_are_cycles(mesh: trimesh.Trimesh) -> bool:
    """Whether the triangles around every vertex form one fan (no pinched vertex)."""
    f = mesh.faces
    v, a, b = f.ravel(), np.roll(f, -1, axis=1).ravel(), np.roll(f, -2, axis=1).ravel()
    n = len(mesh.vertices)
    keys, inverse = np.unique(np.concatenate([v * n + a, v * n + b]), return_inverse=True)
    graph = coo_matrix((np.ones(len(v)), (inverse[:len(v)], inverse[len(v):])),
                       shape=(len(keys), len(keys)))
    return connected_components(graph, connection="weak")[0] == len(np.unique(v))


def overhang_area(mesh: trimesh.Trimesh) -> float:
    """Area of faces facing down by less than 45 degrees from -z, bed faces excluded."""
    on_bed = np.all(np.abs(mesh.triangles[:, :, 2]) < 1e-12, axis=1)
    return float(mesh.area_faces[(-mesh.face_normals[:, 2] > OVERHANG) & ~on_bed].sum())


def is_support(voxels: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The rule, by brute force: for points (k, 3) in metres, whether each is support.

    A point of an empty cell under a voxel is support when its height above the layer's
    floor is at least its Chebyshev distance to that layer's voxels (capped at 1 voxel).
    """
    cell = np.floor((points - grid_origin(S)) / S).astype(int)
    local = (points - grid_origin(S)) / S - cell
    cells = np.argwhere(voxels)
    d = np.full(len(points), 1.0)
    for layer in np.unique(cell[:, 2]):
        rows = cell[:, 2] == layer
        mine = cells[cells[:, 2] == layer]
        if len(mine) == 0:
            continue
        xy = cell[rows, :2] + local[rows, :2]
        gap = np.maximum(np.maximum(mine[None, :, :2] - xy[:, None], xy[:, None]
                                    - mine[None, :, :2] - 1), 0).max(axis=2)
        d[rows] = np.minimum(gap.min(axis=1), 1.0)
    under = support_cells(voxels)[tuple(cell.T)]
    return under & (local[:, 2] >= d)


def distance_to_collision(pieces, points: np.ndarray) -> np.ndarray:
    """Distance (m) of each point to the union of the pieces (0 inside)."""
    boxes = [p for p in pieces if isinstance(p, CollisionBox)]
    hulls = [ConvexHull(p.vertices) for p in pieces if isinstance(p, CollisionConvex)]
    best = np.full(len(points), np.inf)
    for box in boxes:
        gap = np.maximum(np.abs(points - box.centre) - box.size / 2, 0)
        best = np.minimum(best, np.linalg.norm(gap, axis=1))
    outside = best > 0
    if hulls and outside.any():
        inside = np.zeros(len(points), dtype=bool)
        for hull in hulls:
            inside |= (points @ hull.equations[:, :3].T + hull.equations[:, 3]).max(axis=1) < 1e-9
        best[inside] = 0
        surfaces = trimesh.util.concatenate(
            [trimesh.Trimesh(h.points, h.simplices) for h in hulls])
        rest = outside & ~inside
        if rest.any():
            _, gap, _ = trimesh.proximity.closest_point(surfaces, points[rest])
            best[rest] = np.minimum(best[rest], gap)
    return best


def covering_count(pieces, points: np.ndarray) -> np.ndarray:
    """How many convex pieces hold each point strictly inside (1e-9 m margin)."""
    count = np.zeros(len(points), dtype=int)
    for piece in pieces:
        if isinstance(piece, CollisionConvex):
            eq = ConvexHull(piece.vertices).equations
            count += (points @ eq[:, :3].T + eq[:, 3]).max(axis=1) < -1e-9
    return count


# -- the checks every chassis must pass ------------------------------------------------------


def check_solid(solid: ChassisSolid, voxels: np.ndarray, organs: int) -> None:
    mesh = solid.mesh
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.body_count == 1 and mesh.volume > 0
    assert vertex_links_are_cycles(mesh)
    # support and blind holes add no handle: the genus is the voxel grid's
    assert mesh.euler_number == expected_euler_number(voxels)
    assert mesh.euler_number % 2 == 0 and mesh.euler_number <= 2
    assert abs(mesh.volume - solid.analytic_volume) <= VOLUME_TOLERANCE * solid.analytic_volume
    assert solid.analytic_volume == pytest.approx(
        solid.voxel_volume + solid.support_volume - solid.hole_volume)
    assert solid.voxel_volume == pytest.approx(voxels.sum() * S**3)
    assert solid.hole_count == 2 * organs
    assert overhang_area(mesh) == 0.0

    assert not (solid.support & (HEAD_COLUMN | voxels)).any()
    lo, hi = grid_origin(S), grid_origin(S) + N * S
    assert np.all(mesh.bounds[0] >= lo - 1e-12) and np.all(mesh.bounds[1] <= hi + 1e-12)
    centres = mesh.triangles_center
    assert not np.any(np.all(np.abs(centres[:, :2]) < 2.5 * S - 1e-9, axis=1))

    boxes = [p for p in solid.collision if isinstance(p, CollisionBox)]
    cover = np.zeros((N, N, N), dtype=int)
    for box in boxes:
        lo_cell = np.rint((box.centre - box.size / 2 - grid_origin(S)) / S).astype(int)
        hi_cell = np.rint((box.centre + box.size / 2 - grid_origin(S)) / S).astype(int)
        cover[tuple(slice(a, b) for a, b in zip(lo_cell, hi_cell, strict=True))] += 1
    assert (cover == voxels).all()  # exact cover, no overlap
    union = collision_volume(solid.collision)
    assert union == pytest.approx(solid.voxel_volume + solid.support_volume, rel=1e-9)
    assert abs(union - mesh.volume) <= 0.01 * mesh.volume
    surface, _ = trimesh.sample.sample_surface(mesh, 1500, seed=0)
    assert distance_to_collision(solid.collision, surface).max() <= 5e-4


def check_support_partition(solid: ChassisSolid, voxels: np.ndarray, count: int) -> None:
    """The convex pieces partition the support, and the support follows the rule."""
    cells = np.argwhere(solid.support)
    if len(cells) == 0:
        return
    rng = np.random.default_rng(0)
    picks = cells[rng.integers(len(cells), size=count)]
    points = grid_origin(S) + (picks + rng.random((count, 3))) * S
    expected = is_support(voxels, points)
    covered = covering_count(solid.collision, points)
    assert (covered == expected).all()  # disjoint, and exactly the rule's material


# -- random designs ----------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_decoded_designs_give_a_sound_chassis(seed):
    d = design(seed)
    solid = chassis_solid(d.voxels, d.voxel_size, mounts(d))
    check_solid(solid, d.voxels, len(d.organs))
    check_support_partition(solid, d.voxels, 2000)


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1))
def test_random_designs_give_a_sound_chassis(seed):
    d = design(seed)
    check_solid(chassis_solid(d.voxels, d.voxel_size, mounts(d)), d.voxels, len(d.organs))


@settings(SETTINGS, max_examples=80)
@given(seed=st.integers(0, 2**32 - 1), density=st.floats(0.15, 0.85))
def test_repaired_noise_grids_give_a_sound_chassis(seed, density):
    """Noise grids make far more overhang configurations than CPPN shapes do."""
    voxels, _ = repress(np.random.default_rng(seed).random((N, N, N)) < density)
    solid = chassis_solid(voxels, S, [])
    check_solid(solid, voxels, 0)
    check_support_partition(solid, voxels, 1000)


# -- hand-made grids -----------------------------------------------------------------------


def lawful(voxels: np.ndarray) -> np.ndarray:
    """Assert a hand-made grid already obeys every repress rule, and return it."""
    assert (repress(voxels)[0] == voxels).all()
    return voxels


def test_a_single_overhang_gets_one_wedge():
    voxels = lawful(grid((3, 0, -4), (4, 0, -4)))  # (4, 0, -4) overhangs the ring's edge
    solid = chassis_solid(voxels, S, [])
    assert np.argwhere(solid.support).tolist() == [[9, 5, 0]]
    assert solid.support_volume == pytest.approx(S**3 / 2)
    check_solid(solid, voxels, 0)
    check_support_partition(solid, voxels, 3000)
    convex = [p for p in solid.collision if isinstance(p, CollisionConvex)]
    assert len(convex) == 1 and len(convex[0].vertices) == 6  # one triangular prism


def test_a_voxel_held_only_by_a_diagonal_gets_a_pyramid_and_no_edge_contact():
    # (4, 4, -4) stands over an empty cell whose only filled neighbour below is the
    # ring's corner (3, 3, -5), across a vertical edge
    voxels = lawful(grid((3, 3, -4), (4, 3, -4), (4, 4, -4)))
    solid = chassis_solid(voxels, S, [])
    assert sorted(np.argwhere(solid.support).tolist()) == [[9, 8, 0], [9, 9, 0]]
    assert solid.support_volume == pytest.approx(S**3 * (1 / 2 + 1 / 3))
    check_solid(solid, voxels, 0)
    check_support_partition(solid, voxels, 3000)


def test_a_staircase_gets_one_straight_45_degree_ramp():
    voxels = lawful(grid((3, 0, -4), (3, 0, -3), (4, 0, -4), (4, 0, -3), (5, 0, -3)))
    solid = chassis_solid(voxels, S, [])
    assert sorted(np.argwhere(solid.support).tolist()) == [[9, 5, 0], [10, 5, 1]]
    check_solid(solid, voxels, 0)
    mesh = solid.mesh
    down = (mesh.face_normals[:, 2] < -1e-9) & ~np.all(mesh.triangles[:, :, 2] < 1e-12, axis=1)
    assert np.allclose(mesh.face_normals[down], [np.sqrt(0.5), 0, -np.sqrt(0.5)])
    ramp = mesh.triangles[down]
    assert np.allclose(ramp[..., 0] - ramp[..., 2], 3.5 * S)  # all on the plane x - z = 3.5 s


def test_the_expected_euler_number_counts_handles():
    cube = np.zeros((N, N, N), dtype=bool)
    cube[0, 0, 0] = True
    assert expected_euler_number(cube) == 2  # a sphere
    assert expected_euler_number(BASE_RING) == 0  # a torus around the head column
    two_rings = BASE_RING.copy()  # a second ring two layers up, on two pillars
    two_rings[:, :, 2] = BASE_RING[:, :, 0]
    two_rings[[2, 8], 5, 1] = True
    assert expected_euler_number(two_rings) == -4  # genus 3: two rings and the pillar loop


def test_a_grid_with_a_floating_overhang_is_refused():
    voxels = grid((5, 5, -3))  # nothing below it at all
    with pytest.raises(ValueError, match="repress rule"):
        chassis_solid(voxels, S, [])


# -- mounts ----------------------------------------------------------------------------------


def test_each_mount_cuts_two_teardrop_holes_of_the_analytic_volume():
    d = next(design(s) for s in SEEDS if design(s).organs)
    plain = chassis_solid(d.voxels, d.voxel_size, [])
    holed = chassis_solid(d.voxels, d.voxel_size, mounts(d))
    hole = MountHoles()
    removed = plain.mesh.volume - holed.mesh.volume
    assert removed == pytest.approx(2 * len(d.organs) * hole.volume, rel=1e-6)
    r = hole.diameter / 2
    assert hole.area == pytest.approx((3 * np.pi / 4 + 1) * r**2, rel=0.01)  # ideal teardrop
    apex = hole.profile[np.argmax(hole.profile[:, 1])]
    assert apex == pytest.approx([0, r * np.sqrt(2)])  # the point is on top (mount y = up)


def test_holes_keep_their_walls_and_refuse_a_voxel_too_small():
    MountHoles().check(S)
    with pytest.raises(ValueError, match="walls"):
        MountHoles().check(0.015)
    d = next(design(s) for s in SEEDS if design(s).organs)
    with pytest.raises(ValueError, match="walls"):
        chassis_solid(d.voxels, S, mounts(d), hole=MountHoles(spacing=0.016))


def test_a_mount_off_a_free_voxel_face_is_refused():
    voxels = lawful(grid())
    frame = np.array([[0.0, 0, 1], [1, 0, 0], [0, 1, 0]])  # mount frame of a +x face
    centre = grid_origin(S) + (np.array([8, 5, 0]) + 0.5) * S  # ring voxel (3, 0, -5)
    chassis_solid(voxels, S, [(centre + np.array([S / 2, 0, 0]), frame)])  # its free +x face: fine
    with pytest.raises(ValueError, match="not the centre of a voxel face"):
        chassis_solid(voxels, S, [(centre + np.array([S / 2, 0.003, 0]), frame)])
    with pytest.raises(ValueError, match="is empty"):
        chassis_solid(voxels, S, [(centre + np.array([1.5 * S, 0, 0]), frame)])
    with pytest.raises(ValueError, match="holds chassis"):
        chassis_solid(voxels, S, [(centre + np.array([0, S / 2, 0]), np.array(
            [[-1.0, 0, 0], [0, 0, 1], [0, 1, 0]]))])  # +y face, against ring voxel (3, 1)
