"""One JSON reader for user files: size and nesting limits, no recursion, one-line errors."""

import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from are_design import Catalogue, Design, FormatError, Genome, robot_from_json
from are_design.jsonio import MAX_JSON_CHARS, MAX_JSON_DEPTH, document_json, json_depth, load_json
from are_design.print_profiles import load_profiles
from are_design.robot_file import is_design_document

DEEP = ["[" * 100_000, "{\"a\": " * 100_000, "[{\"a\": " * 50_000,
        '{"format": "are-design", "voxels": ' + "[" * 100_000]
READERS = [Genome.from_json, Design.from_json, Catalogue.from_json, robot_from_json]


def _depth(value) -> int:
    """The reference: nesting depth by recursion (fine for the small values drawn here)."""
    if isinstance(value, list):
        return 1 + max(map(_depth, value), default=0)
    if isinstance(value, dict):
        return 1 + max(map(_depth, value.values()), default=0)
    return 0


JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(alphabet=st.sampled_from('ab[]{}"\\\n :,é')),
    lambda inner: st.lists(inner, max_size=4)
    | st.dictionaries(st.text(alphabet=st.sampled_from('k[]{}"\\'), max_size=3), inner,
                      max_size=3),
    max_leaves=30)


@settings(max_examples=300, deadline=None)
@given(value=JSON_VALUES, indent=st.sampled_from([None, 1]))
def test_depth_scan_matches_the_recursive_depth(value, indent):
    text = json.dumps(value, indent=indent)
    assert json_depth(text) == _depth(value)
    assert load_json(text) == value


@pytest.mark.parametrize("text", DEEP)
@pytest.mark.parametrize("read", READERS)
def test_every_reader_refuses_deep_nesting_in_one_line(read, text):
    with pytest.raises(FormatError, match=f"^nested deeper than {MAX_JSON_DEPTH} levels") as exc:
        read(text)
    assert "\n" not in str(exc.value)


def test_deep_text_is_not_a_design_document():
    assert not is_design_document(DEEP[3])
    assert not is_design_document("{" * 100_000)


def test_the_depth_limit_is_exact():
    assert load_json("[" * MAX_JSON_DEPTH + "]" * MAX_JSON_DEPTH) is not None
    with pytest.raises(FormatError, match=f"nested deeper than {MAX_JSON_DEPTH} levels"):
        load_json("[" * (MAX_JSON_DEPTH + 1) + "]" * (MAX_JSON_DEPTH + 1))


def test_brackets_in_strings_do_not_count():
    text = json.dumps(["[" * 1000, "\\\"{" * 500, {"[[[[": "]]]]"}])
    assert json_depth(text) == 2
    assert load_json(text)[0] == "[" * 1000


def test_an_unterminated_string_is_not_json():
    with pytest.raises(FormatError, match="not JSON"):
        load_json('["abc' + "[" * 1000)


def test_text_over_the_size_limit_is_refused_before_parsing():
    text = " " * (MAX_JSON_CHARS - 2) + "[]"
    assert load_json(text) == []
    with pytest.raises(FormatError, match=f"more than the {MAX_JSON_CHARS} characters"):
        load_json(text + " ")


@pytest.mark.parametrize("text, message", [
    ("[NaN]", "NaN is not a JSON number"),
    ('{"a": -Infinity}', "-Infinity is not a JSON number"),
    ("[1e999]", "1e999 is too large for a float"),
    ('{"a": 1, "b": 2, "a": 3}', "key 'a' appears twice in one object"),
    ("[" + "9" * 5000 + "]", "not JSON we can read"),
    ("not json", r"not JSON \(Expecting value at line 1\)"),
    ("", "not JSON"),
])
def test_what_is_not_a_toolkit_number_or_object_is_refused(text, message):
    with pytest.raises(FormatError, match=message) as exc:
        load_json(text)
    assert "\n" not in str(exc.value)


def test_nan_is_read_when_asked_for():
    assert str(load_json("[NaN]", allow_nan=True)[0]) == "nan"


def test_text_only():
    with pytest.raises(FormatError, match="expected JSON text, got bytes"):
        load_json(b"[]")


def test_shipped_documents_read_as_before():
    assert load_profiles().printer().key
    assert Catalogue.default().components["wheel"].links[1].name == "wheel"


_VALUES = st.recursive(st.none() | st.booleans() | st.integers(-2**53, 2**53) | st.text(max_size=5)
                       | st.floats(allow_nan=False, allow_infinity=False),
                       lambda inner: st.lists(inner, max_size=3)
                       | st.dictionaries(st.text(max_size=3), inner, max_size=3), max_leaves=8)


@settings(max_examples=200, deadline=None)
@given(st.dictionaries(st.text(max_size=4), _VALUES, max_size=4))
def test_document_json_reads_back_as_the_document(doc):
    text = document_json(doc)
    assert json.loads(text) == doc and load_json(text) == doc
    assert text.endswith("}\n")


def test_document_json_puts_each_voxel_on_its_line():
    doc = {"format": "are-design", "voxels": [[0, 0, 0], [1, 0, 0]], "organs": []}
    assert document_json(doc).splitlines() == [
        "{", ' "format": "are-design",', ' "voxels": [', "  [0, 0, 0],", "  [1, 0, 0]", " ],",
        ' "organs": []', "}"]
    with pytest.raises(ValueError):
        document_json({"x": float("nan")})


def test_read_text_names_the_file_and_the_problem(tmp_path, monkeypatch):
    from are_design import jsonio
    from are_design.errors import FormatError

    (tmp_path / "a.json").write_text("{}")
    assert jsonio.read_text(tmp_path / "a.json") == "{}"
    for path, problem in ((tmp_path / "no.json", "no such file"),
                          (tmp_path, "is a directory, expected a file")):
        with pytest.raises(FormatError, match=f"^{path}: {problem}$"):
            jsonio.read_text(path)
    monkeypatch.setattr(jsonio, "MAX_JSON_CHARS", 1)
    with pytest.raises(FormatError, match=r"a.json: larger than 0 MiB, more than any"):
        jsonio.read_text(tmp_path / "a.json")


def test_an_endless_file_is_read_with_a_bound():
    """A device whose size says 0 (/dev/zero never ends) is refused after the limit plus
    one character, not read until memory runs out."""
    import resource
    import time

    from are_design.jsonio import MAX_JSON_CHARS, read_text

    zero = Path("/dev/zero")
    if not zero.exists():
        pytest.skip("no /dev/zero here")
    started = time.perf_counter()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(FormatError, match="/dev/zero: larger than 16 MiB"):
        read_text(zero)
    grown_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
    assert time.perf_counter() - started < 10 and grown_kib < 8 * MAX_JSON_CHARS // 1024
