"""``Design``: the repaired voxel chassis and its accepted organs, as pure data."""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import chain
from typing import Any

import numpy as np

from are_design.catalogue import ORGAN_CODES, ORGAN_TYPES, Catalogue, default_catalogue
from are_design.errors import FormatError
from are_design.grid import HALF, N, voxel_centres
from are_design.jsonio import document_json, load_json
from are_design.organs import (
    MAX_ORGANS,
    MOTION_TYPES,
    RULE_MEANINGS,
    RULES,
    VIABILITY_RULE,
    Organ,
    Rejection,
    make_organ,
    place_organs,
    viability,
)
from are_design.repress import chassis_violation
from are_design.tuples import float3

FORMAT = "are-design"
VERSION = 1


@dataclass(frozen=True)
class Traits:
    """Simple measures of a design: voxel count, chassis extents (m), organs per type."""

    voxel_count: int
    extents: tuple[float, float, float]
    organ_counts: dict[str, int] = field(hash=False)


@dataclass(frozen=True)
class Design:
    """A decoded robot design.

    Attributes:
        voxels: boolean (11, 11, 11) repaired chassis grid, indexed ``[x+5, y+5, z+5]``.
        organs: accepted organs in acceptance order (at most 8; the head is not one).
        rejected: candidates a repress rule refused, with the rule.
        voxel_size: voxel edge in metres.
        viable: False when the design has neither a wheel nor a limb.
        reason: why the design is not viable ("" when it is).
        repairs: what each voxel rule changed (rule name -> count).
    """

    voxels: np.ndarray = field(compare=False)
    organs: tuple[Organ, ...]
    rejected: tuple[Rejection, ...]
    voxel_size: float
    viable: bool
    reason: str
    repairs: dict[str, int] = field(hash=False)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Design) and self.to_json() == other.to_json()

    __hash__ = None  # type: ignore[assignment]

    @property
    def traits(self) -> Traits:
        """Voxel count, chassis extents in metres (x, y, z), organ counts per type."""
        idx = np.argwhere(self.voxels)
        extents = float3((idx.max(0) - idx.min(0) + 1) * self.voxel_size)
        counts = {t: sum(o.type == t for o in self.organs) for t in ORGAN_TYPES}
        return Traits(int(self.voxels.sum()), extents, counts)

    @property
    def descriptor(self) -> tuple[tuple[int, int], ...]:
        """The sparse morphological descriptor: (flat voxel index, ARE type code) pairs.

        The dense form (:meth:`descriptor_dense`) is an 11x11x11 matrix, 0 except at each
        organ's voxel (1 wheel, 2 sensor, 3 limb, 4 castor). Two organs on one voxel
        keep the last one's code, as in a dense matrix.
        """
        cells: dict[int, int] = {}
        for organ in self.organs:
            x, y, z = (v + HALF for v in organ.voxel)
            cells[int(np.ravel_multi_index((x, y, z), (N, N, N)))] = ORGAN_CODES[organ.type]
        return tuple(sorted(cells.items()))

    def descriptor_dense(self) -> np.ndarray:
        """The descriptor as an int (11, 11, 11) matrix."""
        flat = np.zeros(N**3, dtype=np.int8)
        for index, code in self.descriptor:
            flat[index] = code
        return flat.reshape(N, N, N)

    def voxel_centres(self) -> np.ndarray:
        """Robot-frame centres (k, 3) of the filled voxels, metres."""
        return voxel_centres(np.argwhere(self.voxels) - HALF, self.voxel_size)

    # -- serialisation ------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """The design document as a dict (see :meth:`to_json`)."""
        traits = self.traits
        return {
            "format": FORMAT,
            "version": VERSION,
            "voxel_size": self.voxel_size,
            "voxels": (np.argwhere(self.voxels) - HALF).tolist(),
            "organs": [
                {"type": o.type, "voxel": list(o.voxel), "normal": [*o.normal, 0],
                 "position": list(o.position), "rotation": [list(r) for r in o.rotation]}
                for o in self.organs
            ],
            "rejected": [
                {"type": r.type, "voxel": list(r.voxel), "normal": [*r.normal, 0],
                 "rule": r.rule}
                for r in self.rejected
            ],
            "viable": self.viable,
            "reason": self.reason,
            "repairs": dict(self.repairs),
            "traits": {"voxel_count": traits.voxel_count, "extents": list(traits.extents),
                       "organ_counts": traits.organ_counts},
            "descriptor": [list(item) for item in self.descriptor],
        }

    def to_json(self) -> str:
        """The design as JSON: voxels as [x, y, z] grid coordinates, organs, viability."""
        return document_json(self.to_dict())

    @classmethod
    def from_json(cls, text: str, *, catalogue: Catalogue | None = None) -> Design:
        """Read a design document written by :meth:`to_json`, and check it.

        The text is read by :func:`are_design.jsonio.load_json` (size and nesting
        limits), then the document is held to what the decoder would make of its voxels
        and organs (see :meth:`from_dict`), so a hand-edited file is refused rather than
        trusted.

        Args:
            text: the document.
            catalogue: the components the design was decoded with (default: shipped); the
                organ rules and the voxel size range are this catalogue's.

        Raises:
            FormatError: not JSON, wrong format or version, malformed fields, or a claim
                the rules do not give (the message names the rule).
        """
        return cls.from_dict(load_json(text), catalogue=catalogue)

    @classmethod
    def from_dict(cls, doc: Any, *, catalogue: Catalogue | None = None) -> Design:
        """A parsed design document, checked against the rules the decoder applies.

        Beyond the fields' types, the document is refused (FormatError naming the rule)
        when:

        * ``voxel_size`` is outside the catalogue's range
          (:meth:`Catalogue.check_voxel_size <are_design.catalogue.Catalogue.check_voxel_size>`);
        * the chassis breaks an invariant of the repress rules
          (:data:`are_design.repress.CHASSIS_RULES`: base_ring, head_column, connected,
          supported, manifold, no_cavity), an empty chassis included;
        * there are more than :data:`~are_design.organs.MAX_ORGANS` organs, an organ is on
          an empty voxel or on a face that is not outward (its neighbour is filled), or
          the organ rules refuse it, placed in the document's order
          (:data:`~are_design.organs.RULES`, by :func:`~are_design.organs.place_organs`);
        * ``viable`` or ``reason`` is not what the viability rule gives for the organs
          (:data:`~are_design.organs.VIABILITY_RULE`);
        * a derived field that is present (an organ's ``position`` or ``rotation``,
          ``traits``, ``descriptor``) is not what the voxels and organs give.

        ``rejected`` and ``repairs`` record what the decoder did with the CPPN's output,
        which the document does not hold: only their form is checked.

        Args:
            doc: the parsed document.
            catalogue: as :meth:`from_json`.

        Raises:
            FormatError: as :meth:`from_json`.
        """
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            raise FormatError(f"not a design document (format must be {FORMAT!r})")
        if doc.get("version") != VERSION:
            raise FormatError(f"unsupported design version {doc.get('version')!r}")
        catalogue = catalogue or default_catalogue()
        try:
            size = _voxel_size(doc["voxel_size"], catalogue)
            voxels = _voxel_grid(doc["voxels"])
            organs = tuple(_organ(o, size) for o in _list(doc["organs"], "organs"))
            rejected = tuple(_rejection(r) for r in _list(doc.get("rejected", []), "rejected"))
            viable = doc["viable"]
            if not isinstance(viable, bool):
                raise FormatError(f'"viable" must be true or false, got {viable!r}')
            reason = doc.get("reason")
            if reason is not None and not isinstance(reason, str):
                raise FormatError(f'"reason" must be a string, got {reason!r}')
            repairs = _repairs(doc.get("repairs", {}))
        except FormatError:
            raise
        except KeyError as exc:
            raise FormatError(f"missing field {exc.args[0]!r}") from None
        except (TypeError, ValueError, IndexError) as exc:
            raise FormatError(f"bad value: {exc}") from None
        _check_rules(voxels, organs, size, catalogue)
        derived_viable, derived_reason = viability(organs)
        _check_viability(organs, viable, reason, derived_viable, derived_reason)
        design = cls(voxels, organs, rejected, size, viable, derived_reason, repairs)
        _check_derived(doc, design)
        return design


