"""An independent checker of every design rule (docs/method/design-space.md), for the tests.

It is written without the decoder's helpers: plain loops over the grid, and point
sampling for the organ solids, so that a bug in the decoder's fast paths cannot hide
itself in the check.
"""

from __future__ import annotations

from collections import deque
from itertools import product

import numpy as np

from are_design import Catalogue, Design
from are_design.placed_shapes import CORRIDOR_TOP

N, H = 11, 5


def _filled(grid: np.ndarray, x: int, y: int, z: int) -> bool:
    inside = all(0 <= v < N for v in (x, y, z))
    return bool(inside and grid[x, y, z])


def _connected(cells: list[tuple[int, int, int]]) -> bool:
    if not cells:
        return True
    members = set(cells)
    seen, queue = {cells[0]}, deque([cells[0]])
    while queue:
        x, y, z = queue.popleft()
        for dx, dy, dz in ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)):
            nxt = (x + dx, y + dy, z + dz)
            if nxt in members and nxt not in seen:
                seen.add(nxt)
                queue.append(nxt)
    return len(seen) == len(members)


def _sample_points(kind: str, centre: np.ndarray, half: np.ndarray, radius: float,
                   axis: int) -> np.ndarray:
    """Points strictly inside one robot-frame shape (7 per axis of its bounding box)."""
    f = np.linspace(-0.95, 0.95, 7)
    pts = centre + np.stack(np.meshgrid(f, f, f, indexing="ij"), -1).reshape(-1, 3) * half
    if kind == "sphere":
        pts = pts[np.linalg.norm(pts - centre, axis=1) < radius * 0.999]
    elif kind == "cylinder":
        planar = np.delete(pts - centre, axis, axis=1)
        pts = pts[np.linalg.norm(planar, axis=1) < radius * 0.999]
    return pts


def organ_solids(design: Design, catalogue: Catalogue) -> list[list[dict]]:
    """Each organ's shapes in the robot frame (kind, centre, half, radius, axis, contact)."""
    solids = []
    for organ in design.organs:
        rot = np.array(organ.rotation)
        pos = np.array(organ.position)
        shapes = []
        for s in catalogue.components[organ.type].shapes:
            local_half = s.half_extents()
            half = np.abs(rot) @ local_half
            shapes.append({"kind": s.kind, "centre": pos + rot @ np.array(s.centre),
                           "half": half, "radius": s.radius,
                           "axis": int(np.argmax(np.abs(rot[:, s.axis]))),
                           "contact": s.floor_contact})
        solids.append(shapes)
    return solids


def printed_cells(voxels: np.ndarray) -> np.ndarray:
    """Voxels plus the cells straight under a voxel that are empty: the printed chassis
    puts 45-degree support material there, so organs must keep out of them too."""
    cells = voxels.copy()
    cells[:, :, :-1] |= voxels[:, :, 1:]
    return cells


def _inside_voxels(design: Design, pts: np.ndarray, margin: float) -> np.ndarray:
    s = design.voxel_size
    rel = (pts - np.array([-(H + 0.5) * s, -(H + 0.5) * s, 0.0])) / s
    idx = np.floor(rel).astype(int)
    frac = rel - idx
    ok = np.all((idx >= 0) & (idx < N), axis=1)
    deep = np.all((frac > margin / s) & (frac < 1 - margin / s), axis=1)
    hit = np.zeros(len(pts), dtype=bool)
    hit[ok] = printed_cells(design.voxels)[idx[ok, 0], idx[ok, 1], idx[ok, 2]]
    return hit & deep


def _inside_shape(shape: dict, pts: np.ndarray, margin: float) -> np.ndarray:
    d = pts - shape["centre"]
    if shape["kind"] == "box":
        return np.all(np.abs(d) < shape["half"] - margin, axis=1)
    if shape["kind"] == "sphere":
        return np.linalg.norm(d, axis=1) < shape["radius"] - margin
    a = shape["axis"]
    planar = np.linalg.norm(np.delete(d, a, axis=1), axis=1)
    return (np.abs(d[:, a]) < shape["half"][a] - margin) & (planar < shape["radius"] - margin)


