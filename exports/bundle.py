"""The export bundle of one robot: print files, robot descriptions, report.

The files are those of docs/method/fabrication.md ("The export bundle").

Everything is written into a temporary directory beside the target and renamed into
place at the end, so a failed export leaves nothing half-written.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from are_design import Catalogue, Design, Genome
from are_design.print_profiles import Printer, load_profiles
from are_design.printability import PrintabilityReport, check_design
from are_design.robot_model import ModelError, RobotModel, Visual
from exports.assembly import write_assembly
from exports.blueprint import write_blueprint
from exports.bom import BillOfMaterials, bill_of_materials
from exports.files import write_text_atomic
from exports.mjcf import write_mjcf, write_mjcf_scene
from exports.mounting import MountingPlan, mounting_plan
from exports.preview import write_preview
from exports.raster import Triangles
from exports.slicer import SlicerEstimate, find_slicer, slice_estimate
from exports.stl import write_stl, write_stls
from exports.threemf import write_3mf
from exports.urdf import mesh_uri_prefix, write_urdf
from exports.usd import write_usd

LINKS = {
    "chassis.stl": "the part to print (mm, +z up, no support)",
    "chassis.3mf": "the same part as 3MF (millimetres declared in the file)",
    "bom.csv": "the bill of materials",
    "blueprint.csv": "ARE's layout of the organs (0,type,x,y,z,rx,ry,rz; metres, radians)",
    "report.md": "printability report and bill of materials",
    "robot.urdf": "the robot for ROS and other simulators",
    "robot.usda": "the robot for Omniverse / Isaac",
    "robot.xml": "the MJCF the simulator runs",
    "design.json": "the design",
}
"""Files the assembly sheet lists when the bundle has them, with what each is for."""


class ExportError(ValueError):
    """The bundle cannot be written where or how it was asked (the message says why)."""


@dataclass(frozen=True)
class _Job:
    """What the format writers of one bundle share: the robot, its plan and bill of
    materials, the staging directory ``out``, the STL path of each visual (``meshes``),
    robot.urdf's mesh URI prefix, the preview's triangles and title, and the names
    written so far (``files``, which grows as each format is written; the assembly sheet
    lists them)."""

    model: RobotModel
    design: Design
    plan: MountingPlan
    bom: BillOfMaterials
    catalogue: Catalogue
    out: Path
    meshes: dict[str, str]
    mesh_uri: str
    scene: Triangles
    title: str
    files: list[str]


@dataclass(frozen=True)
class Format:
    """One format a bundle can hold.

    Attributes:
        write: writes the format's files into the job's directory and returns their names
            (relative paths); each file is validated as it is written (read back by its
            writer, which raises ModelError and leaves nothing when the check fails).
        meshes: the format needs the STL parts (robot descriptions reference them).
    """

    write: Callable[[_Job], list[str]]
    meshes: bool = False


def _stl(job: _Job) -> list[str]:
    """chassis.3mf (the STL parts are written before, for every format that needs them)."""
    write_3mf(job.model.chassis, job.out / "chassis.3mf")
    return ["chassis.3mf"]


def _urdf(job: _Job) -> list[str]:
    """robot.urdf, its meshes named as the job's mesh URI says."""
    write_urdf(job.model, job.out / "robot.urdf", mesh_files=job.meshes, mesh_uri=job.mesh_uri)
    return ["robot.urdf"]


def _usd(job: _Job) -> list[str]:
    """robot.usda."""
    write_usd(job.model, job.out / "robot.usda")
    return ["robot.usda"]


def _mjcf(job: _Job) -> list[str]:
    """robot.xml, the MJCF the simulator runs, and scene.xml, which opens it on a floor."""
    write_mjcf(job.model, job.out / "robot.xml", mesh_files=job.meshes)
    write_mjcf_scene(job.out / "robot.xml", job.out / "scene.xml")
    return ["robot.xml", "scene.xml"]


def _bom(job: _Job) -> list[str]:
    """bom.csv, the bill of materials."""
    write_text_atomic(job.out / "bom.csv", job.bom.to_csv())
    return ["bom.csv"]


def _blueprint(job: _Job) -> list[str]:
    """blueprint.csv, ARE's layout of the organs."""
    write_blueprint(job.model, job.out / "blueprint.csv", plan=job.plan, catalogue=job.catalogue)
    return ["blueprint.csv"]


