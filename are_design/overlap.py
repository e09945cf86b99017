"""Exact overlap tests between axis-aligned primitives (metres).

Boxes are axis-aligned, cylinder axes are coordinate axes: that is all an organ on a
+-x/+-y face can be (see :mod:`are_design.catalogue`). Two solids *overlap* when they
interpenetrate by more than ``eps``; touching does not count. The one approximation:
two cylinders with different axes are tested as one cylinder against the other's
bounding box (conservative: it may reject, never accept, an intersection).
"""

from __future__ import annotations

import numpy as np

from are_design.grid import N, grid_origin
from are_design.placed_shapes import PlacedShapes

BOX, CYLINDER, SPHERE = 0, 1, 2


def shapes_vs_boxes(shapes: PlacedShapes, lo: np.ndarray, hi: np.ndarray,
                    eps: float) -> np.ndarray:
    """Which shape overlaps which box.

    Args:
        shapes: k placed shapes (absolute positions).
        lo, hi: (m, 3) box corners, the same for every shape; or (k, m, 3), per shape.
        eps: penetration depth below which contact is not overlap.

    Returns:
        bool (k, m).
    """
    if lo.ndim == 2:
        lo, hi = lo[None], hi[None]
    c = shapes.centre[:, None, :]
    s_lo, s_hi = c - shapes.half[:, None, :], c + shapes.half[:, None, :]
    depth = np.minimum(s_hi, hi) - np.maximum(s_lo, lo)  # (k, m, 3)
    gap = np.maximum(np.maximum(lo - c, c - hi), 0.0)
    on_axis = np.eye(3, dtype=bool)[shapes.axis][:, None, :]  # cylinder axis, (k, 1, 3)
    r = shapes.radius[:, None]
    box = np.all(depth > eps, axis=2)
    sphere = np.sqrt((gap**2).sum(axis=2)) < r - eps
    radial = np.sqrt(np.where(on_axis, 0.0, gap**2).sum(axis=2)) < r - eps
    axial = np.where(on_axis, depth, np.inf).min(axis=2) > eps
    kind = shapes.kind[:, None]
    return np.where(kind == BOX, box, np.where(kind == SPHERE, sphere, radial & axial))


def _round_vs_box(kind: int, c: list[float], r: float, half_axis: float, axis: int,
                  lo: list[float], hi: list[float], eps: float) -> bool:
    """Exact test of one sphere or cylinder against one box (plain floats)."""
    gap = [max(lo[i] - c[i], 0.0, c[i] - hi[i]) for i in range(3)]
    if kind == SPHERE:
        return gap[0] ** 2 + gap[1] ** 2 + gap[2] ** 2 < (r - eps) ** 2 if r > eps else False
    depth = min(hi[axis], c[axis] + half_axis) - max(lo[axis], c[axis] - half_axis)
    radial = sum(g * g for i, g in enumerate(gap) if i != axis)
    return depth > eps and r > eps and radial < (r - eps) ** 2


def _round_vs_round(a: dict, b: dict, eps: float) -> bool:
    """Exact test of two round shapes (a cylinder pair with crossed axes: conservative)."""
    if a["kind"] == SPHERE and b["kind"] == CYLINDER:
        a, b = b, a
    d = [b["c"][i] - a["c"][i] for i in range(3)]
    if a["kind"] == SPHERE:  # sphere-sphere
        return sum(v * v for v in d) < (a["r"] + b["r"] - eps) ** 2
    axis = a["axis"]
    planar = sum(v * v for i, v in enumerate(d) if i != axis) ** 0.5
    if b["kind"] == SPHERE:
        axial_gap = max(abs(d[axis]) - a["half"][axis], 0.0)
        radial_gap = max(planar - a["r"], 0.0)
        return axial_gap**2 + radial_gap**2 < (b["r"] - eps) ** 2
    if axis != b["axis"]:  # cylinder against the other cylinder's bounding box
        lo = [b["c"][i] - b["half"][i] for i in range(3)]
        hi = [b["c"][i] + b["half"][i] for i in range(3)]
        return _round_vs_box(CYLINDER, a["c"], a["r"], a["half"][axis], axis, lo, hi, eps)
    depth = a["half"][axis] + b["half"][axis] - abs(d[axis])
    return depth > eps and planar < a["r"] + b["r"] - eps


def _shape(s: PlacedShapes, i: int) -> dict:
    return {"kind": int(s.kind[i]), "c": s.centre[i].tolist(), "half": s.half[i].tolist(),
            "r": float(s.radius[i]), "axis": int(s.axis[i])}


def _shape_vs_box(shape: dict, lo: list[float], hi: list[float], eps: float) -> bool:
    if shape["kind"] == BOX:
        return True  # the caller has seen the bounding boxes overlap
    axis = shape["axis"]
    return _round_vs_box(shape["kind"], shape["c"], shape["r"], shape["half"][axis], axis, lo,
                         hi, eps)


def _near(lo_a: np.ndarray, hi_a: np.ndarray, lo_b: np.ndarray, hi_b: np.ndarray,
          eps: float) -> np.ndarray:
    """Pairs (i, j) whose boxes a[i] and b[j] overlap by more than eps: int (p, 2)."""
    depth = np.minimum(hi_a[:, None], hi_b[None]) - np.maximum(lo_a[:, None], lo_b[None])
    return np.argwhere(np.all(depth > eps, axis=2))


