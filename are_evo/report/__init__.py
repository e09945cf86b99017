"""The paper's figures and one HTML page, drawn from run databases or run records only.

:func:`load_runs` reads run directories (``run.db``, and beside it ``selection.json`` and
``train.db`` when they exist), run records (``*.run.json``: what to keep of a run in git
instead of its database, see :mod:`are_evo.report.record`) or campaign directories (their
run subdirectories and records) into :class:`RunData`; one function per figure turns the
runs into a :class:`ReportFigure` (a matplotlib figure and a caption with the numbers
behind it, or no figure and the reason why); :func:`write_report` writes every figure as
PNG and SVG and ``index.html``.

Computation time is the wall clock of a run as its database saw it: the last recorded
evaluation's time minus the run's start (so a pause between sessions counts); the summed
wall time of the evaluations (CPU time, whatever the workers) is given beside it.
In the SVG files, axes, lines and text are vectors; hexbins, large point clouds and the
rendered robots are embedded pictures (the files stay small for 10000-evaluation runs).

The package has one module per job, each importing only the ones before it:

* :mod:`are_evo.report.data`: reading a run directory (:class:`RunData`,
  :class:`SelectionData`, :class:`JobData`, :class:`ReportError`, :func:`load_run`);
* :mod:`are_evo.report.record`: run records (:func:`run_record`, :func:`record_text`,
  :func:`write_run_record`, :func:`load_run_record`, :func:`run_from_record`,
  :data:`RECORD_FORMAT`, :data:`RECORD_VERSION`, :data:`RECORD_SUFFIX`) and reading runs
  and campaigns from directories and records alike (:func:`find_runs`, :func:`load_runs`);
* :mod:`are_evo.report.groups`: which runs are pooled: the runs of one method at one
  setting (their configuration but for the seed), a group labelled by the keys that
  differ where the runs of a method differ (``mehk (duration 30 s, population 10)``),
  never pooled as replicates; the figures and the summary count groups;
* :mod:`are_evo.report.style`: what every figure shares: :class:`ReportFigure`, the
  methods' (groups') order and colours (:func:`methods_of`, :func:`method_colour`), times
  in the unit of their size (``format_duration``: ``8 s``, ``12.5 min``, ``40 h``);
* :mod:`are_evo.report.evolution`: the evolution curve of a run
  (:func:`evolution_curve`) and its figure; :mod:`are_evo.report.gallery`: the
  gallery's robots (:func:`gallery_entries`), its figure and its 3D page
  (:func:`gallery_page`, ``gallery.html``: offline, turned with the mouse);
* :mod:`are_evo.report.figures`: the paper's other figures, :func:`method_summary` and
  :func:`report_figures`, every figure in order; :mod:`are_evo.report.statistics`: the
  tests (:func:`brunner_munzel`, :func:`permutation_test`, :func:`holm`);
* :mod:`are_evo.report.page`: the files: :func:`save_figure` (PNG and SVG),
  :func:`save_figure_file` (one of them),
  :func:`render_index` (``index.html``, with each run's configuration and versions,
  ``configuration_table``) and :func:`write_report`.

Import these names from ``are_evo.report`` itself, which re-exports them (its
``__all__``). ``format_number`` and ``format_duration`` of :mod:`are_evo.report.style`,
the functions of :mod:`are_evo.report.groups` and ``TIME_MEASURE`` of
:mod:`are_evo.report.figures` serve only the figures and the page, and ``run_method``,
``selection_from_document`` and ``missing_pick`` of :mod:`are_evo.report.data` only the
readers; they are not re-exported.
"""

from __future__ import annotations

from are_evo.report.data import (
    JobData,
    ReportError,
    RunData,
    SelectionData,
    load_run,
)
from are_evo.report.evolution import CURVE_POINTS, EvolutionCurve, evolution_curve, figure_evolution
from are_evo.report.figures import (
    CHASSIS,
    KDE_POINTS,
    ORGANS,
    figure_chassis,
    figure_downstream,
    figure_learning,
    figure_organs,
    figure_pareto,
    figure_time_and_score,
    method_summary,
    report_figures,
)
from are_evo.report.gallery import (
    GALLERY_DEFAULT,
    GALLERY_PAGE,
    GalleryEntry,
    figure_gallery,
    gallery_entries,
    gallery_page,
)
from are_evo.report.page import render_index, save_figure, save_figure_file, write_report
from are_evo.report.record import (
    RECORD_FORMAT,
    RECORD_SUFFIX,
    RECORD_VERSION,
    find_runs,
    load_run_record,
    load_runs,
    record_text,
    run_from_record,
    run_record,
    write_run_record,
)
from are_evo.report.statistics import brunner_munzel, holm, permutation_test
from are_evo.report.style import ReportFigure, method_colour, methods_of

__all__ = [
    "CHASSIS",
    "CURVE_POINTS",
    "GALLERY_DEFAULT",
    "GALLERY_PAGE",
    "KDE_POINTS",
    "ORGANS",
    "RECORD_FORMAT",
    "RECORD_SUFFIX",
    "RECORD_VERSION",
    "EvolutionCurve",
    "GalleryEntry",
    "JobData",
    "ReportError",
    "ReportFigure",
    "RunData",
    "SelectionData",
    "brunner_munzel",
    "evolution_curve",
    "figure_chassis",
    "figure_downstream",
    "figure_evolution",
    "figure_gallery",
    "figure_learning",
    "figure_organs",
    "figure_pareto",
    "figure_time_and_score",
    "find_runs",
    "gallery_entries",
    "gallery_page",
    "holm",
    "load_run",
    "load_run_record",
    "load_runs",
    "method_colour",
    "method_summary",
    "methods_of",
    "permutation_test",
    "record_text",
    "render_index",
    "report_figures",
    "run_from_record",
    "run_record",
    "save_figure",
    "save_figure_file",
    "write_report",
    "write_run_record",
]
