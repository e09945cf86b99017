"""Configuration files read key by key and written back (:mod:`are_evo.config_file`).
Not test_config_file.py: tests/cli has one, and pytest needs distinct basenames."""

from __future__ import annotations

import tomllib

import pytest

from are_evo.config_file import ConfigKey, config_toml, read_config, toml_type


def _whole(text: str) -> int:
    value = int(text)
    if value < 1:
        raise ValueError(f"expected 1 or more, got {text!r}")
    return value


KEYS = {"budget": ConfigKey(_whole, number=True), "task": ConfigKey(),
        "methods": ConfigKey(), "method": ConfigKey(choices=("mehk", "mefc")),
        "thresholds": ConfigKey(), "resume": ConfigKey(switch=("yes", "no"))}


def test_values_are_read_as_an_option_s_text():
    doc = ('budget = 40\ntask = "hill"\nmethods = ["mehk", "mefc"]\nmethod = "mefc"\n'
           'thresholds = {mehk = 0.4, mefc = 0.2}\nresume = false\n')
    assert read_config(doc, KEYS) == {
        "budget": 40, "task": "hill", "methods": "mehk,mefc", "method": "mefc",
        "thresholds": "mehk=0.4,mefc=0.2", "resume": "no"}
    assert read_config('budget = "7"', KEYS) == {"budget": 7}


@pytest.mark.parametrize(("doc", "message"), [
    ("budget = \n", "f.toml: not valid TOML: Invalid value (at line 1"),
    ("a = " + "[" * 100_000 + "]" * 100_000, "f.toml: not valid TOML: nested too deeply"),
    ("budgte = 4", "f.toml: unknown key 'budgte'; did you mean budget?"),
    ("zzz = 4", "f.toml: unknown key 'zzz'; valid keys: budget, method, methods, resume,"),
    ("budget = 0", "f.toml: budget: expected 1 or more, got '0'"),
    ("budget = [4]", "f.toml: budget: expected a number, got an array [4]"),
    ("task = 3", "f.toml: task: expected a string, got an integer 3"),
    ("method = 'nosuch'", "f.toml: method: expected one of mehk, mefc, got 'nosuch'"),
    ("resume = 'yes'", "f.toml: resume: expected true or false, got a string 'yes'"),
    ("thresholds = {mehk = true}", "f.toml: thresholds: expected a string, got a table"),
])
def test_refusals_name_the_source_and_the_key(doc, message):
    with pytest.raises(ValueError) as refused:
        read_config(doc, KEYS, source="f.toml")
    assert str(refused.value).startswith(message)


def test_toml_types_and_the_written_document():
    assert [toml_type(v) for v in (True, 1, 1.5, "", [], {})] == [
        "true/false", "an integer", "a float", "a string", "an array", "a table"]
    text = config_toml({"budget": 4, "methods": ["mehk"]}, comment="a note")
    assert text.startswith("# a note\n") and tomllib.loads(text) == {
        "budget": 4, "methods": ["mehk"]}


def test_a_key_takes_an_option_validators_refusal():
    """An argparse validator (``are``'s options') refuses with ArgumentTypeError."""
    import argparse

    def whole(text):
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}")

    with pytest.raises(ValueError, match=r"^f\.toml: budget: expected a whole number, got 'x'$"):
        read_config('budget = "x"', {"budget": ConfigKey(whole)}, source="f.toml")