_FACES = {(1, 0): "+x", (-1, 0): "-x", (0, 1): "+y", (0, -1): "-y"}
_POSE_TOLERANCE = 1e-9  # metres (and rotation entries): a derived pose must match this well


def _list(raw: Any, name: str) -> list:
    if not isinstance(raw, list):
        raise FormatError(f'"{name}" must be a list, got {type(raw).__name__}')
    return raw


def _voxel_size(raw: Any, catalogue: Catalogue) -> float:
    if isinstance(raw, bool) or not isinstance(raw, (int, float)):
        raise FormatError(f"voxel_size must be a number of metres, got {raw!r}")
    try:
        catalogue.check_voxel_size(float(raw))
    except ValueError as exc:
        raise FormatError(f"voxel_size: {exc}") from None
    return float(raw)


def _voxel_grid(cells: Any) -> np.ndarray:
    cells = _list(cells, "voxels")
    voxels = np.zeros((N, N, N), dtype=bool)
    if (set(map(type, cells)) <= {list} and set(map(len, cells)) <= {3}
            and set(map(type, chain.from_iterable(cells))) <= {int}):  # the fast path
        index = np.array(cells, dtype=object).reshape(-1, 3)
        if np.all(np.abs(index) <= HALF):
            voxels[tuple(index.astype(np.int64).T + HALF)] = True
            if voxels.sum() == len(cells):
                return voxels
    voxels[:] = False
    for cell in cells:  # find the first bad cell, for the message
        index = np.add(_grid_cell(cell), HALF)
        if voxels[tuple(index)]:
            raise FormatError(f"voxel {cell!r} is listed twice")
        voxels[tuple(index)] = True
    return voxels


