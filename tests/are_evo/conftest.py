"""Robots the training tests share: a roller that drives along x, and its body alone."""

import numpy as np
import pytest

from are_design import Design
from are_design.grid import BASE_RING, HEAD_COLUMN, N
from are_design.organs import make_organ

S = 0.0198


def roller() -> Design:
    """A two-layer slab around the head with a wheel at each corner of the +-y faces:
    it rolls along x, the corridor's axis."""
    voxels = np.zeros((N, N, N), dtype=bool)
    voxels[2:9, 2:9, 0:2] = True
    voxels &= ~HEAD_COLUMN
    voxels |= BASE_RING
    organs = tuple(make_organ("wheel", (sx * 3, sy * 3, -4), (0, sy), S)
                   for sx in (1, -1) for sy in (1, -1))
    return Design(voxels, organs, (), S, True, "", {})


@pytest.fixture(scope="module")
def design_json():
    """The roller's design document."""
    return roller().to_json()


@pytest.fixture(scope="module")
def bare_design_json():
    """The roller's body without its wheels: nothing to train."""
    return Design(roller().voxels, (), (), S, False, "no wheel and no limb", {}).to_json()
