"""The arenas of the ARE tasks, added to a robot's ``mujoco.MjSpec``.

The tasks are those of ``docs/method/simulation.md`` ("Arenas and tasks"); ``docs/arenas.md``
describes the arenas as built here, the exploration arena's obstacle layout included.

Every arena is a frozen dataclass of keyword-only options whose defaults are the
method's; ``arena.build(spec)`` adds it to ``spec.worldbody``. Building is
deterministic: the same options give the same model (and the same ``spec.to_xml()``),
the rough terrain's bumps included (they come from a seeded generator).

Conventions (units SI, angles in radians):

* the floor is the plane z = 0 outside the terrain; a height field's lowest point is at
  z = 0 too, so every arena's floor at its start point is (close to) z = 0;
* :attr:`extent` is the floor area inside the walls' inner faces; walls are boxes of
  :data:`WALL_THICKNESS` standing outside it (the outer walls) or on it (obstacles);
* every geom, asset and body an arena adds is named ``arena_*``, except the pushing
  task's cube, the free body :data:`EMITTER` (with a site of the same name at its centre);
* contact parameters are MuJoCo's defaults (friction 1, 0.005, 0.0001).

Arenas: :class:`ExplorationArena` (2 x 2 m with obstacles, laid out as ARE's scene or as a
pinwheel), :class:`CorridorArena`
(12 x 2 m), :class:`RoughCorridorArena` (the corridor on a height field whose bumps grow
along it), :class:`HillArena` (4 x 4 m around a round hill), :class:`PushingArena` (the
corridor and a 10 cm cube that emits IR).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import RegularGridInterpolator
from scipy.ndimage import gaussian_filter

import are_sim.mujoco_log  # noqa: F401  (MuJoCo's warnings to logging)

__all__ = [
    "ARE_EDGE_WALLS",
    "ARE_INNER_WALLS",
    "ARE_OBSTACLE_THICKNESS",
    "EMITTER",
    "EXPLORATION_LAYOUTS",
    "TERRAIN_BASE",
    "WALL_HEIGHT",
    "WALL_THICKNESS",
    "Arena",
    "CorridorArena",
    "ExplorationArena",
    "Extent",
    "HillArena",
    "PushingArena",
    "RoughCorridorArena",
    "Terrain",
    "Wall",
]

WALL_HEIGHT = 0.15
"""Height of every arena wall and obstacle, m (the exploration arena's, used for all)."""
WALL_THICKNESS = 0.02
"""Thickness of every wall and obstacle, m."""
TERRAIN_BASE = 0.05
"""Depth of a height field's solid base below z = 0, m; the floor plane of an arena whose
height field covers the whole floor lies at its bottom, out of the robot's reach."""
EMITTER = "ir_emitter"
"""Name of the pushing task's cube body and of the site at its centre (the IR emitter)."""

_WALL_RGBA = (0.45, 0.47, 0.52, 1.0)
_OBSTACLE_RGBA = (0.70, 0.45, 0.30, 1.0)
_TERRAIN_RGBA = (0.55, 0.65, 0.45, 1.0)
_EMITTER_RGBA = (0.90, 0.20, 0.15, 1.0)
_BUMP_CLIP = 2.5
"""Where the rough terrain's standardised noise is clipped, standard deviations."""
_CHECKER = 0.25
"""Side of the floor texture's squares, m (the exploration grid's cells)."""


@dataclass(frozen=True)
class Extent:
    """An axis-aligned floor rectangle, m: ``xmin <= x <= xmax``, ``ymin <= y <= ymax``."""

    xmin: float
    xmax: float
    ymin: float
    ymax: float

    @property
    def size(self) -> tuple[float, float]:
        """Width along x and y, m."""
        return self.xmax - self.xmin, self.ymax - self.ymin

    @property
    def centre(self) -> tuple[float, float]:
        """Centre (x, y), m."""
        return (self.xmin + self.xmax) / 2, (self.ymin + self.ymax) / 2

    def covers(self, other: Extent) -> bool:
        """Whether this rectangle holds all of ``other``."""
        return bool(self.contains([[other.xmin, other.ymin], [other.xmax, other.ymax]]).all())

    def contains(self, points: ArrayLike, *, margin: float = 0.0) -> NDArray[np.bool_]:
        """Which points lie inside the rectangle grown by ``margin`` on every side.

        Args:
            points: positions (..., 2) or (..., 3), m; only x and y are used.
            margin: how far outside the rectangle still counts as inside, m.

        Returns:
            bool array (...,).
        """
        p = np.asarray(points, float)
        x, y = p[..., 0], p[..., 1]
        return ((x >= self.xmin - margin) & (x <= self.xmax + margin)
                & (y >= self.ymin - margin) & (y <= self.ymax + margin))

    def normalise(self, points: ArrayLike) -> NDArray[np.float64]:
        """Positions as fractions of the rectangle, (0, 0) at (xmin, ymin), clipped to [0, 1].

        Args:
            points: positions (..., 2) or (..., 3), m; only x and y are used.

        Returns:
            (..., 2) array in [0, 1].
        """
        p = np.asarray(points, float)[..., :2]
        low = np.array([self.xmin, self.ymin])
        return np.clip((p - low) / np.array(self.size), 0.0, 1.0)


@dataclass(frozen=True)
class Wall:
    """A wall or obstacle: a box standing on z = 0.

    ``centre`` (x, y) and ``length`` (m) are its footprint's centre and long side,
    ``yaw`` (rad) the direction of the long side from +x.
    """

    name: str
    centre: tuple[float, float]
    length: float
    yaw: float
    height: float = WALL_HEIGHT
    thickness: float = WALL_THICKNESS

    def corners(self) -> NDArray[np.float64]:
        """The footprint's four corners (4, 2), m, counter-clockwise."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        along, across = np.array([c, s]) * self.length / 2, np.array([-s, c]) * self.thickness / 2
        signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]])
        return np.asarray(self.centre) + signs[:, :1] * along + signs[:, 1:] * across

    def add_to(self, body: mujoco.MjsBody, rgba: tuple[float, ...]) -> None:
        """Add the wall to ``body`` as a box geom named as the wall."""
        body.add_geom(name=self.name, type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[self.length / 2, self.thickness / 2, self.height / 2],
                      pos=[*self.centre, self.height / 2], quat=_yaw_quat(self.yaw), rgba=rgba)


@dataclass(frozen=True)
class Terrain:
    """A height field on a regular grid, m: ``heights[j, i]`` is the floor height at
    ``(x[i], y[j])``, with ``heights.min() == 0``. Between grid points MuJoCo's surface is
    piecewise linear; :meth:`at` interpolates bilinearly (the same at grid points). Where
    the grid's rectangle leaves the arena's floor, the floor is the plane z = 0."""

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    heights: NDArray[np.float64]

    def at(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Floor height (m) at points (x, y) of the grid's rectangle (broadcast together)."""
        points = np.stack(np.broadcast_arrays(np.asarray(y, float), np.asarray(x, float)), -1)
        interpolate = RegularGridInterpolator((self.y, self.x), self.heights)
        return interpolate(points.reshape(-1, 2)).reshape(points.shape[:-1])

    @property
    def extent(self) -> Extent:
        """The rectangle the grid covers."""
        return Extent(float(self.x[0]), float(self.x[-1]), float(self.y[0]), float(self.y[-1]))

    def add_to(self, spec: mujoco.MjSpec, name: str) -> None:
        """Add the height field asset and its geom (named ``name``) to ``spec``.

        The asset stores the heights as given; MuJoCo scales them to [0, 1] and back by
        ``size[2] = heights.max()``, which is exact because the minimum is 0.
        """
        rx, ry = (self.x[-1] - self.x[0]) / 2, (self.y[-1] - self.y[0]) / 2
        spec.add_hfield(name=name, size=[rx, ry, float(self.heights.max()), TERRAIN_BASE],
                        nrow=len(self.y), ncol=len(self.x), userdata=self.heights.ravel())
        spec.worldbody.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname=name,
                                pos=[(self.x[0] + self.x[-1]) / 2, (self.y[0] + self.y[-1]) / 2,
                                     0.0], rgba=_TERRAIN_RGBA)


