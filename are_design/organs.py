"""Organ slots and organ acceptance (docs/method/design-space.md, steps 7-8)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from are_design.catalogue import NORMALS, ORGAN_TYPES, Catalogue, mount_rotation
from are_design.grid import HALF, N, voxel_centres
from are_design.overlap import VoxelQuery, shapes_hit_box, shapes_meet_boxes, shapes_vs_shapes
from are_design.placed_shapes import CORRIDOR_TOP, PlacedShapes
from are_design.support import support_cells
from are_design.tuples import float3, int2, int3

MAX_ORGANS = 8
"""The most organs a design carries (the head not counted)."""
MAX_LIMBS = 4
"""The most limbs among those organs."""
LIMB = ORGAN_TYPES.index("limb")
RULES = ("limb_limit", "below_floor", "intersects_chassis", "intersects_head",
         "intersects_organ", "not_accessible")
"""Rejection rules, in the order they are tested."""
RULE_MEANINGS = {
    "limb_limit": f"a design carries at most {MAX_LIMBS} limbs",
    "below_floor": "it reaches below the floor",
    "intersects_chassis": "it meets the printed chassis (its voxels or their support)",
    "intersects_head": "it meets the head",
    "intersects_organ": "it meets an organ placed before it",
    "not_accessible": "its assembly corridor from above is blocked",
}
"""What each rule of :data:`RULES` refuses, for messages."""
VIABILITY_RULE = "needs_motion"
"""Step 9: a design is viable when it carries a wheel or a limb."""
MOTION_TYPES = ("wheel", "limb")
"""The organ types that move a robot."""
NOT_VIABLE = "no wheel and no limb"
"""The reason a design without :data:`MOTION_TYPES` is not viable."""


@dataclass(frozen=True)
class Slot:
    """A chassis voxel face that may carry an organ: grid voxel and outward normal."""

    voxel: tuple[int, int, int]
    normal: tuple[int, int]


@dataclass(frozen=True)
class Organ:
    """An accepted organ: type, slot, and its mount frame's pose in the robot frame.

    ``position`` (metres) is the centre of the chassis face; ``rotation`` is the 3 x 3
    matrix whose columns are the mount frame's axes (z = outward normal, y = up).
    """

    type: str
    voxel: tuple[int, int, int]
    normal: tuple[int, int]
    position: tuple[float, float, float]
    rotation: tuple[tuple[float, float, float], ...]

    @property
    def normal3(self) -> tuple[int, int, int]:
        """The outward normal as a 3-vector (its z is always 0)."""
        return (self.normal[0], self.normal[1], 0)


@dataclass(frozen=True)
class Rejection:
    """A candidate organ that a rule refused."""

    type: str
    voxel: tuple[int, int, int]
    normal: tuple[int, int]
    rule: str


def viability(organs: Sequence[Organ]) -> tuple[bool, str]:
    """Step 9 (rule :data:`VIABILITY_RULE`): whether a design with these organs is viable.

    Returns:
        (viable, reason): viable when an organ is a wheel or a limb; the reason is ""
        then, else :data:`NOT_VIABLE`.
    """
    moves = any(o.type in MOTION_TYPES for o in organs)
    return moves, "" if moves else NOT_VIABLE


def find_slots(voxels: np.ndarray, strength: np.ndarray) -> list[Slot]:
    """Step 7: every +-x/+-y voxel face whose outward neighbour is empty, in order.

    Order: lowest z first; within a layer the voxel with the strongest organ signal of
    the CPPN first (so the genome decides where organs go); then x, y and the normal
    order +x, -x, +y, -y. Deterministic: no ties are left to a sort's whim.

    Args:
        voxels: boolean (11, 11, 11) repaired grid.
        strength: float (11, 11, 11), the largest organ output at each voxel.
    """
    a = _slot_array(voxels, strength)
    return [Slot(int3(row[:3] - HALF), NORMALS[row[3]]) for row in a]


def _slot_array(voxels: np.ndarray, strength: np.ndarray) -> np.ndarray:
    """Slots as an int array (k, 4) of grid indices and normal index, in slot order."""
    padded = np.pad(voxels, 1)
    parts = []
    for k, (nx, ny) in enumerate(NORMALS):
        neighbour = padded[1 + nx:1 + nx + N, 1 + ny:1 + ny + N, 1:1 + N]
        idx = np.argwhere(voxels & ~neighbour)
        parts.append(np.column_stack([idx, np.full(len(idx), k)]))
    a = np.concatenate(parts)
    order = np.lexsort((a[:, 3], a[:, 1], a[:, 0], -strength[a[:, 0], a[:, 1], a[:, 2]],
                        a[:, 2]))
    return a[order]


def printed_cells(voxels: np.ndarray) -> np.ndarray:
    """The cells the printed chassis occupies: the voxels and every cell that gets support
    material under an overhang (see :mod:`are_design.support`). Organs must keep clear of
    all of them."""
    return voxels | support_cells(voxels)


def face_centre(voxel: tuple[int, int, int], normal: tuple[int, int],
                voxel_size: float) -> np.ndarray:
    """Robot-frame centre (3,) of a voxel's face with outward ``normal``, metres."""
    return face_centres(np.array([voxel]), np.array([normal]), voxel_size)[0]


