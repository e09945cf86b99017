"""The gallery of the report: each run's best robot, then its picks, drawn
(:func:`gallery_entries`, :func:`figure_gallery`) and shown in 3D on a page of their own
(:func:`gallery_page`, ``gallery.html``: offline, the robots inline)."""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from are_design import Genome, build, decode
from are_evo.report.data import GALLERY_DEFAULT, RunData
from are_evo.report.groups import grouped
from are_evo.report.style import (
    ReportFigure,
    method_colour,
    methods_of,
    plain_text,
)
from exports.glb import glb_bytes
from exports.preview import draw_model
from exports.viewer import viewer_html

#: The file name of the gallery's 3D page in a report directory.
GALLERY_PAGE = "gallery.html"


@dataclass(frozen=True, eq=False)
class GalleryEntry:
    """A robot of the gallery.

    Attributes:
        run: the run's name.
        method: its method.
        evaluation_id: its evaluation in the run.
        labels: why it is shown (``best``, pick names).
        fitness: its exploration score.
        genome: its genome.
        downstream: task -> best downstream score, from the run's finished jobs.
    """

    run: str
    method: str
    evaluation_id: int
    labels: tuple[str, ...]
    fitness: float
    genome: Genome
    downstream: dict[str, float]


def gallery_entries(runs: Sequence[RunData], n: int) -> list[GalleryEntry]:
    """The robots of the gallery: the best design of every run, then the picks, at most n.

    Args:
        runs: the runs.
        n: the most robots to show.

    Returns:
        the entries (a design that is both best and a pick is shown once, with both names).
    """
    chosen: dict[tuple[int, int], list[str]] = {}
    for k, run in enumerate(runs):
        if run.best_id is not None:
            chosen[(k, run.best_id)] = ["best"]
    for k, run in enumerate(runs):
        for pick, i in (run.selection.picks.items() if run.selection else ()):
            chosen.setdefault((k, i), []).append(pick)
    entries = []
    for (k, i), labels in list(chosen.items())[:n]:
        run = runs[k]
        downstream: dict[str, float] = {}
        for job in run.jobs:
            if job.evaluation_id == i and job.best_score is not None and job.status == "done":
                downstream[job.task] = max(job.best_score, downstream.get(job.task, -math.inf))
        entries.append(GalleryEntry(run.name, run.method, i, tuple(labels),
                                    _fitness_of(run, i), run.genomes[i], downstream))
    return entries


def _fitness_of(run: RunData, evaluation_id: int) -> float:
    """The exploration score of a run's best design or of one of its picks."""
    where = np.flatnonzero(run.evaluations.ids == evaluation_id)
    if len(where):
        return float(run.evaluations.fitness[where[0]])
    selection = run.selection  # a pick: load_run checked it is among the selection's designs
    assert selection is not None
    return float(selection.fitness[np.flatnonzero(selection.ids == evaluation_id)[0]])


def figure_gallery(runs: Sequence[RunData], *, n: int = GALLERY_DEFAULT) -> ReportFigure:
    """Figure 7: rendered robots with their scores (see :func:`gallery_entries`).

    Args:
        runs: the runs.
        n: the most robots to draw.

    Returns:
        the figure (left out when n is 0 or no run has a scored design).

    Raises:
        ValueError: n below 0 (pass 0 to leave the gallery out).
    """
    name, title = "gallery", "Gallery of robots"
    if n < 0:
        raise ValueError(f"n must be at least 0 (0 leaves the gallery out), got {n}")
    if n == 0:
        return ReportFigure(name, title, "Left out: a gallery of 0 robots was asked for.",
                            None)
    runs = grouped(runs)  # the titles' colours are the groups'
    entries = gallery_entries(runs, n)
    if not entries:
        return ReportFigure(name, title, "Left out: no run has a scored design yet.", None)
    methods = methods_of(runs)
    cols = min(4, len(entries))
    rows = math.ceil(len(entries) / cols)
    fig = Figure(figsize=(3.2 * cols, 3.4 * rows), dpi=100, layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax, entry in zip(axes, entries, strict=False):
        draw_model(ax, build(decode(entry.genome)), width=320)  # a picture, in the SVG too
        scores = f"explore {entry.fitness:.3f}"
        if entry.downstream:
            scores += "\n" + ", ".join(f"{t} {s:.2f}" for t, s in entry.downstream.items())
        ax.set_title(plain_text(f"{entry.run} #{entry.evaluation_id} ({', '.join(entry.labels)})"
                           f"\n{scores}"), fontsize=8, color=method_colour(entry.method, methods))
    for ax in axes[len(entries):]:
        ax.set_visible(False)
    total = sum(r.best_id is not None for r in runs)
    caption = (f"{len(entries)} robots, decoded from their genomes (in run.db or the run "
               f"record) and drawn by the toolkit's preview renderer: the best design of each "
               f"run ({total} runs have one), then the selection's picks; titles give the "
               f"exploration score and, for trained robots, the best downstream score per task. "
               + "; ".join(f"{e.run} #{e.evaluation_id} {'/'.join(e.labels)} "
                           f"{e.fitness:.3f}" for e in entries) + ".")
    return ReportFigure(name, title, caption, fig)


def entry_label(entry: GalleryEntry) -> str:
    """How a gallery robot is named: ``RUN #ID (LABELS), explore SCORE``."""
    return (f"{entry.run} #{entry.evaluation_id} ({', '.join(entry.labels)}), explore "
            f"{entry.fitness:.3f}")


def gallery_page(runs: Sequence[RunData], *, n: int = GALLERY_DEFAULT) -> str | None:
    """The gallery's robots in an interactive 3D view (``gallery.html``).

    The robots are those of :func:`figure_gallery`, decoded from their genomes, each as
    its ``robot.glb`` (:func:`exports.glb.glb_bytes`) inline with the viewer's script
    (:func:`exports.viewer.viewer_html`): the page works from a file, offline; a list
    chooses the robot shown.

    Args:
        runs: the runs.
        n: the most robots to show.

    Returns:
        a self-contained HTML document, or None when there is no robot to show (n is 0
        or no run has a scored design).

    Raises:
        ValueError: n below 0.
    """
    if n < 0:
        raise ValueError(f"n must be at least 0 (0 leaves the gallery out), got {n}")
    entries = gallery_entries(grouped(runs), n) if n else []
    if not entries:
        return None
    robots = [(entry_label(e), glb_bytes(build(decode(e.genome)))) for e in entries]
    esc = html.escape
    return "\n".join([
        "<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
        "<title>ARE report: the gallery in 3D</title>",
        "<style>body { font-family: system-ui, sans-serif; margin: 2em auto; "
        "max-width: 760px; padding: 0 1em; color: #222; }</style>", "</head>", "<body>",
        "<h1>The gallery in 3D</h1>",
        f"<p>{len(entries)} robots of the report's gallery "
        '(<a href="index.html#gallery">index.html</a>), decoded from their genomes, at '
        "rest: the best design of each run, then the selection's picks, coloured by part as "
        "in the previews.</p>",
        viewer_html(robots, element_id="gallery-view"),
        "<ul>" + "".join(f"<li>{esc(label)}</li>" for label, _ in robots) + "</ul>",
        "</body>", "</html>", ""])