def _assembly(job: _Job) -> list[str]:
    """The sheet lists the bundle's files written before it (:data:`LINKS`)."""
    links = {name: what for name, what in LINKS.items() if name in job.files}
    return write_assembly(job.model, job.design, job.plan, job.bom, job.out, links=links,
                          catalogue=job.catalogue, title=f"Assembly sheet: {job.title}",
                          scene=job.scene)


REGISTRY: dict[str, Format] = {
    "stl": Format(_stl, meshes=True),
    "urdf": Format(_urdf, meshes=True),
    "usd": Format(_usd),
    "mjcf": Format(_mjcf, meshes=True),
    "bom": Format(_bom),
    "blueprint": Format(_blueprint),
    "assembly": Format(_assembly),
}
"""Each format of a bundle by name, in the order they are written (the assembly sheet
last: it lists the others); adding a format is one entry."""
FORMATS = tuple(REGISTRY)
"""What a bundle can hold; ``bom`` is bom.csv, ``assembly`` the assembly sheet (HTML, PDF
and its picture). report.md always carries the bill of materials."""


@dataclass(frozen=True)
class Bundle:
    """What an export wrote: the directory, its files (relative paths), the printability
    report, the robot, its mounting plan and bill of materials."""

    directory: Path
    files: tuple[str, ...]
    report: PrintabilityReport
    model: RobotModel
    plan: MountingPlan
    bom: BillOfMaterials


def mesh_files(model: RobotModel) -> dict[str, str]:
    """Where each visual solid's STL goes, relative to the bundle: visual name -> path."""
    return {v.name: ("chassis.stl" if v.name == "chassis" else f"parts/{v.name}.stl")
            for link in model.links for v in link.visuals}


def export_bundle(design: Design, directory: str | Path, *, genome: Genome | None = None,
                  catalogue: Catalogue | None = None, printer: Printer | None = None,
                  formats: Sequence[str] = FORMATS, overwrite: bool = False,
                  use_slicer: bool = False, mesh_uri: str = "",
                  evaluation: Mapping[str, Any] | None = None) -> Bundle:
    """Write the bundle of one robot into ``directory``.

    Args:
        design: the robot's design.
        directory: the bundle directory; it must not exist or be empty, unless overwrite.
        genome: the genome, written as ``genome.json`` for provenance when given.
        catalogue: the component catalogue (default: shipped).
        printer: the printer profile for the report (default: the shipped default).
        formats: any of :data:`FORMATS` (``stl`` writes ``chassis.3mf`` too; the STL
            parts are written whenever URDF or MJCF, which reference them, is asked for).
        overwrite: replace a non-empty directory.
        use_slicer: take the chassis' print time and filament in the bill of materials
            from an installed slicer (PrusaSlicer or CuraEngine) instead of the model.
        mesh_uri: how robot.urdf names its meshes: ``""`` relative paths,
            ``package://NAME/`` (the bundle is the ROS package NAME) or ``file://``
            (absolute URIs of the bundle's place); :func:`exports.urdf.check_mesh_uri`.
        evaluation: where the robot comes from (its run, evaluation, score and everything
            that replays its episode), written as ``evaluation.json`` when given.

    Returns:
        what was written.

    Raises:
        ExportError: bad formats or mesh URI, a non-empty directory without
            ``overwrite``, or the current directory (or one holding it), which would be
            replaced.
        SlicerError: ``use_slicer`` and no slicer is installed, or it failed.
        ModelError: a writer's validation failed (nothing is left behind).
    """
    unknown = set(formats) - set(FORMATS)
    if unknown:
        raise ExportError(f"unknown formats {sorted(unknown)}; use some of {', '.join(FORMATS)}")
    target = Path(directory)
    if target.exists() and (not target.is_dir() or any(target.iterdir())) and not overwrite:
        raise ExportError(f"{target}: exists and is not empty; pass overwrite=True to replace it")
    if target.exists() and Path.cwd().resolve().is_relative_to(target.resolve()):
        raise ExportError(f"{target}: is the current directory or holds it, which the bundle "
                          "would replace; choose another directory")
    place = target.absolute()  # "dir/." or "dir/.." have no name to put a staging folder by
    try:
        uri_prefix = mesh_uri_prefix(mesh_uri, place)
    except ValueError as exc:
        raise ExportError(f"mesh URI: {exc}") from None
    if use_slicer:
        find_slicer()  # before any work
    catalogue = catalogue or Catalogue.default()
    printer = printer or load_profiles().printer()
    model, verdict = check_design(design, catalogue=catalogue, printer=printer)
    plan = mounting_plan(design, catalogue=catalogue)
    place.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=place.parent, prefix=f".{place.name}."))
    umask = os.umask(0)
    os.umask(umask)
    staging.chmod(0o777 & ~umask)  # mkdtemp makes it private; the bundle is an ordinary dir
    try:
        meshes = _write_meshes(model, staging, set(formats))
        sliced = _slice(model, staging, printer) if use_slicer else None
        bom = bill_of_materials(model, plan=plan, printer=printer, sliced=sliced)
        title = f"{len(design.organs)} organs, {design.traits.voxel_count} voxels"
        job = _Job(model, design, plan, bom, catalogue, staging, meshes, uri_prefix,
                   Triangles.of(model), title, files=sorted(set(meshes.values())))
        files = _write_all(job, genome, verdict, set(formats))
        if evaluation is not None:
            (staging / "evaluation.json").write_text(json.dumps(dict(evaluation), indent=1)
                                                     + "\n")
            files = sorted([*files, "evaluation.json"])
        _replace_dir(staging, place)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return Bundle(target, tuple(files), verdict, model, plan, bom)


