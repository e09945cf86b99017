"""A run's evaluations as one flat table (:meth:`RunDatabase.evaluation_table
<are_evo.evolution.RunDatabase.evaluation_table>`), for pandas and spreadsheets: the rows,
their CSV and JSON forms, and how an episode summary becomes columns; a run's counted
evaluations as aligned arrays (:class:`Evaluations`)."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from exports.files import spreadsheet_cell

#: The axis names of the flat table's point columns (``extents.x``...).
AXES = ("x", "y", "z")


@dataclass(frozen=True, eq=False)
class EvaluationTable:
    """A run's evaluations as one flat table, for pandas and spreadsheets
    (:meth:`RunDatabase.evaluation_table`, ``are runs RUN --csv/--json``).

    Attributes:
        columns: the column names, in order.
        rows: one per evaluation, in id order: column -> value (None where empty; the
            ``descriptor`` a list of [flat index, code] pairs).
        genomes: each row's genome document (:meth:`are_design.Genome.to_json`, decoded).
        summaries: each row's whole episode summary.
    """

    columns: tuple[str, ...]
    rows: tuple[dict[str, Any], ...]
    genomes: tuple[dict[str, Any], ...]
    summaries: tuple[dict[str, Any], ...]

    def __len__(self) -> int:
        return len(self.rows)

    def to_csv(self) -> str:
        """The table as CSV: a header line of the column names, then one line per row;
        an empty field for None, ``True``/``False`` for ``counted``, the descriptor as
        JSON text; no genome, no whole summary. A text that a spreadsheet would read as a
        formula (``=...``, ``@...``: from a crafted database) gets a leading ``'``
        (:func:`exports.files.spreadsheet_cell`)."""
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow([spreadsheet_cell(name) for name in self.columns])
        for row in self.rows:
            writer.writerow([spreadsheet_cell("" if value is None else json.dumps(value)
                                              if name == "descriptor" else value)
                             for name, value in row.items()])
        return out.getvalue()

    def to_json(self) -> str:
        """The table as a JSON array of one object per row (one per line): the columns,
        then ``genome`` (the genome document) and ``summary`` (the whole episode summary,
        also the entries no column holds, such as the explored grid)."""
        rows = (json.dumps({**row, "genome": genome, "summary": summary})
                for row, genome, summary in zip(self.rows, self.genomes, self.summaries,
                                                 strict=True))
        return "[\n" + ",\n".join(rows) + "\n]\n"


def summary_columns(summary: dict[str, Any]) -> dict[str, Any]:
    """The flat table's columns of one episode summary: ``summary.KEY`` for a number,
    text or boolean, ``summary.KEY.x``, ``.y`` (, ``.z``) for a point (2 or 3 numbers)."""
    columns: dict[str, Any] = {}
    for key, value in summary.items():
        if isinstance(value, str | int | float):
            columns[f"summary.{key}"] = value
        elif (isinstance(value, list) and len(value) in (2, 3)
              and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)):
            columns |= {f"summary.{key}.{axis}": v for axis, v in zip(AXES, value, strict=False)}
    return columns


@dataclass(frozen=True, eq=False)
class Evaluations:
    """A run's counted evaluations that have a score, as aligned arrays in id order.

    Attributes:
        ids: evaluation ids, (n,) int64.
        fitness: exploration scores, (n,).
        ok: whether the episode's status was ``ok`` (else unstable or failed), (n,) bool.
        wall_time_s: each evaluation's wall time, s, (n,).
        voxel_count: voxels of the chassis, (n,) (NaN where unknown).
        extents: chassis extents x, y, z, m, (n, 3) (NaN where unknown).
        organs: organ count column (``wheels``, ``limbs``, ``sensors``, ``castors``) ->
            counts, (n,) (NaN where unknown).
    """

    ids: np.ndarray
    fitness: np.ndarray
    ok: np.ndarray
    wall_time_s: np.ndarray
    voxel_count: np.ndarray
    extents: np.ndarray
    organs: dict[str, np.ndarray]

    def __len__(self) -> int:
        return len(self.ids)

    @classmethod
    def concatenate(cls, parts: Sequence[Evaluations]) -> Evaluations:
        """The evaluations of several runs, one after the other (ids repeat across runs).

        Raises:
            ValueError: no parts, or parts with other organ columns.
        """
        if not parts:
            raise ValueError("pass at least one Evaluations to concatenate")
        if any(p.organs.keys() != parts[0].organs.keys() for p in parts):
            raise ValueError("the parts have other organ columns; concatenate runs of one "
                             "kind of record")
        arrays = {f.name: np.concatenate([getattr(p, f.name) for p in parts])
                  for f in fields(cls) if f.name != "organs"}
        return cls(**arrays, organs={k: np.concatenate([p.organs[k] for p in parts])
                                     for k in parts[0].organs})
