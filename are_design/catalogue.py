"""The component catalogue: organ envelopes for the repress rules, kept as data.

A component is a list of primitive shapes (boxes, cylinders, spheres) in its *mount
frame*: origin at the centre of the chassis face it sits on, +z along the outward
normal, +y up, +x = y cross z. Each organ also carries the connector's shapes. The
assembly corridor of a component is the footprint of every shape extruded upwards to
the top of the build volume. Organ normals are always +-x or +-y, so in the robot frame
every box stays axis-aligned and every cylinder axis is a coordinate axis: the
intersection tests can be exact and vectorised.
"""

from __future__ import annotations

import math
import numbers
import re
import unicodedata
from dataclasses import dataclass, field
from functools import cache, cached_property
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from are_design.errors import FormatError
from are_design.grid import HEAD_HALF_WIDTH, LENGTH_ROUNDING, N
from are_design.jsonio import bounded_text, load_json
from are_design.mount_holes import MountHoles
from are_design.placed_shapes import CORRIDOR_TOP, PlacedShapes
from are_design.print_profiles import CURRENCY
from are_design.tuples import float2, float3, int2

ORGAN_TYPES = ("wheel", "limb", "sensor", "castor")
"""The organ types, in the order of the CPPN's organ outputs."""
ORGAN_CODES = {"wheel": 1, "sensor": 2, "limb": 3, "castor": 4}
"""ARE's type numbers, used by the morphological descriptor."""
NORMALS = ((1, 0), (-1, 0), (0, 1), (0, -1))
"""Outward face normals that may carry an organ, as (nx, ny)."""

_HEAD_COLUMN_VOXELS = 2 * HEAD_HALF_WIDTH + 1  # the head column's width in voxels
LINK_NAME = re.compile(r"[A-Za-z0-9_]{1,64}")
"""What a component link's ``name`` may be: 1 to 64 ASCII letters, digits or ``_``. A
link's name becomes part of file names in an export bundle (``parts/wheel0_mount.stl``)
and of URDF, MJCF and USD names, so nothing else (no ``/``, ``\\``, ``.``, space or
control character) is accepted; names of one component must differ, ignoring case."""


SOURCING_FIELDS = ("supplier", "part_number", "unit_cost", "currency")
"""The fields of a bought part's optional ``sourcing`` object in a catalogue."""
MAX_SOURCING_TEXT = 200
"""The longest ``supplier`` or ``part_number`` a catalogue may give, in characters."""


MIN_PRINCIPAL_INERTIA = 1e-12
"""The smallest principal moment of inertia (kg m^2) a component link may have, as
estimated from its mass and solids when the catalogue is read. MuJoCo refuses a body
whose inertia has an eigenvalue below 1e-15; the estimate (the solids summed, their
overlaps counted twice) is close to, not equal to, the mesh inertia the design gets, so
the floor keeps three orders of magnitude above MuJoCo's. A shipped part's smallest
moment is about 1e-6."""


def mount_rotation(normal: tuple[int, int]) -> np.ndarray:
    """Rotation (3, 3) whose columns are the mount frame's x, y, z in the robot frame."""
    nx, ny = normal
    # columns: x = y cross z = (-ny, nx, 0), y = up, z = the outward normal
    return np.array([[-ny, 0.0, nx], [nx, 0.0, ny], [0.0, 1.0, 0.0]])


@dataclass(frozen=True)
class Shape:
    """A primitive solid in a mount frame (metres).

    ``kind`` is ``box`` (``size`` = full extents), ``cylinder`` (``radius``, ``length``
    along local ``axis``) or ``sphere`` (``radius``). ``floor_contact`` marks the parts
    meant to touch the ground (wheel tyre, castor ball, foot): they may reach the floor
    plane within the catalogue's tolerance. ``friction`` overrides the simulator's
    sliding friction for this shape (the castor ball is nearly frictionless).
    """

    kind: str
    centre: tuple[float, float, float]
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.0
    length: float = 0.0
    axis: int = 2
    floor_contact: bool = False
    friction: float | None = None

    def half_extents(self) -> np.ndarray:
        """Half sizes (3,) of the shape's box in its own frame."""
        if self.kind == "box":
            return np.asarray(self.size) / 2
        if self.kind == "sphere":
            return np.full(3, self.radius)
        half = np.full(3, self.radius)
        half[self.axis] = self.length / 2
        return half


