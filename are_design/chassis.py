"""The printed chassis solid: voxels + 45 degree support - mount holes.

The rules are in docs/method/fabrication.md ("The chassis solid").

**Construction.** The voxel union and the support material (:mod:`are_design.support`)
are meshed directly from the grid with numpy, never by a boolean union of cubes. Every
vertex lies on the half-voxel lattice. The support's triangles have only primitive edges
(a unit step, or a diagonal of a half-voxel square or cube), so no lattice point lies
inside them; an exposed voxel face is two triangles, or a fan around its centre through
exactly those of its edge midpoints that the support's mesh uses. So no vertex sits inside
another triangle's edge, and shared lattice points give a watertight mesh, wound outwards
by construction. A voxel face against a support cell is inside the solid (the support
covers it), except the top face of a voxel under a support cell, which the support only
touches along lines. The support adds its underside (8 triangles per cell, at 45 degrees)
and its vertical sides towards empty cells. Then **one** manifold3d boolean subtracts
every mount hole.

**Mounts.** Each organ's connector is fixed by two M3 heat-set inserts in the chassis
face it sits on (:class:`MountHoles`): holes of 4.0 mm diameter and 6 mm depth, 12 mm
apart along the mount frame's x at the face centre's height. The holes run horizontally,
so their section is a teardrop whose top is a 45 degree point (straight tangents from the
circle at 45 and 135 degrees to an apex at r*sqrt(2)): no face of the hole overhangs by
more than 45 degrees. Walls to the voxel face's edges are 1.9 mm at the sides and 7.1 mm
above (at least 1.2 mm, checked for the voxel size); each cutter starts 0.5 mm outside the
face. A mount must sit on the centre of a voxel face whose outward cell is empty and holds
no support (the decoder guarantees it), so a hole removes exactly its own volume.

**Head slot.** Nothing is added. Repress step 3 empties the 5 x 5 head column at every
height and support never enters it, which leaves a square column 5 voxels wide (99 mm at
19.8 mm voxels) for the 84 mm head: 7.5 mm clearance each side, kept free of any
chassis feature.

**Volume.** The analytic volume is voxels + support - holes, each from its rule (voxel
count, support cell heights, the holes' polygon area times depth), never from the mesh;
the solid's volume must match it within :data:`VOLUME_TOLERANCE` (0.1 %), and
:func:`chassis_solid` raises if it does not. The holes are printed as 32-gon teardrops and
their analytic area is that polygon's (0.6 % below the ideal circle's teardrop).

**Collision.** MuJoCo collides a mesh as its convex hull, so the chassis is handed over
as disjoint convex pieces: axis-aligned boxes from a greedy merge of the voxel grid (the
exact union of the voxels), and prisms of the support, one per convex region where its
underside is one plane, merged along each wall while they stay convex (a run of wedges
under one voxel face, with its mitred ends at inner corners, is one prism). Together they
are the solid without its holes: holes are ignored in collision.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cache
from itertools import product

import manifold3d
import numpy as np
import trimesh
from scipy.spatial import ConvexHull

from are_design.grid import DEFAULT_VOXEL_SIZE, HALF, N, grid_origin
from are_design.mount_holes import MountHoles
from are_design.support import (
    RING,
    TOP,
    cell_volumes,
    ring_heights,
    support_cells,
    underside,
)
from are_design.tuples import int3

VOLUME_TOLERANCE = 1e-3
"""Largest relative difference between the solid's volume and the analytic volume."""

_KEY = 2 * N + 1  # lattice points per axis; a point's key is X + _KEY * (Y + _KEY * Z)


@dataclass(frozen=True, eq=False)
class CollisionBox:
    """An axis-aligned collision box: ``centre`` (3,) and full ``size`` (3,), metres."""

    centre: np.ndarray
    size: np.ndarray


@dataclass(frozen=True, eq=False)
class CollisionConvex:
    """A convex collision piece: the hull of ``vertices`` (k, 3), metres."""

    vertices: np.ndarray