def _slice(model: RobotModel, staging: Path, printer: Printer) -> SlicerEstimate:
    """The slicer's estimate for the chassis (its STL from the bundle, or a temporary one)."""
    material = load_profiles().material(model.material)
    if (staging / "chassis.stl").is_file():
        return slice_estimate(staging / "chassis.stl", printer, material)
    with tempfile.TemporaryDirectory(prefix="are-slice-") as tmp:
        stl = write_stl(model.chassis, Path(tmp) / "chassis.stl")
        return slice_estimate(stl, printer, material)


def _write_meshes(model: RobotModel, out: Path, formats: set[str]) -> dict[str, str]:
    """The STL files, when a format that needs them is asked for: visual name -> STL path.

    Organs of one type have the same solids in their link frames: each distinct solid is
    written and checked once, and its file copied for the others.
    """
    if not any(REGISTRY[name].meshes for name in formats):
        return {}
    meshes = mesh_files(model)
    (out / "parts").mkdir()
    first: dict[bytes, Visual] = {}  # each distinct solid -> the first visual that has it
    copies: list[tuple[Visual, Visual]] = []
    for link in model.links:
        for visual in link.visuals:
            solid = visual.mesh
            key = hashlib.blake2b(repr(solid.faces.shape).encode()
                                  + np.ascontiguousarray(solid.vertices).tobytes()
                                  + np.ascontiguousarray(solid.faces).tobytes()).digest()
            copies.append((first.setdefault(key, visual), visual))
    write_stls([v.mesh for v in first.values()], [out / meshes[v.name] for v in first.values()])
    for source, visual in copies:
        if source is not visual:
            shutil.copyfile(out / meshes[source.name], out / meshes[visual.name])
    return meshes


def _write_all(job: _Job, genome: Genome | None, verdict: PrintabilityReport,
               formats: set[str]) -> list[str]:
    """Write the files every bundle has, then each asked-for format in :data:`REGISTRY`'s
    order.

    Args:
        job: the bundle being written (its ``files`` grow as formats are written).
        genome: written as genome.json when given.
        verdict: the printability report (report.json, report.md).
        formats: the names of the formats to write.

    Returns:
        the bundle's files, relative paths, sorted.
    """
    out = job.out
    (out / "design.json").write_text(job.design.to_json())
    job.files.append("design.json")
    if genome is not None:
        (out / "genome.json").write_text(genome.to_json())
        job.files.append("genome.json")
    (out / "report.json").write_text(verdict.to_json())
    (out / "report.md").write_text(verdict.to_markdown() + "\n" + job.bom.to_markdown())
    write_preview(job.model, out / "preview.png", title=job.title, scene=job.scene)
    job.files.extend(["report.json", "report.md", "preview.png"])
    for name, kind in REGISTRY.items():
        if name in formats:
            job.files.extend(kind.write(job))
    return sorted(set(job.files) | set(_written(out)))


def _written(out: Path) -> list[str]:
    """The files under ``out`` so far, relative paths."""
    return sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())


def _replace_dir(staging: Path, target: Path) -> None:
    """Move ``staging`` to ``target``, replacing what is there (old one removed last)."""
    if not target.exists():
        os.rename(staging, target)
        return
    old = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.old."))
    os.rename(target, old / "bundle")
    os.rename(staging, target)
    shutil.rmtree(old, ignore_errors=True)


__all__ = ["FORMATS", "LINKS", "REGISTRY", "Bundle", "ExportError", "Format", "ModelError",
           "export_bundle", "mesh_files"]
