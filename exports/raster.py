"""A z-buffered triangle rasteriser in numpy: orthographic, flat-shaded views of a robot.

Faster than drawing thousands of polygons with matplotlib (the assembly sheet's five
views take about a third of the time) and exact where triangles overlap: each pixel
centre takes the colour of the nearest triangle that covers it. Shading is that of
:mod:`exports.preview` (a fixed light, back faces culled). No antialiasing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from are_design.robot_model import RobotModel
from exports.preview import LIGHT, view_rotation


@dataclass(frozen=True)
class View:
    """A rendered view: RGB pixels (h, w, 3) and where they lie in camera axes (metres):
    ``extent`` = (left, right, bottom, top); ``rotation`` maps the robot frame to camera
    axes (x right, y up, z towards the viewer)."""

    image: np.ndarray
    extent: tuple[float, float, float, float]
    rotation: np.ndarray


def view_triangles(model: RobotModel, rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Front-facing triangles of every visual, in camera axes (k, 3, 3), and RGB (k, 3)."""
    poses = model.link_poses()
    tris, colours = [], []
    for link in model.links:
        pose = poses[link.name]
        for visual in link.visuals:
            world = visual.mesh.vertices @ pose[:3, :3].T + pose[:3, 3]
            normals = visual.mesh.face_normals @ pose[:3, :3].T
            facing = normals @ rotation[2] > 1e-9
            tris.append((world @ rotation.T)[visual.mesh.faces[facing]])
            shade = 0.35 + 0.65 * np.clip(normals[facing] @ LIGHT, 0, 1)
            colours.append(np.asarray(visual.rgba)[None, :3] * shade[:, None])
    return np.concatenate(tris), np.clip(np.concatenate(colours), 0, 1)


def rasterise(tris: np.ndarray, colours: np.ndarray, top_left: tuple[float, float],
              size: tuple[int, int], scale: float) -> np.ndarray:
    """Draw triangles with a z-buffer.

    Args:
        tris: (k, 3, 3) vertices in camera axes (x right, y up, z towards the viewer).
        colours: (k, 3) RGB in [0, 1].
        top_left: camera (x, y) of the image's top-left corner, metres.
        size: (width, height) in pixels.
        scale: pixels per metre.

    Returns:
        uint8 (height, width, 3), white where no triangle covers a pixel centre.
    """
    w, h = size
    u = (tris[..., 0] - top_left[0]) * scale - 0.5  # pixel-centre coordinates
    v = (top_left[1] - tris[..., 1]) * scale - 0.5
    u0 = np.clip(np.ceil(u.min(1)), 0, w).astype(np.int64)
    u1 = np.clip(np.floor(u.max(1)), -1, w - 1).astype(np.int64)
    v0 = np.clip(np.ceil(v.min(1)), 0, h).astype(np.int64)
    v1 = np.clip(np.floor(v.max(1)), -1, h - 1).astype(np.int64)
    nu, nv = np.maximum(u1 - u0 + 1, 0), np.maximum(v1 - v0 + 1, 0)
    # edge functions e_i(p) = a_i * pu + b_i * pv + c_i, >= 0 inside (any winding)
    a = v[:, [1, 2, 0]] - v[:, [2, 0, 1]]
    b = u[:, [2, 0, 1]] - u[:, [1, 2, 0]]
    c = u[:, [1, 2, 0]] * v[:, [2, 0, 1]] - u[:, [2, 0, 1]] * v[:, [1, 2, 0]]
    area = c.sum(axis=1)
    sign = np.sign(area)[:, None]
    a, b, c = a * sign, b * sign, c * sign
    count = np.where(np.abs(area) > 1e-9, nu * nv, 0)
    tri = np.repeat(np.arange(len(tris)), count)
    local = np.arange(tri.size) - np.repeat(np.cumsum(count) - count, count)
    width = nu[tri]
    pu, pv = u0[tri] + local % width, v0[tri] + local // width
    e = a[tri] * pu[:, None] + b[tri] * pv[:, None] + c[tri]
    inside = (e >= 0).all(axis=1)
    tri, pu, pv, e = tri[inside], pu[inside], pv[inside], e[inside]
    depth = (e * tris[tri, :, 2][:, [0, 1, 2]]).sum(axis=1) / e.sum(axis=1)
    pixel = pv * w + pu
    order = np.lexsort((depth, pixel))
    pixel, tri = pixel[order], tri[order]
    nearest = np.append(pixel[1:] != pixel[:-1], True)
    image = np.full((h * w, 3), 255, dtype=np.uint8)
    image[pixel[nearest]] = np.round(colours[tri[nearest]] * 255).astype(np.uint8)
    return image.reshape(h, w, 3)


def render_views(model: RobotModel, directions: list[tuple[float, float]], *,
                 width: int = 360, pad: float = 0.05) -> list[View]:
    """Views of a robot from (azimuth, elevation) directions in degrees, at one scale.

    Args:
        model: the robot at rest.
        directions: the view directions.
        width: pixels across the widest view (the scale of every view).
        pad: margin around each view, as a fraction of the widest view.

    Returns:
        one :class:`View` per direction.
    """
    prepared = []
    for azimuth, elevation in directions:
        rotation = view_rotation(azimuth, elevation)
        tris, colours = view_triangles(model, rotation)
        flat = tris.reshape(-1, 3)
        prepared.append((rotation, tris, colours, flat.min(axis=0), flat.max(axis=0)))
    widest = max(hi[0] - lo[0] for _, _, _, lo, hi in prepared) * (1 + 2 * pad)
    scale = width / widest
    views = []
    for rotation, tris, colours, lo, hi in prepared:
        margin = pad * widest
        left, top = lo[0] - margin, hi[1] + margin
        size = (int(np.ceil((hi[0] - lo[0] + 2 * margin) * scale)),
                int(np.ceil((hi[1] - lo[1] + 2 * margin) * scale)))
        image = rasterise(tris, colours, (left, top), size, scale)
        views.append(View(image, (left, left + size[0] / scale, top - size[1] / scale, top),
                          rotation))
    return views


__all__ = ["View", "rasterise", "render_views", "view_triangles"]
