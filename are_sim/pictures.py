"""Pictures of arenas and episodes, drawn with matplotlib (no OpenGL).

:func:`draw` gives a task's arena from above (walls, obstacles, terrain colours, the
exploration grid, the pushing cube, the start); :func:`draw_trajectory` adds an episode's
path of the robot's base.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Polygon, Rectangle

from are_sim.arenas import HillArena, PushingArena, RoughCorridorArena
from are_sim.tasks import Task, Trajectory, VisitedCells

TITLES = {
    "explore": "exploration: 2 x 2 m, {obstacles} obstacles, 1200 s, score = visited cells / 64",
    "locomotion": "locomotion: 12 x 2 m corridor, 240 s, score = forward progress / 11 m",
    "rough": "rough locomotion: bumps grow along the corridor, 240 s, score = progress / 11 m",
    "hill": "hill climbing: 4 x 4 m, hill 0.5 m high, 120 s, score = height gained / 0.55 m",
    "push": "pushing: corridor + 10 cm IR cube, 240 s, score = cube distance / 11 m",
}


def draw_top(ax: Axes, task: Task) -> None:
    """The arena from above: terrain colours, walls, cells, cube and start."""
    arena, extent = task.arena, task.arena.extent
    terrain = arena.terrain()
    (sx, sy) = extent.size
    floor = ax.add_patch(Rectangle((extent.xmin, extent.ymin), sx, sy, color="0.93", zorder=0))
    if terrain is not None:
        image = ax.imshow(terrain.heights * 100, origin="lower", cmap="viridis",
                          extent=(terrain.x[0], terrain.x[-1], terrain.y[0], terrain.y[-1]),
                          interpolation="bilinear")
        ax.figure.colorbar(image, ax=ax, label="floor height (cm)", shrink=0.8, pad=0.01)
        r, g, b, a = image.to_rgba(np.zeros((1, 1)))[0, 0]  # the plane z = 0 beside it
        floor.set_color((float(r), float(g), float(b), float(a)))
    if isinstance(task.scorer, VisitedCells):
        cells = task.scorer.cells
        for k in range(1, cells):
            x = extent.xmin + k * extent.size[0] / cells
            y = extent.ymin + k * extent.size[1] / cells
            ax.axvline(x, color="0.75", lw=0.6, ls=":", zorder=1)
            ax.axhline(y, color="0.75", lw=0.6, ls=":", zorder=1)
    for wall in arena.walls():
        colour = "0.35" if wall.name.startswith("arena_wall") else "saddlebrown"
        ax.add_patch(Polygon(wall.corners(), closed=True, color=colour, zorder=3))
    if isinstance(arena, PushingArena):
        size = arena.cube_size
        ax.add_patch(Rectangle((arena.cube_x - size / 2, arena.cube_y - size / 2), size, size,
                               color="crimson", zorder=4, label="IR cube"))
    (x, y), yaw = task.start, task.yaw
    arrow = 0.08 * max(extent.size)
    ax.plot(x, y, "o", color="royalblue", ms=7, zorder=5, label="start")
    ax.annotate("", xy=(x + arrow * math.cos(yaw), y + arrow * math.sin(yaw)), xytext=(x, y),
                zorder=5,
                arrowprops={"arrowstyle": "->", "color": "royalblue", "lw": 1.8})
    pad = 0.1
    ax.set_xlim(extent.xmin - pad, extent.xmax + pad)
    ax.set_ylim(extent.ymin - pad, extent.ymax + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)


def draw_profile(ax: Axes, task: Task) -> None:
    """The height field's profile: along the corridor, or through the hill's centre."""
    arena = task.arena
    terrain = arena.terrain()
    if terrain is None:
        raise ValueError(f"task {task.name!r} has a flat floor: draw_profile needs a height field")
    if isinstance(arena, RoughCorridorArena):
        x = np.concatenate([[arena.extent.xmin], terrain.x])  # the plane before the field
        low, high = (np.concatenate([[0.0], h]) for h in (terrain.heights.min(axis=0),
                                                           terrain.heights.max(axis=0)))
        ax.fill_between(x, 100 * low, 100 * high, color="olivedrab", alpha=0.4,
                        label="min to max across the corridor")
        envelope = np.clip((x - arena.flat_length)
                           / (arena.length - arena.flat_length), 0, 1) * arena.max_bump
        ax.plot(x, 100 * envelope, "k--", lw=1, label="envelope")
        ax.set_xlabel("x along the corridor (m)")
        ax.set_xlim(x[0], x[-1])
    elif isinstance(arena, HillArena):
        r = np.linspace(0, math.hypot(*arena.extent.size) / 2, 400)
        ax.plot(r, 100 * arena.hill_height(r), color="olivedrab", label="hill profile")
        start_r = math.hypot(*task.start)
        ax.axvline(start_r, color="royalblue", ls=":", label=f"start (r = {start_r:.2f} m)")
        ax.set_xlabel("distance from the hill's centre (m)")
        ax.set_xlim(r[0], r[-1])
    ax.set_ylabel("height (cm)")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)


def draw(task: Task) -> Figure:
    """The figure of one task's arena."""
    extent = task.arena.extent
    sx, sy = extent.size
    terrain = task.arena.terrain() is not None
    width = 11.0 if sx > 2 * sy else 6.5
    top_height = width * (sy + 0.2) / (sx + 0.2) + 0.9
    figure = Figure(figsize=(width, top_height + (2.4 if terrain else 0.0)),
                    layout="constrained")
    if terrain:
        top, bottom = figure.subplots(2, 1, height_ratios=[top_height, 2.4])
        draw_profile(bottom, task)
    else:
        top = figure.subplots()
    draw_top(top, task)
    obstacles = sum(w.name.startswith("arena_obstacle") for w in task.arena.walls())
    figure.suptitle(TITLES[task.name].format(obstacles=obstacles), fontsize=10)
    return figure


def draw_trajectory(task: Task, trajectory: Trajectory, *, title: str = "") -> Figure:
    """The arena from above with the base's path (colour = time) and, for exploration,
    the visited cells shaded.

    Args:
        task: the task the episode ran.
        trajectory: the episode's recorded base positions (world frame, m).
        title: the figure's title (default: the task's description).
    """
    figure = draw(task)
    top = figure.axes[0]
    if isinstance(task.scorer, VisitedCells):
        _, summary = task.scorer(trajectory, task.arena.extent)
        extent, cells = task.arena.extent, task.scorer.cells
        visited = np.array(summary["visited_grid"], dtype=bool)
        for i, j in np.argwhere(visited):
            top.add_patch(Rectangle((extent.xmin + i * extent.size[0] / cells,
                                     extent.ymin + j * extent.size[1] / cells),
                                    extent.size[0] / cells, extent.size[1] / cells,
                                    color="gold", alpha=0.35, zorder=1))
    xy = trajectory.base[:, :2]
    points = top.scatter(xy[:, 0], xy[:, 1], c=trajectory.times, s=2, cmap="plasma",
                         zorder=6)
    figure.colorbar(points, ax=top, label="time (s)", shrink=0.8, pad=0.01)
    if title:
        figure.suptitle(title, fontsize=10)
    return figure
