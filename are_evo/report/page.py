"""The report's files: every figure as PNG and SVG, and ``index.html``.

:func:`save_figure` writes one figure as PNG and SVG, :func:`save_figure_file` as one
file, atomically and reproducibly; :func:`render_index`
makes the page (the summary per method, or per group where the runs of a method differ in
their setting, and per run, each run's configuration and versions
(:func:`configuration_table`), then every figure with its caption);
:func:`write_report` draws every figure of :func:`are_evo.report.figures.report_figures`
and writes them, ``index.html`` and the gallery's 3D view (``gallery.html``,
:func:`are_evo.report.gallery.gallery_page`) into a directory.
"""

from __future__ import annotations

import html
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure

from are_evo.downstream._selection import SELECTION_FILENAME
from are_evo.downstream._train_database import FILENAME as TRAIN_FILENAME
from are_evo.report.data import RunData
from are_evo.report.figures import TIME_MEASURE, method_summary, report_figures
from are_evo.report.gallery import GALLERY_DEFAULT, GALLERY_PAGE, gallery_page
from are_evo.report.groups import (
    differing_keys,
    group_labels,
    natural_key,
    setting_of,
    value_text,
)
from are_evo.report.style import ReportFigure, format_duration, format_number
from exports.files import atomic_write, write_text_atomic

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: The configuration's keys in the order of the configuration table (others follow).
_CONFIG_ORDER = ("seed", "duration", "population", "budget", "tournament", "task", "profile",
                 "timestep")
#: The versions' keys in the order of the configuration table (others follow).
_VERSION_ORDER = ("are-toolkit", "are-toolkit commit", "mujoco", "numpy", "python")


_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1100px;
       color: #222; line-height: 1.45; padding: 0 1em; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; margin-top: 2em; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.7em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
