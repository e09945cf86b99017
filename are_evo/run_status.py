"""A run's status as text, its evaluation table as files and its configuration as a TOML
file: what ``are runs`` prints and writes, for scripts too.

Everything here reads the run database only (:class:`~are_evo.evolution.RunDatabase`,
read-only is enough, also while a driver writes it), so it imports neither the simulator
nor, unless asked to draw the evolution curve (:func:`write_outputs`), the plotting
libraries.
"""

from __future__ import annotations

import datetime
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import NamedTuple, TextIO

import numpy as np

from are_evo.evolution._budget import budget_text
from are_evo.evolution._database import EvaluationTable, RunDatabase
from are_evo.evolution._rescore_summary import rescore_summary
from are_evo.run_log import terminal_safe
from are_evo.sqlite_store import driver_running

TABLE_FORMATS: dict[str, Callable[[EvaluationTable], str]] = {
    "csv": EvaluationTable.to_csv, "json": EvaluationTable.to_json}
"""The formats of a run's evaluation table (:func:`write_tables`): name -> its text."""


def format_duration(seconds: float) -> str:
    """Seconds as ``42 s``, ``3 min 05 s`` or ``2 h 07 min`` (rounded to the second)."""
    seconds = round(seconds)
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"


def local_time(unix_time: float | None, *, format: str = "%Y-%m-%d %H:%M:%S") -> str:
    """A Unix time as local time in ``format`` (a :meth:`~datetime.datetime.strftime`
    format; ``-`` for None)."""
    if unix_time is None:
        return "-"
    return datetime.datetime.fromtimestamp(unix_time).strftime(format)


def driver_status(stored: str, path: Path) -> str:
    """A database's stored status, ``killed`` where it says ``running`` and no driver
    holds the database at ``path``."""
    return "killed" if stored == "running" and not driver_running(path) else stored


#: How many of the fittest designs :func:`run_status` lists unless told.
TOP = 5

#: How many of a run's latest counted results its pace is measured over (:func:`time_left`).
PACE_WINDOW = 50

#: A gap between two results longer than this many times their median gap is a pause (the
#: run was stopped and resumed), which the pace leaves out.
PAUSE_FACTOR = 10.0

#: The fewest gaps between results that a pace is measured over (fewer cannot tell a
#: pause from the pace).
MIN_GAPS = 5


def recent_pace(times: Sequence[float]) -> float | None:
    """Results per second over ``times``, pauses left out.

    Args:
        times: Unix times of consecutive results, s, ascending.

    Returns:
        the results per second between them, over the gaps no longer than
        :data:`PAUSE_FACTOR` times their median gap (every gap where the median is 0);
        None with fewer than :data:`MIN_GAPS` gaps, or none of the times apart.
    """
    gaps = np.diff(np.asarray(times, dtype=float))
    if gaps.size < MIN_GAPS:
        return None
    median = float(np.median(gaps))
    kept = gaps[gaps <= PAUSE_FACTOR * median] if median > 0 else gaps
    total = float(kept.sum())
    return kept.size / total if total > 0 else None


class TimeLeft(NamedTuple):
    """What an evolution needs to reach its budget (:func:`time_left`)."""

    seconds: float
    """the time left, s, counted from ``since``"""
    since: float
    """the Unix time of the last counted result"""


def time_left(database: RunDatabase, counted: int, budget: int) -> TimeLeft | None:
    """The time an evolution needs after its last counted result to reach its budget, at
    its recent pace (its last :data:`PACE_WINDOW` counted results, :func:`recent_pace`).

    Args:
        database: the run's database.
        counted: its counted evaluations.
        budget: its budget of counted evaluations.

    Returns:
        the time left, from the last counted result; None at the budget, or without a
        pace yet.
    """
    if counted >= budget:
        return None
    times = database.counted_times(PACE_WINDOW)
    pace = recent_pace(times)
    return None if pace is None else TimeLeft((budget - counted) / pace, times[-1])


def _cell(value: object) -> object:
    """A table cell: ``-`` for a missing value."""
    return "-" if value is None else value