def _grid_cell(cell: Any) -> tuple[int, int, int]:
    """A voxel's grid coordinates [x, y, z], integers in -5..5."""
    if (not isinstance(cell, list) or len(cell) != 3
            or not all(type(c) is int and abs(c) <= HALF for c in cell)):
        raise FormatError(f"voxel {cell!r} is not [x, y, z] with integers in -5..5")
    return tuple(cell)


def _normal(raw: Any) -> tuple[int, int]:
    if (not isinstance(raw, list) or len(raw) != 3 or not all(type(v) is int for v in raw)
            or raw[2] != 0 or tuple(raw[:2]) not in _FACES):
        raise FormatError(f"normal {raw!r} is not one of +-x, +-y")
    return tuple(raw[:2])


def _organ_type(name: Any) -> str:
    if name not in ORGAN_TYPES:
        raise FormatError(f"unknown organ type {name!r}; use one of {', '.join(ORGAN_TYPES)}")
    return name


def _organ(raw: dict, voxel_size: float) -> Organ:
    return make_organ(_organ_type(raw["type"]), _grid_cell(raw["voxel"]),
                      _normal(raw["normal"]), voxel_size)


def _rejection(raw: dict) -> Rejection:
    rule = raw["rule"]
    if rule not in RULES:
        raise FormatError(f"unknown rejection rule {rule!r}")
    return Rejection(_organ_type(raw["type"]), _grid_cell(raw["voxel"]),
                     _normal(raw["normal"]), rule)


def _repairs(raw: Any) -> dict[str, int]:
    if not isinstance(raw, dict):
        raise FormatError(f'"repairs" must be an object, got {type(raw).__name__}')
    for key, count in raw.items():
        if type(count) is not int or count < 0:
            raise FormatError(f"repairs: {key!r} is {count!r}, not a count")
    return dict(raw)


def _what(k: int, organ: Organ) -> str:
    return f"organ {k} ({organ.type} at {organ.voxel})"