class Arena(ABC):
    """What every arena provides; subclasses are frozen dataclasses of options.

    A subclass defines :attr:`extent` and :meth:`walls`, and :meth:`terrain` when its
    floor is not flat; :meth:`build` adds the floor, the terrain and the walls.
    :attr:`emitter` names the arena's IR-emitting body (None: there is none).
    """

    emitter: ClassVar[str | None] = None
    floor_friction: float = 1.0
    """Sliding friction of the floor (MuJoCo takes the larger of two geoms' values)."""

    @property
    @abstractmethod
    def extent(self) -> Extent:
        """The floor inside the walls."""

    @abstractmethod
    def walls(self) -> tuple[Wall, ...]:
        """Every wall and obstacle, outer walls first."""

    def terrain(self) -> Terrain | None:
        """The height field of the floor, None for a flat floor."""
        return None

    def floor_height(self, x: float, y: float) -> float:
        """Height of the floor at (x, y) inside the extent, m (0 off the height field)."""
        terrain = self.terrain()
        if terrain is None or not terrain.extent.contains([x, y]):
            return 0.0
        return float(terrain.at(x, y))

    def build(self, spec: mujoco.MjSpec) -> None:
        """Add the arena to ``spec``: floor plane, height field (if any), walls, a light.

        The floor plane is at z = 0 unless a height field covers the whole floor; then it
        lies at the field's base, out of the robot's reach. A plane is far cheaper to
        collide with than a height field, whose every cell under a resting geom is a
        convex collision test and a contact, so flat floor is left to the plane.

        Args:
            spec: the model to add to (normally the robot's, from ``robot_mjspec``).
        """
        extent, terrain = self.extent, self.terrain()
        covered = terrain is not None and terrain.extent.covers(extent)
        spec.add_texture(name="arena_floor", type=mujoco.mjtTexture.mjTEXTURE_2D,
                         builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=64, height=64,
                         rgb1=[0.88, 0.88, 0.85], rgb2=[0.78, 0.78, 0.75])
        material = spec.add_material(name="arena_floor", texuniform=True,
                                     texrepeat=[1 / (2 * _CHECKER)] * 2)
        material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "arena_floor"
        (cx, cy), (sx, sy) = extent.centre, extent.size
        spec.worldbody.add_geom(name="arena_floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                                pos=[cx, cy, -TERRAIN_BASE if covered else 0.0],
                                size=[sx / 2 + 0.5, sy / 2 + 0.5, _CHECKER],
                                material="arena_floor",
                                friction=[self.floor_friction, 0.005, 0.0001])
        if terrain is not None:
            terrain.add_to(spec, "arena_terrain")
        for wall in self.walls():
            rgba = _WALL_RGBA if wall.name.startswith("arena_wall") else _OBSTACLE_RGBA
            wall.add_to(spec.worldbody, rgba)
        spec.worldbody.add_light(name="arena_light", pos=[cx, cy, 3.0], dir=[0.0, 0.0, -1.0],
                                 type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                                 diffuse=[0.6, 0.6, 0.6], castshadow=False)


