"""The ARE tasks: an arena, a start pose, a duration and a score.

The tasks are those of ``docs/method/simulation.md`` ("Arenas and tasks"), as built in
``docs/arenas.md``.

A :class:`Task` is made of separate pieces, as in dm_control's composer: the arena (which
builds itself into the robot's ``MjSpec``, :mod:`are_sim.arenas`), the robot's start
pose, the episode's duration, and a scorer that turns the recorded
:class:`Trajectory` into a :class:`TaskScore`. The episode runner

1. builds the robot's spec, calls ``task.build(spec)`` and places the robot's base-frame
   origin at ``(x, y) = task.start`` on the floor (``task.floor_height(x, y)``), turned by
   ``task.yaw`` about +z (from the world's +x towards +y);
2. records, at t = 0 (the placed pose) and after every control step, the world position
   of the base body's frame origin and of every body named in ``task.tracked``;
3. calls ``task.score(trajectory)``.

Scores are clipped to [0, 1]; the measures they come from (see each scorer) are exact
functions of the recorded samples, vectorised over time. Every summary also holds
``final_position``: the base's last (x, y) as fractions of the arena's extent, (0, 0) at
its (xmin, ymin) corner, which the novelty search uses.

Example:
    >>> task = get_task("locomotion")
    >>> task.duration, task.start, task.yaw
    (240.0, (0.5, 0.0), 0.0)
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol

import mujoco
import numpy as np
from numpy.typing import NDArray

from are_sim.arenas import (
    EMITTER,
    Arena,
    CorridorArena,
    ExplorationArena,
    Extent,
    HillArena,
    PushingArena,
    RoughCorridorArena,
)

__all__ = [
    "CORRIDOR_DISTANCE",
    "HILL_HEIGHT",
    "TASKS",
    "Climb",
    "ObjectDisplacement",
    "Progress",
    "Scorer",
    "Task",
    "TaskScore",
    "Trajectory",
    "VisitedCells",
    "arena_extent",
    "explore_task",
    "get_task",
    "hill_task",
    "locomotion_task",
    "push_task",
    "rough_task",
]

CORRIDOR_DISTANCE = 11.0
"""Distance (m) that scores 1 in the corridor tasks (12 m less 0.5 m at each end)."""
HILL_HEIGHT = 0.55
"""Height gain (m) that scores 1 in the hill task."""


@dataclass(frozen=True)
class Trajectory:
    """What the runner recorded over an episode, world frame, SI units.

    Args:
        times: (T,) simulated times of the samples, s, increasing, ``times[0]`` the start.
        base: (T, 3) positions of the base body's frame origin, m.
        objects: body name -> (T, 3) positions of that body's frame origin, m.

    Raises:
        ValueError: no sample, mismatched shapes, or a non-finite value (the runner marks
            such an episode ``unstable`` and does not score it).
    """

    times: NDArray[np.float64]
    base: NDArray[np.float64]
    objects: Mapping[str, NDArray[np.float64]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        times, base = np.asarray(self.times, float), np.asarray(self.base, float)
        objects = {name: np.asarray(p, float) for name, p in self.objects.items()}
        if times.ndim != 1 or len(times) == 0:
            raise ValueError(f"times must be (T,) with T >= 1, got shape {times.shape}")
        for name, p in {"base": base, **objects}.items():
            if p.shape != (len(times), 3):
                raise ValueError(f"{name} must be ({len(times)}, 3), got {p.shape}")
            if not np.isfinite(p).all():
                raise ValueError(f"{name} has non-finite positions")
        if not np.isfinite(times).all():
            raise ValueError("times has non-finite values")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "base", base)
        object.__setattr__(self, "objects", objects)


@dataclass(frozen=True)
class TaskScore:
    """A task's score in [0, 1] and a JSON-friendly ``summary`` of the trajectory."""

    score: float
    summary: dict[str, Any]


