"""Solids of the bought parts: each component link's shapes as one watertight mesh.

The primitives of :mod:`are_design.catalogue` are the parts' geometry; a link's solid is
their exact union (manifold3d), so what is drawn, exported and collided is one thing.
"""

from __future__ import annotations

from functools import lru_cache

import manifold3d
import numpy as np
import trimesh

from are_design.catalogue import Shape

SEGMENTS = 32  # facets around a cylinder or sphere


def shape_manifold(shape: Shape) -> manifold3d.Manifold:
    """One primitive as a manifold in its frame (metres)."""
    if shape.kind == "box":
        solid = manifold3d.Manifold.cube(list(shape.size), True)
    elif shape.kind == "sphere":
        solid = manifold3d.Manifold.sphere(shape.radius, SEGMENTS)
    else:
        solid = manifold3d.Manifold.cylinder(shape.length, shape.radius, shape.radius,
                                             SEGMENTS, True)
        if shape.axis == 0:
            solid = solid.rotate([0.0, 90.0, 0.0])
        elif shape.axis == 1:
            solid = solid.rotate([90.0, 0.0, 0.0])
    return solid.translate(list(shape.centre))


def to_trimesh(solid: manifold3d.Manifold) -> trimesh.Trimesh:
    """A manifold as a trimesh (no processing: the manifold is already closed)."""
    mesh = solid.to_mesh()
    return trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3].astype(float),
                           np.asarray(mesh.tri_verts), process=False)


@lru_cache(maxsize=256)
def _union(shapes: tuple[Shape, ...]) -> trimesh.Trimesh:
    return to_trimesh(manifold3d.Manifold.batch_boolean(
        [shape_manifold(s) for s in shapes], manifold3d.OpType.Add))


def link_solid(shapes: tuple[Shape, ...], offset: np.ndarray) -> trimesh.Trimesh:
    """The union of ``shapes`` (mount frame) moved by ``-offset`` into a link frame.

    Args:
        shapes: the link's primitives, mount frame, metres.
        offset: (3,) the link frame's origin in the mount frame.

    Returns:
        a new watertight mesh (the cached one is never handed out).
    """
    mesh = _union(shapes).copy()
    mesh.apply_translation(-np.asarray(offset, dtype=float))
    return mesh