def run_status(database: RunDatabase, *, top: int = TOP) -> str:
    """A run's status as text: configuration, budget used, timings, the best designs.

    A run whose database says ``running`` while no driver holds it was stopped without
    finishing (killed), and the text says to resume it. Text from the database is shown
    with its control characters escaped (:func:`terminal_safe`).

    Args:
        database: the run's database (read-only is enough).
        top: how many of the best designs to list (0: none).

    Returns:
        the status, several lines.

    Raises:
        ValueError: ``top`` below 0.
        DatabaseError: a database that cannot be read.
    """
    if top < 0:
        raise ValueError(f"top must be 0 or more, got {top}")
    summary = database.summary()
    info, config = summary.info, summary.info.config
    status = driver_status(info.status, database.path)
    if status == "killed":
        status = "stopped without finishing (killed?): continue it with resume=True"
    counts = summary.by_status
    lines = [
        f"run:       {config['method']}, {budget_text(config['budget'], info.extensions)}, "
        f"population "
        f"{config['population']}, tournament {config['tournament']}, {config['duration']:g} s "
        f"episodes of {config['task']}, seed {info.seed}",
        f"status:    {status}; started {local_time(info.started)}, ended {local_time(info.ended)}; "
        f"last session: {info.executor}, {info.workers} worker(s)",
        "versions:  " + ", ".join(f"{k} {v}" for k, v in info.versions.items()),
        f"budget:    {summary.counted}/{config['budget']} counted evaluations; "
        f"{summary.evaluated} evaluated: "
        + ", ".join(f"{counts.get(s, 0)} {s}" for s in ("ok", "unstable", "failed",
                                                        "non-viable")),
    ]
    if summary.wall_time_median_s is not None:
        first, last = summary.first_recorded, summary.last_recorded
        span = (last - first) / 60.0
        rate = f", {summary.counted / span:.1f} counted per minute" if span > 0 else ""
        lines.append(f"timings:   evaluation wall time median {summary.wall_time_median_s:.2f} "
                     f"s, total {format_duration(summary.wall_time_total_s)}; first to last "
                     f"result {format_duration(last - first)}{rate}")
    left = time_left(database, summary.counted, summary.budget) \
        if status == "running" else None
    if left is not None:
        lines.append(f"left:      {summary.budget - summary.counted} counted evaluations, "
                     f"about {format_duration(left.seconds)} after the last counted result "
                     f"({local_time(left.since, format='%H:%M:%S')}), at the pace of the last "
                     f"{min(PACE_WINDOW, summary.counted)} (pauses left out)")
    rows = database.best(top, ok_only=False)
    if rows:
        lines.append(f"best {len(rows)}:")
        lines.append(f"  {'id':>6} {'parent':>6} {'fitness':>8} {'voxels':>6} {'wheels':>6} "
                     f"{'limbs':>5} {'sensors':>7} {'castors':>7}")
        for r in rows:
            lines.append(f"  {r.id:>6} {_cell(r.parent_id):>6} {r.fitness:>8.4f} "
                         f"{_cell(r.voxel_count):>6} {_cell(r.wheels):>6} "
                         f"{_cell(r.limbs):>5} {_cell(r.sensors):>7} {_cell(r.castors):>7}"
                         + ("" if r.status == "ok" else f"  ({r.status})"))
    lines += rescore_lines(database)
    return "\n".join(terminal_safe(line) for line in lines)


def rescore_lines(database: RunDatabase) -> list[str]:
    """The run's re-scorings (:func:`are_evo.evolution.rescore`) as lines of its status:
    per controller, the designs and episodes, and their mean recorded and re-scored
    fitness."""
    rows = database.rescores()
    recorded = {i: row.fitness for i, row in database.rows(r.evaluation_id for r in rows).items()}
    return [f"rescored:  {s.controller}: {s.designs} designs, {s.episodes} episodes on fresh "
            f"seeds, mean {s.rescored:.4f}"
            + ("" if s.recorded is None else f" (recorded {s.recorded:.4f})")
            for s in rescore_summary(rows, recorded)]