@dataclass(frozen=True)
class JointSpec:
    """The joint that connects a component link to the previous one (mount frame, at rest).

    ``kind`` is ``continuous`` (wheels) or ``revolute`` (limbs, limited to
    [``lower``, ``upper``] radians); ``effort`` in N m, ``velocity`` in rad/s, ``damping``
    in N m s/rad, ``armature`` in kg m^2.
    """

    kind: str
    origin: tuple[float, float, float]
    axis: tuple[float, float, float]
    effort: float
    velocity: float
    lower: float | None = None
    upper: float | None = None
    damping: float = 0.0
    armature: float = 0.0


@dataclass(frozen=True)
class ComponentLink:
    """One rigid link of a component: its shapes (mount frame, at rest), mass, joint.

    The first link of every component is fixed to the chassis and carries the
    connector; each later link hangs on the one before it by ``joint``.
    """

    name: str
    mass: float
    shapes: tuple[Shape, ...]
    joint: JointSpec | None = None


@dataclass(frozen=True)
class SensorSpec:
    """A proximity sensor and IR receiver looking along the mount frame's +z."""

    origin: tuple[float, float, float]
    range: float
    cone_angle: float
    ir_radius: float


@dataclass(frozen=True)
class Sourcing:
    """Where a bought part comes from, as a catalogue gives it: the supplier, its part
    number, and the price of one (``unit_cost`` in ``currency``, three capital letters as
    ISO 4217). ``""`` and None mean unknown, as everywhere in the shipped catalogue
    (which parts ARE's robots were made of, and their prices, is not guessed)."""

    supplier: str = ""
    part_number: str = ""
    unit_cost: float | None = None
    currency: str = ""


@dataclass(frozen=True)
class Component:
    """One organ type: its links (connector included), ARE type code and mount footprint.

    ``footprint`` is the mount's rectangle on the chassis face (width along the mount
    frame's x, height along its y, metres), centred on the face centre.
    """

    name: str
    code: int
    links: tuple[ComponentLink, ...]
    footprint: tuple[float, float]
    sensor: SensorSpec | None = None
    sourcing: Sourcing = Sourcing()

    @property
    def shapes(self) -> tuple[Shape, ...]:
        """Every shape of every link, at rest: the envelope the repress tests use."""
        return tuple(s for link in self.links for s in link.shapes)

    @property
    def mass(self) -> float:
        """Total mass in kg, connector included."""
        return sum(link.mass for link in self.links)


_KIND = {"box": 0, "cylinder": 1, "sphere": 2}