def face_centres(voxels: np.ndarray, normals: np.ndarray, voxel_size: float) -> np.ndarray:
    """Robot-frame centres (k, 3) of faces: grid coordinates (k, 3), normals (k, 2)."""
    centre = voxel_centres(voxels, voxel_size)
    centre[:, :2] += 0.5 * voxel_size * normals
    return centre


def make_organ(organ: str, voxel: tuple[int, int, int], normal: tuple[int, int],
               voxel_size: float) -> Organ:
    """An :class:`Organ` with its mount pose computed from its slot."""
    face = face_centre(voxel, normal, voxel_size)
    rotation = mount_rotation(normal)
    return Organ(organ, int3(voxel), int2(normal), float3(face),
                 tuple(float3(row) for row in rotation))


def accept_organs(voxels: np.ndarray, organ_types: np.ndarray, strength: np.ndarray, *,
                  catalogue: Catalogue, voxel_size: float
                  ) -> tuple[list[Organ], list[Rejection]]:
    """Step 8: walk the slots in order and accept organs that break no rule.

    Args:
        voxels: boolean (11, 11, 11) repaired grid.
        organ_types: int (11, 11, 11), index into :data:`ORGAN_TYPES` (the CPPN argmax).
        strength: float (11, 11, 11), the largest organ output (orders the slots).
        catalogue: the component envelopes and tolerances.
        voxel_size: voxel edge in metres.

    Returns:
        the accepted organs (at most 8, at most 4 limbs) and the rejected candidates.
    """
    slots = _slot_array(voxels, strength)
    types = organ_types[slots[:, 0], slots[:, 1], slots[:, 2]]
    return _walk(slots, types, voxels, catalogue, voxel_size)


def place_organs(voxels: np.ndarray, placements: Sequence[tuple[str, tuple[int, int, int],
                                                                tuple[int, int]]], *,
                 catalogue: Catalogue, voxel_size: float
                 ) -> tuple[list[Organ], list[Rejection]]:
    """Step 8 for organs chosen by hand: the same rules, on the given slots in order.

    A hand-built design (such as the reference robots) obeys exactly what a decoded one
    does; only the candidates and their order are the caller's, not the CPPN's.

    Args:
        voxels: boolean (11, 11, 11) repaired grid.
        placements: (organ type, grid voxel (x, y, z) in -5..5, outward normal (nx, ny))
            per candidate, in the order to try them.
        catalogue: the component envelopes and tolerances.
        voxel_size: voxel edge in metres.

    Returns:
        the accepted organs and the rejected candidates, as :func:`accept_organs`.

    Raises:
        ValueError: for an unknown organ type, or a placement that is not a slot (a
            chassis voxel whose face with that normal is free).
    """
    free = {tuple(row) for row in _slot_array(voxels, np.zeros(voxels.shape)).tolist()}
    rows, types = [], []
    for organ, voxel, normal in placements:
        if organ not in ORGAN_TYPES:
            raise ValueError(f"unknown organ type {organ!r}; use one of "
                             f"{', '.join(ORGAN_TYPES)}")
        row = (*(int(v) + HALF for v in voxel), NORMALS.index(tuple(normal))
               if tuple(normal) in NORMALS else -1)
        if row not in free:
            raise ValueError(f"{organ} at voxel {tuple(voxel)} normal {tuple(normal)} is not "
                             "a slot: pass a chassis voxel whose face on that side is free")
        rows.append(row)
        types.append(ORGAN_TYPES.index(organ))
    slots = np.array(rows, dtype=np.int64).reshape(-1, 4)
    return _walk(slots, np.array(types, dtype=np.int64), voxels, catalogue, voxel_size)