Collision = CollisionBox | CollisionConvex


@dataclass(frozen=True, eq=False)
class ChassisSolid:
    """The printable chassis and its collision decomposition (robot frame, SI).

    Attributes:
        mesh: the solid, metres; watertight, one body.
        analytic_volume: voxel_volume + support_volume - hole_volume (m^3), from the rules.
        voxel_volume: voxel count * voxel edge^3 (m^3).
        support_volume: support material (m^3).
        hole_volume: removed by the mount holes (m^3).
        voxel_count: number of voxels.
        support: bool (11, 11, 11), the cells that hold support material.
        hole_count: number of holes cut.
        collision: disjoint boxes (the voxels) and convex pieces (the support).
    """

    mesh: trimesh.Trimesh
    analytic_volume: float
    voxel_volume: float
    support_volume: float
    hole_volume: float
    voxel_count: int
    support: np.ndarray = field(repr=False)
    hole_count: int
    collision: tuple[Collision, ...] = field(repr=False)


def chassis_solid(voxels: np.ndarray, voxel_size: float = DEFAULT_VOXEL_SIZE,
                  mounts: Sequence[tuple[np.ndarray, np.ndarray]] = (), *,
                  hole: MountHoles | None = None) -> ChassisSolid:
    """Build the printable chassis of a repaired voxel grid with a mount per organ.

    Args:
        voxels: bool (11, 11, 11) repaired grid, indexed ``[x+5, y+5, z+5]``.
        voxel_size: voxel edge in metres.
        mounts: one (position (3,), rotation (3, 3)) per organ: the centre of its chassis
            face and the mount frame (columns x, y = up, z = outward normal), metres.
        hole: the fixing-hole pattern; :class:`MountHoles` () when None.

    Returns:
        the solid, its volumes and its collision decomposition.

    Raises:
        ValueError: the grid breaks the repress rule, a mount is not on a free voxel face,
            or there are mounts and the hole pattern does not fit the voxel.
        RuntimeError: the mesh or the boolean came out wrong (a bug, never expected).
    """
    hole = MountHoles() if hole is None else hole
    if len(mounts):
        hole.check(voxel_size)
    voxels = np.asarray(voxels, dtype=bool)
    heights = underside(voxels)
    support = support_cells(voxels)
    _check_mounts(voxels, support, voxel_size, mounts)
    cells = np.argwhere(support)
    ring = ring_heights(heights, cells)
    points, triangles = _lattice_mesh(voxels, support, heights, cells, ring)
    vertices = grid_origin(voxel_size) + points * (voxel_size / 2)

    solid = manifold3d.Manifold(manifold3d.Mesh64(
        vert_properties=np.ascontiguousarray(vertices),
        tri_verts=np.ascontiguousarray(triangles, dtype=np.uint64)))
    if solid.status() != manifold3d.Error.NoError:
        raise RuntimeError(f"the voxel mesh is not a manifold ({solid.status()})")
    if len(mounts):
        cut_vertices, cut_triangles = _cutters(mounts, hole)
        cutters = manifold3d.Manifold(manifold3d.Mesh64(
            vert_properties=cut_vertices, tri_verts=cut_triangles.astype(np.uint64)))
        solid = manifold3d.Manifold.batch_boolean([solid, cutters],
                                                  manifold3d.OpType.Subtract)
    out = solid.to_mesh64()
    mesh = trimesh.Trimesh(np.asarray(out.vert_properties)[:, :3],
                           np.asarray(out.tri_verts, dtype=np.int64), process=False)

    voxel_volume = float(voxels.sum()) * voxel_size**3
    support_volume = float(cell_volumes(ring).sum()) * voxel_size**3
    hole_volume = 2 * len(mounts) * hole.volume
    analytic = voxel_volume + support_volume - hole_volume
    if abs(solid.volume() - analytic) > VOLUME_TOLERANCE * analytic:
        raise RuntimeError(f"chassis volume {solid.volume():.6e} m^3 differs from the "
                           f"analytic {analytic:.6e} m^3 by more than {VOLUME_TOLERANCE:.1%}")
    collision: tuple[CollisionBox | CollisionConvex, ...] = (
        *box_decomposition(voxels, voxel_size), *support_pieces(cells, ring, voxel_size))
    return ChassisSolid(mesh, analytic, voxel_volume, support_volume, hole_volume,
                        int(voxels.sum()), support, 2 * len(mounts), collision)