@dataclass(frozen=True)
class Catalogue:
    """The organ components, the head envelope and the tolerances of the repress tests.

    ``floor_contact_tolerance`` is how far below the floor plane (the chassis underside,
    z = 0) a part meant to touch the ground may reach (m); ``ground_clearance`` the least
    height at which those parts must hold every other part above a flat floor for the
    robot not to drag (m; :mod:`are_design.ground`, docs/design.md, "Floor").
    ``head_sourcing`` is where the head comes from (unknown in the shipped catalogue).
    """

    name: str
    components: dict[str, Component]
    head_size: tuple[float, float, float]
    head_mass: float
    head_clearance: float
    floor_contact_tolerance: float
    intersection_tolerance: float
    ground_clearance: float = 0.002
    source: str = field(default="", compare=False)
    head_sourcing: Sourcing = Sourcing()

    @classmethod
    def default(cls) -> Catalogue:
        """The catalogue shipped with the toolkit (the numbers of docs/method/components.md)."""
        text = resources.files("are_design").joinpath("data/components.json").read_text()
        return cls.from_json(text, source="are_design/data/components.json")

    @classmethod
    def load(cls, path: str | Path) -> Catalogue:
        """Read a catalogue file; raises FormatError naming the problem."""
        return cls.from_json(bounded_text(path), source=str(path))

    @classmethod
    def from_json(cls, text: str, *, source: str = "") -> Catalogue:
        """Parse and validate a catalogue document (``"format": "are-catalogue"``).

        The text is read by :func:`are_design.jsonio.load_json` (size and nesting limits).
        Each component link's ``name`` must match :data:`LINK_NAME` (1 to 64 ASCII
        letters, digits or ``_``; it becomes a file name in an export bundle), and the
        names of one component must differ, ignoring case. A component's and the head's
        optional ``sourcing`` (:class:`Sourcing`) holds only :data:`SOURCING_FIELDS`:
        texts of at most :data:`MAX_SOURCING_TEXT` characters with no control
        characters, a ``unit_cost`` that is a finite number >= 0 with a ``currency``.

        Raises:
            FormatError: naming the field and the problem.
        """
        doc = load_json(text)
        if not isinstance(doc, dict) or doc.get("format") != "are-catalogue":
            raise FormatError("not a component catalogue (format must be 'are-catalogue')")
        if doc.get("version") != 1:
            raise FormatError(f"unsupported catalogue version {doc.get('version')!r}")
        try:
            raw = doc["components"]
            connector = raw["connector"]
            components = {name: _component(name, raw[name], connector) for name in ORGAN_TYPES}
            head = doc["head"]
            return cls(
                name=str(doc.get("name", "")),
                components=components,
                head_size=float3(head["size"]),
                head_mass=float(head["mass"]),
                head_clearance=float(head.get("clearance", 0.001)),
                floor_contact_tolerance=float(doc.get("floor_contact_tolerance", 0.001)),
                intersection_tolerance=float(doc.get("intersection_tolerance", 1e-4)),
                ground_clearance=float(doc.get("ground_clearance", 0.002)),
                source=source,
                head_sourcing=_sourcing(head.get("sourcing"), "head.sourcing"),
            )
        except FormatError:
            raise
        except KeyError as exc:
            raise FormatError(f"missing field {exc.args[0]!r}") from None
        except (TypeError, ValueError) as exc:
            raise FormatError(f"bad value: {exc}") from None

    def voxel_size_range(self) -> tuple[float, float]:
        """The voxel edges (m) a robot of this catalogue can be decoded and made with.

        The smallest is the larger of what the head needs (its width plus
        ``head_clearance`` each side within the 5-voxel head column) and what the mount
        holes need (:attr:`are_design.mount_holes.MountHoles.smallest_voxel`: 18.4 mm for the
        M3 pattern). The largest keeps the whole robot, the 11-voxel chassis and the
        organs on its top layer, below :data:`CORRIDOR_TOP`, the height up to which the
        organ rules test the assembly corridors.

        Returns:
            (smallest, largest), metres; 18.4 mm and 909.09 mm for the shipped catalogue.
        """
        head = (max(self.head_size[:2]) + 2 * self.head_clearance) / _HEAD_COLUMN_VOXELS
        reach = max(float((p.centre[:, 2] + p.half[:, 2]).max()) for p in self._placed.values())
        largest = min(CORRIDOR_TOP / N, (CORRIDOR_TOP - reach) / (N - 0.5))
        return max(head, MountHoles().smallest_voxel), largest

    def check_voxel_size(self, voxel_size: float) -> None:
        """Refuse a voxel edge this catalogue's robots cannot be made with: not a positive
        finite number, or outside :meth:`voxel_size_range` (a head column too narrow for
        the head, voxel faces too small for the mount holes, or a robot taller than the
        assembly corridors the organ rules test).

        Raises:
            ValueError: saying why, and the range of sizes to use instead, in mm.
        """
        lo, hi = self.voxel_size_range()
        which = f"catalogue {self.name!r}" if self.name else "this catalogue"
        use = f"use a voxel size from {lo * 1e3:.2f} to {hi * 1e3:.2f} mm (the range of {which})"
        if not lo <= hi + LENGTH_ROUNDING:
            raise ValueError(f"no voxel size fits {which}: its head and the mount holes need "
                             f"at least {lo * 1e3:.2f} mm, its organs' corridors allow at most "
                             f"{hi * 1e3:.2f} mm; use a smaller head or organs")
        if isinstance(voxel_size, bool) or not isinstance(voxel_size, numbers.Real):
            raise ValueError(f"voxel size {voxel_size!r} is not a number of metres; {use}")
        if not (math.isfinite(voxel_size) and voxel_size > 0):
            raise ValueError(f"voxel size {voxel_size!r} m is not a positive finite length; "
                             f"{use}")
        column = _HEAD_COLUMN_VOXELS * voxel_size
        need = max(self.head_size[:2]) + 2 * self.head_clearance
        if column < need - LENGTH_ROUNDING:
            raise ValueError(
                f"voxel size {voxel_size * 1000:.2f} mm gives a {column * 1000:.1f} mm head "
                f"column, too narrow for the {max(self.head_size[:2]) * 1000:.0f} mm head and "
                f"{self.head_clearance * 1000:g} mm clearance each side; {use}")
        holes = MountHoles()
        if voxel_size < holes.smallest_voxel - LENGTH_ROUNDING:
            raise ValueError(
                f"voxel size {voxel_size * 1000:.2f} mm: a voxel face is too small for the "
                f"mount holes ({holes.diameter * 1e3:g} mm, {holes.spacing * 1e3:g} mm apart, "
                f"{holes.wall * 1e3:g} mm of wall to the face's edges); {use}")
        if voxel_size > hi + LENGTH_ROUNDING:
            raise ValueError(
                f"voxel size {voxel_size:g} m: the robot would reach above {CORRIDOR_TOP:g} m,"
                f" the top of the assembly corridors the organ rules test; {use}")

    @cached_property
    def _placed(self) -> dict[tuple[str, tuple[int, int]], PlacedShapes]:
        out = {}
        for name, comp in self.components.items():
            for normal in NORMALS:
                out[name, normal] = _place(comp.shapes, mount_rotation(normal))
        return out

    def placed(self, organ: str, normal: tuple[int, int]) -> PlacedShapes:
        """Shapes of ``organ`` on a face with outward ``normal``, relative to the face centre."""
        return self._placed[organ, int2(normal)]

    @cached_property
    def placement_table(self) -> tuple[PlacedShapes, np.ndarray]:
        """Every (organ type, normal)'s shapes in one padded table, for vectorised lookups.

        Returns:
            shapes whose arrays have leading shape (4 types, 4 normals, S) (S = most shapes
            of any component), and the bool (4, 4, S) mask of real (not padding) shapes.
        """
        most = max(len(c.shapes) for c in self.components.values())
        fields: dict[str, list] = {f: [] for f in PlacedShapes.FIELDS}
        valid = np.zeros((len(ORGAN_TYPES), len(NORMALS), most), dtype=bool)
        for t, organ in enumerate(ORGAN_TYPES):
            for k, normal in enumerate(NORMALS):
                one = self.placed(organ, normal)
                valid[t, k, : len(one)] = True
                for f in PlacedShapes.FIELDS:
                    value = getattr(one, f)
                    pad = np.zeros((most - len(one), *value.shape[1:]), dtype=value.dtype)
                    fields[f].append(np.concatenate([value, pad]))
        shape = (len(ORGAN_TYPES), len(NORMALS), most)
        table = PlacedShapes(*(np.stack(fields[f]).reshape(*shape, *fields[f][0].shape[1:])
                               for f in PlacedShapes.FIELDS))
        return table, valid

    def head_box(self, voxel_size: float) -> tuple[np.ndarray, np.ndarray]:
        """The head's box (lo, hi) in the robot frame: centred on the column, on the floor."""
        del voxel_size  # the head sits on the floor plane whatever the voxel size
        half = np.array(self.head_size) / 2
        return np.array([-half[0], -half[1], 0.0]), np.array([half[0], half[1], 2 * half[2]])