EXPLORATION_LAYOUTS = ("are", "pinwheel")
"""The obstacle layouts of :class:`ExplorationArena`: ARE's scene, or a regular pinwheel."""

_S = math.sqrt(0.5)
ARE_INNER_WALLS = (((0.15, -0.60), (_S, -_S)), ((-0.10, -0.60), (-_S, -_S)),
                   ((0.10, 0.60), (_S, _S)), ((-0.15, 0.60), (-_S, _S)),
                   ((-0.60, 0.15), (-_S, _S)), ((-0.60, -0.10), (-_S, -_S)),
                   ((0.60, -0.15), (_S, -_S)), ((0.60, 0.10), (_S, _S)))
"""ARE's diagonal walls (scene ``exp_side_obstacles_hard``): centre (x, y) and the
direction of the long side, m; two walls at +-45 degrees on each axis, 0.6 m out."""
ARE_EDGE_WALLS = ((-0.85, 0.275), (-0.85, -0.225), (-0.225, -0.85), (0.275, -0.85),
                  (0.85, 0.225), (0.85, -0.275), (-0.275, 0.85), (0.225, 0.85))
"""Centres (x, y) of ARE's short walls, m, each at right angles to the nearest outer wall
and reaching from 0.725 to 0.975 m out from the centre."""
ARE_OBSTACLE_THICKNESS = 0.003
"""Thickness of ARE's obstacles, m."""


