"""How ``are`` starts: ``main`` builds the parser of the command it runs only, so that
``are --help`` and ``are runs RUN`` load neither the simulator nor the mesh, numerical or
plotting libraries; and what it prints is what the full parser (the CLI reference) says."""

from __future__ import annotations

import contextlib
import io
import json
import subprocess
import sys

import pytest

from are_evo.cli import build_parser, command_named, main
from are_evo.cli.common import COMMANDS

HEAVY = ("trimesh", "mujoco", "numba", "scipy", "matplotlib", "pxr")
"""The libraries that a command reading nothing but a run database must not import."""
WRAPPER = ("import json, sys\n"
           "from are_evo.cli import main\n"
           "status = main(sys.argv[1:])\n"
           f"loaded = sorted(m for m in {HEAVY!r} if m in sys.modules)\n"
           'print(json.dumps({"status": status, "loaded": loaded}))\n')
"""``are ARGV`` as the console script runs it, then the heavy modules it loaded."""


def _are(*argv, cwd) -> dict:
    """``are ARGV`` in a fresh interpreter: its exit status and the heavy modules it
    loaded (the last line it printed)."""
    done = subprocess.run([sys.executable, "-c", WRAPPER, *argv], cwd=cwd,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """A small real run: four evaluations of one-second episodes."""
    from are_evo.evolution import RunConfig, evolve

    run_dir = tmp_path_factory.mktemp("startup") / "run"
    evolve(run_dir, RunConfig(budget=4, population=4, duration=1.0, seed=3),
           executor="serial")
    return run_dir


def test_help_and_runs_load_no_heavy_library(tiny_run):
    assert _are("--help", cwd=tiny_run.parent) == {"status": 0, "loaded": []}
    assert _are("runs", tiny_run.name, cwd=tiny_run.parent) == {"status": 0, "loaded": []}
    assert _are("-v", "runs", "-n", "2", str(tiny_run), cwd=tiny_run.parent) == {
        "status": 0, "loaded": []}
    from are_evo.campaign import CampaignConfig

    campaign = tiny_run.parent  # a folder of runs, and the runs a campaign plans
    (campaign / "campaign.json").write_text(CampaignConfig(replicates=1).to_json())
    assert _are("runs", str(campaign), cwd=campaign) == {"status": 0, "loaded": []}


def test_the_wrapper_sees_a_heavy_import(tiny_run):
    """The check above can fail: a command that simulates loads MuJoCo (its --help no
    longer does)."""
    assert _are("random", "--seed", "1", "-o", "g.json", cwd=tiny_run.parent)["status"] == 0
    found = _are("sim", "g.json", "--duration", "0.1", cwd=tiny_run.parent)
    assert found["status"] == 0 and "mujoco" in found["loaded"]
    assert _are("sim", "--help", cwd=tiny_run.parent) == {"status": 0, "loaded": []}


def _printed(parser, argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            parser.parse_args(argv)
            code = 0
        except SystemExit as exc:
            code = exc.code
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize("argv", [["--help"], ["bogus"], [], ["-v"]])
def test_top_level_output_is_the_full_parsers(argv):
    """``are --help``, an unknown command and a missing one: the placeholders give what
    the full parser gives, listing every command."""
    assert _printed(build_parser(full=()), argv) == _printed(build_parser(), argv)
    if argv == ["--help"]:
        text = _printed(build_parser(full=()), argv)[1]
        for name, command in COMMANDS.items():
            assert f"{name}" in text and command.help.split()[0] in text, name


@pytest.mark.parametrize("name", list(COMMANDS))
def test_each_commands_help_is_the_full_parsers(name):
    """What main builds for a command (it alone in full) prints the same help as the
    parser of the CLI reference, and its own options' errors the same line."""
    alone, full = build_parser(full=(name,)), build_parser()
    helped = _printed(alone, [name, "--help"])
    assert helped[0] == 0 and helped[1]
    assert helped == _printed(full, [name, "--help"])
    assert _printed(alone, [name, "--no-such-option"]) == \
        _printed(full, [name, "--no-such-option"])


def test_main_builds_the_named_command_only(monkeypatch, capsys):
    built = []
    monkeypatch.setattr("are_evo.cli.build_parser",
                        lambda *, full=None: built.append(full) or build_parser(full=full))
    assert main(["-q", "runs", "--help"]) == 0
    assert main(["--version"]) == 0
    assert main(["nothing-like-a-command"]) == 2
    assert built == [("runs",), (), ("nothing-like-a-command",)]
    assert "invalid choice: 'nothing-like-a-command'" in capsys.readouterr().err


@pytest.mark.parametrize(("argv", "expected"), [
    (["runs", "RUN"], "runs"), (["-v", "-q", "evolve", "-v"], "evolve"),
    (["--", "runs"], "runs"), (["--version"], None), ([], None), (["-vv"], None)])
def test_command_named(argv, expected):
    assert command_named(argv) == expected
