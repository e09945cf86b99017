"""A run's evaluations as one flat table (:meth:`RunDatabase.evaluation_table
<are_evo.evolution.RunDatabase.evaluation_table>`), for pandas and spreadsheets: the rows,
their CSV and JSON forms, and how an episode summary becomes columns."""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from typing import Any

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