@cache
def default_catalogue() -> Catalogue:
    """The shipped catalogue (:meth:`Catalogue.default`), read once and shared."""
    return Catalogue.default()


def _shapes(raw: list[dict[str, Any]]) -> tuple[Shape, ...]:
    shapes = []
    for entry in raw:
        kind = entry["kind"]
        if kind not in _KIND:
            raise FormatError(f"unknown shape kind {kind!r}; use box, cylinder or sphere")
        shape = Shape(
            kind=kind,
            centre=float3(entry["centre"]),
            size=float3(entry.get("size", (0, 0, 0))),
            radius=float(entry.get("radius", 0.0)),
            length=float(entry.get("length", 0.0)),
            axis=int(entry.get("axis", 2)),
            floor_contact=bool(entry.get("floor_contact", False)),
            friction=float(entry["friction"]) if "friction" in entry else None,
        )
        if not np.all(shape.half_extents() > 0):
            raise FormatError(f"{kind} shape needs positive sizes")
        shapes.append(shape)
    return tuple(shapes)


def _joint(raw: dict[str, Any], where: str) -> JointSpec:
    kind = raw["type"]
    if kind not in ("continuous", "revolute"):
        raise FormatError(f"{where}: joint type {kind!r}; use continuous or revolute")
    lower = upper = None
    if kind == "revolute":
        lower, upper = float(raw["lower"]), float(raw["upper"])
        if not lower < upper:
            raise FormatError(f"{where}: joint limits must have lower < upper")
    joint = JointSpec(
        kind=kind,
        origin=float3(raw["origin"]),
        axis=float3(raw["axis"]),
        effort=float(raw["effort"]),
        velocity=float(raw["velocity"]),
        lower=lower,
        upper=upper,
        damping=float(raw.get("damping", 0.0)),
        armature=float(raw.get("armature", 0.0)),
    )
    if joint.effort <= 0 or joint.velocity <= 0:
        raise FormatError(f"{where}: joint effort and velocity must be positive")
    if not np.isclose(np.linalg.norm(joint.axis), 1.0):
        raise FormatError(f"{where}: joint axis must be a unit vector")
    return joint