def write_tables(database: RunDatabase, files: Mapping[str, str | Path | None], *,
                 stream: TextIO | None = None,
                 on_write: Callable[[Path, int], None] | None = None) -> None:
    """Write a run's evaluation table (:meth:`RunDatabase.evaluation_table`: every
    evaluation, counted or not) in each format asked, each file atomically.

    Args:
        database: the run's database.
        files: format (a key of :data:`TABLE_FORMATS`) -> its file; None: ``stream``.
        stream: where a table without a file goes (default: standard output).
        on_write: called with each file written and the evaluations in it.

    Raises:
        ValueError: an unknown format.
        DatabaseError: a database that cannot be read.
    """
    unknown = sorted(set(files) - set(TABLE_FORMATS))
    if unknown:
        raise ValueError(f"files: unknown format {unknown[0]!r}; expected "
                         f"{' or '.join(TABLE_FORMATS)}")
    if not files:
        return
    from exports.files import write_text_atomic

    table = database.evaluation_table()
    for name, out in files.items():
        text = TABLE_FORMATS[name](table)
        if out is None:
            (stream or sys.stdout).write(text)
        else:
            written = write_text_atomic(out, text)
            if on_write is not None:
                on_write(written, len(table))


def run_config_toml(run_dir: str | Path) -> str:
    """A run's configuration (:func:`are_evo.evolution.run_config`: as stored, all of it) as a
    TOML file for ``are evolve NEW_DIR --config FILE``, which repeats the run. A run made
    before runs recorded their physics step has no ``timestep`` key (a new run takes
    today's step, and the file's comment says so).

    Raises:
        DatabaseError: no run database in ``run_dir``, or one that cannot be read.
    """
    from are_evo.config_file import config_toml
    from are_evo.evolution import run_config

    doc = run_config(run_dir).to_dict()
    comment = ("a run's configuration (are runs RUN --config): are evolve NEW_DIR --config "
               "FILE repeats the run")
    if doc["timestep"] is None:
        del doc["timestep"]
        comment += (" on today's physics (the run was made before runs recorded their "
                    "physics step)")
    return config_toml(doc, comment=comment)


#: The files :func:`check_outputs` checks: the evaluation tables (:data:`TABLE_FORMATS`)
#: and the run record (:func:`write_record`), which may go to standard output, and the
#: evolution curve (``plot``, a PNG or SVG file).
OUTPUT_NAMES = (*TABLE_FORMATS, "record", "plot")

#: What each of :data:`OUTPUT_NAMES` is, as ``are runs`` says it (the option ``--NAME
#: FILE`` of each, in this order): the file's form (its metavar) and the help sentence.
OUTPUT_HELP = {
    "plot": ("OUT.png", "also write the run's evolution curve (best so far and population "
                        "median fitness against counted evaluations, as in 'are report') "
                        "to this PNG (or .svg) file"),
    "csv": ("OUT.csv", "also write every evaluation, counted or not, as a CSV row (the "
                       "columns of docs/guide/reading-runs.md); - for standard output, "
                       "which then carries only the table"),
    "json": ("OUT.json", "also write every evaluation as an object of a JSON array (the "
                         "CSV's columns, the genome and the whole episode summary); - for "
                         "standard output"),
    "record": ("OUT.json", "also write the run's record: what 'are report' draws of it (its "
                           "configuration, versions, counted evaluations, the genomes of its "
                           "best design and picks, its selection) in a small JSON file to "
                           "keep instead of run.db; name it NAME.run.json for 'are report "
                           "DIR' to find it in DIR; - for standard output"),
}


