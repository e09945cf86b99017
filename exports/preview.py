"""``preview.png``: a shaded picture of a robot from a 3/4 view (no OpenGL).

Drawn by the exact rasteriser of :mod:`exports.raster` (each pixel shows the nearest
triangle that covers it, back faces culled, a fixed light), the title with Pillow.
:func:`draw_model` puts the same picture into a matplotlib axes (the report's gallery,
the user guide).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from PIL import Image, ImageDraw

from are_design.robot_model import RobotModel
from exports.files import write_png
from exports.raster import Triangles, font, render_views

if TYPE_CHECKING:
    from matplotlib.axes import Axes

AZIMUTH, ELEVATION = -60.0, 25.0
"""The 3/4 view, degrees."""
SIZE = (640, 480)
"""``preview.png``'s width and height in pixels."""
TITLE_BAND = 36
"""Pixels above the picture for its title."""


def draw_model(ax: Axes, model: RobotModel, *, azimuth: float = AZIMUTH,
               elevation: float = ELEVATION, labels: dict[str, str] | None = None,
               width: int = 480) -> None:
    """Draw every visual solid of ``model`` at rest into a 2-D axes, as a picture.

    Args:
        ax: the matplotlib axes (its aspect is set equal, its frame hidden).
        model: the robot.
        azimuth: the view direction's azimuth, degrees.
        elevation: the view direction's elevation, degrees.
        labels: optional text per link name, drawn at the link's centre.
        width: pixels across the rasterised picture (matplotlib resamples it).
    """
    view = render_views(model, [(azimuth, elevation)], width=width)[0]
    ax.imshow(view.image, extent=view.extent, interpolation="antialiased")
    ax.set_aspect("equal")
    ax.axis("off")
    poses = model.link_poses()
    for name, text in (labels or {}).items():
        centre = poses[name][:3, 3] @ view.rotation.T
        ax.annotate(text, centre[:2], ha="center", va="center", fontsize=9, weight="bold",
                    color="white", bbox={"boxstyle": "circle", "fc": "black", "alpha": 0.7})


def write_preview(model: RobotModel, path: str | Path, *, title: str = "",
                  scene: Triangles | None = None) -> Path:
    """Write a PNG picture of the robot (:data:`SIZE`, the title above it), atomically.

    Args:
        model: the robot.
        path: the ``.png`` file.
        title: a line of text above the picture (none when empty).
        scene: ``Triangles.of(model)`` when the caller has it already (the bundle shares it
            with the assembly sheet's views); default: computed here.

    Returns:
        the written path.
    """
    width, height = SIZE
    top = TITLE_BAND if title else 0
    view = render_views(model, [(AZIMUTH, ELEVATION)], width=width, height=height - top,
                        scene=scene)[0]
    canvas = Image.new("RGB", SIZE, "white")
    h, w = view.image.shape[:2]
    canvas.paste(Image.fromarray(view.image), ((width - w) // 2, top + (height - top - h) // 2))
    if title:
        ImageDraw.Draw(canvas).text((width / 2, 10), title, fill="black", font=font(17),
                                    anchor="mt")
    return write_png(path, np.asarray(canvas))


__all__ = ["AZIMUTH", "ELEVATION", "SIZE", "draw_model", "write_preview"]
