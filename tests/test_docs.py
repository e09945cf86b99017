"""The documentation site: the generated CLI reference, the how-to page and the build.

The command line reference (``docs/cli.md``) and the how-to page are generated at build
time by ``docs/hooks.py``; these tests compare what it renders with the parser and the
examples, then build the whole site with ``mkdocs build --strict`` (skipped only where
mkdocs is not installed: ``pip install ".[docs]"``).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import re
import shlex
import sqlite3
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

from are_evo.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("are_design", "are_sim", "exports", "are_evo", "are_evo.evolution",
            "are_evo.downstream", "are_evo.campaign", "are_evo.executors")


def _hooks():
    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "docs" / "hooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _parser_commands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """prog -> sub-parser for every command, walked here independently of the hook."""
    found = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                found[sub.prog] = sub
                found.update(_parser_commands(sub))
    return found


def _sections(markdown: str) -> dict[str, str]:
    """``## heading`` -> the text up to the next such heading."""
    parts = re.split(r"^## (.+)$", markdown, flags=re.M)
    return dict(zip(parts[1::2], parts[2::2], strict=True))


def _page(src_uri: str) -> SimpleNamespace:
    return SimpleNamespace(file=SimpleNamespace(src_uri=src_uri))


def test_cli_reference_has_every_command_and_only_those():
    hooks = _hooks()
    page = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    rendered = hooks.on_page_markdown(page, _page("cli.md"), None, None)
    sections = {name: text for name, text in _sections(rendered).items()
                if name.startswith("are ")}
    commands = _parser_commands(build_parser())
    assert len(commands) >= 15  # the commands of cli.py and of the modules it registers
    assert set(sections) == set(commands)
    for prog, sub in commands.items():
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction):  # -h is on every command
                continue
            for flag in action.option_strings:
                assert re.search(rf"`[^`]*{re.escape(flag)}\b", sections[prog]), (prog, flag)
        assert f"usage: {prog}" in sections[prog]


def test_cli_reference_follows_a_new_command():
    """A command added to the parser appears in the page without touching the page."""
    hooks = _hooks()
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    extra = sub.add_parser("frobnicate", help="a command the docs have never seen")
    extra.add_argument("--level", type=int, default=3, help="how much (default %(default)s)")
    sections = _sections(hooks.cli_reference(parser))
    assert "are frobnicate" in sections
    assert "how much (default 3)" in sections["are frobnicate"]
    assert "*a command the docs have never seen.*" in sections["are frobnicate"]


def test_pages_without_their_marker_are_refused():
    hooks = _hooks()
    with pytest.raises(ValueError, match="marker"):
        hooks.on_page_markdown("# Command line\n", _page("cli.md"), None, None)
    with pytest.raises(ValueError, match="marker"):
        hooks.on_page_markdown("# How-to\n", _page("guide/howto.md"), None, None)
    assert hooks.on_page_markdown("# Other\n", _page("design.md"), None, None) == "# Other\n"


def test_howto_page_shows_every_example():
    hooks = _hooks()
    page = (ROOT / "docs" / "guide" / "howto.md").read_text(encoding="utf-8")
    rendered = hooks.on_page_markdown(page, _page("guide/howto.md"), None, None)
    scripts = sorted((ROOT / "examples").glob("[0-9]*.py"))
    assert scripts
    for script in scripts:
        assert f"`examples/{script.name}`" in rendered
        assert script.read_text(encoding="utf-8").rstrip() in rendered


def test_examples_page_refuses_an_example_without_docstring(tmp_path):
    hooks = _hooks()
    (tmp_path / "01_bare.py").write_text("print('hello')\n")
    with pytest.raises(ValueError, match=r"01_bare\.py: the example has no module docstring"):
        hooks.examples_page(tmp_path)
    with pytest.raises(ValueError, match="no example scripts"):
        hooks.examples_page(tmp_path / "missing")


def test_mkdocs_build_strict(tmp_path):
    """The whole site builds without a warning, and holds every command and public name."""
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings_handlers.python")
    site = tmp_path / "site"
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                           str(site)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr

    cli = (site / "cli" / "index.html").read_text(encoding="utf-8")
    for prog in _parser_commands(build_parser()):
        assert f'id="{prog.replace(" ", "-")}"' in cli, prog

    api = "".join(page.read_text(encoding="utf-8") for page in (site / "api").rglob("*.html"))
    documented = {anchor.rsplit(".", 1)[-1] for anchor in re.findall(r'id="([\w.]+)"', api)}
    for package in PACKAGES:
        missing = set(importlib.import_module(package).__all__) - documented
        assert not missing, f"{package}: not in docs/api/: {sorted(missing)}"


def _blocks(markdown: str, language: str = "") -> list[str]:
    """The fenced code blocks of a page in one language (``""``: those without one)."""
    return re.findall(rf"^```{language}\n(.*?)^```$", markdown, flags=re.M | re.S)


def test_reading_a_run_page_runs_on_a_real_run(tmp_path, monkeypatch, capsys):
    """docs/guide/reading-runs.md on a small real run at the page's path: its ``are``
    commands (the tables, the run record and the report drawn from it), then its Python
    blocks in order (pandas), then its SQL; what they compute is what the database holds."""
    from are_evo.cli import main
    from are_evo.evolution import RunConfig, RunDatabase, evolve
    from are_evo.report import load_run_record

    monkeypatch.chdir(tmp_path)
    evolve("runs/demo", RunConfig(budget=4, population=4, duration=1.0, seed=3),
           executor="serial")
    page = (ROOT / "docs" / "guide" / "reading-runs.md").read_text(encoding="utf-8")
    shell = [shlex.split(line, comments=True) for block in _blocks(page)
             for line in block.replace("\\\n", "").splitlines()
             if line.startswith(("are ", "sqlite3 "))]
    commands = [argv for argv in shell if argv[0] == "are"]
    assert [argv[1] for argv in commands] == ["runs", "runs", "runs", "report"]
    for argv in commands:
        assert main(argv[1:]) == 0, argv
    (record,) = [argv[argv.index("--record") + 1] for argv in commands if "--record" in argv]
    (report,) = [Path(argv[argv.index("-o") + 1]) for argv in commands if argv[1] == "report"]
    assert (report / "index.html").is_file() and (report / "evolution.png").is_file()
    namespace: dict = {}
    for block in _blocks(page, "python"):
        exec(compile(block, "docs/guide/reading-runs.md", "exec"), namespace)
    with RunDatabase.open("runs/demo/run.db", readonly=True) as database:
        summary = database.summary()
        (best,) = database.best(1)
        ok = [row.id for row in database.best(summary.counted)]
    assert len(namespace["table"]) == len(namespace["records"]) == len(namespace["frame"]) \
        == summary.evaluated == load_run_record(record).evaluated
    assert (namespace["best"]["id"], namespace["best"]["fitness"]) == (best.id, best.fitness)
    assert sorted(namespace["ok"]["id"]) == sorted(ok)
    for name in ("fitness", "wheels", "summary.cells_visited", "extents.z"):  # NaN = NaN
        assert namespace["frame"][name].equals(namespace["records"][name]), name
        assert namespace["frame"][name].equals(namespace["table"][name]), name
    (query,) = [argv for argv in shell if argv[0] == "sqlite3"]  # without the sqlite3 shell
    conn = sqlite3.connect(query[1].removeprefix("file:").split("?")[0])
    rows = conn.execute(query[2]).fetchall()
    conn.close()
    assert [row[0] for row in rows] == ok[:5] and rows[0][1] == best.fitness
