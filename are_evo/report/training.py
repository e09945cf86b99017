"""The downstream figures: the trained robots' task scores per method (the paper's
Figure 5), against their number of components (its Figure 6) and against the
exploration score that evolution gave them, and the NCMA-ES learning curves.

Each takes the runs (their finished training jobs, :class:`~are_evo.report.data.JobData`)
and gives a :class:`~are_evo.report.style.ReportFigure`, left out with the reason where no
job is done. A job's robot is found among its run's evaluations by its
``evaluation_id``: its organ counts and its exploration score come from there.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from textwrap import fill

import numpy as np
from matplotlib.figure import Figure
from scipy import stats

from are_evo.downstream import DOWNSTREAM_TASKS
from are_evo.report.data import JobData, RunData
from are_evo.report.groups import grouped, paired_groups
from are_evo.report.statistics import brunner_munzel
from are_evo.report.style import (
    ReportFigure,
    finite_median,
    format_number,
    method_colour,
    method_label,
    method_tick,
    methods_of,
    plain_text,
    strip_offsets,
)

#: Fewest (robot, task) points of a method for a Spearman correlation in a caption.
MIN_CORRELATED = 3
#: Fewest points for the correlation's p-value (scipy's t approximation, too far off on
#: fewer: at three points a perfect order gets p = 0 where the exact p is 1/3).
MIN_CORRELATION_P = 10


def _left_out_training(runs: Sequence[RunData], name: str, title: str,
                       not_yet: str) -> ReportFigure:
    """A training figure left out: no run has a train.db, or (else) ``not_yet``."""
    reason = "no run has a train.db" if not any(r.jobs for r in runs) else not_yet
    return ReportFigure(name, title, f"Left out: {reason}.", None)


def _tasks_of(jobs: Iterable[JobData]) -> list[str]:
    present = {j.task for j in jobs}
    return [t for t in DOWNSTREAM_TASKS if t in present] + sorted(
        present - set(DOWNSTREAM_TASKS))


def figure_downstream(runs: Sequence[RunData]) -> ReportFigure:
    """Figure 5: downstream best scores per task as violins per method, with the
    Brunner-Munzel p-value between MEHK and each MEFC arm on each panel.

    Args:
        runs: the runs (their finished training jobs are drawn).

    Returns:
        the figure (left out when no training job is done).
    """
    name, title = "downstream", "Downstream best scores per task"
    runs = grouped(runs)
    jobs = _done_jobs(runs)
    if not jobs:
        return _left_out_training(runs, name, title, "no training job is done yet")
    tasks = _tasks_of(jobs)
    methods = methods_of(runs)
    fig = Figure(figsize=(max(3.8 * len(tasks), 5.0), 4), dpi=100, layout="constrained")
    axes = fig.subplots(1, len(tasks), squeeze=False)[0]
    parts = []
    for ax, task in zip(axes, tasks, strict=True):
        groups = [np.array([j.best_score for j in jobs if j.task == task and j.method == m])
                  for m in methods]
        for k, (m, g) in enumerate(zip(methods, groups, strict=True)):
            colour = method_colour(m, methods)
            if len(g) > 1 and np.ptp(g) > 0:
                body = ax.violinplot([g], positions=[k], showmedians=True, widths=0.7)
                for patch in body["bodies"]:
                    patch.set_facecolor(colour)
                    patch.set_alpha(0.5)
                for part in ("cbars", "cmins", "cmaxes", "cmedians"):
                    body[part].set_color(colour)
            ax.scatter(k + strip_offsets(len(g), 0.16), np.sort(g), s=14, color=colour, zorder=3)
        ax.set_xticks(range(len(methods)), [method_tick(m) for m in methods])
        ax.set_xlim(-0.6, len(methods) - 0.4)
        ax.set_ylabel("best score")
        pairs, unpaired = paired_groups(runs)
        texts = [brunner_munzel(groups[methods.index(a)], groups[methods.index(b)])[1]
                 + ("" if len(pairs) == 1 else f" ({method_label(a)} vs {method_label(b)})")
                 for a, b in pairs]
        text = "; ".join(texts) if texts else (
            f"n/a ({unpaired})" if unpaired
            else f"n/a (only {', '.join(method_label(m) for m in methods)})")
        lines = [fill(line, 56) for line in (texts or [text])]
        ax.set_title(plain_text("\n".join([task, "Brunner-Munzel", *lines])), fontsize=8)
        counts = ", ".join(f"{method_label(m)} n = {len(g)} median "
                           f"{format_number(finite_median(g.tolist()))}"
                           for m, g in zip(methods, groups, strict=True))
        parts.append(f"{task}: {counts}; {text}")
    unfinished = sum(1 for r in runs for j in r.jobs) - len(jobs)
    caption = ("The best task score each NCMA-ES job reached, one point per (robot, task) "
               "job; violins where a method has two or more distinct scores. Brunner-Munzel "
               "test between MEHK and each MEFC arm (two-sided). " + "; ".join(parts) + "."
               + (f" {unfinished} job(s) not done are left out." if unfinished else ""))
    return ReportFigure(name, title, caption, fig)


def figure_learning(runs: Sequence[RunData]) -> ReportFigure:
    """NCMA-ES learning curves (best so far against evaluations), per task, a
    line per job, coloured by method.

    Args:
        runs: the runs.

    Returns:
        the figure (left out when no job has a generation recorded).
    """
    name, title = "learning", "NCMA-ES learning curves"
    runs = grouped(runs)
    jobs = [j for r in runs for j in r.jobs if len(j.curve)]
    if not jobs:
        return _left_out_training(runs, name, title, "no training generation is recorded yet")
    tasks = _tasks_of(jobs)
    methods = methods_of(runs)
    fig = Figure(figsize=(3.6 * len(tasks), 3.6), dpi=100, layout="constrained")
    axes = fig.subplots(1, len(tasks), squeeze=False)[0]
    parts = []
    for ax, task in zip(axes, tasks, strict=True):
        for m in methods:
            mine = [j for j in jobs if j.task == task and j.method == m]
            for k, job in enumerate(mine):
                ax.plot(job.curve[:, 0], job.curve[:, 1], color=method_colour(m, methods),
                        lw=1.2, alpha=0.8, label=plain_text(method_label(m)) if k == 0 else None)
            if mine:
                final = finite_median(float(j.curve[-1, 1]) for j in mine)
                parts.append(f"{task} {method_label(m)}: {len(mine)} jobs, median final best "
                             f"{format_number(final)}")
        ax.set_title(plain_text(task))
        ax.set_xlabel("evaluations")
        ax.set_ylabel("best score so far")
        ax.legend(fontsize=8)
    caption = ("Best task score so far against the cumulative number of evaluations, one "
               "line per (robot, task) job, coloured by the method that evolved the robot. "
               + "; ".join(parts) + ".")
    return ReportFigure(name, title, caption, fig)


def _done_jobs(runs: Sequence[RunData]) -> list[JobData]:
    return [j for r in runs for j in r.jobs if j.status == "done" and j.best_score is not None]


def _job_points(runs: Sequence[RunData], axis: int
                ) -> list[tuple[JobData, float, tuple[float, float]]]:
    """Every done job with a finite score whose robot is among its run's evaluations with
    a known trait ``axis`` (0: the number of components, 1: the exploration score): the
    job, its best score and its robot's (number of components, exploration score);
    components are the organs (wheels, limbs, sensors, castors), the head not counted."""
    points = []
    for run in runs:
        ev = run.evaluations
        components = np.sum([ev.organs[c] for c in ev.organs], axis=0) if ev.organs \
            else np.full(len(ev), np.nan)
        for job in _done_jobs([run]):
            at = int(np.searchsorted(ev.ids, job.evaluation_id)) \
                if job.evaluation_id is not None else len(ev)
            if at == len(ev) or ev.ids[at] != job.evaluation_id:
                continue  # not among the run's counted evaluations
            traits = (float(components[at]), float(ev.fitness[at]))
            score = job.best_score
            if score is not None and np.isfinite(score) and np.isfinite(traits[axis]):
                points.append((job, score, traits))
    return points


def _spearman(x: Sequence[float], y: Sequence[float]) -> str:
    """Spearman's rank correlation as a caption says it, or why there is none."""
    if len(x) < MIN_CORRELATED:
        return f"(n = {len(x)}) too few for a correlation"
    if np.ptp(x) == 0 or np.ptp(y) == 0:
        return f"(n = {len(x)}) no correlation (a constant)"
    rho, p = stats.spearmanr(x, y)
    said = f"(n = {len(x)}) Spearman rho = {rho:.2f}"
    return said + (f" (p = {format_number(float(p), 2)})" if len(x) >= MIN_CORRELATION_P
                   else "")


