"""The packages' layering, read from the source: no module imports upward.

``docs/architecture.md`` states the layering::

    are_design  <--  exports
                <--  are_sim          (exports and are_sim do not import each other)
    are_evo     imports all three; the command line sits on top of everything

and inside ``are_evo``::

    executors, sqlite_store, sqlite_schema, version, bundle_folders, run_log,
    write_faults  (the floor)
      <--  evolution  <--  downstream  <--  campaign  <--  report  <--  cli
                                       <--  run_status, progress, config_file, tracking

Every ``.py`` module of the four packages is parsed with ``ast`` (nothing is imported)
and every import in it is collected: at module level and inside functions or
``TYPE_CHECKING`` blocks, ``import x.y`` and ``from x import y`` (whose ``y`` may be a
module, so ``x.y`` counts too), relative imports resolved against the module's package.
The test fails, naming ``file:line`` and the import, when

* ``are_design`` imports ``are_sim``, ``exports`` or ``are_evo``;
* ``exports`` imports ``are_sim`` or ``are_evo``;
* ``are_sim`` imports ``exports`` or ``are_evo``;
* inside ``are_evo``, a module imports one above it (:data:`FORBIDDEN`);
* a module outside the command line imports the command line (the module or package
  ``are_evo.cli`` and everything in it);
* the modules of a package import each other in a circle (``a`` imports ``b``, which
  imports ``a``, perhaps through others), counting every import: at module level, in a
  ``TYPE_CHECKING`` block or inside a function. An import names the deepest module it
  loads: ``from pkg import sub`` the module ``pkg.sub``, ``from pkg import Name`` the
  package ``pkg``.

Imports through strings (``importlib.import_module``, entry points) are not seen.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("are_design", "are_sim", "exports", "are_evo")
_ABOVE_BOTH = ("are_evo.campaign", "are_evo.campaign_estimate", "are_evo.report",
               "are_evo.run_status", "are_evo.progress", "are_evo.config_file",
               "are_evo.tracking")
_ABOVE_THE_FLOOR = ("are_evo.evolution", "are_evo.downstream", *_ABOVE_BOTH)
FORBIDDEN: dict[str, tuple[str, ...]] = {
    "are_design": ("are_sim", "exports", "are_evo"),
    "exports": ("are_sim", "are_evo"),
    "are_sim": ("exports", "are_evo"),
    # inside are_evo: evolution <- downstream <- the modules above both (campaign <- report,
    # run_status, progress, config_file, tracking), on a floor of shared modules that
    # import none
    "are_evo.evolution": ("are_evo.downstream", *_ABOVE_BOTH),
    "are_evo.downstream": _ABOVE_BOTH,
    "are_evo.campaign": ("are_evo.report",),
    "are_evo.campaign_estimate": ("are_evo.report",),
    "are_evo.executors": _ABOVE_THE_FLOOR,
    "are_evo.sqlite_store": _ABOVE_THE_FLOOR,
    "are_evo.sqlite_schema": _ABOVE_THE_FLOOR,
    "are_evo.version": _ABOVE_THE_FLOOR,
    "are_evo.bundle_folders": _ABOVE_THE_FLOOR,
    "are_evo.run_log": _ABOVE_THE_FLOOR,
    "are_evo.write_faults": _ABOVE_THE_FLOOR,
}
"""package or module -> the packages and modules it must not import (are_evo may import
the other three packages)."""
CLI = "are_evo.cli"


@dataclass(frozen=True)
class Import:
    """One imported module: the line it is on, the statement as written, and the full
    dotted name it may load."""

    line: int
    statement: str
    module: str


def module_name(path: Path, root: Path = ROOT) -> tuple[str, bool]:
    """The dotted name of a source file under ``root`` and whether it is a package."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    is_package = parts[-1] == "__init__"
    if is_package:
        parts.pop()
    return ".".join(parts), is_package


