"""The export bundle of one robot: print files, robot descriptions, report.

The files are those of docs/method/fabrication.md ("The export bundle").

Everything is written into a staging folder beside the target
(:class:`exports.files.Staging`) and renamed into place at the end, so a failed export
leaves nothing half-written. The rename is the only step that can meet what is at the
target: without ``overwrite`` it succeeds only where the target is absent or an empty
folder at that moment (the kernel's rename refuses a non-empty one), and with
``overwrite`` only a folder that holds nothing but the files an export writes
(:func:`foreign_entry`) is moved aside and removed.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import re
import shlex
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
from exports.files import (
    Staging,
    rename_error,
    sweep_staging,
    write_text_atomic,
)
from exports.glb import write_glb
from exports.mjcf import write_mjcf, write_mjcf_scene
from exports.mounting import MountingPlan, mounting_plan
from exports.preview import write_preview
from exports.raster import Triangles
from exports.slicer import (
    CONFIG,
    SlicerEstimate,
    find_slicer,
    slice_estimate,
    slicing_command,
    slicing_markdown,
    write_prusa_config,
)
from exports.stl import write_stl, write_stls
from exports.threemf import write_3mf
from exports.urdf import mesh_uri_prefix, write_urdf
from exports.usd import write_usd

LINKS = {
    "chassis.stl": "the part to print (mm, +z up, no support)",
    "chassis.3mf": "the same part as 3MF (millimetres declared in the file)",
    CONFIG: f"PrusaSlicer's settings for the printer: {slicing_command()}",
    "bom.csv": "the bill of materials",
    "blueprint.csv": "ARE's layout of the organs (0,type,x,y,z,rx,ry,rz; metres, radians)",
    "report.md": "printability report and bill of materials",
    "robot.urdf": "the robot for ROS and other simulators",
    "robot.usda": "the robot for Omniverse / Isaac",
    "robot.glb": "the robot at rest as binary glTF (any 3D viewer, Blender, three.js)",
    "robot.xml": "the MJCF the simulator runs",
    "design.json": "the design",
}
"""Files the assembly sheet lists when the bundle has them, with what each is for."""


BUNDLE_FILES = frozenset({
    *LINKS, "genome.json", "report.json", "preview.png", "scene.xml", "evaluation.json",
    "assembly.html", "assembly.pdf"})
"""The files an export writes at the top of a bundle."""
BUNDLE_FOLDERS = {"parts": re.compile(r"[^/]+\.stl"), "parts/collision": re.compile(r"[^/]+\.stl"),
                  "assembly": re.compile(r"views\.png")}
"""The folders an export writes in a bundle (relative paths), and the names of the files
in each."""
ALWAYS_WRITTEN = ("design.json", "report.json", "report.md", "preview.png")
"""The files every bundle holds, whatever its formats (robot.glb too, which
:func:`foreign_entry` does not require: bundles written before it may be replaced)."""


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
    printer: Printer | None = None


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
    """chassis.3mf and print.ini, PrusaSlicer's settings for the printer (the STL parts
    are written before, for every format that needs them)."""
    write_3mf(job.model.chassis, job.out / "chassis.3mf")
    write_prusa_config(job.out / CONFIG, job.printer or load_profiles().printer(),
                       load_profiles().material(job.model.material))
    return ["chassis.3mf", CONFIG]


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
    """The sheet lists the bundle's files written before it (:data:`LINKS`) and shows
    robot.glb in 3D."""
    links = {name: what for name, what in LINKS.items() if name in job.files}
    return write_assembly(job.model, job.design, job.plan, job.bom, job.out, links=links,
                          catalogue=job.catalogue, title=f"Assembly sheet: {job.title}",
                          scene=job.scene, glb=(job.out / "robot.glb").read_bytes())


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

    @property
    def slicing_command(self) -> str | None:
        """The shell command that slices the chassis with the bundle's ``print.ini``
        (``cd DIR && prusa-slicer --load print.ini --export-gcode chassis.stl``); None
        when the bundle has no ``print.ini`` (no ``stl`` format)."""
        if CONFIG not in self.files or "chassis.stl" not in self.files:
            return None
        return f"cd {shlex.quote(str(self.directory))} && {slicing_command()}"

    @property
    def verdict(self) -> str:
        """``printable`` or ``NOT printable`` (the report's), for a line about the bundle."""
        return "printable" if self.report.printable else "NOT printable"

    def summary(self, *, files: bool = True) -> str:
        """What ``are export`` prints of the bundle: ``wrote N files to DIR/``, then (with
        ``files``) each file, the printability summary, the assembly's verdict and the
        slicing command.

        Args:
            files: the lines after the first (False: the first line alone).
        """
        if not files:
            return f"wrote {len(self.files)} files to {self.directory}/"
        lines = [f"wrote {len(self.files)} files to {self.directory}/:",
                 *(f"  {name}" for name in self.files), self.report.summary(),
                 f"assembly: {self.plan.verdict()}"]
        command = self.slicing_command
        return "\n".join(lines + ([f"slice it: {command}"] if command else []))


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
        overwrite: replace a non-empty directory, which must then be an earlier bundle:
            holding nothing but the files an export writes (:func:`foreign_entry`),
            anything else refuses it. Only the final swap removes it, moved aside in
            the staging folder and checked again first.
        use_slicer: take the chassis' print time and filament in the bill of materials
            from an installed slicer (PrusaSlicer or CuraEngine) instead of the model.
        mesh_uri: how robot.urdf names its meshes: ``""`` relative paths,
            ``package://NAME/`` (the bundle is the ROS package NAME) or ``file://``
            (absolute URIs of the bundle's place); :func:`exports.urdf.check_mesh_uri`.
        evaluation: where the robot comes from (its run, evaluation, score and everything
            that replays its episode), written as ``evaluation.json`` when given.

    A symbolic link as ``directory`` is written through: the bundle goes where it points
    (:func:`os.path.realpath`) and the link stays. The bundle is built in a staging
    folder ``.are-<8 hex>`` beside that place, whose name adds nothing to the target's
    (a target of any legal name works) and never appears in a message; staging folders
    of killed exports there are removed first (:func:`exports.files.sweep_staging`).

    Without ``overwrite``, the bundle is renamed onto the target only if, at that
    moment, the target is absent or an empty folder: a target that another writer (or
    the user) filled meanwhile is left as it is and the export refused in one line, as
    at the start. Two exports into one new target: one wins, the other is refused.

    Returns:
        what was written.

    Raises:
        ExportError: bad formats or mesh URI, a file, a non-empty directory without
            ``overwrite`` (also one filled while the export ran), with ``overwrite`` a
            directory holding what no export writes, the current directory (or one
            holding it), which would be replaced, or a rename the system refuses.
        SlicerError: ``use_slicer`` and no slicer is installed, or it failed.
        ModelError: a writer's validation failed (nothing is left behind).
    """
    unknown = set(formats) - set(FORMATS)
    if unknown:
        raise ExportError(f"unknown formats {sorted(unknown)}; use some of {', '.join(FORMATS)}")
    target = Path(directory)
    place = Path(os.path.realpath(target))  # a symbolic link is written through
    if place.exists() and not place.is_dir():
        raise ExportError(f"{target}: is a file, expected a directory")
    if place.is_dir() and any(place.iterdir()):
        if not overwrite:
            raise ExportError(f"{target}: exists and is not empty; pass overwrite=True to "
                              "replace it")
        _refuse_foreign(place, target)
    if place.exists() and Path.cwd().resolve().is_relative_to(place):
        raise ExportError(f"{target}: is the current directory or holds it, which the bundle "
                          "would replace; choose another directory")
    try:
        uri_prefix = mesh_uri_prefix(mesh_uri, target.absolute())
    except ValueError as exc:
        raise ExportError(f"mesh URI: {exc}") from None
    if use_slicer:
        find_slicer()  # before any work
    catalogue = catalogue or Catalogue.default()
    printer = printer or load_profiles().printer()
    model, verdict = check_design(design, catalogue=catalogue, printer=printer)
    plan = mounting_plan(design, catalogue=catalogue)
    try:
        place.parent.mkdir(parents=True, exist_ok=True)
        sweep_staging(place.parent)
        staging = Staging(place.parent)
    except OSError as exc:
        raise ExportError(f"{target}: cannot write it ({exc.strerror or exc})") from None
    with staging:
        try:
            out = staging.new
            meshes = _write_meshes(model, out, set(formats))
            sliced = _slice(model, out, printer) if use_slicer else None
            bom = bill_of_materials(model, plan=plan, printer=printer, sliced=sliced,
                                    catalogue=catalogue)
            title = f"{len(design.organs)} organs, {design.traits.voxel_count} voxels"
            job = _Job(model, design, plan, bom, catalogue, out, meshes, uri_prefix,
                       Triangles.of(model), title, files=sorted(set(meshes.values())),
                       printer=printer)
            files = _write_all(job, genome, verdict, set(formats))
            if evaluation is not None:
                (out / "evaluation.json").write_text(json.dumps(dict(evaluation), indent=1)
                                                     + "\n")
                files = sorted([*files, "evaluation.json"])
        except Exception as exc:
            hidden = staging.hide(exc, target)
            if hidden is exc:
                raise
            raise hidden from None
        _put_in_place(staging, place, target, overwrite)
    return Bundle(target, tuple(files), verdict, model, plan, bom)


def foreign_entry(directory: str | Path) -> str | None:
    """The first thing in ``directory`` that no export writes, as a relative path; None
    when it holds only bundle files (what ``overwrite`` may replace).

    The rule, a conservative one (a bundle carries no manifest): every entry is a
    regular file named as in :data:`BUNDLE_FILES`, or one of :data:`BUNDLE_FOLDERS`
    holding only regular files of its names (and its own folders there); no symbolic
    link, nothing else; and the files of :data:`ALWAYS_WRITTEN` are all there. A name
    that is missing is reported as ``"<name> (missing)"``, a link as ``directory`` as
    ``"a symbolic link"``.

    Raises:
        OSError: ``directory`` cannot be listed (absent, a file).
    """
    directory = Path(directory)
    if directory.is_symlink():
        return "a symbolic link"
    folders = [(directory, "")]
    while folders:
        folder, relative = folders.pop()
        for entry in sorted(folder.iterdir()):
            name = f"{relative}{entry.name}"
            if name in BUNDLE_FOLDERS and not entry.is_symlink() and entry.is_dir():
                folders.append((entry, f"{name}/"))
            elif not _regular(entry) or not (
                    BUNDLE_FOLDERS[relative[:-1]].fullmatch(entry.name) if relative
                    else entry.name in BUNDLE_FILES):
                return name
    missing = [name for name in ALWAYS_WRITTEN if not _regular(directory / name)]
    return f"{missing[0]} (missing)" if missing else None


def remove_bundle(directory: str | Path) -> bool:
    """Remove the folder ``directory`` if it is a bundle (:func:`foreign_entry` finds
    nothing else in it) or empty: moved into a staging folder beside it, checked again
    there, and removed with it; put back when it changed in between.

    Returns:
        whether it was removed (not: absent, not a bundle, or it cannot be moved).
    """
    directory = Path(directory)
    try:
        if not _removable(directory):
            return False
        staging = Staging(directory.parent)
    except OSError:
        return False
    with staging:
        try:
            os.rename(directory, staging.old)
        except OSError:
            return False
        if not _removable(staging.old):
            try:
                os.rename(staging.old, directory)
            except OSError:
                staging.keep(staging.old)
            return False
    return True


def _removable(directory: Path) -> bool:
    """Whether the folder ``directory`` holds nothing or only a bundle."""
    return not directory.is_symlink() and (not any(directory.iterdir())
                                           or foreign_entry(directory) is None)


def _regular(path: Path) -> bool:
    return not path.is_symlink() and path.is_file()


def _refuse_foreign(place: Path, target: Path) -> None:
    """Refuse a target folder that holds what no export writes (:func:`foreign_entry`)."""
    foreign = foreign_entry(place)
    if foreign is not None:
        raise ExportError(f"{target}: is not an export bundle ({foreign}); overwrite=True "
                          "replaces only a bundle the toolkit wrote, so move it or choose "
                          "another directory")


def _put_in_place(staging: Staging, place: Path, target: Path, overwrite: bool) -> None:
    """Rename the staged bundle onto ``place`` (``target`` in messages).

    The rename succeeds where ``place`` is absent or an empty folder at that moment.
    Where it holds something, with ``overwrite`` and a bundle there, the bundle is moved
    aside into the staging folder, checked again (it may have changed since the start;
    then it is put back and the export refused), and the staged one renamed in; the old
    one goes with the staging folder. Where another writer moves things meanwhile, this
    tries again a few times, then refuses.

    Raises:
        ExportError: the one line of :func:`exports.files.rename_error`, or a target that
            is not a bundle.
    """
    for _ in range(3):
        try:
            os.rename(staging.new, place)
            return
        except OSError as exc:
            if not overwrite or exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                raise ExportError(rename_error(exc, target)) from None
        try:
            _refuse_foreign(place, target)
        except FileNotFoundError:
            continue  # another writer moved it: the target may be free now
        except OSError as exc:
            raise ExportError(rename_error(exc, target)) from None
        try:
            os.rename(place, staging.old)
        except FileNotFoundError:
            continue  # another writer moved it: the target may be free now
        except OSError as exc:
            raise ExportError(rename_error(exc, target)) from None
        foreign = foreign_entry(staging.old)
        if foreign is not None:  # changed since the check: put back, untouched
            try:
                os.rename(staging.old, place)
            except OSError:  # and the target taken meanwhile: keep it beside
                kept = staging.keep(staging.old)
                raise ExportError(f"{target}: changed while the export ran; what it held "
                                  f"is kept in {kept}") from None
            _refuse_foreign(place, target)
        try:
            os.rename(staging.new, place)
            return
        except OSError as exc:  # another writer's is there now: it won
            raise ExportError(rename_error(exc, target)) from None
    raise ExportError(f"{target}: other writers replace it at the same time; try again")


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
    slicing = "\n" + slicing_markdown(job.printer) if job.printer and "stl" in formats else ""
    (out / "report.md").write_text(verdict.to_markdown() + "\n" + job.bom.to_markdown()
                                   + slicing)
    write_preview(job.model, out / "preview.png", title=job.title, scene=job.scene)
    write_glb(job.model, out / "robot.glb")
    job.files.extend(["report.json", "report.md", "preview.png", "robot.glb"])
    for name, kind in REGISTRY.items():
        if name in formats:
            job.files.extend(kind.write(job))
    return sorted(set(job.files) | set(_written(out)))


def _written(out: Path) -> list[str]:
    """The files under ``out`` so far, relative paths."""
    return sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())


__all__ = ["ALWAYS_WRITTEN", "BUNDLE_FILES", "BUNDLE_FOLDERS", "FORMATS", "LINKS",
           "REGISTRY", "Bundle", "ExportError", "Format", "ModelError", "export_bundle",
           "foreign_entry", "mesh_files", "remove_bundle"]
