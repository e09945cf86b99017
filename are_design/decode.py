"""``decode``: genome -> repaired ``Design`` (docs/method/design-space.md, steps 1-9)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict

import numpy as np

from are_design.catalogue import ORGAN_TYPES, Catalogue, default_catalogue
from are_design.design import Design
from are_design.genome import Genome
from are_design.grid import DEFAULT_VOXEL_SIZE, N, normalised_inputs
from are_design.organs import Organ, Rejection, accept_organs, place_organs, viability
from are_design.repress import RepressReport, apply_base, repress

_INPUTS = normalised_inputs()


def query_cppn(genome: Genome, *, chassis_threshold: float = 0.0
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Step 1: the CPPN on all 1331 voxels at once (outputs centred, see DECISION_LEVEL).

    Returns:
        chassis (bool, 11x11x11): chassis output > ``chassis_threshold``;
        organ_types (int, 11x11x11): argmax of the organ outputs (index into ORGAN_TYPES);
        strength (float, 11x11x11): the largest organ output.
    """
    out = genome.centred_outputs(_INPUTS).reshape(5, N, N, N)
    organs = out[1:]
    return out[0] > chassis_threshold, organs.argmax(axis=0), organs.max(axis=0)


def draws_a_shape(genome: Genome, *, chassis_threshold: float = 0.0) -> bool:
    """Whether a network draws a robot at all, judged from its outputs alone.

    True when the chassis output is below the threshold somewhere (not the full grid),
    meets the base ring in the bottom layer (so step 2 keeps it) and a wheel or limb
    output wins at some voxel. :func:`are_design.variation.random_genome` draws until
    this holds: networks that fail it decode to the bare ring or a grid without motion,
    whatever mutation does next.
    """
    chassis, organ_types, _ = query_cppn(genome, chassis_threshold=chassis_threshold)
    if chassis.all() or apply_base(chassis)[1]:
        return False
    motion = [ORGAN_TYPES.index("wheel"), ORGAN_TYPES.index("limb")]
    return bool(np.isin(organ_types, motion).any())


def decode(genome: Genome, *, voxel_size: float = DEFAULT_VOXEL_SIZE,
           catalogue: Catalogue | None = None, chassis_threshold: float = 0.0) -> Design:
    """Decode a genome into a design that obeys every repress rule.

    Args:
        genome: the CPPN.
        voxel_size: voxel edge in metres (default ARE's 19.8 mm).
        catalogue: organ envelopes; the shipped default when None.
        chassis_threshold: a voxel is chassis where the chassis output exceeds this.

    Returns:
        the design; check ``design.viable`` (a design without wheel and limb is not).

    Raises:
        ValueError: a voxel size outside the catalogue's range
            (:meth:`~are_design.catalogue.Catalogue.voxel_size_range`: not a positive
            finite number, a head column too narrow for the head, voxel faces too small
            for the mount holes, or a robot taller than the assembly corridors); the
            message gives the range to use, in mm.
    """
    catalogue = catalogue or default_catalogue()
    catalogue.check_voxel_size(voxel_size)
    chassis, organ_types, strength = query_cppn(genome, chassis_threshold=chassis_threshold)
    voxels, report = repress(chassis)
    organs, rejected = accept_organs(voxels, organ_types, strength, catalogue=catalogue,
                                     voxel_size=voxel_size)
    return _design(voxels, report, organs, rejected, voxel_size)


def compose_design(chassis: np.ndarray, placements: Sequence[tuple[str, tuple[int, int, int],
                                                                   tuple[int, int]]], *,
                   voxel_size: float = DEFAULT_VOXEL_SIZE,
                   catalogue: Catalogue | None = None) -> Design:
    """A hand-built design: a chassis grid and organs chosen by hand, through the same
    repress rules and organ rules as a decoded genome (steps 2-9).

    Args:
        chassis: boolean (11, 11, 11) grid indexed ``[x+5, y+5, z+5]``, before repair.
        placements: (organ type, grid voxel (x, y, z), outward normal (nx, ny)) per
            candidate organ, tried in this order (see :func:`are_design.organs.place_organs`).
        voxel_size: voxel edge in metres.
        catalogue: organ envelopes; the shipped default when None.

    Returns:
        the design; a candidate that breaks a rule is in ``rejected``, with the rule.

    Raises:
        ValueError: for a grid of the wrong shape, a voxel size outside the catalogue's
            range (as :func:`decode`), or a placement that is not a slot of the repaired
            chassis.
    """
    chassis = np.asarray(chassis, dtype=bool)
    if chassis.shape != (N, N, N):
        raise ValueError(f"chassis must be a boolean ({N}, {N}, {N}) grid, "
                         f"got shape {chassis.shape}")
    catalogue = catalogue or default_catalogue()
    catalogue.check_voxel_size(voxel_size)
    voxels, report = repress(chassis)
    organs, rejected = place_organs(voxels, placements, catalogue=catalogue,
                                    voxel_size=voxel_size)
    return _design(voxels, report, organs, rejected, voxel_size)


def _design(voxels: np.ndarray, report: RepressReport, organs: list[Organ],
            rejected: list[Rejection], voxel_size: float) -> Design:
    """The design of a repaired grid and its organs, with its viability (step 9)."""
    has_motion, reason = viability(organs)
    repairs = {k: int(v) for k, v in asdict(report).items()}
    return Design(voxels, tuple(organs), tuple(rejected), voxel_size, has_motion, reason,
                  repairs)
