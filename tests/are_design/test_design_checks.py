"""A design file is re-checked, not trusted: ``Design.from_json`` holds a document to what
the decoder would make of its voxels and organs, and refuses, naming the rule, what it
would not."""

import copy
import json
from importlib import resources

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from are_design import (
    MAX_LIMBS,
    MAX_ORGANS,
    REFERENCE_ROBOTS,
    RULES,
    Catalogue,
    Design,
    FormatError,
    decode,
    mutate,
    query_cppn,
    random_genome,
    reference_design,
    repress,
    robot_from_json,
)
from are_design.grid import BASE_RING, HALF, N
from are_design.organs import viability
from are_design.repress import CHASSIS_RULES, chassis_violation

ROOT = resources.files("are_design").joinpath("data", "robots")


def doc_of(name: str) -> dict:
    return json.loads(ROOT.joinpath(f"{name}.design.json").read_text())


def read(doc: dict, **kwargs) -> Design:
    return Design.from_json(json.dumps(doc), **kwargs)


def refused(doc: dict, message: str, **kwargs) -> str:
    with pytest.raises(FormatError, match=message) as exc:
        read(doc, **kwargs)
    assert "\n" not in str(exc.value)
    return str(exc.value)


def bare(grid: np.ndarray) -> dict:
    """A design document of a chassis without organs (derived fields left out)."""
    return {"format": "are-design", "version": 1, "voxel_size": 0.0198,
            "voxels": (np.argwhere(grid) - HALF).tolist(), "organs": [], "viable": False}


# -- what reads back ------------------------------------------------------------------------


@pytest.mark.parametrize("name", REFERENCE_ROBOTS)
def test_shipped_designs_read_back_byte_identical(name):
    text = ROOT.joinpath(f"{name}.design.json").read_text()
    assert Design.from_json(text).to_json() == text
    assert reference_design(name).to_json() == text


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), steps=st.integers(0, 20),
       threshold=st.floats(-0.9, 0.9), size=st.floats(0.0184, 0.03))
def test_every_decoded_design_reads_back_byte_identical(seed, steps, threshold, size):
    rng = np.random.default_rng(seed)
    genome = random_genome(rng)
    for _ in range(steps):
        genome = mutate(genome, rng)
    text = decode(genome, voxel_size=size, chassis_threshold=threshold).to_json()
    assert Design.from_json(text).to_json() == text


def test_a_seeded_run_of_designs_reads_back_byte_identical():
    rng = np.random.default_rng(15)
    for _ in range(40):
        design = decode(random_genome(rng))
        text = design.to_json()
        again = Design.from_json(text)
        assert again.to_json() == text and (again.voxels == design.voxels).all()


def test_a_design_of_a_custom_catalogue_reads_back_with_it():
    doc = json.loads(resources.files("are_design").joinpath("data/components.json").read_text())
    for link in doc["components"]["wheel"]["links"]:
        for shape in link["shapes"]:
            if shape["kind"] == "cylinder":
                shape["radius"] = 0.04
    big = Catalogue.from_json(json.dumps(doc))
    rng = np.random.default_rng(3)
    for _ in range(10):
        text = decode(random_genome(rng), catalogue=big).to_json()
        assert Design.from_json(text, catalogue=big).to_json() == text
        assert robot_from_json(text, catalogue=big)[0].to_json() == text


def test_a_minimal_document_without_derived_fields_is_read():
    doc = doc_of("car")
    for key in ("traits", "descriptor", "reason", "rejected", "repairs"):
        doc.pop(key, None)
    for organ in doc["organs"]:
        del organ["position"], organ["rotation"]
    design = read(doc)
    assert design.organs == reference_design("car").organs and design.reason == ""


# -- the chassis ----------------------------------------------------------------------------