@dataclass(frozen=True, kw_only=True)
class ExplorationArena(Arena):
    """The exploration arena: a walled square with obstacles, centred on the origin.

    ``layout="are"`` (the default) lays the obstacles out as ARE's scene for the paper's
    experiments (``exp_side_obstacles_hard``), all ``WALL_HEIGHT`` high and 3 mm thick:

    * 8 walls of ``inner_length`` (0.35 m) at 45 degrees, in pairs across each axis about
      0.6 m out (:data:`ARE_INNER_WALLS`); the two walls of a pair meet towards the
      centre, like a roof, while the diagonals are open;
    * 8 walls of ``edge_length`` (0.25 m) standing out of the outer walls at right angles
      to them, two on each side (:data:`ARE_EDGE_WALLS`).

    ``layout="pinwheel"`` (the toolkit's first layout) places them regularly:

    * ``inner_walls`` walls of ``inner_length`` centred on a circle of ``inner_radius``
      at angles ``pi (2k + 1) / inner_walls`` (22.5 + 45 k degrees with 8), each turned
      45 degrees from its radial line (diagonal to the centre: a pinwheel);
    * ``edge_walls`` walls of ``edge_length`` standing out of the outer walls, at right
      angles to them, where the rays at angles ``pi (2k + 1) / edge_walls`` from the centre
      meet the walls (with 10: 3 on the walls y = +-size/2, 2 on x = +-size/2).

    With the pinwheel's defaults the narrowest gap between two obstacles is 0.13 m (an
    inner wall's tip and an edge wall) and the passages through the inner ring are
    0.28 m wide. Obstacles are named ``arena_obstacle_<k>``, inner walls first.

    Args:
        layout: one of :data:`EXPLORATION_LAYOUTS`.
        size: side of the square floor inside the walls, m.
        inner_walls, inner_length, inner_radius: the walls around the centre (count, m, m;
            the count and radius are the pinwheel's).
        edge_walls, edge_length: the walls near the edge (count, m; the count is the
            pinwheel's).
        floor_friction: sliding friction of the floor (MuJoCo's default 1; ARE's tiled
            floor had a very high one).

    Raises:
        ValueError: for an unknown layout or a friction that is not finite and > 0.
    """

    layout: str = "are"
    floor_friction: float = 1.0
    size: float = 2.0
    inner_walls: int = 8
    inner_length: float = 0.35
    inner_radius: float = 0.6
    edge_walls: int = 10
    edge_length: float = 0.25

    def __post_init__(self) -> None:
        if self.layout not in EXPLORATION_LAYOUTS:
            raise ValueError(f"unknown exploration layout {self.layout!r}; use one of "
                             f"{', '.join(EXPLORATION_LAYOUTS)}")
        if not (math.isfinite(self.floor_friction) and self.floor_friction > 0):
            raise ValueError(f"floor_friction must be finite and > 0, got "
                             f"{self.floor_friction!r}")

    @property
    def extent(self) -> Extent:
        half = self.size / 2
        return Extent(-half, half, -half, half)

    def walls(self) -> tuple[Wall, ...]:
        obstacles = self._are() if self.layout == "are" else self._pinwheel()
        return (*_outer_walls(self.extent),
                *(Wall(f"arena_obstacle_{k}", centre, length, yaw, thickness=thickness)
                  for k, (centre, length, yaw, thickness) in enumerate(obstacles)))

    def _are(self) -> list[tuple[tuple[float, float], float, float, float]]:
        """ARE's obstacles as (centre, length, yaw, thickness)."""
        t = ARE_OBSTACLE_THICKNESS
        inner = [(centre, self.inner_length, math.atan2(d[1], d[0]), t)
                 for centre, d in ARE_INNER_WALLS]
        edge = [((x, y), self.edge_length, 0.0 if abs(x) > abs(y) else math.pi / 2, t)
                for x, y in ARE_EDGE_WALLS]
        return inner + edge

    def _pinwheel(self) -> list[tuple[tuple[float, float], float, float, float]]:
        """The regular layout's obstacles as (centre, length, yaw, thickness)."""
        obstacles = []
        for k in range(self.inner_walls):
            angle = math.pi * (2 * k + 1) / self.inner_walls
            obstacles.append(((self.inner_radius * math.cos(angle),
                               self.inner_radius * math.sin(angle)),
                              self.inner_length, angle + math.pi / 4, WALL_THICKNESS))
        half = self.size / 2
        inset = half - self.edge_length / 2
        for k in range(self.edge_walls):
            angle = math.pi * (2 * k + 1) / self.edge_walls
            c, s = math.cos(angle), math.sin(angle)
            if abs(c) >= abs(s):  # meets a wall x = +-half
                obstacles.append(((math.copysign(inset, c), half * s / abs(c)),
                                  self.edge_length, 0.0, WALL_THICKNESS))
            else:  # meets a wall y = +-half
                obstacles.append(((half * c / abs(s), math.copysign(inset, s)),
                                  self.edge_length, math.pi / 2, WALL_THICKNESS))
        return obstacles