class Scorer(Protocol):
    """Turns a trajectory into a raw score (clipped by the task) and a summary."""

    @property
    def tracked(self) -> tuple[str, ...]:
        """Bodies whose positions the scorer needs in ``Trajectory.objects``."""
        ...

    def __call__(self, trajectory: Trajectory, extent: Extent) -> tuple[float, dict[str, Any]]:
        """Raw score and summary entries of ``trajectory`` in an arena of ``extent``."""
        ...


@dataclass(frozen=True, kw_only=True)
class VisitedCells:
    """Exploration: the fraction of the cells of a ``cells`` x ``cells`` grid over the
    arena's extent in which the base's (x, y) lay at one recorded sample at least.

    A point on a boundary between cells counts for the cell above it (the last row and
    column include their outer edge); points outside the extent count for no cell.

    Summary: ``cells_visited`` (int) and ``visited_grid`` (``cells`` lists of ``cells``
    bools; ``visited_grid[i][j]`` is the cell i-th along x, j-th along y from (xmin, ymin)).
    """

    cells: int = 8
    tracked: ClassVar[tuple[str, ...]] = ()

    def __call__(self, trajectory: Trajectory, extent: Extent) -> tuple[float, dict[str, Any]]:
        xy = trajectory.base[:, :2]
        inside = extent.contains(xy)
        index = np.minimum((extent.normalise(xy[inside]) * self.cells).astype(int),
                           self.cells - 1)
        grid = np.zeros((self.cells, self.cells), bool)
        grid[index[:, 0], index[:, 1]] = True
        visited = int(grid.sum())
        return visited / self.cells**2, {"cells_visited": visited,
                                         "visited_grid": grid.tolist()}


@dataclass(frozen=True, kw_only=True)
class Progress:
    """Locomotion: the largest forward progress of the base along ``axis``, from its
    first recorded position, over ``distance``: ``max_t ((p_t - p_0) . axis) / distance``
    with p the base's (x, y); a robot that only moves backwards scores 0.

    Summary: ``distance_m``, the largest progress (m, >= 0).
    """

    axis: tuple[float, float] = (1.0, 0.0)
    distance: float = CORRIDOR_DISTANCE
    tracked: ClassVar[tuple[str, ...]] = ()

    def __call__(self, trajectory: Trajectory, extent: Extent) -> tuple[float, dict[str, Any]]:
        xy = trajectory.base[:, :2]
        progress = max(float(((xy - xy[0]) @ np.asarray(self.axis, float)).max()), 0.0)
        return progress / self.distance, {"distance_m": progress}


@dataclass(frozen=True, kw_only=True)
class Climb:
    """Hill climbing: the largest rise of the base-frame origin above its first recorded
    height, over the samples at least ``settle`` seconds after the first, over ``height``:
    ``max_{t >= t_0 + settle} (z_t - z_0) / height`` (0 when no sample is that late). The
    first second is left out so that the robot settling onto the floor does not count.

    Summary: ``height_m``, that rise (m, may be negative).
    """

    settle: float = 1.0
    height: float = HILL_HEIGHT
    tracked: ClassVar[tuple[str, ...]] = ()

    def __call__(self, trajectory: Trajectory, extent: Extent) -> tuple[float, dict[str, Any]]:
        late = trajectory.times >= trajectory.times[0] + self.settle
        z = trajectory.base[:, 2]
        rise = float((z[late] - z[0]).max()) if late.any() else 0.0
        return rise / self.height, {"height_m": rise}


@dataclass(frozen=True, kw_only=True)
class ObjectDisplacement:
    """Pushing: the largest horizontal distance of body ``body`` from its first recorded
    position, over ``distance``: ``max_t |q_t - q_0| / distance`` with q its (x, y).

    Summary: ``object_distance_m`` (m) and ``object_final_position``, the body's last
    (x, y) as fractions of the extent (like ``final_position``).
    """

    body: str = EMITTER
    distance: float = CORRIDOR_DISTANCE

    @property
    def tracked(self) -> tuple[str, ...]:
        return (self.body,)

    def __call__(self, trajectory: Trajectory, extent: Extent) -> tuple[float, dict[str, Any]]:
        if self.body not in trajectory.objects:
            raise ValueError(f"the trajectory has no positions of body {self.body!r}")
        xy = trajectory.objects[self.body][:, :2]
        moved = float(np.linalg.norm(xy - xy[0], axis=1).max())
        return moved / self.distance, {
            "object_distance_m": moved,
            "object_final_position": extent.normalise(xy[-1]).tolist()}