def shapes_vs_shapes(a: PlacedShapes, b: PlacedShapes, eps: float) -> bool:
    """Whether any shape of ``a`` overlaps any shape of ``b`` (bounding boxes first)."""
    for i, j in _near(a.centre - a.half, a.centre + a.half, b.centre - b.half,
                      b.centre + b.half, eps).tolist():
        sa, sb = _shape(a, i), _shape(b, j)
        if sa["kind"] == BOX or sb["kind"] == BOX:
            box, other = (sa, sb) if sa["kind"] == BOX else (sb, sa)
            lo = [box["c"][k] - box["half"][k] for k in range(3)]
            hi = [box["c"][k] + box["half"][k] for k in range(3)]
            if _shape_vs_box(other, lo, hi, eps):
                return True
        elif _round_vs_round(sa, sb, eps):
            return True
    return False


def shapes_hit_box(shapes: PlacedShapes, lo: np.ndarray, hi: np.ndarray, eps: float
                   ) -> np.ndarray:
    """Which shapes overlap the one box (lo, hi), each (3,): bool (k,)."""
    s_lo, s_hi = shapes.centre - shapes.half, shapes.centre + shapes.half
    hits = np.all(np.minimum(s_hi, hi) - np.maximum(s_lo, lo) > eps, axis=1)
    lo_list, hi_list = lo.tolist(), hi.tolist()
    for i in np.flatnonzero(hits & (shapes.kind != BOX)).tolist():
        hits[i] = _shape_vs_box(_shape(shapes, i), lo_list, hi_list, eps)
    return hits


def shapes_meet_boxes(shapes: PlacedShapes, lo: np.ndarray, hi: np.ndarray, eps: float) -> bool:
    """Whether any shape overlaps any box (lo, hi), each (m, 3): bounding boxes first."""
    for i, j in _near(shapes.centre - shapes.half, shapes.centre + shapes.half, lo, hi,
                      eps).tolist():
        if _shape_vs_box(_shape(shapes, i), lo[j].tolist(), hi[j].tolist(), eps):
            return True
    return False


class VoxelQuery:
    """Fast questions about the filled voxels of one grid: count in a box, exact overlap."""

    def __init__(self, voxels: np.ndarray, voxel_size: float, eps: float) -> None:
        self.voxels = voxels
        self.size = voxel_size
        self.eps = eps
        self.origin = grid_origin(voxel_size)
        table = np.zeros((N + 1,) * 3, dtype=np.int32)
        table[1:, 1:, 1:] = voxels.cumsum(0).cumsum(1).cumsum(2)
        self._table = table

    def cell_range(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Index ranges [i0, i1) of the cells that boxes (..., 3) overlap by more than eps."""
        i0 = np.floor((lo + self.eps - self.origin) / self.size).astype(int)
        i1 = np.ceil((hi - self.eps - self.origin) / self.size).astype(int)
        i0 = np.clip(i0, 0, N)
        return i0, np.clip(np.maximum(i1, i0), 0, N)

    def count(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Filled voxels overlapping each box (..., 3) by more than eps: int (...)."""
        i0, i1 = self.cell_range(lo, hi)
        t = self._table
        x0, y0, z0 = i0[..., 0], i0[..., 1], i0[..., 2]
        x1, y1, z1 = i1[..., 0], i1[..., 1], i1[..., 2]
        return (t[x1, y1, z1] - t[x0, y1, z1] - t[x1, y0, z1] - t[x1, y1, z0]
                + t[x0, y0, z1] + t[x0, y1, z0] + t[x1, y0, z0] - t[x0, y0, z0])

    def shape_hits(self, shapes: PlacedShapes) -> np.ndarray:
        """Which of ``shapes`` (absolute positions) overlap a filled voxel: bool (k,)."""
        lo, hi = shapes.centre - shapes.half, shapes.centre + shapes.half
        hits = self.count(lo, hi) > 0
        refine = np.flatnonzero(hits & (shapes.kind != BOX))
        if len(refine):
            hits[refine] = self._round_hits(
                PlacedShapes(*(getattr(shapes, f)[refine] for f in PlacedShapes.FIELDS)))
        return hits

    def _round_hits(self, shapes: PlacedShapes) -> np.ndarray:
        """Exact voxel test for shapes, each against the filled cells of its own window."""
        i0, i1 = self.cell_range(shapes.centre - shapes.half, shapes.centre + shapes.half)
        span = int((i1 - i0).max())
        window = np.stack(np.meshgrid(*[np.arange(span)] * 3, indexing="ij"), -1).reshape(-1, 3)
        cells = i0[:, None, :] + window[None]  # (k, w, 3)
        valid = np.all(cells < i1[:, None, :], axis=2)
        cells = np.minimum(cells, N - 1)
        valid &= self.voxels[cells[..., 0], cells[..., 1], cells[..., 2]]
        corner = self.origin + cells * self.size
        return (shapes_vs_boxes(shapes, corner, corner + self.size, self.eps) & valid).any(1)
