"""``Design``: the repaired voxel chassis and its accepted organs, as pure data."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from are_design.catalogue import ORGAN_CODES, ORGAN_TYPES
from are_design.errors import FormatError
from are_design.grid import HALF, N, voxel_centres
from are_design.organs import RULES, Organ, Rejection, make_organ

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
        extents = tuple(float(v) for v in (idx.max(0) - idx.min(0) + 1) * self.voxel_size)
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
        return json.dumps(self.to_dict(), indent=1, allow_nan=False) + "\n"

    @classmethod
    def from_json(cls, text: str) -> Design:
        """Read a design document written by :meth:`to_json`.

        Raises:
            FormatError: not JSON, wrong format or version, or malformed fields.
        """
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise FormatError(f"not JSON ({exc.msg} at line {exc.lineno})") from None
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            raise FormatError(f"not a design document (format must be {FORMAT!r})")
        if doc.get("version") != VERSION:
            raise FormatError(f"unsupported design version {doc.get('version')!r}")
        try:
            size = float(doc["voxel_size"])
            if not math.isfinite(size) or size <= 0:
                raise FormatError(f"voxel_size must be a positive number, got {size}")
            voxels = np.zeros((N, N, N), dtype=bool)
            for cell in doc["voxels"]:
                voxels[tuple(_grid_index(cell))] = True
            organs = tuple(_organ(o, size) for o in doc["organs"])
            rejected = tuple(_rejection(r) for r in doc.get("rejected", []))
            return cls(voxels, organs, rejected, size, bool(doc["viable"]),
                       str(doc.get("reason", "")), {str(k): int(v) for k, v in
                                                    doc.get("repairs", {}).items()})
        except KeyError as exc:
            raise FormatError(f"missing field {exc.args[0]!r}") from None
        except (TypeError, ValueError, IndexError) as exc:
            raise FormatError(f"bad value: {exc}") from None


def _grid_index(cell: Any) -> np.ndarray:
    idx = np.asarray(cell)
    if idx.shape != (3,) or idx.dtype.kind != "i" or np.any(np.abs(idx) > HALF):
        raise FormatError(f"voxel {cell!r} is not [x, y, z] with integers in -5..5")
    return idx + HALF


def _normal(raw: Any) -> tuple[int, int]:
    normal = tuple(int(v) for v in raw)
    if len(normal) != 3 or normal[2] != 0 or normal[:2] not in {(1, 0), (-1, 0), (0, 1),
                                                                  (0, -1)}:
        raise FormatError(f"normal {raw!r} is not one of +-x, +-y")
    return normal[:2]


def _organ_type(name: Any) -> str:
    if name not in ORGAN_TYPES:
        raise FormatError(f"unknown organ type {name!r}; use one of {', '.join(ORGAN_TYPES)}")
    return name


def _organ(raw: dict, voxel_size: float) -> Organ:
    voxel = tuple(int(v) for v in _grid_index(raw["voxel"]) - HALF)
    return make_organ(_organ_type(raw["type"]), voxel, _normal(raw["normal"]), voxel_size)


def _rejection(raw: dict) -> Rejection:
    rule = raw["rule"]
    if rule not in RULES:
        raise FormatError(f"unknown rejection rule {rule!r}")
    return Rejection(_organ_type(raw["type"]), tuple(int(v) for v in _grid_index(raw["voxel"])
                                                    - HALF), _normal(raw["normal"]), rule)