def _scatter_by_task(runs: Sequence[RunData], *, name: str, title: str, axis: int,
                     trait: str, xlabel: str, what: str) -> ReportFigure:
    """A panel per task: each done job's best score against one trait of its robot
    (``axis`` 0: the number of components, 1: the exploration score), coloured by
    method, with Spearman's correlation per method and pooled in the caption."""
    runs = grouped(runs)
    points = _job_points(runs, axis)
    if not points:
        return _left_out_training(runs, name, title, "no training job is done yet" if not
                                  _done_jobs(runs) else "no done job's robot is among its "
                                  f"run's evaluations with a known {trait}")
    tasks = _tasks_of(j for j, _, _ in points)
    methods = methods_of(runs)
    fig = Figure(figsize=(3.6 * len(tasks), 3.6), dpi=100, layout="constrained")
    axes = fig.subplots(1, len(tasks), squeeze=False)[0]
    parts = []
    for ax, task in zip(axes, tasks, strict=True):
        mine = [(j.method, score, traits[axis]) for j, score, traits in points
                if j.task == task]
        said = []
        for k, m in enumerate(methods):
            x = np.array([t for method, _, t in mine if method == m])
            y = np.array([score for method, score, _ in mine if method == m])
            if not len(x):
                continue
            shift = (k - (len(methods) - 1) / 2) * 0.12 if axis == 0 else 0.0
            ax.scatter(x + shift, y, s=18, alpha=0.8, color=method_colour(m, methods),
                       edgecolors="white", linewidths=0.5, label=plain_text(method_label(m)))
            said.append(f"{method_label(m)} {_spearman(x.tolist(), y.tolist())}")
        said.append(f"pooled {_spearman([t for *_, t in mine], [s for _, s, _ in mine])}")
        parts.append(f"{task}: " + "; ".join(said))
        ax.set_title(plain_text(task))
        ax.set_xlabel(xlabel)
        ax.set_ylabel("best score")
        ax.legend(fontsize=8)
    caption = (f"The best task score each NCMA-ES job reached against {what}, one point "
               "per (robot, task) job, coloured by the method that evolved the robot; "
               "Spearman's rank correlation per method and pooled. " + ". ".join(parts)
               + ".")
    return ReportFigure(name, title, caption, fig)


def figure_components(runs: Sequence[RunData]) -> ReportFigure:
    """The paper's Figure 6: each trained robot's best task score against its number of
    components (organs), a panel per task.

    Args:
        runs: the runs (their finished training jobs are drawn).

    Returns:
        the figure (left out when no job is done).
    """
    return _scatter_by_task(runs, name="components",
                            title="Downstream best scores against the number of components",
                            axis=0, trait="number of components",
                            xlabel="components (organs)",
                            what="its robot's number of components (organs: wheels, limbs, "
                                 "sensors and castors; points of each method shifted "
                                 "apart)")


def figure_exploration_downstream(runs: Sequence[RunData]) -> ReportFigure:
    """Each trained robot's best task score against the exploration score evolution
    recorded for it, a panel per task: whether exploring well foretells learning well.

    Args:
        runs: the runs (their finished training jobs are drawn).

    Returns:
        the figure (left out when no job is done).
    """
    return _scatter_by_task(runs, name="exploration_downstream",
                            title="Downstream best scores against the exploration score",
                            axis=1, trait="exploration score",
                            xlabel="exploration score (recorded)",
                            what="the exploration score its robot was recorded with in "
                                 "evolution")
