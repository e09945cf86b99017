"""A folder of runs at a glance (``are runs CAMPAIGN_DIR``): each run's evolution,
re-scorings, selection and training, as its files hold them.

Everything is read, never written (:meth:`~are_evo.evolution.RunDatabase.open` read-only),
so it works while ``are campaign`` or another driver goes on, and on an archive; it
imports neither the simulator nor the plotting libraries. The runs are those a
``campaign.json`` plans (also those not started yet) and every subdirectory holding a
``run.db``.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from are_evo.campaign import FILENAME as CAMPAIGN_FILENAME
from are_evo.campaign import stored_run_plan
from are_evo.downstream._selection import SELECTION_FILENAME, read_picks
from are_evo.downstream._train_database import FILENAME as TRAIN_FILENAME
from are_evo.downstream._train_database import TrainDatabase
from are_evo.evolution._database import FILENAME as RUN_FILENAME
from are_evo.evolution._database import RunDatabase
from are_evo.run_log import terminal_safe
from are_evo.run_status import driver_status, format_duration, local_time, time_left
from are_evo.sqlite_store import DatabaseError


@dataclass(frozen=True)
class CampaignRun:
    """Where one run of a folder stands.

    Attributes:
        name: its folder's name.
        evolution: ``not started``, ``running`` (a driver holds it), ``killed`` (it says
            running, but no driver holds it), ``interrupted``, ``finished``, or
            ``unreadable`` (see ``error``).
        counted: counted evaluations (None before the run starts).
        budget: its budget of counted evaluations (None before it starts).
        seconds_left: a running evolution's time to its budget after its last counted
            result, at its recent pace (:func:`~are_evo.run_status.time_left`; None when
            it is not running, is at its budget or has no pace yet).
        last_recorded: the Unix time of its last evaluation, re-evaluation or training
            generation (None without any).
        rescored: controller -> re-evaluations on fresh seeds, in controller order.
        picks: how many picks its selection made (two picks may be one design; None: no
            ``selection.json``).
        training: the training's status (``running``, ``killed``, ``done``, ``stopped``;
            None: no ``train.db``).
        jobs_done: its jobs ``done`` or ``failed``.
        jobs: its jobs.
        train_evaluations: the evaluations its jobs spent.
        error: why a file of the run cannot be read (``unreadable``; else empty).
    """

    name: str
    evolution: str
    counted: int | None = None
    budget: int | None = None
    seconds_left: float | None = None
    last_recorded: float | None = None
    rescored: tuple[tuple[str, int], ...] = ()
    picks: int | None = None
    training: str | None = None
    jobs_done: int = 0
    jobs: int = 0
    train_evaluations: int = 0
    error: str = ""


def campaign_run(run_dir: str | Path) -> CampaignRun:
    """Read where the run in ``run_dir`` stands.

    Args:
        run_dir: the run's directory (its ``run.db``, ``selection.json``, ``train.db``).

    Returns:
        the run's state; ``unreadable``, with the reason, where one of its files cannot
        be read (a corrupt database, a malformed selection).
    """
    run_dir = Path(run_dir)
    if not (run_dir / RUN_FILENAME).is_file():
        return CampaignRun(run_dir.name, "not started")
    try:
        with RunDatabase.open(run_dir / RUN_FILENAME, readonly=True) as database:
            summary, rescores = database.summary(), database.rescores()
            times = [summary.last_recorded, database.last_rescored()]
            evolution = driver_status(summary.info.status, database.path)
            left = time_left(database, summary.counted, summary.budget) \
                if evolution == "running" else None
            seconds_left = None if left is None else left.seconds
        picks = len(read_picks(run_dir)[0]) if (run_dir / SELECTION_FILENAME).is_file() \
            else None
        training: dict = {}
        if (run_dir / TRAIN_FILENAME).is_file():
            with TrainDatabase.open(run_dir / TRAIN_FILENAME, readonly=True) as database:
                jobs = database.jobs()
                training = {"training": driver_status(database.status(), database.path),
                            "jobs": len(jobs),
                            "jobs_done": sum(j.status in ("done", "failed") for j in jobs),
                            "train_evaluations": sum(j.evaluations for j in jobs)}
                times.append(database.last_recorded())
    except (DatabaseError, ValueError) as exc:
        return CampaignRun(run_dir.name, "unreadable", error=str(exc))
    return CampaignRun(run_dir.name, evolution, summary.counted, summary.budget, seconds_left,
                       max((t for t in times if t is not None), default=None),
                       tuple(sorted(Counter(r.controller for r in rescores).items())),
                       picks, **training)


def is_runs_folder(directory: str | Path) -> bool:
    """Whether ``directory`` is a folder of runs: it holds a ``campaign.json``, or a
    subdirectory holding a ``run.db`` (False where it cannot be listed)."""
    directory = Path(directory)
    try:
        return (directory / CAMPAIGN_FILENAME).is_file() or any(
            (p / RUN_FILENAME).is_file() for p in directory.iterdir())
    except OSError:
        return False


def campaign_runs(directory: str | Path) -> list[CampaignRun]:
    """Where every run of a folder stands: those its ``campaign.json`` plans, in its
    order, then any other subdirectory holding a ``run.db``, by name.

    Args:
        directory: the folder (:func:`is_runs_folder`).

    Returns:
        each run's state (:func:`campaign_run`).

    Raises:
        ValueError: ``directory`` is not a folder of runs, or its ``campaign.json``
            cannot be read (the message names it).
    """
    directory = Path(directory)
    if not is_runs_folder(directory):
        raise ValueError(f"{directory}: no {RUN_FILENAME} in its subdirectories, and no "
                         f"{CAMPAIGN_FILENAME}")
    names = [name for _, _, name in stored_run_plan(directory) or []]
    names += sorted(p.name for p in directory.iterdir()
                    if (p / RUN_FILENAME).is_file() and p.name not in names)
    return [campaign_run(directory / name) for name in names]


def campaign_status(directory: str | Path) -> str:
    """A folder of runs as text: a row per run (:func:`campaign_runs`) with its last
    activity in local time, a line per unreadable run, and the totals.

    Args:
        directory: the folder.

    Returns:
        the status, several lines (names and errors with their control characters
        escaped, :func:`~are_evo.run_log.terminal_safe`).

    Raises:
        ValueError: as :func:`campaign_runs`.
    """
    runs = campaign_runs(directory)
    rows = [("run", "evolution", "re-scored (episodes)", "picks", "training", "last")]
    for r in runs:
        evolution = r.evolution if r.counted is None else f"{r.counted}/{r.budget} {r.evolution}"
        if r.seconds_left is not None:
            evolution += f", {format_duration(r.seconds_left)} left"
        rows.append((
            r.name, evolution,
            " ".join(f"{c} {n}" for c, n in r.rescored) or "-",
            "-" if r.picks is None else str(r.picks),
            "-" if r.training is None else
            f"{r.jobs_done}/{r.jobs} jobs, {r.train_evaluations} evaluations, {r.training}",
            local_time(r.last_recorded, format="%m-%d %H:%M")))
    cells = [[terminal_safe(cell) for cell in row] for row in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(cells[0]))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip()
             for row in cells]
    lines += [terminal_safe(f"{r.name}: unreadable: {r.error}") for r in runs if r.error]
    counts = {"evolved": sum(r.evolution == "finished" for r in runs),
              "re-scored": sum(bool(r.rescored) for r in runs),
              "selected": sum(r.picks is not None for r in runs),
              "trained": sum(r.training == "done" for r in runs)}
    lines.append(f"{len(runs)} run{'' if len(runs) == 1 else 's'}: "
                 + ", ".join(f"{n} {stage}" for stage, n in counts.items()))
    return "\n".join(lines)