def _grid(*cells: tuple[int, int, int], base: np.ndarray | None = None) -> np.ndarray:
    grid = BASE_RING.copy() if base is None else base.copy()
    for cell in cells:
        grid[tuple(np.add(cell, HALF))] = True
    return grid


def _without(grid: np.ndarray, cell: tuple[int, int, int]) -> np.ndarray:
    grid = grid.copy()
    grid[tuple(np.add(cell, HALF))] = False
    return grid


def _cavity_grid() -> np.ndarray:
    grid = BASE_RING.copy()
    grid[3 + HALF:6 + HALF, -1 + HALF:2 + HALF, 0:3] = True
    grid[4 + HALF, HALF, 1] = False  # (4, 0, -4), enclosed
    return grid


CAR = np.zeros((N, N, N), dtype=bool)
CAR[tuple((np.array(doc_of("car")["voxels"]) + HALF).T)] = True
BAD_CHASSIS = {
    "empty": (np.zeros((N, N, N), dtype=bool), "base_ring", "no voxels"),
    "ring voxel missing": (_without(BASE_RING, (3, 0, -5)),
                           "base_ring", r"base ring voxel \(3, 0, -5\) is empty"),
    "head column": (_grid((0, 0, -5)), "head_column", r"voxel \(0, 0, -5\) is in the head"),
    "floating voxel": (_grid((5, 5, 5)), "connected",
                       r"voxel \(5, 5, 5\) is not face-connected to the base ring"),
    "overhang": (_grid((3, 0, -4), (4, 0, -4), (5, 0, -4)), "supported",
                 r"voxel \(5, 0, -4\) overhangs"),
    "edge contact": (_grid((3, 2, -3), (2, 3, -3), base=CAR), "manifold",
                     "voxels meet only along an edge or at a corner in the 2 x 2 x 2 block "
                     r"from \(2, 2, -4\) to \(3, 3, -3\)"),
    "cavity": (_cavity_grid(), "no_cavity", r"empty cell \(4, 0, -4\) is enclosed"),
}


@pytest.mark.parametrize("case", BAD_CHASSIS)
def test_a_chassis_the_repress_rules_would_change_is_refused(case):
    grid, rule, message = BAD_CHASSIS[case]
    assert rule in CHASSIS_RULES
    assert chassis_violation(grid)[0] == rule
    assert not np.array_equal(repress(grid)[0], grid)  # the decoder would have changed it
    text = refused(bare(grid), f"^chassis: {message}.*\\(rule {rule}\\)$")
    assert text.count("rule") == 1


def test_the_invariants_hold_exactly_where_repress_changes_nothing():
    rng = np.random.default_rng(4)
    grids = [query_cppn(random_genome(rng), chassis_threshold=t)[0]
             for t in (-0.6, 0.0, 0.6) for _ in range(15)]
    grids += [repress(g)[0] for g in grids] + [rng.random((N, N, N)) < 0.5 for _ in range(5)]
    grids += [case[0] for case in BAD_CHASSIS.values()] + [CAR, BASE_RING]
    for grid in grids:
        unchanged = np.array_equal(repress(grid)[0], grid)
        assert (chassis_violation(grid) is None) == unchanged


# -- the organs -----------------------------------------------------------------------------


def test_an_organ_on_an_empty_voxel_is_refused():
    doc = doc_of("car")
    doc["organs"][2]["voxel"] = [3, 0, 2]
    refused(doc, r"^organ 2 \(castor at \(3, 0, 2\)\): on an empty voxel$")


def test_an_organ_on_a_covered_face_is_refused():
    doc = doc_of("car")
    doc["organs"][2]["normal"] = [0, 1, 0]
    refused(doc, r"^organ 2 \(castor at \(3, 0, -4\)\): its \+y face is against voxel "
                 r"\(3, 1, -4\), not an outward face$")


