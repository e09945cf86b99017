"""Names re-exported by are_evo.report, for type checkers; ``__init__.py`` loads them
lazily."""

from .data import (
    GALLERY_DEFAULT,
    JobData,
    ReportError,
    RunData,
    SelectionData,
    load_run,
)
from .diversity import RunDiversity, figure_diversity, run_diversity
from .evolution import CURVE_POINTS, EvolutionCurve, evolution_curve, figure_evolution
from .figures import (
    CHASSIS,
    KDE_POINTS,
    ORGANS,
    figure_chassis,
    figure_organs,
    figure_pareto,
    figure_time_and_score,
    method_summary,
    report_figures,
)
from .gallery import (
    GALLERY_PAGE,
    GalleryEntry,
    figure_gallery,
    gallery_entries,
    gallery_page,
)
from .page import render_index, save_figure, save_figure_file, write_report
from .record import (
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
from .rescored import figure_cross_evaluation, rescored_means
from .statistics import brunner_munzel, holm, permutation_test, permutation_text
from .style import ReportFigure, method_colour, methods_of
from .training import (
    figure_components,
    figure_downstream,
    figure_exploration_downstream,
    figure_learning,
)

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
    "RunDiversity",
    "SelectionData",
    "brunner_munzel",
    "evolution_curve",
    "figure_chassis",
    "figure_components",
    "figure_cross_evaluation",
    "figure_diversity",
    "figure_downstream",
    "figure_evolution",
    "figure_exploration_downstream",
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
    "permutation_text",
    "record_text",
    "render_index",
    "report_figures",
    "rescored_means",
    "run_diversity",
    "run_from_record",
    "run_record",
    "save_figure",
    "save_figure_file",
    "write_report",
    "write_run_record",
]
