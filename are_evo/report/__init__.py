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
* :mod:`are_evo.report.diversity`: the diversity of a run's bodies and Pareto front
  (:func:`run_diversity`, :class:`RunDiversity`) and its figure
  (:func:`figure_diversity`);
* :mod:`are_evo.report.statistics`: the tests (:func:`brunner_munzel`,
  :func:`permutation_test`, :func:`permutation_text`, :func:`holm`);
  :mod:`are_evo.report.rescored`: the cross-evaluation, each run's re-scored designs
  under each controller (:func:`rescored_means`, :func:`figure_cross_evaluation`);
  :mod:`are_evo.report.training`: the
  downstream figures (:func:`figure_downstream`, the paper's Figure 5;
  :func:`figure_components`, its Figure 6; :func:`figure_learning`;
  :func:`figure_exploration_downstream`);
* :mod:`are_evo.report.figures`: the paper's figures of evolution, :func:`method_summary`
  and :func:`report_figures`, every figure in order;
* :mod:`are_evo.report.page`: the files: :func:`save_figure` (PNG and SVG),
  :func:`save_figure_file` (one of them),
  :func:`render_index` (``index.html``, with each run's configuration and versions,
  ``configuration_table``) and :func:`write_report`.

Import these names from ``are_evo.report`` itself, which re-exports them (its
``__all__``, listed in ``__init__.pyi`` and imported on first use, ``lazy_loader``, so
that ``are report --help`` loads no matplotlib). ``format_number`` and ``format_duration``
of :mod:`are_evo.report.style`,
the functions of :mod:`are_evo.report.groups` and ``TIME_MEASURE`` of
:mod:`are_evo.report.figures` serve only the figures and the page, and ``run_method``,
``selection_from_document`` and ``missing_pick`` of :mod:`are_evo.report.data` only the
readers; they are not re-exported.
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
