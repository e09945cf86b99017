"""Output hygiene (issue 30 item 9): `-q` leaves `are evolve`'s and `are export`'s last
line only; every positional argument and every `-o` has a help text; the help texts that
list a bundle's files name robot.glb and print.ini; `are select --threshold` says its
default is scaled by the episode length."""

import argparse

import pytest

from are_evo.cli import build_parser, main
from are_evo.cli.common import COMMANDS


def run(*argv):
    return main([str(a) for a in argv])


def _parsers():
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


@pytest.mark.parametrize("command", list(COMMANDS))
def test_every_positional_and_output_option_says_what_it_is(command):
    parser = _parsers()[command]
    for action in parser._actions:
        if not action.option_strings or "-o" in action.option_strings:
            assert action.help, f"are {command}: {action.dest} has no help"


def test_the_bundle_files_listed_name_robot_glb_and_print_ini():
    parsers = _parsers()
    for command in ("export", "best"):
        text = parsers[command].format_help()
        assert "robot.glb" in text and "print.ini" in text, command
    threshold = parsers["select"].format_help()
    assert "scaled by the run's episode length below 1200 s" in " ".join(threshold.split())


def test_quiet_evolve_prints_its_last_line_only(tmp_path, capsys):
    small = ("--budget", 3, "--population", 2, "--duration", 1, "--executor", "serial")
    assert run("-q", "evolve", tmp_path / "run", *small) == 0
    out = capsys.readouterr().out
    assert out.startswith("finished: 3 counted evaluations") and out.count("\n") == 1, out
    assert run("evolve", tmp_path / "loud", *small) == 0
    assert capsys.readouterr().out.count("\n") > 1


def test_quiet_export_prints_its_last_line_only(tmp_path, capsys):
    genome = tmp_path / "g.json"
    run("random", "--seed", 3, "-o", genome)
    capsys.readouterr()
    assert run("-q", "export", genome, "-o", tmp_path / "out", "--formats", "stl") == 0
    out = capsys.readouterr().out
    assert out.startswith("wrote ") and out.endswith(f"files to {tmp_path / 'out'}/\n")
    assert out.count("\n") == 1, out
