"""The cross-evaluation figure: each run's re-scored designs (``are rescore``) under each
controller that drove them, per method.

Under its own controller a method's designs show what its evolution found; under a
controller common to every method (homeokinesis, the paper's fixed controller, the
scripted explorer) the bodies are compared on one yardstick, which tells better bodies
from bodies only better driven.
"""

from __future__ import annotations

from collections.abc import Sequence
from textwrap import fill

import numpy as np
from matplotlib.figure import Figure

from are_evo.evolution import METHODS
from are_evo.report.data import RunData
from are_evo.report.groups import grouped, paired_groups
from are_evo.report.statistics import permutation_text
from are_evo.report.style import (
    ReportFigure,
    base_method,
    finite_median,
    format_number,
    method_label,
    methods_of,
    plain_text,
    strip_box,
)

CONTROLLER_ORDER = ("hk", "fixed", "fixed-are", "scripted")
"""The panels' order; a controller not named here comes after them, sorted."""


def rescored_means(runs: Sequence[RunData]) -> dict[str, dict[str, list[float]]]:
    """Each run's mean re-scored fitness (over all its re-evaluations under a controller),
    by controller and method.

    Args:
        runs: grouped runs (:func:`~are_evo.report.groups.grouped`).

    Returns:
        controller -> method -> one mean per run that has re-evaluations under it, in the
        runs' order.
    """
    means: dict[str, dict[str, list[float]]] = {}
    for run in runs:
        for summary in run.rescore_summaries():
            means.setdefault(summary.controller, {}).setdefault(run.method, []).append(
                summary.rescored)
    return means


def figure_cross_evaluation(runs: Sequence[RunData]) -> ReportFigure:
    """Each run's re-scored designs under each controller, a panel per controller, with
    the exact permutation test between MEHK and each MEFC arm on each panel.

    Args:
        runs: the runs (their re-evaluations are drawn).

    Returns:
        the figure (left out where no run has a re-evaluation).
    """
    name, title = "cross_evaluation", "Re-scored designs under each controller"
    runs = grouped(runs)
    means = rescored_means(runs)
    if not means:
        return ReportFigure(name, title, "Left out: no run has re-scored designs yet "
                            "(are rescore RUN).", None)
    controllers = sorted(means, key=lambda c: (CONTROLLER_ORDER.index(c)
                                               if c in CONTROLLER_ORDER else
                                               len(CONTROLLER_ORDER), c))
    methods = methods_of(runs)
    pairs, unpaired = paired_groups(runs)
    fig = Figure(figsize=(max(3.6 * len(controllers), 5.0), 4.2), dpi=100,
                 layout="constrained")
    axes = fig.subplots(1, len(controllers), squeeze=False, sharey=True)[0]
    parts = []
    for ax, controller in zip(axes, controllers, strict=True):
        groups = [np.array(means[controller].get(m, [])) for m in methods]
        strip_box(ax, groups, methods, methods)
        compared = [(groups[methods.index(a)], groups[methods.index(b)], a, b)
                    for a, b in pairs]
        tests = [f"{permutation_text(x, y)} ({method_label(a)} vs {method_label(b)})"
                 for x, y, a, b in compared if min(len(x), len(y)) >= 2]
        own = [method_label(m) for m in methods if METHODS.get(base_method(m)) == controller]
        heading = controller + (f" (own of {', '.join(own)})" if own else "")
        ax.set_title(plain_text("\n".join([heading, *(fill(t, 46) for t in tests)])),
                     fontsize=9)
        counts = ", ".join(f"{method_label(m)} n = {len(g)} median "
                           f"{format_number(finite_median(g.tolist()))}"
                           for m, g in zip(methods, groups, strict=True) if len(g))
        parts.append(f"{controller}: {counts}" + "".join(f"; {t}" for t in tests))
    axes[0].set_ylabel("mean re-scored exploration score")
    owns = ", ".join(f"{method_label(m)} {c}" for m, c in METHODS.items())
    caption = ("Each point is one run: the mean score of its re-scored designs (its fittest, "
               "each on fresh episode seeds; are rescore) under the panel's controller; "
               f"boxes show quartiles. A method's own controller: {owns}; homeokinesis (hk), "
               "the paper's fixed controller (fixed) and the scripted explorer drive any "
               "body, so under them the bodies are compared on one yardstick. Exact "
               "two-sided permutation tests of the means between MEHK and each MEFC arm, "
               "unadjusted, where both have two runs or more. " + "; ".join(parts) + "."
               + (f" Not tested: {unpaired}." if unpaired else ""))
    return ReportFigure(name, title, caption, fig)
