"""The packages import their public names on first use (``lazy_loader``, from the names
their ``__init__.pyi`` lists): importing a package loads no heavy library, and every
public name still resolves, to the object its module defines."""

from __future__ import annotations

import ast
import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAZY = ("are_design", "exports", "are_evo", "are_evo.evolution", "are_evo.downstream",
        "are_evo.report")
"""The packages whose ``__init__`` loads its names lazily from ``__init__.pyi``."""
HEAVY = ("trimesh", "mujoco", "numba", "scipy", "matplotlib", "pxr")


def _stub(package: str) -> tuple[dict[str, str | None], list[str]]:
    """The stub's ``name -> module`` (None for a submodule: ``from . import name``) and its
    ``__all__``."""
    tree = ast.parse((ROOT / package.replace(".", "/") / "__init__.pyi").read_text(
        encoding="utf-8"))
    names = {alias.name: node.module and f"{package}.{node.module}" for node in tree.body
             if isinstance(node, ast.ImportFrom) for alias in node.names}
    (listed,) = [ast.literal_eval(node.value) for node in tree.body
                 if isinstance(node, ast.Assign) and node.targets[0].id == "__all__"]
    return names, listed


def test_importing_the_packages_loads_no_heavy_library():
    code = ("import json, sys; import " + ", ".join(LAZY)
            + f"; print(json.dumps(sorted(m for m in {HEAVY!r} if m in sys.modules)))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=True)
    assert json.loads(done.stdout) == []


@pytest.mark.parametrize("package", LAZY)
def test_every_public_name_resolves_to_its_modules_object(package):
    names, listed = _stub(package)
    module = importlib.import_module(package)
    assert sorted(listed) == sorted(names) == sorted(module.__all__)
    for name, defined_in in names.items():
        assert getattr(module, name) is (
            importlib.import_module(f"{package}.{name}") if defined_in is None
            else getattr(importlib.import_module(defined_in), name))
    with pytest.raises(AttributeError):
        module.no_such_name  # noqa: B018


def test_from_imports_work():
    from are_design import Design, Genome, decode
    from are_evo.evolution import RunConfig, RunDatabase, evolve
    from exports import FORMATS, export_bundle, write_stl

    assert callable(decode) and callable(evolve) and callable(export_bundle)
    assert callable(write_stl) and "stl" in FORMATS
    assert Design.__module__ == "are_design.design" and Genome.__name__ == "Genome"
    assert RunConfig.__module__ == "are_evo.evolution._ame"
    assert RunDatabase.__name__ == "RunDatabase"


def _commands() -> list[str]:
    from are_evo.cli.common import COMMANDS

    return list(COMMANDS)


@pytest.mark.parametrize("command", _commands())
def test_a_commands_help_loads_no_simulator_mesh_library_or_matplotlib(command, loaded_after):
    """``are CMD --help`` builds the command's parser in full from light modules: the
    registries' names (:mod:`are_sim.names`, :mod:`exports.formats`) and configuration
    classes whose modules import the simulator only when they run."""
    code = ("import contextlib, io\nfrom are_evo.cli import main\n"
            f"with contextlib.redirect_stdout(io.StringIO()):\n    main([{command!r}, '--help'])")
    assert loaded_after(code, ("mujoco", "trimesh", "manifold3d", "scipy", "matplotlib",
                               "numba", "pxr")) == []
