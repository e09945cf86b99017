"""The export bundle of one robot (fabrication.md): print files, robot descriptions, report.

Everything is written into a temporary directory beside the target and renamed into
place at the end, so a failed export leaves nothing half-written.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from are_design import Catalogue, Design, Genome
from are_design.printability import PrintabilityReport, check_design
from are_design.profiles import Printer
from are_design.robot_model import ModelError, RobotModel
from exports.mjcf import write_mjcf
from exports.preview import write_preview
from exports.stl import write_stl
from exports.urdf import write_urdf
from exports.usd import write_usd

FORMATS = ("stl", "urdf", "usd", "mjcf")


class ExportError(ValueError):
    """The bundle cannot be written where or how it was asked (the message says why)."""


@dataclass(frozen=True)
class Bundle:
    """What an export wrote: the directory, its files (relative paths) and the report."""

    directory: Path
    files: tuple[str, ...]
    report: PrintabilityReport
    model: RobotModel


def mesh_files(model: RobotModel) -> dict[str, str]:
    """Where each visual solid's STL goes, relative to the bundle: visual name -> path."""
    return {v.name: ("chassis.stl" if v.name == "chassis" else f"parts/{v.name}.stl")
            for link in model.links for v in link.visuals}


def export_bundle(design: Design, directory: str | Path, *, genome: Genome | None = None,
                  catalogue: Catalogue | None = None, printer: Printer | None = None,
                  formats: Sequence[str] = FORMATS, overwrite: bool = False) -> Bundle:
    """Write the bundle of one robot into ``directory``.

    Args:
        design: the robot's design.
        directory: the bundle directory; it must not exist or be empty, unless overwrite.
        genome: the genome, written as ``genome.json`` for provenance when given.
        catalogue: the component catalogue (default: shipped).
        printer: the printer profile for the report (default: the shipped default).
        formats: any of stl, urdf, usd, mjcf (the STL parts are written whenever URDF or
            MJCF, which reference them, is asked for).
        overwrite: replace a non-empty directory.

    Returns:
        what was written.

    Raises:
        ExportError: bad formats, or a non-empty directory without ``overwrite``.
        ModelError: a writer's validation failed (nothing is left behind).
    """
    unknown = set(formats) - set(FORMATS)
    if unknown:
        raise ExportError(f"unknown formats {sorted(unknown)}; use some of {', '.join(FORMATS)}")
    target = Path(directory)
    if target.exists() and (not target.is_dir() or any(target.iterdir())) and not overwrite:
        raise ExportError(f"{target}: exists and is not empty; pass --overwrite to replace it")
    model, verdict = check_design(design, catalogue=catalogue, printer=printer)
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}."))
    umask = os.umask(0)
    os.umask(umask)
    staging.chmod(0o777 & ~umask)  # mkdtemp makes it private; the bundle is an ordinary dir
    try:
        files = _write_all(model, design, genome, verdict, staging, set(formats))
        _replace_dir(staging, target)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return Bundle(target, tuple(files), verdict, model)


def _write_all(model: RobotModel, design: Design, genome: Genome | None,
               verdict: PrintabilityReport, out: Path, formats: set[str]) -> list[str]:
    files = []
    meshes = mesh_files(model)
    if formats & {"stl", "urdf", "mjcf"}:
        (out / "parts").mkdir()
        for link in model.links:
            for visual in link.visuals:
                write_stl(visual.mesh, out / meshes[visual.name])
                files.append(meshes[visual.name])
    if "urdf" in formats:
        write_urdf(model, out / "robot.urdf", mesh_files=meshes)
        files.append("robot.urdf")
    if "usd" in formats:
        write_usd(model, out / "robot.usda")
        files.append("robot.usda")
    if "mjcf" in formats:
        write_mjcf(model, out / "robot.xml", mesh_files=meshes)
        files.append("robot.xml")
    (out / "design.json").write_text(design.to_json())
    files.append("design.json")
    if genome is not None:
        (out / "genome.json").write_text(genome.to_json())
        files.append("genome.json")
    (out / "report.json").write_text(verdict.to_json())
    (out / "report.md").write_text(verdict.to_markdown())
    write_preview(model, out / "preview.png", title=f"{len(design.organs)} organs, "
                  f"{design.traits.voxel_count} voxels")
    files += ["report.json", "report.md", "preview.png"]
    extra = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    return sorted(set(files) | set(extra))


def _replace_dir(staging: Path, target: Path) -> None:
    """Move ``staging`` to ``target``, replacing what is there (old one removed last)."""
    if not target.exists():
        os.rename(staging, target)
        return
    old = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.old."))
    os.rename(target, old / "bundle")
    os.rename(staging, target)
    shutil.rmtree(old, ignore_errors=True)


__all__ = ["FORMATS", "Bundle", "ExportError", "ModelError", "export_bundle", "mesh_files"]
