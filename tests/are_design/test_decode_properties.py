"""Property-based tests: every decoded design obeys every rule (docs/method/design-space.md)."""

from dataclasses import replace

import numpy as np
from design_rules import rule_violations
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from are_design import decode, mutate, random_genome

SETTINGS = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1))
def test_random_genomes_decode_to_lawful_designs(seed, catalogue):
    design = decode(random_genome(np.random.default_rng(seed)))
    assert rule_violations(design, catalogue) == []


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), steps=st.integers(1, 30))
def test_mutation_chains_decode_to_lawful_designs(seed, steps, catalogue):
    rng = np.random.default_rng(seed)
    genome = random_genome(rng)
    for _ in range(steps):
        genome = mutate(genome, rng)
    design = decode(genome)
    assert rule_violations(design, catalogue) == []


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), threshold=st.floats(-0.9, 0.9))
def test_any_threshold_gives_lawful_designs(seed, threshold, catalogue):
    design = decode(random_genome(np.random.default_rng(seed)), chassis_threshold=threshold)
    assert rule_violations(design, catalogue) == []


def test_the_checker_catches_broken_designs(catalogue):
    """The rule checker is not blind: break a lawful design and it complains."""
    design = decode(random_genome(np.random.default_rng(4)))
    assert rule_violations(design, catalogue) == []
    broken = design.voxels.copy()
    broken[5, 5, 3] = True  # head column
    broken[0, 0, 10] = True  # floating, unsupported, disconnected
    problems = rule_violations(replace(design, voxels=broken), catalogue)
    assert any("head column" in p for p in problems)
    assert any("support" in p for p in problems)
    assert any("one face-connected body" in p for p in problems)

    edge = design.voxels.copy()
    edge[:, :, 9:] = False
    edge[0, 0, 8], edge[1, 1, 9] = True, True  # a diagonal step: edge contact only
    assert any("edge- or corner-only" in p for p in rule_violations(replace(design,
                                                                           voxels=edge), catalogue))

    assert design.organs, "seed 4 should carry organs"
    twice = replace(design, organs=design.organs + design.organs[:1])
    assert any("intersects organ" in p for p in rule_violations(twice, catalogue))