def test_an_organ_below_the_floor_is_refused():
    doc = doc_of("car")
    doc["organs"][0]["voxel"] = [0, 3, -5]
    del doc["organs"][0]["position"]
    doc.pop("descriptor")
    refused(doc, r"^organ 0 \(wheel at \(0, 3, -5\)\): the organ rules refuse it on its \+y "
                 r"face: it reaches below the floor \(rule below_floor\)$")


def test_an_organ_twice_is_refused():
    doc = doc_of("car")
    doc["organs"].append(copy.deepcopy(doc["organs"][0]))
    refused(doc, r"^organ 4 \(wheel at \(0, 3, -4\)\): .* \(rule intersects_organ\)$")


def test_a_fifth_limb_is_refused():
    doc = doc_of("walker")
    doc["organs"].append({"type": "limb", "voxel": [3, 3, -4], "normal": [0, 1, 0]})
    doc.pop("traits"), doc.pop("descriptor")
    refused(doc, r"^organ 4 \(limb at \(3, 3, -4\)\): .*at most 4 limbs \(rule limb_limit\)$")


def test_more_organs_than_a_design_carries_are_refused():
    doc = doc_of("car")
    doc["organs"] = doc["organs"] * 3
    refused(doc, f"^12 organs: a design carries at most {MAX_ORGANS}$")


def test_each_rejected_candidate_is_refused_as_an_organ_with_its_rule():
    """A candidate the decoder rejected, listed as an organ after the accepted ones (the
    first 7, so that there is room for it), is refused by the same rule: the organs placed
    before it include those accepted before it was rejected (the walk stops at 8)."""
    rng = np.random.default_rng(8)
    seen = set()
    for _ in range(40):
        design = decode(random_genome(rng))
        kept = design.organs[:MAX_ORGANS - 1]
        base = json.loads(design.to_json())
        base.pop("traits"), base.pop("descriptor"), base.pop("reason")
        base["organs"] = base["organs"][:len(kept)]
        base["viable"] = viability(kept)[0]
        limbs = sum(o.type == "limb" for o in kept)
        firsts = {r.rule: r for r in reversed(design.rejected)}  # the first of each rule
        for rejection in firsts.values():
            doc = copy.deepcopy(base)
            doc["organs"].append({"type": rejection.type, "voxel": list(rejection.voxel),
                                  "normal": [*rejection.normal, 0]})
            allowed = {rejection.rule}
            if rejection.rule == "not_accessible":  # with more organs before it
                allowed.add("intersects_organ")
            if rejection.type == "limb" and limbs == MAX_LIMBS:
                allowed = {"limb_limit"}  # tested first, whatever the slot
            text = refused(doc, rf"^organ {len(kept)} \({rejection.type} at .*\(rule \w+\)$")
            assert text.rsplit("(rule ", 1)[1].rstrip(")") in allowed
            seen.add(rejection.rule)
    assert seen == set(RULES)


# -- viability ------------------------------------------------------------------------------


def test_a_sensor_only_design_that_claims_to_be_viable_is_refused():
    doc = doc_of("car_sensors")
    doc["organs"] = [o for o in doc["organs"] if o["type"] == "sensor"]
    doc.pop("traits"), doc.pop("descriptor")
    refused(doc, r'^"viable": true but the design has no wheel and no limb '
                 r"\(rule needs_motion\)$")
    doc["viable"], doc["reason"] = False, "no wheel and no limb"
    design = read(doc)
    assert not design.viable and design.reason == "no wheel and no limb"


def test_a_moving_design_that_claims_not_to_be_viable_is_refused():
    doc = doc_of("hybrid")
    doc["viable"] = False
    refused(doc, r'^"viable": false but organ 0 \(wheel at \(0, 3, -4\)\) moves it '
                 r"\(rule needs_motion\)$")


def test_a_reason_the_rule_does_not_give_is_refused():
    doc = doc_of("car")
    doc["reason"] = "too heavy"
    refused(doc, r"^\"reason\": 'too heavy' but the viability rule gives '' "
                 r"\(rule needs_motion\)$")