def _link_name(raw: Any, component: str, k: int, taken: dict[str, int]) -> str:
    """A link's name, refused unless it matches :data:`LINK_NAME` and is new in its
    component (``taken``: the names so far, case-folded, to their link index)."""
    where = f"components.{component}.links[{k}].name"
    if not isinstance(raw, str) or not LINK_NAME.fullmatch(raw):
        raise FormatError(f"{where} {raw!r}: a link name becomes a file name in the export "
                          "bundle; use 1 to 64 ASCII letters, digits or '_'")
    if raw.casefold() in taken:
        raise FormatError(f"{where} {raw!r}: link {taken[raw.casefold()]} has the same name "
                          "(names must differ, ignoring case: each becomes a file name)")
    taken[raw.casefold()] = k
    return raw


def _component(name: str, entry: dict[str, Any], connector: dict[str, Any]) -> Component:
    links = []
    taken: dict[str, int] = {}
    for k, raw in enumerate(entry["links"]):
        where = f"{name} link {k}"
        link_name = _link_name(raw["name"], name, k, taken)
        mass = float(raw["mass"])
        shapes = _shapes(raw["shapes"])
        if k == 0 and entry.get("connector", True):
            mass += float(connector["mass"])
            shapes = _shapes(connector["shapes"]) + shapes
        if not mass > 0:
            raise FormatError(f"{where}: mass must be positive, got {mass}")
        smallest = _smallest_principal_inertia(mass, shapes)
        if not smallest >= MIN_PRINCIPAL_INERTIA:
            raise FormatError(f"{where}: its mass ({mass:g} kg) and solids give no valid "
                              f"inertia (smallest principal moment {smallest:.3g} kg m^2, "
                              f"at least {MIN_PRINCIPAL_INERTIA:g} needed: a simulator "
                              "refuses the part); give it more mass or larger solids")
        if (k == 0) != ("joint" not in raw):
            raise FormatError(f"{where}: the first link is fixed, every later one needs a joint")
        joint = _joint(raw["joint"], where) if k else None
        links.append(ComponentLink(link_name, mass, shapes, joint))
    if not links:
        raise FormatError(f"{name}: a component needs at least one link")
    sensor = entry.get("sensor")
    return Component(
        name, ORGAN_CODES[name], tuple(links),
        float2(entry.get("footprint", connector["footprint"])),
        SensorSpec(float3(sensor["origin"]), float(sensor["range"]),
                   float(sensor["cone_angle"]), float(sensor["ir_radius"])) if sensor else None,
        _sourcing(entry.get("sourcing"), f"components.{name}.sourcing"))