def _check_rules(voxels: np.ndarray, organs: tuple[Organ, ...], voxel_size: float,
                 catalogue: Catalogue) -> None:
    """Refuse a chassis or organs the decoder could not have made (FormatError, naming
    the rule)."""
    broken = chassis_violation(voxels)
    if broken:
        raise FormatError(f"chassis: {broken[1]} (rule {broken[0]})")
    if len(organs) > MAX_ORGANS:
        raise FormatError(f"{len(organs)} organs: a design carries at most {MAX_ORGANS}")
    for k, organ in enumerate(organs):
        cell = np.add(organ.voxel, HALF)
        if not voxels[tuple(cell)]:
            raise FormatError(f"{_what(k, organ)}: on an empty voxel")
        out = cell + np.array(organ.normal3)
        if np.all((out >= 0) & (out < N)) and voxels[tuple(out)]:
            raise FormatError(f"{_what(k, organ)}: its {_FACES[organ.normal]} face is against "
                              f"voxel {tuple(int(v) for v in out - HALF)}, not an outward face")
    placed, refused = place_organs(voxels, [(o.type, o.voxel, o.normal) for o in organs],
                                   catalogue=catalogue, voxel_size=voxel_size)
    if refused:
        k = next((k for k, (a, b) in enumerate(zip(organs, placed, strict=False))
                  if (a.type, a.voxel, a.normal) != (b.type, b.voxel, b.normal)), len(placed))
        rule = refused[0].rule
        raise FormatError(f"{_what(k, organs[k])}: the organ rules refuse it on its "
                          f"{_FACES[organs[k].normal]} face: {RULE_MEANINGS[rule]} "
                          f"(rule {rule})")


def _check_viability(organs: tuple[Organ, ...], viable: bool, reason: str | None,
                     derived_viable: bool, derived_reason: str) -> None:
    """Refuse ``viable`` / ``reason`` claims the viability rule does not give."""
    rule = f"(rule {VIABILITY_RULE})"
    if viable and not derived_viable:
        raise FormatError(f'"viable": true but the design has {derived_reason} {rule}')
    if not viable and derived_viable:
        k, organ = next((k, o) for k, o in enumerate(organs) if o.type in MOTION_TYPES)
        raise FormatError(f'"viable": false but {_what(k, organ)} moves it {rule}')
    if reason is not None and reason != derived_reason:
        raise FormatError(f'"reason": {reason!r} but the viability rule gives '
                          f"{derived_reason!r} {rule}")


def _check_derived(doc: dict, design: Design) -> None:
    """Refuse derived fields (organ poses, traits, descriptor) that are present but are not
    what the design's voxels and organs give."""
    for k, (raw, organ) in enumerate(zip(doc["organs"], design.organs, strict=True)):
        for name, want in (("position", organ.position), ("rotation", organ.rotation)):
            if name in raw and not _close(raw[name], want):
                raise FormatError(f"{_what(k, organ)}: {name} {raw[name]!r} is not the "
                                  f"{'centre' if name == 'position' else 'mount frame'} of "
                                  f"its {_FACES[organ.normal]} face at voxel_size "
                                  f"{design.voxel_size:g} ({[*np.asarray(want).tolist()]!r})")
    derived = design.to_dict()
    traits = doc.get("traits")
    if traits is not None:
        want = derived["traits"]
        if not isinstance(traits, dict):
            raise FormatError(f'"traits" must be an object, got {type(traits).__name__}')
        for key, value in traits.items():
            same = (_close(value, want[key]) if key == "extents" else value == want.get(key))
            if key not in want or not same:
                raise FormatError(f"traits: {key} {value!r} but the voxels and organs give "
                                  f"{want.get(key)!r}")
    if "descriptor" in doc and doc["descriptor"] != derived["descriptor"]:
        raise FormatError(f"descriptor {doc['descriptor']!r} but the organs give "
                          f"{derived['descriptor']!r}")


def _close(raw: Any, want: Any) -> bool:
    """Whether ``raw`` (from JSON) is the numbers ``want`` (nested tuples), to 1 nm."""
    if raw == _lists(want):  # what to_json writes: the fast path
        return True
    try:
        given = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        return False
    want = np.asarray(want, dtype=float)
    return given.shape == want.shape and bool(np.allclose(given, want, rtol=0,
                                                          atol=_POSE_TOLERANCE))


def _lists(value: Any) -> Any:
    """Nested tuples as nested lists (as JSON reads them)."""
    return [_lists(v) for v in value] if isinstance(value, (tuple, list)) else value