def imports_of(source: str, module: str, is_package: bool = False) -> list[Import]:
    """Every module an import statement of ``source`` (the text of ``module``) may load.

    ``from x import y`` yields ``x`` and ``x.y`` (``y`` may be a submodule); a relative
    import is resolved against the package of ``module`` (the module itself when it is
    a package's ``__init__``).
    """
    package = module.split(".") if is_package else module.split(".")[:-1]
    found: list[Import] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                found.append(Import(node.lineno, f"import {alias.name}", alias.name))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                up = node.level - 1
                if up > len(package) - 1:
                    raise ValueError(f"{module}:{node.lineno}: relative import beyond the top")
                base = package[: len(package) - up]
                target = ".".join([*base, *([node.module] if node.module else [])])
            else:
                target = node.module or ""
            names = ", ".join(alias.name for alias in node.names)
            statement = f"from {'.' * node.level}{node.module or ''} import {names}"
            if node.module:
                found.append(Import(node.lineno, statement, target))
            for alias in node.names:
                if alias.name != "*":
                    found.append(Import(node.lineno, statement, f"{target}.{alias.name}"))
    return sorted(found, key=lambda item: (item.line, item.module))


def _within(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def is_cli(module: str) -> bool:
    """Whether a module belongs to the command line (``are_evo.cli`` as a module or a
    package)."""
    return _within(module, CLI)


def violations(source: str, module: str, is_package: bool = False) -> list[str]:
    """The imports of ``module`` that break a rule, as ``line: statement (the rule)``."""
    bad: dict[tuple[int, str], str] = {}  # one per statement: its first broken rule
    for item in imports_of(source, module, is_package):
        broken = [(owner, target) for owner, targets in FORBIDDEN.items()
                  if _within(module, owner) for target in targets
                  if _within(item.module, target)]
        if broken:
            rule = "{} must not import {}".format(*broken[0])
        elif is_cli(item.module) and not is_cli(module):
            rule = f"only the command line imports {item.module}"
        else:
            continue
        bad.setdefault((item.line, item.statement), f"{item.line}: {item.statement} ({rule})")
    return list(bad.values())


def imported_modules(source: str, module: str, is_package: bool,
                     modules: set[str]) -> set[str]:
    """The modules of ``modules`` that ``module`` imports: for each import the deepest
    module it names (``from pkg import sub``: ``pkg.sub``; ``from pkg import Name``:
    ``pkg``; ``import a.b``: ``a.b``), the module itself left out."""
    by_statement: dict[tuple[int, str], list[str]] = {}
    for item in imports_of(source, module, is_package):
        by_statement.setdefault((item.line, item.statement), []).append(item.module)
    found = set()
    for (_, statement), targets in by_statement.items():
        base = min(targets, key=len)
        if statement.startswith("from ") and len(targets) > 1 and all(
                t.startswith(base + ".") for t in targets if t != base):
            targets = [t for t in targets if t != base]  # the names say which module
        for target in targets:
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target != module:
                found.add(target)
    return found


def import_circles(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """The circles of an import graph (module -> the modules it imports): its strongly
    connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    circles = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for other in sorted(graph.get(node, ())):
            if other not in index:
                visit(other)
                low[node] = min(low[node], low[other])
            elif other in on_stack:
                low[node] = min(low[node], index[other])
        if low[node] == index[node]:
            component = set()
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.add(top)
                if top == node:
                    break
            if len(component) > 1:
                circles.append(frozenset(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return circles


def package_graph(sources: dict[str, tuple[str, bool]]) -> dict[str, set[str]]:
    """The import graph of modules (name -> (source, is_package)), each module's edges
    kept inside its own top-level package."""
    modules = set(sources)
    return {name: {t for t in imported_modules(source, name, is_package, modules)
                   if t.split(".")[0] == name.split(".")[0]}
            for name, (source, is_package) in sources.items()}


def _sources() -> list[Path]:
    files = sorted(p for package in PACKAGES for p in (ROOT / package).rglob("*.py"))
    return [p for p in files if "__pycache__" not in p.parts]


def test_the_packages_are_found() -> None:
    names = {module_name(path)[0] for path in _sources()}
    for package in PACKAGES:
        assert package in names, f"{package}/__init__.py not found under {ROOT}"
    assert len(names) > 40


def test_no_module_imports_upward() -> None:
    found = []
    for path in _sources():
        module, is_package = module_name(path)
        source = path.read_text(encoding="utf-8")
        found += [f"{path.relative_to(ROOT)}:{v}" for v in violations(source, module, is_package)]
    assert not found, "upward imports:\n" + "\n".join(found)


def test_no_import_circle_inside_a_package() -> None:
    sources = {}
    for path in _sources():
        module, is_package = module_name(path)
        source = path.read_text(encoding="utf-8")
        stub = path.with_suffix(".pyi")  # a lazy package's names: it imports their modules
        sources[module] = (source + "\n" + stub.read_text(encoding="utf-8")
                           if stub.is_file() else source, is_package)
    circles = set(import_circles(package_graph(sources)))
    assert circles == set(), "import circles:\n" + "\n".join(
        " <-> ".join(sorted(c)) for c in circles)


@pytest.mark.parametrize(("sources", "circles"), [
    ({"p": ("", True), "p.a": ("from p.b import f", False), "p.b": ("import p.a", False)},
     [{"p.a", "p.b"}]),
    ({"p": ("", True), "p.a": ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                               "    from p.b import B", False),
      "p.b": ("def f():\n    from p.c import g\n", False),
      "p.c": ("from . import a", False)}, [{"p.a", "p.b", "p.c"}]),  # through a function
    ({"p": ("from p.a import A\nfrom p.b import B", True),
      "p.a": ("from p import b", False), "p.b": ("import numpy", False)},
     []),  # a package's __init__ re-exports; its modules import siblings, not it
    ({"p": ("from p.a import A", True), "p.a": ("from p import Name", False)},
     [{"p", "p.a"}]),  # a name from the package's __init__, which imports the module
    ({"p": ("", True), "p.a": ("from . import b, c", False), "p.b": ("", False),
      "p.c": ("from .a import f", False)}, [{"p.a", "p.c"}]),  # relative, several names
    ({"p": ("", True), "p.a": ("import q.b", False), "q": ("", True),
      "q.b": ("import p.a", False)}, []),  # across packages: the layering rules' business
])
def test_circles_on_synthetic_sources(sources: dict[str, tuple[str, bool]],
                                      circles: list[set[str]]) -> None:
    assert sorted(map(sorted, import_circles(package_graph(sources)))) == \
        sorted(map(sorted, circles))


# ------------------------------------------------------ each rule can fail, and allows


@pytest.mark.parametrize(("module", "is_package", "source", "expected"), [
    # are_design sits at the bottom
    ("are_design.build", False, "import are_sim", ["1: import are_sim"]),
    ("are_design.build", False, "from exports.stl import write_stl",
     ["1: from exports.stl import write_stl"]),
    ("are_design.build", False, "def f():\n    import are_evo.evolution._ame\n",
     ["2: import are_evo.evolution._ame"]),  # inside a function
    ("are_design.build", False,
     "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from are_sim import Task\n",
     ["3: from are_sim import Task"]),
    ("are_design.build", False, "import are_sim.scene as scene", ["1: import are_sim.scene"]),
    ("are_design.build", False, "import numpy\nfrom are_design.grid import N\nfrom . import grid",
     []),
    # exports and are_sim do not import each other, nor are_evo
    ("exports.bundle", False, "from are_sim.scene import build_scene",
     ["1: from are_sim.scene import build_scene"]),
    ("exports", True, "from are_evo import cli", ["1: from are_evo import cli"]),
    ("are_sim.episode", False, "import exports.files", ["1: import exports.files"]),
    ("are_sim.controllers", True, "from exports import write_urdf, write_usd",
     ["1: from exports import write_urdf, write_usd"]),  # once per statement
    ("are_sim.episode", False, "import are_evo", ["1: import are_evo"]),
    ("exports.bundle", False, "from are_design.mjspec import robot_mjspec\nfrom . import stl", []),
    ("are_sim.controllers.reference", False,
     "from .homeokinesis import SOX_DEFAULTS\nfrom are_design import build", []),
    # inside are_evo: the floor, evolution, downstream, campaign, report, each only downward
    ("are_evo.evolution._run", False, "from are_evo.downstream._export import PICK_FOLDER",
     ["1: from are_evo.downstream._export import PICK_FOLDER"]),
    ("are_evo.evolution._run", False, "from ..downstream import train",
     ["1: from ..downstream import train"]),
    ("are_evo.downstream._training", False, "from are_evo.campaign import CampaignConfig",
     ["1: from are_evo.campaign import CampaignConfig"]),
    ("are_evo.campaign", False, "from are_evo.report.data import load_run",
     ["1: from are_evo.report.data import load_run"]),
    ("are_evo.executors", False, "from are_evo.evolution import evaluate",
     ["1: from are_evo.evolution import evaluate"]),
    ("are_evo.downstream._training", False,
     "from are_evo.evolution._database import RunDatabase\nfrom are_evo.executors import "
     "Dispatcher\nfrom are_evo.evolution import RunConfig", []),
    ("are_evo.report.data", False,
     "from are_evo.campaign import FILENAME\nfrom are_evo.downstream import TrainDatabase", []),
    # only the command line imports the command line, in either layout
    ("are_evo.campaign", False, "from are_evo.cli import run_command",
     ["1: from are_evo.cli import run_command"]),
    ("are_evo.campaign", False, "from are_evo import cli", ["1: from are_evo import cli"]),
    ("are_evo.campaign", False, "from . import cli", ["1: from . import cli"]),
    ("are_evo.campaign", False, "import are_evo.cli.evolution",
     ["1: import are_evo.cli.evolution"]),
    ("are_evo.evolution._run", False, "def f():\n    from are_evo.cli.common import load\n",
     ["2: from are_evo.cli.common import load"]),
    ("are_sim.episode", False, "from are_evo.cli import main",
     ["1: from are_evo.cli import main (are_sim must not import are_evo)"]),
    ("are_evo.cli.evolution", False, "from .common import load\nfrom are_evo.cli import x",
     []),  # the package layout
    ("are_evo.cli", True, "from . import evolution, design\nfrom .common import load", []),
    ("are_evo.campaign", False,
     "from are_evo.evolution._run import evolve\nfrom are_evo import evolution\n"
     "import exports, are_sim", []),
    ("are_evo.climate", False, "import are_evo.client", []),  # names that merely start so
])
def test_rules_on_synthetic_sources(module: str, is_package: bool, source: str,
                                    expected: list[str]) -> None:
    found = violations(source, module, is_package)
    assert len(found) == len(expected), found
    for text, prefix in zip(found, expected, strict=True):
        assert text.startswith(prefix), (text, prefix)


@pytest.mark.parametrize(("module", "is_package", "source", "imported"), [
    ("are_evo.cli.design", False, "from ..evolution import evolve",
     ["are_evo.evolution", "are_evo.evolution.evolve"]),
    ("are_evo.cli", True, "from .common import load", ["are_evo.cli.common",
                                                       "are_evo.cli.common.load"]),
    ("are_evo.cli", False, "from . import common", ["are_evo.common"]),  # cli.py
    ("exports", True, "import are_design.offscreen as gl", ["are_design.offscreen"]),
    ("are_sim.scene", False, "from are_design import *", ["are_design"]),
])
def test_imports_are_resolved(module: str, is_package: bool, source: str,
                              imported: list[str]) -> None:
    assert [item.module for item in imports_of(source, module, is_package)] == imported


def test_a_relative_import_beyond_the_top_is_an_error() -> None:
    with pytest.raises(ValueError, match="beyond the top"):
        imports_of("from ... import x", "are_sim.episode")


def test_module_names() -> None:
    assert module_name(ROOT / "are_evo" / "cli" / "__init__.py") == ("are_evo.cli", True)
    assert module_name(ROOT / "are_evo" / "cli.py") == ("are_evo.cli", False)
    assert module_name(ROOT / "are_sim" / "controllers" / "reference.py") == (
        "are_sim.controllers.reference", False)
    assert is_cli("are_evo.cli") and is_cli("are_evo.cli.common")
    assert not is_cli("are_evo.client") and not is_cli("are_evo.bom_cli")
