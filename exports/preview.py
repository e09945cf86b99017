"""``preview.png``: a shaded picture of a robot, drawn with matplotlib (no OpenGL).

Triangles of every visual solid are projected orthographically from a 3/4 view, back
faces culled, sorted far to near (painter's algorithm) and shaded by a fixed light.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure

from are_design.robot_model import RobotModel

LIGHT = np.array([0.4, -0.5, 0.77]) / np.linalg.norm([0.4, -0.5, 0.77])


def view_rotation(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Rotation (3, 3) from the robot frame to camera axes (x right, y up, z to viewer)."""
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    towards = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    right = np.cross([0.0, 0.0, 1.0], towards)
    right /= np.linalg.norm(right)
    up = np.cross(towards, right)
    return np.stack([right, up, towards])


def draw_model(ax: Axes, model: RobotModel, *, azimuth: float = -60.0,
               elevation: float = 25.0, labels: dict[str, str] | None = None) -> None:
    """Draw every visual solid of ``model`` at rest into a 2-D axes.

    Args:
        ax: the matplotlib axes (its aspect is set equal, its frame hidden).
        model: the robot.
        azimuth: the view direction's azimuth, degrees.
        elevation: the view direction's elevation, degrees.
        labels: optional text per link name, drawn at the link's centre.
    """
    view = view_rotation(azimuth, elevation)
    poses = model.link_poses()
    polys, colours, depth = [], [], []
    for link in model.links:
        pose = poses[link.name]
        for visual in link.visuals:
            tri = visual.mesh.vertices[visual.mesh.faces] @ pose[:3, :3].T + pose[:3, 3]
            normals = visual.mesh.face_normals @ pose[:3, :3].T
            cam = tri @ view.T
            facing = normals @ view[2] > 0
            shade = 0.35 + 0.65 * np.clip(normals[facing] @ LIGHT, 0, 1)
            polys.append(cam[facing, :, :2])
            colours.append(np.asarray(visual.rgba)[None, :3] * shade[:, None])
            depth.append(cam[facing, :, 2].mean(axis=1))
    polys_all = np.concatenate(polys)
    order = np.argsort(np.concatenate(depth))
    rgb = np.clip(np.concatenate(colours), 0, 1)
    ax.add_collection(PolyCollection(polys_all[order], facecolors=rgb[order],
                                     edgecolors=rgb[order], linewidths=0.2))
    lo, hi = polys_all.reshape(-1, 2).min(0), polys_all.reshape(-1, 2).max(0)
    pad = 0.05 * (hi - lo).max()
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.axis("off")
    for name, text in (labels or {}).items():
        centre = poses[name][:3, 3] @ view.T
        ax.annotate(text, centre[:2], ha="center", va="center", fontsize=9, weight="bold",
                    color="white", bbox={"boxstyle": "circle", "fc": "black", "alpha": 0.7})


def write_preview(model: RobotModel, path: str | Path, *, title: str = "") -> None:
    """Write a PNG picture of the robot (640 x 480 pixels)."""
    fig = Figure(figsize=(8, 6), dpi=80)
    ax = fig.add_axes((0.0, 0.0, 1.0, 0.93 if title else 1.0))
    draw_model(ax, model)
    if title:
        fig.suptitle(title)
    fig.savefig(path, pil_kwargs={"compress_level": 1})  # fast to write; size matters less