def rule_violations(design: Design, catalogue: Catalogue) -> list[str]:
    """Every broken rule of docs/method/design-space.md, as readable strings (empty if none)."""
    g = design.voxels
    bad: list[str] = []
    coords = [tuple(int(v) for v in c) for c in np.argwhere(g)]
    # base ring and head column
    for i, j in product(range(N), range(N)):
        x, y = i - H, j - H
        ring = max(abs(x), abs(y)) <= 3 and not (max(abs(x), abs(y)) <= 2)
        if ring and not g[i, j, 0]:
            bad.append(f"base ring voxel ({x}, {y}, -5) missing")
        if max(abs(x), abs(y)) <= 2 and g[i, j, :].any():
            bad.append(f"head column ({x}, {y}) not empty")
    if not _connected(coords):
        bad.append("chassis is not one face-connected body")
    for x, y, z in coords:
        if z > 0 and not any(_filled(g, x + dx, y + dy, z - 1)
                             for dx, dy in product((-1, 0, 1), repeat=2)):
            bad.append(f"voxel {(x - H, y - H, z - H)} has no support below")
    for px, py, pz in product(range(N + 1), repeat=3):  # grid points, cells around each
        cells = [(px - 1 + a, py - 1 + b, pz - 1 + c) for a, b, c in product((0, 1), repeat=3)]
        full = [c for c in cells if _filled(g, *c)]
        empty = [c for c in cells if not _filled(g, *c)]
        if not (_connected(full) and _connected(empty)):
            bad.append(f"edge- or corner-only contact at grid point {(px, py, pz)}")
    outside = {(x, y, z) for x, y, z in product(range(-1, N + 1), repeat=3)
               if not all(0 <= v < N for v in (x, y, z))}
    empties = [c for c in product(range(N), repeat=3) if not g[c]]
    if not _connected(list(outside) + empties):
        bad.append("the chassis encloses a cavity")
    # organs
    if len(design.organs) > 8:
        bad.append(f"{len(design.organs)} organs (max 8)")
    if sum(o.type == "limb" for o in design.organs) > 4:
        bad.append("more than 4 limbs")
    for o in design.organs:
        x, y, z = (v + H for v in o.voxel)
        nx, ny = o.normal
        if not g[x, y, z]:
            bad.append(f"organ at empty voxel {o.voxel}")
        if (nx, ny) not in {(1, 0), (-1, 0), (0, 1), (0, -1)}:
            bad.append(f"organ on a face with normal {o.normal}")
        if _filled(g, x + nx, y + ny, z):
            bad.append(f"organ at {o.voxel} faces a filled neighbour")
    eps = 2 * catalogue.intersection_tolerance
    solids = organ_solids(design, catalogue)
    hl, hh = catalogue.head_box(design.voxel_size)
    head = {"kind": "box", "centre": (hl + hh) / 2, "half": (hh - hl) / 2}
    for i, shapes in enumerate(solids):
        name = f"organ {i} ({design.organs[i].type} at {design.organs[i].voxel})"
        for s in shapes:
            low = s["centre"][2] - (s["radius"] if s["kind"] == "sphere" else s["half"][2])
            limit = catalogue.floor_contact_tolerance if s["contact"] else 1e-9
            if low < -limit - 1e-12:
                bad.append(f"{name} reaches {low * 1000:.2f} mm below the floor")
            pts = _sample_points(s["kind"], s["centre"], s["half"], s["radius"], s["axis"])
            if _inside_voxels(design, pts, eps).any():
                bad.append(f"{name} intersects the chassis")
            if _inside_shape(head, pts, eps).any():
                bad.append(f"{name} intersects the head")
            for j, other in enumerate(solids[:i]):
                if any(_inside_shape(t, pts, eps).any() for t in other):
                    bad.append(f"{name} intersects organ {j}")
            # corridor: the shape's footprint from its top up to the corridor top
            top = s["centre"][2] + s["half"][2]
            f = np.linspace(-0.95, 0.95, 7)
            zs = np.concatenate([np.linspace(top + eps, top + 0.3, 31), [CORRIDOR_TOP - 1]])
            grid_pts = np.stack(np.meshgrid(f, f, indexing="ij"), -1).reshape(-1, 2)
            xy = s["centre"][:2] + grid_pts * s["half"][:2]
            corridor = np.array([[px, py, pz] for px, py in xy for pz in zs])
            if _inside_voxels(design, corridor, eps).any():
                bad.append(f"{name}: assembly corridor crosses the chassis")
            for j, other in enumerate(solids[:i]):
                if any(_inside_shape(t, corridor, eps).any() for t in other):
                    bad.append(f"{name}: assembly corridor crosses organ {j}")
    return bad
