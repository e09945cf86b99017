"""Design traits, descriptor and JSON."""

import json

import numpy as np
import pytest

from are_design import Design, FormatError, Genome, decode, random_genome


@pytest.fixture(scope="module")
def designs():
    rng = np.random.default_rng(21)
    return [decode(random_genome(rng)) for _ in range(30)]


def test_json_round_trip_is_exact(designs):
    for d in designs:
        text = d.to_json()
        again = Design.from_json(text)
        assert again.to_json() == text
        assert (again.voxels == d.voxels).all() and again.organs == d.organs


def test_json_has_the_documented_fields(designs):
    doc = json.loads(designs[0].to_json())
    assert {"voxels", "organs", "viable"} <= doc.keys()
    assert all(len(v) == 3 and all(isinstance(c, int) for c in v) for v in doc["voxels"])
    for organ in doc["organs"]:
        assert organ["type"] in ("wheel", "limb", "sensor", "castor")
        assert len(organ["voxel"]) == 3 and organ["normal"][2] == 0


def test_same_genome_same_design_bytes():
    g = random_genome(np.random.default_rng(99))
    assert decode(g).to_json() == decode(Genome.from_json(g.to_json())).to_json()


def test_traits_and_descriptor(designs):
    for d in designs:
        t = d.traits
        assert t.voxel_count == d.voxels.sum()
        assert sum(t.organ_counts.values()) == len(d.organs)
        dense = d.descriptor_dense()
        assert dense.shape == (11, 11, 11) and np.count_nonzero(dense) <= 8
        assert len(d.descriptor) == np.count_nonzero(dense)
        for o in d.organs:
            code = dense[o.voxel[0] + 5, o.voxel[1] + 5, o.voxel[2] + 5]
            assert code in (1, 2, 3, 4)
        assert d.viable == any(o.type in ("wheel", "limb") for o in d.organs)
        assert d.viable or d.reason
        for e in t.extents:
            assert 0 < e <= 11 * d.voxel_size + 1e-12


def test_organ_pose_is_the_face_centre(designs):
    d = next(d for d in designs if d.organs)
    s = d.voxel_size
    for o in d.organs:
        x, y, z = o.voxel
        expect = np.array([s * x + s / 2 * o.normal[0], s * y + s / 2 * o.normal[1],
                           s * (z + 5) + s / 2])
        assert np.allclose(o.position, expect)
        rot = np.array(o.rotation)
        assert np.allclose(rot[:, 2], [*o.normal, 0]) and np.allclose(rot[:, 1], [0, 0, 1])
        assert np.isclose(np.linalg.det(rot), 1)


@pytest.mark.parametrize("text, message", [
    ("[]", "not a design"),
    ('{"format": "are-design", "version": 7}', "version"),
    ('{"format": "are-design", "version": 1, "voxel_size": 0.02, "voxels": [[9, 0, 0]],'
     ' "organs": [], "viable": false}', "integers in -5..5"),
    ('{"format": "are-design", "version": 1, "voxel_size": 0.02, "voxels": [],'
     ' "organs": [{"type": "rocket", "voxel": [0, 0, 0], "normal": [1, 0, 0]}],'
     ' "viable": false}', "unknown organ type"),
])
def test_bad_design_documents(text, message):
    with pytest.raises(FormatError, match=message):
        Design.from_json(text)