@dataclass(frozen=True, kw_only=True)
class Task:
    """One task: where (arena), from where (start, yaw), how long (duration), how well.

    Args:
        name: the task's registry name.
        arena: the arena, built into the robot's spec by :meth:`build`.
        start: (x, y) of the robot's base-frame origin at the start, m, world frame.
        yaw: the robot's heading at the start, rad: its frame's +x turned from the world's
            +x towards +y.
        duration: episode length, simulated seconds.
        scorer: turns the trajectory into the score.
    """

    name: str
    arena: Arena
    start: tuple[float, float]
    yaw: float
    duration: float
    scorer: Scorer

    @property
    def tracked(self) -> tuple[str, ...]:
        """Bodies (besides the robot's base) the runner records at every control step."""
        return self.scorer.tracked

    @property
    def emitter(self) -> str | None:
        """Name of the body that emits IR (its site has the same name), None if none."""
        return self.arena.emitter

    def floor_height(self, x: float, y: float) -> float:
        """Height of the arena's floor at (x, y), m (0 on a flat floor)."""
        return self.arena.floor_height(x, y)

    def build(self, spec: mujoco.MjSpec) -> None:
        """Add the arena to ``spec`` (the robot's spec; the runner places the robot)."""
        self.arena.build(spec)

    def score(self, trajectory: Trajectory) -> TaskScore:
        """Score an episode.

        Args:
            trajectory: the recorded positions (see the module docstring).

        Returns:
            the score, clipped to [0, 1], and the summary: the scorer's entries plus
            ``final_position`` (normalised (x, y), 2 floats) and ``final_position_m``
            (the base's last (x, y, z), m).
        """
        raw, entries = self.scorer(trajectory, self.arena.extent)
        final = trajectory.base[-1]
        summary = {"final_position": self.arena.extent.normalise(final).tolist(),
                   "final_position_m": final.tolist(), **entries}
        return TaskScore(float(np.clip(raw, 0.0, 1.0)), summary)


def arena_extent(task: Task) -> Extent:
    """The floor inside the task's walls (x, y bounds, m), to tell when a robot has left."""
    return task.arena.extent


def explore_task(*, duration: float = 1200.0, **arena: Any) -> Task:
    """Exploration: the 2 x 2 m arena with obstacles, from its centre, facing +x.

    Args:
        duration: episode length, s.
        **arena: options of :class:`ExplorationArena`.
    """
    return Task(name="explore", arena=ExplorationArena(**arena), start=(0.0, 0.0), yaw=0.0,
                duration=duration, scorer=VisitedCells())


def locomotion_task(*, duration: float = 240.0, start_offset: float = 0.5,
                    **arena: Any) -> Task:
    """Flat locomotion: the 12 x 2 m corridor, from ``start_offset`` (m) past its x = 0
    end on its axis, facing +x along it.

    Args:
        duration: episode length, s.
        start_offset: distance of the start from the corridor's end wall, m.
        **arena: options of :class:`CorridorArena`.
    """
    return _corridor_task("locomotion", CorridorArena(**arena), duration, start_offset,
                          Progress())


def rough_task(*, duration: float = 240.0, start_offset: float = 0.5, **arena: Any) -> Task:
    """Rough locomotion: as :func:`locomotion_task` on :class:`RoughCorridorArena`.

    Args:
        duration: episode length, s.
        start_offset: distance of the start from the corridor's end wall, m.
        **arena: options of :class:`RoughCorridorArena` (``seed`` among them).
    """
    return _corridor_task("rough", RoughCorridorArena(**arena), duration, start_offset,
                          Progress())


