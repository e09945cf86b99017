"""The mounting order, checked against an independent sampling of the built solids."""

import numpy as np
import pytest
from mounting_cases import blocked_design, crossings, hook_catalogue, hook_design

from are_design import Catalogue, Design, build, decode, random_genome
from exports.mounting import HEAD, mounting_plan

SEEDS = [1, 3, 7, 11]


def reversed_design(design):
    """The same robot with its organs listed the other way round."""
    return Design(design.voxels, design.organs[::-1], design.rejected, design.voxel_size,
                  design.viable, design.reason, design.repairs)


def assert_order_respects(design, catalogue):
    plan = mounting_plan(design, catalogue=catalogue)
    model = build(design, catalogue=catalogue)
    pairs = crossings(design, model, catalogue)
    assert plan.assemblable
    assert sorted(plan.order) == [HEAD, *range(len(design.organs))]
    for a, b in pairs:  # b reaches into a's corridor: a must be mounted first
        assert plan.step(a) < plan.step(b), (a, b)
    return plan, pairs


@pytest.mark.parametrize("seed", SEEDS)
def test_the_order_keeps_every_corridor_clear(seed):
    catalogue = Catalogue.default()
    design = decode(random_genome(np.random.default_rng(seed)))
    _, forward = assert_order_respects(design, catalogue)
    plan, backward = assert_order_respects(reversed_design(design), catalogue)
    n = len(design.organs)
    assert backward == {(n - 1 - a, n - 1 - b) for a, b in forward}
    if backward:  # the listed order is wrong for the reversed robot; the computed one is not
        assert plan.order != (HEAD, *range(n))


def test_some_robot_has_an_organ_over_another():
    """The check above is not empty: seeds 1 and 11 each have a crossing."""
    catalogue = Catalogue.default()
    found = [crossings(d, build(d), catalogue) for d in
             (decode(random_genome(np.random.default_rng(s))) for s in (1, 11))]
    assert all(found)


def test_a_cycle_is_flagged_not_assemblable():
    catalogue, design = hook_catalogue(), hook_design()
    assert crossings(design, build(design, catalogue=catalogue), catalogue) == {(0, 1), (1, 0)}
    plan = mounting_plan(design, catalogue=catalogue)
    assert not plan.assemblable
    assert plan.stuck == (0, 1) and plan.chassis_blocked == ()
    assert plan.order == (HEAD, 0, 1)  # the head can still go first
    assert "no order exists for organ 0, organ 1" in plan.verdict()


def test_a_corridor_through_the_chassis_is_flagged():
    plan = mounting_plan(blocked_design())
    assert plan.chassis_blocked == (0,) and not plan.assemblable
    assert plan.verdict().startswith("NOT assemblable: the printed chassis blocks")
