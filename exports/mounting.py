"""The mounting order of a robot's parts: one in which every assembly corridor stays clear.

Each part (the head and every organ) is lowered onto the chassis from above along its
*assembly corridor*: the footprint of each of its catalogue shapes, from the shape's top
up to the top of the build volume (``PlacedShapes.corridor``, the same geometry the
decoder's ``not_accessible`` rule tests). Organ B *crosses* part A's corridor when one of
B's shapes overlaps it (``shapes_meet_boxes``, exact, the decoder's tolerance); then A
must be mounted before B. The mounting order is a topological order of that relation,
smallest organ index first among the parts that are free (so a decoded design, whose
organs were accepted with clear corridors in their own order, is mounted in that order,
head first). A cycle leaves no order: the parts on it (and those waiting on them) are
*stuck*. An organ whose corridor crosses the printed chassis (support included) cannot
be mounted from above in any order. Either makes the design *not assemblable*.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from are_design.catalogue import Catalogue
from are_design.design import Design
from are_design.organs import printed_cells
from are_design.overlap import VoxelQuery, shapes_meet_boxes
from are_design.placed_shapes import PlacedShapes

HEAD = -1
"""The head's index in a mounting order (organs are 0, 1, ...)."""


@dataclass(frozen=True)
class MountingPlan:
    """A computed mounting order and what, if anything, stands in its way.

    Attributes:
        order: every part, :data:`HEAD` or an organ index, in mounting order; when the
            design is not assemblable the parts that could be ordered come first, then
            the stuck ones by index.
        before: for each organ index, the parts whose corridors it crosses (they must be
            mounted before it); the head's under key :data:`HEAD`.
        stuck: parts on (or waiting on) a cycle of the relation, by index.
        chassis_blocked: parts whose corridor crosses the printed chassis.
    """

    order: tuple[int, ...]
    before: dict[int, tuple[int, ...]]
    stuck: tuple[int, ...]
    chassis_blocked: tuple[int, ...]

    @property
    def assemblable(self) -> bool:
        """True when every part can be mounted, in :attr:`order`, with clear corridors."""
        return not self.stuck and not self.chassis_blocked

    def step(self, part: int) -> int:
        """The 1-based mounting step of a part (:data:`HEAD` or an organ index)."""
        return self.order.index(part) + 1

    def verdict(self) -> str:
        """One line: assemblable, or which parts are in the way and why."""
        if self.assemblable:
            return (f"assemblable: mount the {len(self.order)} parts in the order given, "
                    "every assembly corridor stays clear")
        why = []
        if self.chassis_blocked:
            why.append("the printed chassis blocks the corridor of "
                       + ", ".join(part_name(p) for p in self.chassis_blocked))
        if self.stuck:
            why.append("no order exists for " + ", ".join(part_name(p) for p in self.stuck)
                       + " (their corridors cross each other in a cycle)")
        return "NOT assemblable: " + "; ".join(why)


def part_name(part: int) -> str:
    """``head`` or ``organ K``."""
    return "head" if part == HEAD else f"organ {part}"


def head_shapes(catalogue: Catalogue, voxel_size: float) -> PlacedShapes:
    """The head's box as placed shapes in the robot frame."""
    lo, hi = catalogue.head_box(voxel_size)
    return PlacedShapes(np.array([0]), ((lo + hi) / 2)[None], ((hi - lo) / 2)[None],
                        np.zeros(1), np.array([2]), np.zeros(1, dtype=bool))


def mounting_plan(design: Design, *, catalogue: Catalogue | None = None) -> MountingPlan:
    """Compute the mounting order of a design's head and organs.

    Args:
        design: the design (its organs' slots and the printed cells of its chassis).
        catalogue: the component catalogue it was decoded with (default: shipped).

    Returns:
        the plan: order, the crossing relation, and what makes it not assemblable.
    """
    catalogue = catalogue or Catalogue.default()
    eps = catalogue.intersection_tolerance
    parts = [HEAD, *range(len(design.organs))]
    shapes = [head_shapes(catalogue, design.voxel_size)] + [
        catalogue.placed(o.type, o.normal).shifted(np.array(o.position))
        for o in design.organs]
    corridors = [s.corridor() for s in shapes]
    query = VoxelQuery(printed_cells(design.voxels), design.voxel_size, eps)
    chassis_blocked = tuple(p for p, (lo, hi) in zip(parts, corridors, strict=True)
                            if query.count(lo, hi).any())
    # before[b] holds every a whose corridor b crosses: a goes first
    before = {b: tuple(a for ia, a in enumerate(parts) if ia != ib
                       and shapes_meet_boxes(shapes[ib], *corridors[ia], eps))
              for ib, b in enumerate(parts)}
    waiting = {p: set(before[p]) for p in parts}
    order: list[int] = []
    while True:
        free = [p for p in parts if p not in order and not waiting[p]]
        if not free:
            break
        nxt = min(free)  # HEAD (-1) first, then the smallest organ index
        order.append(nxt)
        for rest in waiting.values():
            rest.discard(nxt)
    stuck = tuple(p for p in parts if p not in order)
    return MountingPlan(tuple(order) + stuck, before, stuck, chassis_blocked)


__all__ = ["HEAD", "MountingPlan", "head_shapes", "mounting_plan", "part_name"]
