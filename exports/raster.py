"""A z-buffered triangle rasteriser in numpy: orthographic, flat-shaded views of a robot.

Every picture of a robot the toolkit draws (``preview.png``, the assembly sheet's views,
the report's gallery) comes from here. It is exact where triangles overlap: each pixel
centre takes the colour of the nearest triangle that covers it. Triangles are filled one
pixel row at a time (each row's span from the three edge functions), so only covered
pixels are visited. Back faces are culled; faces are shaded by a fixed light
(:data:`LIGHT`). No antialiasing.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import ImageFont

from are_design.robot_model import RobotModel

LIGHT = np.array([0.4, -0.5, 0.77]) / np.linalg.norm([0.4, -0.5, 0.77])
"""Direction towards the light, robot frame (unit vector)."""


@dataclass(frozen=True)
class View:
    """A rendered view: RGB pixels (h, w, 3) and where they lie in camera axes (metres):
    ``extent`` = (left, right, bottom, top); ``rotation`` maps the robot frame to camera
    axes (x right, y up, z towards the viewer)."""

    image: np.ndarray
    extent: tuple[float, float, float, float]
    rotation: np.ndarray


def view_rotation(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Rotation (3, 3) from the robot frame to camera axes (x right, y up, z to viewer)."""
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    towards = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    right = np.cross([0.0, 0.0, 1.0], towards)
    right /= np.linalg.norm(right)
    up = np.cross(towards, right)
    return np.stack([right, up, towards])