def hill_task(*, duration: float = 120.0, start: tuple[float, float] = (1.4, 1.4),
              **arena: Any) -> Task:
    """Hill climbing: the 4 x 4 m arena centred on the hill, from ``start`` (the +x +y
    corner by default, 0.6 m from both walls, at the hill's foot), facing the hill's top.

    Args:
        duration: episode length, s.
        start: (x, y) of the start, m, in the arena's frame (hill centre at the origin).
        **arena: options of :class:`HillArena`.
    """
    x, y = start
    return Task(name="hill", arena=HillArena(**arena), start=(x, y), yaw=math.atan2(-y, -x),
                duration=duration, scorer=Climb())


def push_task(*, duration: float = 240.0, start_offset: float = 0.5,
              cube_distance: float = 0.5, **arena: Any) -> Task:
    """Object pushing: the flat corridor, started as :func:`locomotion_task`, with the IR
    cube ``cube_distance`` (m) straight ahead of the start (centre to start point).

    Args:
        duration: episode length, s.
        start_offset: distance of the start from the corridor's end wall, m.
        cube_distance: distance from the start point to the cube's centre, m.
        **arena: options of :class:`PushingArena` other than ``cube_x`` and ``cube_y``.
    """
    corridor = PushingArena(cube_x=start_offset + cube_distance, cube_y=0.0, **arena)
    return _corridor_task("push", corridor, duration, start_offset, ObjectDisplacement())


def _corridor_task(name: str, corridor: CorridorArena, duration: float, start_offset: float,
                   scorer: Scorer) -> Task:
    """A task in ``corridor`` from ``start_offset`` on its axis, facing +x."""
    return Task(name=name, arena=corridor, start=(start_offset, 0.0), yaw=0.0,
                duration=duration, scorer=scorer)


TASKS: dict[str, Callable[..., Task]] = {
    "explore": explore_task,
    "locomotion": locomotion_task,
    "rough": rough_task,
    "hill": hill_task,
    "push": push_task,
}
"""Task name -> factory taking the task's keyword options."""


def _shown(exc: Exception) -> str:
    """An exception of a user's task code as one line of a message: its type for any
    but an ImportError, and its text, newlines escaped, at most 200 characters."""
    text = str(exc).replace("\n", "\\n")[:200]
    return text if isinstance(exc, ImportError) else f"{type(exc).__name__}: {text}"


def get_task(name: str, **options: Any) -> Task:
    """The task called ``name``, built by its factory with ``options``.

    Args:
        name: a shipped task (:data:`TASKS`), or your own as ``"package.module:factory"``:
            a function importable in every worker process (on ``PYTHONPATH`` or
            installed) that takes the same keywords as the shipped factories
            (``duration`` and the arena's) and returns a :class:`Task`.
        options: keywords for the factory.

    Raises:
        ValueError: an unknown name (the message lists the valid names), a factory that
            cannot be imported, one that raises (the message names the exception), or
            one that does not return a :class:`Task`.
    """
    if name in TASKS:
        return TASKS[name](**options)
    module_name, colon, attribute = name.partition(":")
    if not colon or not module_name or not attribute:
        raise ValueError(f"unknown task {name!r}; valid tasks: {', '.join(TASKS)}, or your "
                         "own as 'package.module:factory'")
    try:
        factory = getattr(importlib.import_module(module_name), attribute)
    except Exception as exc:  # importing runs the module: anything may come of it
        raise ValueError(f"task {name!r}: cannot import it ({_shown(exc)})") from None
    try:
        task = factory(**options)
    except Exception as exc:
        raise ValueError(f"task {name!r}: its factory raised {_shown(exc)}") from None
    if not isinstance(task, Task):
        raise ValueError(f"task {name!r}: the factory returned {type(task).__name__}, "
                         "not an are_sim.Task")
    return task