def check_outputs(run_dir: str | Path, files: Mapping[str, str | Path | None]
                  ) -> dict[str, Path | None]:
    """Check, before any work, the files a run's tables and record go to.

    Args:
        run_dir: the run's directory (its ``run.db``).
        files: name (of :data:`OUTPUT_NAMES`) -> its file, ``-`` for standard output
            (not the plot's); a name whose file is None or empty is not asked for.

    Returns:
        name -> the file (None: standard output), for each name asked for.

    Raises:
        ValueError: more than one to standard output, a file that cannot be written, one
            of the run database's files, a record not named ``.json``, a plot not named
            ``.png`` or ``.svg`` or in no folder (the messages name the arguments:
            ``argument csv=OUT: ...``).
    """
    from are_evo.evolution._database import FILENAME
    from exports.files import check_output_file

    plot = _checked_plot(files.get("plot"))
    database = Path(run_dir) / FILENAME
    given = {name: files[name] for name in OUTPUT_NAMES if name != "plot" and files.get(name)}
    piped = [name for name, out in given.items() if out == "-"]
    if len(piped) > 1:
        raise ValueError(f"{', '.join(f'argument {name}=-' for name in piped)}: only one "
                         "table or record can go to standard output")
    outputs: dict[str, Path | None] = {}
    for name, out in given.items():
        try:
            outputs[name] = None if out is None or out == "-" else check_output_file(out)
        except ValueError as exc:
            raise ValueError(f"argument {name}: {exc}") from None
    for name, out in outputs.items():
        if out is not None and out.resolve().parent == database.resolve().parent \
                and out.name.startswith(database.name):
            raise ValueError(f"argument {name}={out}: is one of the run database's files; "
                             "choose another name")
    record = outputs.get("record")
    if record is not None and record.suffix.lower() != ".json":
        raise ValueError(f"argument record={record}: expected a .json file name (*.run.json "
                         "for 'are report CAMPAIGN_DIR' to find it)")
    return outputs if plot is None else {**outputs, "plot": plot}


def _checked_plot(out: str | Path | None) -> Path | None:
    """The evolution curve's file, checked (None: not asked for)."""
    from exports.files import check_output_file

    if not out:
        return None
    try:
        plot = check_output_file(out)
    except ValueError as exc:
        raise ValueError(f"argument plot: {exc}") from None
    if not plot.parent.is_dir():
        raise ValueError(f"argument plot={plot}: no such folder {plot.parent}")
    if plot.suffix.lower() not in (".png", ".svg"):
        raise ValueError(f"argument plot={plot}: expected a .png or .svg file name")
    return plot


def write_outputs(database: RunDatabase, run_dir: str | Path,
                  outputs: Mapping[str, Path | None], *, stream: TextIO | None = None,
                  on_write: Callable[[str], None] | None = None) -> None:
    """Write the files :func:`check_outputs` checked, in this order: the evaluation tables
    (:func:`write_tables`), the run record (:func:`write_record`), the evolution curve (as
    ``are report`` draws it).

    Args:
        database: the run's database, open.
        run_dir: the run's directory.
        outputs: what :func:`check_outputs` returned.
        stream: where a table or the record without a file goes (default: standard
            output).
        on_write: called with a line that says each file written
            (``wrote OUT.csv (12 evaluations)``).

    Raises:
        ValueError: a plot of a run without a counted evaluation yet (``argument
            plot=OUT: nothing to draw, ...``).
        ReportError: the run cannot be read for its record
            (:class:`are_evo.report.ReportError`).
        DatabaseError: a database that cannot be read.
    """
    say = on_write or (lambda line: None)
    write_tables(database, {k: out for k, out in outputs.items() if k in TABLE_FORMATS},
                 stream=stream, on_write=lambda out, rows: say(f"wrote {out} ({rows} evaluations)"))
    if "record" in outputs:
        written = write_record(run_dir, outputs["record"], stream=stream)
        if written is not None:
            say(f"wrote {written[0]} (run record: {written[1]} counted evaluations)")
    plot = outputs.get("plot")
    if plot is None:
        return
    from are_evo.report import RunData, figure_evolution, save_figure_file

    figure = figure_evolution([RunData.from_database(database, run_dir)])
    if figure.figure is None:
        raise ValueError(f"argument plot={plot}: nothing to draw, the run has no counted "
                         "evaluation yet")
    say(f"wrote {save_figure_file(figure.figure, plot)}")


def write_record(run_dir: str | Path, out: str | Path | None, *,
                 stream: TextIO | None = None) -> tuple[Path, int] | None:
    """Write a run's record (:func:`are_evo.report.write_run_record`, with the jobs of its
    ``train.db``).

    Args:
        run_dir: the run's directory.
        out: the record's file; None: ``stream``.
        stream: where a record without a file goes (default: standard output).

    Returns:
        the file written and its counted evaluations (None for ``stream``).

    Raises:
        ReportError: the run cannot be read (:class:`are_evo.report.ReportError`).
    """
    from are_evo.report import load_run, record_text, run_record, write_run_record

    run = load_run(run_dir)
    if out is None:
        (stream or sys.stdout).write(record_text(run_record(run)))
        return None
    return write_run_record(run, out), len(run.evaluations)
