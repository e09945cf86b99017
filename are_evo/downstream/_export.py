"""A run's selection for downstream training written, with each pick exported as a bundle:
what ``are select`` and a campaign's selection step do."""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from are_design import Catalogue, Printer, decode
from are_design.grid import DEFAULT_VOXEL_SIZE
from are_evo.bundle_folders import check_out, prune_stale
from are_evo.downstream._selection import (
    DEFAULT_K,
    SELECTION_FILENAME,
    Selection,
    select_run,
    write_selection,
)
from are_evo.evolution._database import FILENAME, RunDatabase
from are_evo.evolution._run import provenance
from exports.bundle import Bundle, export_bundle

PICK_FOLDER = re.compile(r"(fittest|middle|sparsest)_id[0-9]+")
"""The names of the bundle folders :func:`select_and_export` writes: ``<pick>_id<evaluation
id>``."""


@dataclass(frozen=True)
class SelectionExport:
    """What :func:`select_and_export` made.

    Attributes:
        selection: the run's selection.
        path: the ``selection.json`` written.
        bundles: pick name -> its bundle (empty without ``out``).
        removed: the pick folders of an earlier selection removed from ``out``.
    """

    selection: Selection
    path: Path
    bundles: dict[str, Bundle]
    removed: tuple[Path, ...] = ()


def select_and_export(run_dir: str | Path, out: str | Path | None = None, *,
                      threshold: float | None = None, k: int = DEFAULT_K,
                      printer: Printer | None = None, catalogue: Catalogue | None = None,
                      voxel_size: float = DEFAULT_VOXEL_SIZE, overwrite: bool = False,
                      on_select: Callable[[Selection, Path], None] | None = None,
                      on_export: Callable[[str, int, Bundle], None] | None = None
                      ) -> SelectionExport:
    """Select a run's designs for downstream training (:func:`are_evo.downstream.select_run`),
    write ``RUN_DIR/selection.json`` and, with ``out``, export each pick as a bundle
    ``out/<pick>_id<evaluation id>/``.

    The picks are decoded before anything is written, so bad decoding options leave
    nothing behind.

    Args:
        run_dir: the run directory (also while the run goes on).
        out: where the picks' bundles go; None exports nothing.
        threshold: the fitness to exceed (default: the run's method's).
        k: neighbours averaged in the sparsity.
        printer: the printer profile the bundles are checked for.
        catalogue: the components the genomes are decoded with.
        voxel_size: the voxel edge (m) the genomes are decoded with.
        overwrite: replace bundles in a non-empty ``out``; the pick folders of an earlier
            selection there (:data:`PICK_FOLDER`) that this one does not write are
            removed.
        on_select: called with (selection, path of ``selection.json``) once it is written.
        on_export: called with (pick name, evaluation id, bundle) after each bundle.

    Returns:
        the selection, its file, the bundles and the folders removed.

    Raises:
        ValueError: what :func:`~are_evo.downstream.select_run` refuses (no design above the
            threshold among them), a non-empty ``out`` without ``overwrite``, bad
            decoding options.
        DatabaseError: the run database cannot be read.
        OSError: ``selection.json`` cannot be written (``PATH: cannot write (why)``).
        exports.bundle.ExportError: a bundle cannot be written.
    """
    target = None if out is None else check_out(out, overwrite)
    selection = select_run(run_dir, threshold=threshold, k=k)
    designs = {}
    if target is not None:  # decoded before anything is written
        with RunDatabase.open(Path(run_dir) / FILENAME, readonly=True) as database:
            genomes = database.genomes(set(selection.picks.values()))
            info = database.run_info()
            rows = database.rows(selection.picks.values())
        designs = {i: (decode(genome, voxel_size=voxel_size, catalogue=catalogue), genome)
                   for i, genome in genomes.items()}
    try:
        path = write_selection(run_dir, selection)
    except OSError as exc:
        raise OSError(f"{Path(run_dir) / SELECTION_FILENAME}: cannot write ({exc})") from None
    if on_select is not None:
        on_select(selection, path)
    if target is None:
        return SelectionExport(selection, path, {})
    bundles = {}
    for name, i in selection.picks.items():
        design, genome = designs[i]
        bundles[name] = export_bundle(design, target / f"{name}_id{i}", genome=genome,
                                      catalogue=catalogue, printer=printer,
                                      overwrite=overwrite,
                                      evaluation=provenance(run_dir, info, rows[i]))
        if on_export is not None:
            on_export(name, i, bundles[name])
    removed = prune_stale(target, PICK_FOLDER, {b.directory.name for b in bundles.values()})
    return SelectionExport(selection, path, bundles, tuple(removed))