# -- the lattice mesh ---------------------------------------------------------------------

_DIRECTIONS = ((0, 1), (0, -1), (1, 1), (1, -1), (2, 1), (2, -1))
"""Face directions (axis, sign): +x, -x, +y, -y, +z, -z."""
_RING = np.array(RING)
_FAN = np.stack([np.arange(8), np.roll(np.arange(8), -1)], axis=1)
"""Ring index pairs (m, m+1) of the 8 fan triangles around a centre."""


def _face_points(axis: int, sign: int) -> np.ndarray:
    """Lattice offsets (9, 3) of a cell face's ring (counter-clockwise seen from outside)
    and centre, for the face with outward normal (axis, sign)."""
    b, c = (axis + 1) % 3, (axis + 2) % 3
    u, v = (b, c) if sign > 0 else (c, b)  # e_u x e_v = the outward normal
    points = np.zeros((9, 3), dtype=np.int64)
    points[:, axis] = 2 if sign > 0 else 0
    points[:8, u], points[:8, v] = _RING[:, 0], _RING[:, 1]
    points[8, u] = points[8, v] = 1
    return points


_FACE_POINTS = [_face_points(a, s) for a, s in _DIRECTIONS]
_SIDES = np.arange(4)
_FACE_TRIANGLES = np.concatenate([  # indices into a face's 9 points
    np.stack([np.full(4, 8), 2 * _SIDES, 2 * _SIDES + 1], axis=1),  # corner, midpoint
    np.stack([np.full(4, 8), 2 * _SIDES + 1, (2 * _SIDES + 2) % 8], axis=1),  # midpoint, corner
    np.stack([np.full(4, 8), 2 * _SIDES, (2 * _SIDES + 2) % 8], axis=1),  # side, no midpoint
    np.array([[0, 2, 4], [0, 4, 6]]),  # a face without midpoints: two triangles
])
"""Candidate triangles of a voxel face: a fan around the centre that takes each side's
midpoint where the support uses it, or two triangles when no side needs one."""


def _trace_table() -> tuple[np.ndarray, np.ndarray]:
    """Triangles of a support cell's side above its underside profile, for every profile.

    A side is the cell face's square (s, w) in [0, 2]^2 (half-voxels; s along the face,
    w up) above the profile through heights (h0, h1, h2) at s = 0, 1, 2. Each of its four
    half-voxel squares is full, empty, or the half above its diagonal.

    Returns:
        int (27, 8, 3, 2) triangles in (s, w), counter-clockwise, indexed by
        ``9*h0 + 3*h1 + h2``, and bool (27, 8), which of them exist.
    """
    table = np.zeros((27, 8, 3, 2), dtype=np.int64)
    valid = np.zeros((27, 8), dtype=bool)
    for h0 in range(3):
        for h1 in range(3):
            for h2 in range(3):
                tris = []
                for col, (left, right) in enumerate(((h0, h1), (h1, h2))):
                    for row in range(2):
                        a, b = (col, row), (col + 1, row)
                        c, d = (col + 1, row + 1), (col, row + 1)
                        if max(left, right) <= row:
                            tris += [(a, b, c), (a, c, d)]
                        elif min(left, right) >= row + 1:
                            continue
                        elif left <= row:  # the profile climbs a -> c
                            tris.append((a, c, d))
                        else:  # the profile falls d -> b
                            tris.append((d, b, c))
                k = 9 * h0 + 3 * h1 + h2
                if tris:
                    table[k, :len(tris)] = tris
                    valid[k, :len(tris)] = True
    return table, valid


