"""are_design.robot_file: one reader for "a genome or a design file"."""

import numpy as np
import pytest

from are_design import FormatError, decode, load_robot, random_genome, robot_from_json


def test_a_design_document_and_a_genome_give_the_same_design(tmp_path):
    genome = random_genome(np.random.default_rng(5))
    design = decode(genome)
    from_design, none = robot_from_json(design.to_json())
    from_genome, kept = robot_from_json(genome.to_json())
    assert none is None and kept == genome
    assert from_design.to_json() == from_genome.to_json() == design.to_json()
    (tmp_path / "g.json").write_text(genome.to_json())
    assert load_robot(tmp_path / "g.json")[0].to_json() == design.to_json()


def test_the_decoding_options_reach_a_genome_only():
    genome = random_genome(np.random.default_rng(5))
    small = robot_from_json(genome.to_json(), voxel_size=0.019)[0]
    assert small.voxel_size == pytest.approx(0.019)
    design_text = decode(genome).to_json()
    assert robot_from_json(design_text, voxel_size=0.019)[0].voxel_size == \
        pytest.approx(decode(genome).voxel_size)


@pytest.mark.parametrize("text", ["", "[1, 2]", "{\"format\": \"are-design\"}", "not json"])
def test_anything_else_is_a_format_error(text):
    with pytest.raises(FormatError):
        robot_from_json(text)