@dataclass(frozen=True, kw_only=True)
class CorridorArena(Arena):
    """A walled corridor along +x: the floor is ``0 <= x <= length``, ``|y| <= width / 2``.

    Args:
        length: inner length along x, m.
        width: inner width along y, m.
    """

    length: float = 12.0
    width: float = 2.0

    @property
    def extent(self) -> Extent:
        return Extent(0.0, self.length, -self.width / 2, self.width / 2)

    def walls(self) -> tuple[Wall, ...]:
        return _outer_walls(self.extent)


@dataclass(frozen=True, kw_only=True)
class RoughCorridorArena(CorridorArena):
    """The corridor on a height field whose bumps grow with the distance along it.

    The heights are ``h(x, y) = envelope(x) * n(x, y)``: ``n`` is white noise from
    ``numpy.random.default_rng(seed)`` on the grid, smoothed by a Gaussian of standard
    deviation ``bump_scale``, standardised, clipped to +-2.5 standard deviations (about
    1 % of the points) and mapped linearly onto [0, 1]; ``envelope`` is 0 for
    ``x <= flat_length`` and rises linearly to ``max_bump`` at ``x = length``. The floor is
    therefore flat (z = 0) around the start, and the bumps' peak-to-valley height grows
    along the corridor to ``max_bump`` at the far end. The noise is drawn on the grid of
    the whole corridor; the height field keeps its columns from the last one at or before
    ``flat_length`` on, and the flat start is the floor plane.

    Args:
        max_bump: the envelope at the far end, m (> 0).
        bump_scale: Gaussian smoothing of the noise, m (bumps are ~4 x this across).
        flat_length: the flat part at the start, m.
        resolution: grid spacing of the height field, m (at most; the noise's grid spans
            the floor, the height field starts at ``flat_length``).
        seed: seed of the noise.
    """

    max_bump: float = 0.04
    bump_scale: float = 0.05
    flat_length: float = 1.0
    resolution: float = 0.04
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.max_bump > 0 or not 0 <= self.flat_length < self.length:
            raise ValueError("RoughCorridorArena needs max_bump > 0 and "
                             "0 <= flat_length < length")

    def terrain(self) -> Terrain:
        x, y = _grid(self.extent, self.resolution)
        noise = np.random.default_rng(self.seed).standard_normal((len(y), len(x)))
        smooth = gaussian_filter(noise, self.bump_scale / self.resolution, mode="reflect")
        deviation = (smooth - smooth.mean()) / smooth.std()
        unit = (np.clip(deviation, -_BUMP_CLIP, _BUMP_CLIP) + _BUMP_CLIP) / (2 * _BUMP_CLIP)
        envelope = self.max_bump * np.clip((x - self.flat_length)
                                           / (self.length - self.flat_length), 0.0, 1.0)
        first = max(int(np.searchsorted(x, self.flat_length, side="right")) - 1, 0)
        return Terrain(x[first:], y, (unit * envelope)[:, first:])