_TRACE_TABLE, _TRACE_VALID = _trace_table()
_SIDE_AXES = {  # lateral direction -> (corner at s = 0 in cell offsets, s direction)
    (0, 1): ((2, 0, 0), (0, 1, 0)),
    (0, -1): ((0, 2, 0), (0, -1, 0)),
    (1, 1): ((2, 2, 0), (-1, 0, 0)),
    (1, -1): ((0, 0, 0), (1, 0, 0)),
}


def _neighbour(grid: np.ndarray, axis: int, sign: int, outside: bool) -> np.ndarray:
    """``grid`` shifted so each cell sees its neighbour along (axis, sign)."""
    padded = np.pad(grid, 1, constant_values=outside)
    index = [slice(1, N + 1)] * 3
    index[axis] = slice(1 + sign, N + 1 + sign)
    return padded[tuple(index)]


def _lattice_mesh(voxels: np.ndarray, support: np.ndarray, heights: np.ndarray,
                  cells: np.ndarray, ring: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The voxels-plus-support boundary as an indexed mesh on the half-voxel lattice.

    Args:
        voxels: bool (11, 11, 11) grid; support: bool (11, 11, 11) support cells.
        heights: int8 (23, 23, 11) underside heights; cells: int (m, 3) support cells;
            ring: int (m, 8) their ring heights.

    Returns:
        int (V, 3) lattice points (half-voxels from the grid's lowest corner) and
        int (T, 3) outward-wound triangles.
    """
    solid = voxels | support
    corner = 2 * cells
    points = np.zeros((len(cells), 9, 3), dtype=np.int64)  # ring, then the centre
    points[:, :8, :2] = corner[:, None, :2] + _RING
    points[:, :8, 2] = corner[:, None, 2] + ring
    points[:, 8] = corner + 1
    # the underside faces down: ring order is counter-clockwise from above, so reverse
    parts = [np.stack([points[:, np.full(8, 8)], points[:, _FAN[:, 1]],
                       points[:, _FAN[:, 0]]], axis=2).reshape(-1, 3, 3)]

    for (axis, sign), (start, step) in _SIDE_AXES.items():
        free = support & ~_neighbour(solid, axis, sign, outside=False)
        base = 2 * np.argwhere(free) + np.array(start)
        along = base[:, None, :] + np.arange(3)[:, None] * np.array(step)  # (k, 3, 3)
        profile = heights[along[..., 0], along[..., 1], along[..., 2] // 2]
        code = profile @ np.array([9, 3, 1])
        tris = _TRACE_TABLE[code]  # (k, 8, 3, 2)
        lattice = (base[:, None, None] + tris[..., :1] * np.array(step)
                   + tris[..., 1:] * np.array([0, 0, 1]))
        parts.append(lattice[_TRACE_VALID[code]])

    used = np.zeros((_KEY,) * 3, dtype=bool)  # lattice points the support's mesh uses
    for part in parts:
        used[tuple(part.reshape(-1, 3).T)] = True
    for (axis, sign), offsets in zip(_DIRECTIONS, _FACE_POINTS, strict=True):
        covering = voxels if (axis, sign) == (2, 1) else solid
        exposed = voxels & ~_neighbour(covering, axis, sign, outside=False)
        face = 2 * np.argwhere(exposed)[:, None] + offsets  # (n, 9, 3)
        mid = used[tuple(face[:, 1::2].transpose(2, 0, 1))]  # (n, 4) side midpoints used
        split = mid.any(axis=1, keepdims=True)
        keep = np.concatenate([mid & split, mid & split, ~mid & split, ~split[:, [0, 0]]],
                              axis=1)
        parts.append(face[:, _FACE_TRIANGLES][keep])

    triangles = np.concatenate(parts)
    keys = triangles[..., 0] + _KEY * (triangles[..., 1] + _KEY * triangles[..., 2])
    unique, inverse = np.unique(keys.ravel(), return_inverse=True)
    lattice_points = np.column_stack([unique % _KEY, unique // _KEY % _KEY, unique // _KEY**2])
    return lattice_points, inverse.reshape(-1, 3)


# -- mounts ----------------------------------------------------------------------------------


def _check_mounts(voxels: np.ndarray, support: np.ndarray, voxel_size: float,
                  mounts: Sequence[tuple[np.ndarray, np.ndarray]]) -> None:
    """Refuse a mount that is not on the centre of a free, horizontal-normal voxel face."""
    origin = grid_origin(voxel_size)
    for k, (position, rotation) in enumerate(mounts):
        p = np.asarray(position, dtype=float).reshape(3)
        r = np.asarray(rotation, dtype=float).reshape(3, 3)
        normal = np.round(r[:, 2])
        if (not np.allclose(r.T @ r, np.eye(3), atol=1e-9) or np.linalg.det(r) < 0
                or not np.allclose(r[:, 1], [0, 0, 1], atol=1e-9)
                or not np.allclose(r[:, 2], normal, atol=1e-9)):
            raise ValueError(f"mount {k}: rotation must be a mount frame (y up, z along a "
                             f"horizontal grid axis), got {r.tolist()}")
        cell = (p - normal * voxel_size / 2 - origin) / voxel_size - 0.5
        index = np.round(cell).astype(int)
        if not np.allclose(cell, index, atol=1e-6) or np.any((index < 0) | (index >= N)):
            raise ValueError(f"mount {k}: {p.tolist()} is not the centre of a voxel face")
        if not voxels[tuple(index)]:
            raise ValueError(f"mount {k}: its voxel {(index - HALF).tolist()} is empty")
        out = index + normal.astype(int)
        if np.all((out >= 0) & (out < N)) and (voxels | support)[tuple(out)]:
            raise ValueError(f"mount {k}: the cell outside its face, {(out - HALF).tolist()}, "
                             "holds chassis or support material")


def _cutters(mounts: Sequence[tuple[np.ndarray, np.ndarray]],
             hole: MountHoles) -> tuple[np.ndarray, np.ndarray]:
    """All hole cutters as one mesh: teardrop prisms from ``extension`` outside each face
    to ``depth`` inside, outward-wound.

    Returns:
        float (V, 3) vertices (metres, robot frame) and int (T, 3) triangles.
    """
    profile = hole.profile
    m = len(profile)
    local = np.concatenate([
        np.column_stack([profile, np.full(m, -hole.depth)]),
        np.column_stack([profile, np.full(m, hole.extension)]),
    ])
    i = np.arange(m)
    j = (i + 1) % m
    fan = np.arange(1, m - 1)
    prism = np.concatenate([
        np.column_stack([np.zeros(m - 2, int), fan + 1, fan]),  # inner end, facing -z
        np.column_stack([np.full(m - 2, m), m + fan, m + fan + 1]),  # outer end, +z
        np.column_stack([i, j, m + j]),
        np.column_stack([i, m + j, m + i]),
    ])
    positions = np.array([np.asarray(p, dtype=float).reshape(3) for p, _ in mounts])
    rotations = np.array([np.asarray(r, dtype=float).reshape(3, 3) for _, r in mounts])
    shifted = local + (hole.offsets[:, None, None] * np.array([1.0, 0.0, 0.0]))  # (2, 2m, 3)
    vertices = (np.einsum("mij,hvj->mhvi", rotations, shifted)
                + positions[:, None, None]).reshape(-1, 3)
    count = 2 * len(mounts)
    triangles = (prism + (np.arange(count) * 2 * m)[:, None, None]).reshape(-1, 3)
    return np.ascontiguousarray(vertices), triangles


# -- collision --------------------------------------------------------------------------------


def box_decomposition(voxels: np.ndarray, voxel_size: float) -> tuple[CollisionBox, ...]:
    """Greedy merge of the voxels into disjoint axis-aligned boxes (their exact union).

    Cells are visited bottom layer first; from each cell not yet covered a box grows as
    far as it can along x, then y, then z, over cells that are filled and not covered.

    Args:
        voxels: bool (11, 11, 11) grid.
        voxel_size: voxel edge in metres.

    Returns:
        the boxes, robot frame, metres.
    """
    left = np.asarray(voxels, dtype=bool).copy()
    lo_hi = []
    order = np.argwhere(left.transpose(2, 1, 0))[:, ::-1]  # z-major, then y, then x
    for i, j, k in order.tolist():
        if not left[i, j, k]:
            continue
        nx = int(np.logical_and.accumulate(left[i:, j, k]).sum())
        ny = int(np.logical_and.accumulate(left[i:i + nx, j:, k].all(axis=0)).sum())
        nz = int(np.logical_and.accumulate(left[i:i + nx, j:j + ny, k:].all(axis=(0, 1))).sum())
        left[i:i + nx, j:j + ny, k:k + nz] = False
        lo_hi.append((i, j, k, i + nx, j + ny, k + nz))
    bounds = np.array(lo_hi, dtype=float).reshape(-1, 6) * voxel_size
    origin = grid_origin(voxel_size)
    centres = origin + (bounds[:, :3] + bounds[:, 3:]) / 2
    sizes = bounds[:, 3:] - bounds[:, :3]
    return tuple(CollisionBox(c, s) for c, s in zip(centres, sizes, strict=True))


def support_pieces(cells: np.ndarray, ring: np.ndarray,
                   voxel_size: float) -> tuple[CollisionConvex, ...]:
    """Disjoint convex pieces whose union is the support material exactly.

    Over each of a support cell's 8 fan triangles the underside is one plane, rising at
    45 degrees from one backing voxel face or edge. Triangles on the same plane lie in one
    row of cells of one layer (the plane is within a voxel of its backing face); walking
    that row, neighbouring regions join while their union stays convex, so a run of
    wedges along a wall, with its mitred ends at inner corners, is one prism. Each region
    gives the piece between its underside plane and the layer's top.

    Args:
        cells: int (m, 3) grid indices of the support cells.
        ring: int (m, 8) their ring heights (:func:`are_design.support.ring_heights`).
        voxel_size: voxel edge in metres.

    Returns:
        the pieces, robot frame, metres.
    """
    groups: dict[tuple[int, ...], list[np.ndarray]] = {}
    for cell, heights in zip(cells.tolist(), ring.tolist(), strict=True):
        corner = np.array(cell[:2]) * 2
        for (a, b, c), polygon in _cell_regions(tuple(heights)):
            key = (cell[2], a, b, c - a * int(corner[0]) - b * int(corner[1]))
            groups.setdefault(key, []).append(polygon + corner)
    origin = grid_origin(voxel_size)
    pieces = []
    for (layer, a, b, c), polygons in groups.items():
        along = 1 if a else 0  # a plane rising along x runs along y, and the other way
        polygons.sort(key=lambda q: (q[:, along].min(), q[:, along].max()))
        merged = [polygons[0]]
        for polygon in polygons[1:]:
            joined = _hull(np.concatenate([merged[-1], polygon]))
            if np.isclose(_area(joined), _area(merged[-1]) + _area(polygon)):
                merged[-1] = joined
            else:
                merged.append(polygon)
        for polygon in merged:
            depth = polygon @ np.array([a, b]) + c
            bottom = np.column_stack([polygon, depth + 2 * layer])
            rise = depth < TOP
            top = np.column_stack([polygon[rise], np.full(rise.sum(), TOP + 2 * layer)])
            points = np.concatenate([bottom, top])
            pieces.append(CollisionConvex(origin + points * (voxel_size / 2)))
    return tuple(pieces)


def _hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (k, 2) of integer points, counter-clockwise, without collinear points."""
    unique = np.unique(points, axis=0).tolist()  # sorted by x, then y
    if len(unique) < 3:
        return np.array(unique)

    def chain(seq: list[list[int]]) -> list[list[int]]:
        out: list[list[int]] = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out[:-1]

    return np.array(chain(unique) + chain(unique[::-1]))


def _area(polygon: np.ndarray) -> float:
    """Area of a counter-clockwise polygon (k, 2) (shoelace)."""
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(x @ np.roll(y, -1) - y @ np.roll(x, -1))


def _fan_triangle(m: int) -> np.ndarray:
    """Lattice points (3, 2) of fan triangle m of a cell: centre, ring m, ring m+1."""
    return np.array([(1, 1), RING[m], RING[(m + 1) % 8]])


@cache
def _convex_subsets() -> tuple[int, ...]:
    """Bitmasks of the cell's 8 fan triangles whose union is convex, largest first."""
    out = []
    for mask in range(1, 256):
        members = [m for m in range(8) if mask >> m & 1]
        hull = _hull(np.concatenate([_fan_triangle(m) for m in members]))
        if np.isclose(_area(hull), 0.5 * len(members)):
            out.append(mask)
    return tuple(sorted(out, key=lambda s: -bin(s).count("1")))


@cache
def _cell_regions(heights: tuple[int, ...]) -> tuple[tuple[tuple[int, int, int],
                                                          np.ndarray], ...]:
    """One support cell's convex regions of one underside plane each.

    Args:
        heights: the cell's 8 ring heights (half-voxels).

    Returns:
        ((a, b, c), polygon) pairs: the underside is ``a*X + b*Y + c`` half-voxels above
        the layer's floor over the convex polygon (k, 2), both in lattice offsets from the
        cell's corner. The fan triangles of one plane are covered greedily by convex unions.
    """
    planes: dict[tuple[int, int, int], int] = {}
    for m in range(8):
        tri = _fan_triangle(m)
        h = np.array([1, heights[m], heights[(m + 1) % 8]])
        coeff = np.linalg.solve(np.column_stack([tri, np.ones(3)]), h)
        key = int3(np.rint(coeff))
        planes[key] = planes.get(key, 0) | 1 << m
    regions = []
    for plane, group in planes.items():
        while group:
            subset = next(s for s in _convex_subsets() if s & ~group == 0)
            group &= ~subset
            points = np.concatenate([_fan_triangle(m) for m in range(8) if subset >> m & 1])
            regions.append((plane, _hull(points)))
    return tuple(regions)


def expected_euler_number(voxels: np.ndarray) -> int:
    """The Euler number (V - E + F) the chassis surface must have.

    Twice the Euler characteristic of the union of the closed voxel cubes (V - E + F - C
    of that cube complex): the support fills concave corners and the holes are blind, so
    neither adds a handle. For one body, genus = 1 - this / 2.

    Args:
        voxels: bool (11, 11, 11) repaired grid.
    """
    padded = np.pad(np.asarray(voxels, dtype=bool), 1)
    chi = 0
    for spans in product((False, True), repeat=3):  # which axes a cell spans
        present = padded
        for axis, span in enumerate(spans):
            if not span:  # a cell on a lattice plane exists when a cube on either side does
                lo, hi = [slice(None)] * 3, [slice(None)] * 3
                lo[axis], hi[axis] = slice(0, -1), slice(1, None)
                present = present[tuple(lo)] | present[tuple(hi)]
        chi += (-1) ** sum(spans) * int(present.sum())
    return 2 * chi


def collision_volume(pieces: Sequence[Collision]) -> float:
    """Total volume of collision pieces (m^3): the union's volume when they are disjoint.

    Boxes and hulls are summed, so overlapping pieces would count twice; the pieces of
    :func:`chassis_solid` are disjoint (boxes tile the voxels, convex pieces partition the
    support cells' material), so for them this is the union's exact volume.
    """
    total = 0.0
    for piece in pieces:
        if isinstance(piece, CollisionBox):
            total += float(np.prod(piece.size))
        else:
            total += float(ConvexHull(piece.vertices).volume)
    return total