def _walk(slots: np.ndarray, types: np.ndarray, voxels: np.ndarray, catalogue: Catalogue,
          voxel_size: float) -> tuple[list[Organ], list[Rejection]]:
    """Accept, in order, the candidates ``types`` (k,) on ``slots`` (k, 4) that break no
    rule. The tests against the fixed chassis and head are done for a z layer of slots
    at once (a run of slots on one layer); only the tests against organs accepted so far
    run in the walk."""
    eps = catalogue.intersection_tolerance
    grid = slots[:, :3] - HALF
    tests = _FixedTests(slots, types, voxels, catalogue, voxel_size)
    run_ends = np.append(np.flatnonzero(np.diff(slots[:, 2])) + 1, len(slots))
    layer_end = run_ends[np.searchsorted(run_ends, np.arange(len(slots)), side="right")]
    layer_end = layer_end.tolist()  # the end of the run of slots on i's z layer
    done = 0  # slots[:done] have their fixed tests computed

    others: PlacedShapes | None = None  # the shapes of every organ accepted so far
    taken: list[int] = []  # their slot rows
    refused: list[tuple[int, str]] = []
    limbs = 0
    for i, (t, k) in enumerate(zip(types.tolist(), slots[:, 3].tolist(), strict=True)):
        if len(taken) == MAX_ORGANS:
            break
        if i == done:  # the fixed tests run a layer at a time, as the walk gets there
            done = layer_end[i]
            tests.run(i, done)
        is_limb = t == LIMB
        rule = "limb_limit" if is_limb and limbs >= MAX_LIMBS else tests.rule[i]
        if rule:
            refused.append((i, rule))
            continue
        shapes = catalogue.placed(ORGAN_TYPES[t], NORMALS[k]).shifted(tests.faces[i])
        if others is not None and _boxes_meet(tests.body_lo[i], tests.reach_hi[i],
                                              tests.body_lo[taken], tests.body_hi[taken], eps):
            if shapes_vs_shapes(shapes, others, eps):
                rule = "intersects_organ"
            elif shapes_meet_boxes(others, *shapes.corridor(), eps):
                rule = "not_accessible"
        if not rule and tests.corridor_blocked[i]:
            rule = "not_accessible"
        if rule:
            refused.append((i, rule))
            continue
        limbs += is_limb
        taken.append(i)
        others = shapes if others is None else PlacedShapes.stack([others, shapes])
    rows = grid.tolist()
    accepted = [make_organ(ORGAN_TYPES[types[i]], tuple(rows[i]), NORMALS[slots[i, 3]],
                           voxel_size) for i in taken]
    rejected = [Rejection(ORGAN_TYPES[types[i]], tuple(rows[i]), NORMALS[slots[i, 3]], rule)
                for i, rule in refused]
    return accepted, rejected


def _boxes_meet(lo: np.ndarray, hi: np.ndarray, los: np.ndarray, his: np.ndarray,
                eps: float) -> bool:
    """Whether box (lo, hi) overlaps any of the boxes (los, his) by more than eps."""
    return bool(np.all((lo < his - eps) & (hi > los + eps), axis=1).any())


class _FixedTests:
    """The tests against the fixed chassis, head and floor, vectorised over slot ranges.

    After :meth:`run` (start, end), for each slot in the range: ``rule`` is the first of
    below_floor / intersects_chassis / intersects_head it breaks ("" if none),
    ``corridor_blocked`` whether its corridor crosses the chassis, and ``body_lo``,
    ``body_hi``, ``reach_hi`` the bounding box of its organ (and of organ plus corridor).
    """

    def __init__(self, slots: np.ndarray, types: np.ndarray, voxels: np.ndarray,
                 catalogue: Catalogue, voxel_size: float) -> None:
        n = len(slots)
        self.slots, self.types, self.catalogue = slots, types, catalogue
        self.faces = face_centres(slots[:, :3] - HALF, np.array(NORMALS)[slots[:, 3]],
                                  voxel_size)
        self.query = VoxelQuery(printed_cells(voxels), voxel_size,
                                catalogue.intersection_tolerance)
        self.head = catalogue.head_box(voxel_size)
        self.rule = [""] * n
        self.corridor_blocked = [False] * n
        self.body_lo, self.body_hi = np.zeros((n, 3)), np.zeros((n, 3))
        self.reach_hi = np.zeros((n, 3))

    def run(self, start: int, end: int) -> None:
        """Compute the fixed tests for slots[start:end]."""
        cat, eps = self.catalogue, self.catalogue.intersection_tolerance
        rows = np.arange(start, end)
        t, k = self.types[rows], self.slots[rows, 3]
        table, valid = cat.placement_table
        valid = valid[t, k]  # (m, S)
        centre = table.centre[t, k] + self.faces[rows][:, None]
        half = table.half[t, k]
        self.body_lo[rows] = np.where(valid[..., None], centre - half, np.inf).min(axis=1)
        self.body_hi[rows] = np.where(valid[..., None], centre + half, -np.inf).max(axis=1)
        self.reach_hi[rows] = self.body_hi[rows]
        self.reach_hi[rows, 2] = CORRIDOR_TOP
        contact = table.floor_contact[t, k]
        allowed = np.where(contact, cat.floor_contact_tolerance, 1e-9)
        low = (valid & (centre[..., 2] - half[..., 2] < -allowed)).any(axis=1)
        keep = valid & ~low[:, None]
        shapes = PlacedShapes(table.kind[t, k][keep], centre[keep], half[keep],
                              table.radius[t, k][keep], table.axis[t, k][keep], contact[keep])
        owner = np.broadcast_to(rows[:, None], keep.shape)[keep] - start

        def per_slot(flags: np.ndarray) -> list[bool]:
            return (np.bincount(owner, weights=flags, minlength=end - start) > 0).tolist()

        chassis = per_slot(self.query.shape_hits(shapes))
        head = per_slot(shapes_hit_box(shapes, *self.head, eps))
        blocked = per_slot(self.query.count(*shapes.corridor()) > 0)
        for row, lo, c, h, b in zip(range(start, end), low.tolist(), chassis, head, blocked,
                                    strict=True):
            self.rule[row] = ("below_floor" if lo else "intersects_chassis" if c else
                              "intersects_head" if h else "")
            self.corridor_blocked[row] = b