th { background: #f0f0f0; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.92em; color: #333; }
.missing { color: #8a4b00; font-style: italic; }
.warning { color: #8a4b00; font-weight: bold; }
"""


def _time(hours: float | None) -> str:
    """A time given in hours, in the unit of its size (``8 s``, ``12.5 min``, ``40 h``)."""
    return html.escape(format_duration(None if hours is None else hours * 3600))


def _cell(value: Any, digits: int = 3) -> str:
    if isinstance(value, float):
        return format_number(value, digits)
    return html.escape("-" if value is None else str(value))


def rescore_table(runs: Sequence[RunData]) -> list[dict[str, Any]]:
    """One row per run and controller of their re-evaluations: ``run``, ``method``,
    ``controller``, ``designs``, ``episodes``, ``recorded`` (the designs' mean recorded
    fitness) and ``rescored`` (the mean of the re-evaluations), as
    :meth:`RunData.rescore_summaries` gives them."""
    return [{"run": run.name, "method": run.method, **asdict(summary)}
            for run in runs for summary in run.rescore_summaries()]


def _ordered(keys: set[str], first: Sequence[str]) -> list[str]:
    return [k for k in first if k in keys] + sorted(keys - set(first))


def configuration_table(runs: Sequence[RunData]) -> tuple[list[str], list[list[str]]]:
    """Each run's configuration and versions, one row per run: ``run``, ``group`` (its
    group's label, :func:`are_evo.report.groups.group_labels`), ``method``, then every
    configuration key of any run (the seed, then what decides what a run measures:
    duration, population, budget, ...) and every version of any run (the toolkit, its git
    commit, mujoco, numpy, python, ...); ``-`` where a run has none.

    Args:
        runs: the runs.

    Returns:
        the column names (version columns named as the runs' databases name them) and
        the rows' texts.
    """
    config_keys = _ordered({k for r in runs for k in r.config if k != "method"}, _CONFIG_ORDER)
    version_keys = _ordered({k for r in runs for k in r.versions}, _VERSION_ORDER)
    rows = []
    for run, group in zip(runs, group_labels(runs), strict=True):
        rows.append([run.name, group, run.method]
                    + [value_text(k, run.config[k]) if k in run.config else "-"
                       for k in config_keys]
                    + [run.versions.get(k, "-") for k in version_keys])
    return ["run", "group", "method", *config_keys, *version_keys], rows


def pooling_notes(runs: Sequence[RunData]) -> list[str]:
    """A sentence per method whose runs differ in their setting: which keys differ, with
    their values, and that each setting is reported as a group of its own."""
    notes = []
    labels = group_labels(runs)
    for method in dict.fromkeys(r.method for r in runs):
        mine = [r for r in runs if r.method == method]
        keys = differing_keys(mine)
        if not keys:
            continue
        values = "; ".join(
            f"{k} " + ", ".join(sorted({value_text(k, setting_of(r).get(k)) for r in mine},
                                       key=natural_key)) for k in keys)
        groups = sorted({g for r, g in zip(runs, labels, strict=True) if r.method == method},
                        key=natural_key)
        notes.append(f"The {len(mine)} {method} runs differ in their setting ({values}): "
                     f"they are not pooled as replicates; each setting is a group of its own "
                     f"({', '.join(groups)}) in the summary and the figures.")
    return notes


def render_index(runs: Sequence[RunData], figures: Sequence[ReportFigure], *,
                 gallery_3d: str | None = None) -> str:
    """The report page: the summary per method (or group) and per run, each run's
    configuration and versions, then every figure.

    Args:
        runs: the runs.
        figures: the figures (drawn ones are shown as ``NAME.png`` linking ``NAME.svg``).
        gallery_3d: the relative link of the gallery's 3D page, given in the gallery's
            section when drawn (none when None).

    Returns:
        a self-contained HTML document (inline CSS, relative links only).
    """
    e = html.escape
    out = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
           "<title>ARE report</title>", f"<style>{_CSS}</style>", "</head>", "<body>",
           "<h1>ARE report: morpho-evolution and downstream training</h1>",
           f"<p>{len(runs)} run(s), drawn from their databases only (run.db, or its run "
           f"record, and {SELECTION_FILENAME} and {TRAIN_FILENAME} where present). "
           f"{e(TIME_MEASURE)}; "
           "CPU time = the summed wall time of the counted evaluations.</p>",
           "<h2>Summary per method</h2>"]
    out += [f'<p class="warning">{e(note)}</p>' for note in pooling_notes(runs)]
    out += ["<table>",
            "<tr><th>method</th><th>replicates</th><th>evaluations (recorded)</th>"
            "<th>counted, scored</th><th>median best exploration score</th>"
            "<th>median wall time</th><th>median CPU time</th></tr>"]
    for row in method_summary(runs):
        out.append("<tr>" + "".join(f"<td>{_cell(row[k])}</td>" for k in (
            "method", "replicates", "evaluated", "counted", "median_best")) + "".join(
            f"<td>{_time(row[k])}</td>" for k in ("median_hours", "median_cpu_hours"))
            + "</tr>")
    out += ["</table>", "<h2>Runs</h2>", "<table>",
            "<tr><th>run</th><th>method</th><th>status</th><th>budget</th>"
            "<th>counted, scored</th><th>best score</th><th>wall time</th>"
            "<th>selection</th><th>training jobs (done)</th></tr>"]
    for run in runs:
        done = sum(j.status == "done" for j in run.jobs)
        cells = [run.name, run.method, run.status, run.config.get("budget"),
                 len(run.evaluations), run.best_score]
        out.append("<tr>" + "".join(f"<td>{_cell(c)}</td>" for c in cells)
                   + f"<td>{_time(run.hours)}</td>" + "".join(
                       f"<td>{_cell(c)}</td>" for c in (
                           run.selection.source if run.selection else "none",
                           f"{len(run.jobs)} ({done})")) + "</tr>")
    out.append("</table>")
    columns, rows = configuration_table(runs)
    out += ["<h2>Configuration and versions</h2>",
            "<p>Each run's stored configuration (the seed tells replicates apart, the "
            "other keys decide what a run measures: runs of one method are pooled only "
            "where they all agree) and the versions of the session that created it.</p>",
            '<table class="configuration">',
            "<tr>" + "".join(f"<th>{e(c)}</th>" for c in columns) + "</tr>"]
    out += ["<tr>" + "".join(f"<td>{e(c)}</td>" for c in row) + "</tr>" for row in rows]
    out.append("</table>")
    rescored = rescore_table(runs)
    if rescored:
        out += ["<h2>Re-scored designs</h2>",
                "<p>Each run's fittest designs evaluated again on fresh episode seeds "
                "(<code>are rescore</code>): their recorded fitness and the mean of their "
                "re-evaluations.</p>", "<table>",
                "<tr><th>run</th><th>method</th><th>controller</th><th>designs</th>"
                "<th>episodes</th><th>mean recorded fitness</th><th>mean re-scored</th></tr>"]
        for row in rescored:
            out.append("<tr>" + "".join(f"<td>{_cell(row[k])}</td>" for k in (
                "run", "method", "controller", "designs", "episodes", "recorded",
                "rescored")) + "</tr>")
        out.append("</table>")
    for k, fig in enumerate(figures, 1):
        out.append(f'<section id="{e(fig.name)}">')
        out.append(f"<h2>{k}. {e(fig.title)}</h2>")
        if fig.figure is None:
            out.append(f'<p class="missing">{e(fig.caption)}</p>')
        else:
            png, svg = e(f"{fig.name}.png"), e(f"{fig.name}.svg")
            out += ["<figure>", f'<a href="{svg}"><img src="{png}" alt="{e(fig.title)}"></a>',
                    f'<figcaption>{e(fig.caption)} <a href="{svg}">SVG</a></figcaption>',
                    "</figure>"]
            if fig.name == "gallery" and gallery_3d is not None:
                out.append(f'<p><a href="{e(gallery_3d)}">These robots in 3D</a>: turn each '
                           "with the mouse (works offline).</p>")
        out.append("</section>")
    out += ["</body>", "</html>", ""]
    return "\n".join(out)


def _check_png(path: Path) -> None:
    with path.open("rb") as f:
        if f.read(8) != _PNG_SIGNATURE:
            raise ValueError(f"{path}: not a PNG")


def _check_svg(path: Path) -> None:
    if b"<svg" not in path.read_bytes()[:4096]:
        raise ValueError(f"{path}: not an SVG")


def save_figure_file(figure: Figure, path: str | Path) -> Path:
    """Write a figure as one PNG or SVG file (by the suffix), atomically and reproducibly
    (no date or software in the file, fixed SVG element ids).

    Args:
        figure: the figure.
        path: the file, ending in ``.png`` or ``.svg`` (any case).

    Returns:
        the path written.

    Raises:
        ValueError: another suffix.
    """
    path = Path(path)
    kind = path.suffix.lower().lstrip(".")
    if kind not in ("png", "svg"):
        raise ValueError(f"{path}: expected a .png or .svg file name, got "
                         f"{path.suffix or 'no suffix'}")
    with mpl.rc_context({"svg.hashsalt": "are-report"}):
        if kind == "png":
            return atomic_write(path, lambda t: figure.savefig(
                t, format="png", dpi=100, metadata={"Software": None}), _check_png)
        return atomic_write(path, lambda t: figure.savefig(
            t, format="svg", metadata={"Date": None}), _check_svg)


def save_figure(figure: Figure, stem: str | Path) -> list[Path]:
    """Write a figure as ``STEM.png`` and ``STEM.svg`` (see :func:`save_figure_file`).

    Args:
        figure: the figure.
        stem: the path without suffix.

    Returns:
        the two paths written.
    """
    stem = Path(stem)
    return [save_figure_file(figure, stem.with_suffix(".png")),
            save_figure_file(figure, stem.with_suffix(".svg"))]


def write_report(runs: Sequence[RunData], out: str | Path, *, gallery: int = GALLERY_DEFAULT,
                 rng: np.random.Generator,
                 on_write: Callable[[Path], None] | None = None) -> list[Path]:
    """Draw every figure and write them, the gallery's 3D page (:data:`GALLERY_PAGE`,
    when the gallery has robots) and ``index.html`` into ``out``.

    Args:
        runs: the runs (:func:`load_runs`).
        out: the output directory (created; files of the same names are replaced).
        gallery: the most robots in the gallery (0: none).
        rng: the random source of the KDE subsamples (same seed, same files).
        on_write: called with each path once written (progress).

    Returns:
        the paths written, ``index.html`` last.

    Raises:
        ValueError: no runs, or a gallery size below 0.
    """
    if not runs:
        raise ValueError("no runs to report on; pass at least one run (load_runs)")
    if gallery < 0:
        raise ValueError(f"gallery must be at least 0 (0 leaves it out), got {gallery}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    figures = []
    for fig in report_figures(runs, gallery=gallery, rng=rng):
        figures.append(fig)
        if fig.figure is not None:
            for path in save_figure(fig.figure, out / fig.name):
                written.append(path)
                if on_write:
                    on_write(path)
    drawn = any(fig.name == "gallery" and fig.figure is not None for fig in figures)
    page = gallery_page(runs, n=gallery) if drawn else None
    if page is not None:
        written.append(write_text_atomic(out / GALLERY_PAGE, page))
        if on_write:
            on_write(written[-1])
    index = write_text_atomic(out / "index.html", render_index(
        runs, figures, gallery_3d=None if page is None else GALLERY_PAGE))
    written.append(index)
    if on_write:
        on_write(index)
    return written