def _sourcing(raw: Any, where: str) -> Sourcing:
    """A ``sourcing`` object (None: all unknown), refused in one line naming the field."""
    if raw is None:
        return Sourcing()
    if not isinstance(raw, dict):
        raise FormatError(f"{where}: must be an object with {', '.join(SOURCING_FIELDS)}")
    for key in raw:
        if key not in SOURCING_FIELDS:
            raise FormatError(f"{where}.{key}: unknown field; use {', '.join(SOURCING_FIELDS)}")
    texts = {key: _plain_text(raw.get(key), f"{where}.{key}")
             for key in ("supplier", "part_number", "currency")}
    cost = raw.get("unit_cost")
    if cost is not None:
        if isinstance(cost, bool) or not isinstance(cost, numbers.Real) \
                or not math.isfinite(cost) or cost < 0:
            raise FormatError(f"{where}.unit_cost: {cost!r} is not a finite number >= 0")
        cost = float(cost)
    currency = texts["currency"]
    if (cost is not None or currency) and not CURRENCY.fullmatch(currency):
        raise FormatError(f"{where}.currency: {currency!r}; "
                          f"{'a unit_cost needs ' if cost is not None else 'use '}three "
                          "capital letters (ISO 4217, e.g. EUR)")
    return Sourcing(texts["supplier"], texts["part_number"], cost, currency)


def _plain_text(raw: Any, where: str) -> str:
    """A short text field (None: ``""``): a string of at most :data:`MAX_SOURCING_TEXT`
    characters, none of them a control, format or line-separator character."""
    if raw is None:
        return ""
    if not isinstance(raw, str):
        raise FormatError(f"{where}: {raw!r} is not a text")
    if len(raw) > MAX_SOURCING_TEXT:
        raise FormatError(f"{where}: {len(raw)} characters, at most {MAX_SOURCING_TEXT}")
    bad = next((c for c in raw if unicodedata.category(c)[0] == "C"
                or unicodedata.category(c) in ("Zl", "Zp")), None)
    if bad is not None:
        raise FormatError(f"{where}: holds the control character U+{ord(bad):04X}; use "
                          "plain text on one line")
    return raw


def _smallest_principal_inertia(mass: float, shapes: tuple[Shape, ...]) -> float:
    """The smallest principal moment (kg m^2) of a link of ``mass`` (kg) spread uniformly
    over its solids (overlaps counted twice), about its centre of mass; NaN where the
    numbers overflow."""
    volumes, inertias = [], []  # per solid: volume (m^3), inertia per unit density
    for shape in shapes:
        half = shape.half_extents()
        if shape.kind == "box":
            volume = 8 * float(np.prod(half))
            moments = volume / 3 * (half @ half - half**2)  # m (b^2 + c^2) / 12, full sizes
        elif shape.kind == "sphere":
            volume = 4 / 3 * math.pi * shape.radius**3
            moments = np.full(3, 0.4 * volume * shape.radius**2)
        else:
            volume = math.pi * shape.radius**2 * shape.length
            moments = np.full(3, volume * (3 * shape.radius**2 + shape.length**2) / 12)
            moments[shape.axis] = volume * shape.radius**2 / 2
        volumes.append(volume)
        inertias.append(np.diag(moments))
    with np.errstate(all="ignore"):
        density = mass / sum(volumes)
        centres = np.array([s.centre for s in shapes], dtype=float)
        weights = density * np.array(volumes)
        com = weights @ centres / mass
        d = centres - com
        inertia = density * np.sum(inertias, axis=0) + np.einsum(
            "k,kij->ij", weights, (d * d).sum(axis=1)[:, None, None] * np.eye(3)
            - d[:, :, None] * d[:, None, :])
        if not np.isfinite(inertia).all():
            return math.nan
        return float(np.linalg.eigvalsh(inertia)[0])


def _place(shapes: tuple[Shape, ...], rotation: np.ndarray) -> PlacedShapes:
    perm = np.abs(rotation).argmax(axis=1)  # robot axis i takes local axis perm[i]
    return PlacedShapes(
        kind=np.array([_KIND[s.kind] for s in shapes]),
        centre=np.array([rotation @ np.asarray(s.centre) for s in shapes]),
        half=np.array([s.half_extents()[perm] for s in shapes]),
        radius=np.array([s.radius for s in shapes]),
        axis=np.array([int(np.abs(rotation[:, s.axis]).argmax()) for s in shapes]),
        floor_contact=np.array([s.floor_contact for s in shapes]),
    )