@dataclass(frozen=True)
class Triangles:
    """Every visual triangle of a robot at rest, robot frame: corners (k, 3, 3), unit
    normals (k, 3) and RGB (k, 3) shaded by :data:`LIGHT`."""

    corners: np.ndarray
    normals: np.ndarray
    colours: np.ndarray

    @classmethod
    def of(cls, model: RobotModel) -> Triangles:
        """The triangles of every visual solid of ``model`` at rest."""
        poses = model.link_poses()
        corners, normals, colours = [], [], []
        for link in model.links:
            pose = poses[link.name]
            for visual in link.visuals:
                world = visual.mesh.vertices @ pose[:3, :3].T + pose[:3, 3]
                corners.append(world[visual.mesh.faces])
                normals.append(visual.mesh.face_normals @ pose[:3, :3].T)
                colours.append(np.broadcast_to(np.asarray(visual.rgba)[:3],
                                               (len(visual.mesh.faces), 3)))
        normals_all = np.concatenate(normals)
        shade = 0.35 + 0.65 * np.clip(normals_all @ LIGHT, 0, 1)
        return cls(np.concatenate(corners), normals_all,
                   np.clip(np.concatenate(colours) * shade[:, None], 0, 1))

    def facing(self, rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The triangles facing the camera, in camera axes (k, 3, 3), and their RGB."""
        front = self.normals @ rotation[2] > 1e-9
        return self.corners[front] @ rotation.T, self.colours[front]


def _consecutive(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Runs of ``counts[i]`` consecutive integers from ``starts[i]``, one after the other
    (int32: less to move)."""
    first = (starts - (np.cumsum(counts) - counts)).astype(np.int32)
    return np.arange(counts.sum(), dtype=np.int32) + np.repeat(first, counts)


def _run_sums(values: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Sums of consecutive runs of ``values``, ``lengths[i]`` long (0 for an empty run)."""
    total = np.concatenate([[0], np.cumsum(values)])
    return np.diff(total[np.cumsum(lengths)], prepend=0)


def rasterise(tris: np.ndarray, colours: np.ndarray, top_left: tuple[float, float],
              size: tuple[int, int], scale: float) -> np.ndarray:
    """Draw triangles with a z-buffer.

    Per-row and per-pixel values are gathered with ``take`` (about twice as fast as
    indexing with an index array, the same values); values of a whole triangle (its depth
    slope along rows, its index) are repeated once per triangle, not once per row.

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
    # edge functions e_i(p) = a_i * pu + b_i * pv + c_i, >= 0 inside (any winding)
    a = v[:, [1, 2, 0]] - v[:, [2, 0, 1]]
    b = u[:, [2, 0, 1]] - u[:, [1, 2, 0]]
    c = u[:, [1, 2, 0]] * v[:, [2, 0, 1]] - u[:, [2, 0, 1]] * v[:, [1, 2, 0]]
    area = c.sum(axis=1)
    drawn = np.flatnonzero(np.abs(area) > 1e-9)
    sign = np.sign(area[drawn])[:, None]
    a, b, c, v = a[drawn] * sign, b[drawn] * sign, c[drawn] * sign, v[drawn]
    # depth is affine in the pixel: (e . z) / sum(e), and sum(e) = |area|
    z = tris[drawn, :, 2] / np.abs(area[drawn])[:, None]
    za, zb, zc = ((k * z).sum(axis=1) for k in (a, b, c))
    # on a row pv, edge i bounds pu from below (a_i > 0) or above (a_i < 0) at
    # -(b_i pv + c_i) / a_i; an edge along the row (a_i = 0) bounds no pixel of the rows
    # between the triangle's top and bottom. Edge by edge: numpy is slow across 3 columns
    with np.errstate(divide="ignore", invalid="ignore"):
        slope, offset = (-b / a).T, (-c / a).T
    a = a.T
    slope[a == 0] = 0.0
    v0 = np.clip(np.ceil(v.min(axis=1)), 0, h).astype(np.int64)
    v1 = np.clip(np.floor(v.max(axis=1)), -1, h - 1).astype(np.int64)
    rows = np.maximum(v1 - v0 + 1, 0)
    tri, pv = np.repeat(np.arange(len(rows), dtype=np.int32), rows), _consecutive(v0, rows)
    lower, upper = np.full(tri.size, -np.inf), np.full(tri.size, np.inf)
    for i in range(3):
        bound = slope[i].take(tri) * pv + offset[i].take(tri)
        side = a[i].take(tri)
        np.maximum(lower, bound, out=lower, where=side > 0)
        np.minimum(upper, bound, out=upper, where=side < 0)
    lo = np.clip(np.ceil(lower), 0, w).astype(np.int64)
    hi = np.clip(np.floor(upper), -1, w - 1).astype(np.int64)
    # the pixels of each row's span: depth is affine along the row (repeating per-row and
    # per-triangle values is cheaper than gathering them per pixel)
    counts = np.maximum(hi - lo + 1, 0)
    pixels_per_tri = _run_sums(counts, rows)
    pu = _consecutive(lo, counts)
    depth = (np.repeat(zb.take(tri) * pv + zc.take(tri), counts)
             + np.repeat(za, pixels_per_tri) * pu)
    pixel = pu + np.repeat(pv * w, counts)
    nearest = np.full(h * w, -np.inf)
    np.maximum.at(nearest, pixel, depth)
    front = np.flatnonzero(depth == nearest.take(pixel))
    winner = np.full(h * w, -1, dtype=np.int32)
    owner = np.repeat(drawn.astype(np.int32), pixels_per_tri).take(front)
    np.maximum.at(winner, pixel.take(front), owner)  # ties: the last triangle
    rgb = np.vstack([np.round(colours * 255), [255.0, 255.0, 255.0]]).astype(np.uint8)
    return rgb.take(winner, axis=0).reshape(h, w, 3)  # -1: the last row, white


def render_views(model: RobotModel, directions: list[tuple[float, float]], *,
                 width: int = 360, height: int | None = None, pad: float = 0.05,
                 scene: Triangles | None = None) -> list[View]:
    """Views of a robot from (azimuth, elevation) directions in degrees, at one scale.

    Args:
        model: the robot at rest.
        directions: the view directions.
        width: pixels across the widest view (the scale of every view).
        height: at most this many pixels up the tallest view (the scale shrinks to fit).
        pad: margin around each view, as a fraction of the widest view's robot.
        scene: ``Triangles.of(model)`` when the caller has it already (several pictures of
            one robot share it); default: computed here.

    Returns:
        one :class:`View` per direction.
    """
    if scene is None:
        scene = Triangles.of(model)
    prepared = []
    for azimuth, elevation in directions:
        rotation = view_rotation(azimuth, elevation)
        tris, colours = scene.facing(rotation)
        flat = tris.reshape(-1, 3)
        prepared.append((rotation, tris, colours, flat.min(axis=0), flat.max(axis=0)))
    margin = pad * max(hi[0] - lo[0] for _, _, _, lo, hi in prepared)
    widest = max(hi[0] - lo[0] for _, _, _, lo, hi in prepared) + 2 * margin
    scale = width / widest
    if height is not None:
        tallest = max(hi[1] - lo[1] for _, _, _, lo, hi in prepared) + 2 * margin
        scale = min(scale, height / tallest)
    views = []
    for rotation, tris, colours, lo, hi in prepared:
        left, top = lo[0] - margin, hi[1] + margin
        width, height = (int(np.ceil((hi[k] - lo[k] + 2 * margin) * scale - 1e-9))
                         for k in (0, 1))  # less a rounding error: width and height fit
        size = (width, height)
        image = rasterise(tris, colours, (left, top), size, scale)
        views.append(View(image, (left, left + size[0] / scale, top - size[1] / scale, top),
                          rotation))
    return views


@functools.lru_cache(maxsize=16)
def font(size: int, *, bold: bool = False) -> ImageFont.FreeTypeFont:
    """DejaVu Sans (matplotlib's own copy) at ``size`` pixels, for Pillow's text (loaded
    once per size)."""
    import matplotlib  # its data folder only (matplotlib itself is not needed here)

    name = "DejaVuSans-Bold.ttf" if bold else "DejaVuSans.ttf"
    return ImageFont.truetype(str(Path(matplotlib.get_data_path()) / "fonts" / "ttf" / name),
                              size)


__all__ = ["LIGHT", "Triangles", "View", "font", "rasterise", "render_views", "view_rotation"]