# -- derived fields and types ---------------------------------------------------------------


def _edit(path: tuple, value) -> dict:
    doc = doc_of("car")
    target = doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return doc


@pytest.mark.parametrize("path, value, message", [
    (("organs", 0, "position"), [0.0, 0.07, 0.03], r"position .* is not the centre of its "
                                                   r"\+y face"),
    (("organs", 0, "rotation"), [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "is not the mount frame"),
    (("traits", "voxel_count"), 47, "traits: voxel_count 47 but the voxels and organs give 48"),
    (("traits", "extents"), [0.1, 0.1, 0.1], "traits: extents"),
    (("traits", "organ_counts", "wheel"), 3, "traits: organ_counts"),
    (("descriptor",), [[298, 4]], r"descriptor \[\[298, 4\]\] but the organs give"),
    (("voxel_size",), 0.021, r"organ 0 \(wheel at \(0, 3, -4\)\): position"),
    (("viable",), "true", '"viable" must be true or false'),
    (("reason",), 3, '"reason" must be a string'),
    (("voxel_size",), "0.0198", "voxel_size must be a number of metres"),
    (("voxel_size",), True, "voxel_size must be a number of metres"),
    (("voxels", 0), [-3, True, -5], r"voxel \[-3, True, -5\] is not \[x, y, z\]"),
    (("voxels", 0), [-3, -3.0, -5], r"is not \[x, y, z\] with integers"),
    (("voxels", 1), [-3, -3, -5], r"voxel \[-3, -3, -5\] is listed twice"),
    (("voxels",), {"a": 1}, '"voxels" must be a list'),
    (("organs", 0, "normal"), [0, 1.0, 0], "normal .* is not one of"),
    (("repairs", "filled_cavity"), "3", "repairs: 'filled_cavity' is '3', not a count"),
    (("rejected",), [{"type": "wheel", "voxel": [0, 0, 0], "normal": [1, 0, 0],
                      "rule": "too_pretty"}], "unknown rejection rule 'too_pretty'"),
])
def test_a_field_that_disagrees_or_is_malformed_is_refused(path, value, message):
    refused(_edit(path, value), message)


@pytest.mark.parametrize("size, message", [
    (0.0175, "too small for the mount holes"),
    (0.015, "too narrow for the 84 mm head"),
    (0.95, "above 10 m"),
    (-0.02, "not a positive finite length"),
])
def test_a_voxel_size_outside_the_catalogues_range_is_refused(size, message):
    text = refused(_edit(("voxel_size",), size), f"^voxel_size: .*{message}")
    assert "use a voxel size from 18.40 to 909.09 mm" in text


def test_the_voxel_size_range_is_the_catalogues():
    doc = json.loads(resources.files("are_design").joinpath("data/components.json").read_text())
    doc["head"]["size"] = [0.1, 0.1, 0.11]
    wide = Catalogue.from_json(json.dumps(doc))
    text = refused(doc_of("car"), "too narrow for the 100 mm head", catalogue=wide)
    assert "from 20.40 to 909.09 mm" in text
    with pytest.raises(FormatError, match="too narrow"):
        robot_from_json(json.dumps(doc_of("car")), catalogue=wide)


def test_a_non_finite_number_is_refused_in_one_line():
    doc = doc_of("car")
    doc["organs"][0]["position"][0] = float("nan")
    with pytest.raises(FormatError, match="NaN is not a JSON number"):
        Design.from_json(json.dumps(doc))
    with pytest.raises(FormatError, match=r"organ 0 \(wheel at \(0, 3, -4\)\): position \[nan"):
        robot_from_json(json.dumps(doc))  # parsed leniently, refused by the field's check
    doc = doc_of("car")
    doc["voxel_size"] = float("inf")
    with pytest.raises(FormatError, match="voxel_size: voxel size inf m is not a positive"):
        robot_from_json(json.dumps(doc))