@dataclass(frozen=True, kw_only=True)
class HillArena(Arena):
    """A walled square centred on a round hill, as a height field.

    The hill's height at distance r from the centre is ``height`` for
    ``r <= plateau_radius``, ``height * (1 + cos(pi u)) / 2`` with
    ``u = (r - plateau_radius) / (foot_radius - plateau_radius)`` on the slope (smooth at
    both ends; steepest slope ``pi height / (2 (foot - plateau))``, 29 degrees with the
    defaults), and 0 beyond ``foot_radius``.

    Args:
        size: side of the square floor inside the walls, m.
        height: height of the plateau, m.
        plateau_radius, foot_radius: radii of the flat top and of the foot, m.
        resolution: grid spacing of the height field, m (at most).
    """

    size: float = 4.0
    height: float = 0.5
    plateau_radius: float = 0.6
    foot_radius: float = 2.0
    resolution: float = 0.1

    def __post_init__(self) -> None:
        if not self.height > 0 or not 0 <= self.plateau_radius < self.foot_radius:
            raise ValueError("HillArena needs height > 0 and 0 <= plateau_radius < foot_radius")

    @property
    def extent(self) -> Extent:
        half = self.size / 2
        return Extent(-half, half, -half, half)

    def walls(self) -> tuple[Wall, ...]:
        return _outer_walls(self.extent)

    def hill_height(self, r: ArrayLike) -> NDArray[np.float64]:
        """The hill's height (m) at distance(s) ``r`` (m) from its centre."""
        u = np.clip((np.asarray(r, float) - self.plateau_radius)
                    / (self.foot_radius - self.plateau_radius), 0.0, 1.0)
        return self.height * (1 + np.cos(np.pi * u)) / 2

    def terrain(self) -> Terrain:
        x, y = _grid(self.extent, self.resolution)
        return Terrain(x, y, self.hill_height(np.hypot(x[None, :], y[:, None])))


@dataclass(frozen=True, kw_only=True)
class PushingArena(CorridorArena):
    """The flat corridor with a cube that emits IR: a free body named :data:`EMITTER`.

    The cube rests on the floor with its centre at ``(cube_x, cube_y, cube_size / 2)``;
    it has a site :data:`EMITTER` at its centre, which the simulator's IR sensors look for.

    Args:
        cube_x, cube_y: where the cube's centre starts, m.
        cube_size: side of the cube, m.
        cube_mass: its mass, kg (the method gives none; 0.1 kg is a light
            printed cube).
    """

    emitter: ClassVar[str | None] = EMITTER
    cube_x: float = 1.0
    cube_y: float = 0.0
    cube_size: float = 0.1
    cube_mass: float = 0.1

    def build(self, spec: mujoco.MjSpec) -> None:
        super().build(spec)
        half = self.cube_size / 2
        cube = spec.worldbody.add_body(name=EMITTER, pos=[self.cube_x, self.cube_y, half])
        # explicit: the robot's spec does not infer inertia from geoms (and an unset ipos
        # would not be the cube's centre)
        cube.mass, cube.ipos = self.cube_mass, [0.0, 0.0, 0.0]
        cube.inertia = [self.cube_mass * self.cube_size**2 / 6] * 3
        cube.explicitinertial = True
        cube.add_freejoint(name=f"{EMITTER}_free")
        cube.add_geom(name=EMITTER, type=mujoco.mjtGeom.mjGEOM_BOX, size=[half] * 3,
                      rgba=_EMITTER_RGBA)
        cube.add_site(name=EMITTER, size=[0.01, 0.0, 0.0], rgba=[1.0, 1.0, 0.0, 1.0])


def _outer_walls(extent: Extent) -> tuple[Wall, ...]:
    """The four walls around ``extent``: inner faces on its sides, meeting at the corners."""
    t = WALL_THICKNESS
    (cx, cy), (sx, sy) = extent.centre, extent.size
    return (Wall("arena_wall_east", (extent.xmax + t / 2, cy), sy + 2 * t, math.pi / 2),
            Wall("arena_wall_north", (cx, extent.ymax + t / 2), sx + 2 * t, 0.0),
            Wall("arena_wall_west", (extent.xmin - t / 2, cy), sy + 2 * t, math.pi / 2),
            Wall("arena_wall_south", (cx, extent.ymin - t / 2), sx + 2 * t, 0.0))


def _grid(extent: Extent, resolution: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Grid coordinates x (ncol,) and y (nrow,) spanning ``extent``, spacing <= resolution."""
    (sx, sy) = extent.size
    return (np.linspace(extent.xmin, extent.xmax, math.ceil(sx / resolution) + 1),
            np.linspace(extent.ymin, extent.ymax, math.ceil(sy / resolution) + 1))


def _yaw_quat(yaw: float) -> list[float]:
    """Unit quaternion (w, x, y, z) of a rotation by ``yaw`` (rad) about +z."""
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
