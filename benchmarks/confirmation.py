"""The confirmation campaign (``docs/confirmation.md``, its protocol): its runs, resumably.

Run: ``python benchmarks/confirmation.py --runs /work/runs/confirmation``, again after any
interruption. Each run (``RUNS/<arm>-<seed>``) goes through its stages, each a command of
the toolkit that continues where it stopped:

1. ``evolve``: ``are evolve`` with the protocol's settings (campaign_1200's: 500 counted
   evaluations of 1200 s, a population of 100, tournament 4; ``--resume`` once its
   directory exists), one worker;
2. ``rescore:own``, ``rescore:hk``, ``rescore:fixed``, ``rescore:scripted``: ``are rescore
   RUN --top 5 --seeds 5 --controller C`` (the primary endpoint under its own controller,
   then the cross-evaluation);
3. ``select``: ``are select RUN`` (the paper's selection at the method's threshold; a run
   with no design above it has no downstream endpoint, and its training is skipped);
4. ``train``: ``are train RUN --task all --budget 500 --population 20 --seed SEED`` (ARE's
   stop rules, the run's seed as the training's; ``--resume`` once ``train.db`` exists),
   one worker.

Stages 1 and 2 of every run come first (the exploration family is read from them), in
replicate-major order (``mehk-06``, ``mefc-06``, ``mefc-are-06``, ``mehk-07``...), a run's
re-scorings before the next run's evolution; then stages 3 and 4, in the same order.
``--parallel`` commands go at a time, never two of one run, at the lowest CPU priority
(``nice``), so that the machine stays usable. The stages done are kept in
``RUNS/confirmation-state.json`` (written atomically after each); after every stage the
run's record (``are runs RUN --record``, with its re-scorings and training jobs) is
written to ``--records`` (default ``docs/confirmation/runs``), the part to commit; the
databases stay in ``--runs``. Progress: each run's ``RUNS/<name>.log`` (the output of its
commands) and ``RUNS/confirmation.log`` (one line per start and finish).

``python benchmarks/confirmation.py --reading`` prints, from the records in ``--records``,
the protocol's exploration endpoints per run (P: the mean of the re-scored top five under
the run's own controller, 5 fresh seeds each; S: the final population median), the four
tests of the exploration family (exact permutation, Holm), the downstream endpoints (D per
task: the mean over a run's picks of each job's best task score) and the eight tests of
the downstream family, with the Brunner-Munzel test over the picks beside them, the
protocol's reading of H1 and H2 against each MEFC arm (H1: P's verdict; H2: confirmed
where D is confirmed on all four tasks), then what
is measured but decides nothing: the cross-evaluation (the top five under homeokinesis,
the paper's fixed controller and the scripted explorer) and the diversity of the final
populations. A run not yet re-scored has no P (``-``), one not yet trained no D.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from campaign_1200 import evolve_command

from exports.files import write_text_atomic

ARMS = ("mehk", "mefc", "mefc-are")
MEFC_ARMS = ARMS[1:]
SEEDS = tuple(range(6, 16))
RECORDS = Path(__file__).resolve().parent.parent / "docs" / "confirmation" / "runs"
TOP, SEEDS_PER_DESIGN = 5, 5
CROSS = ("hk", "fixed", "scripted")


def rescored_mean(run, controller: str) -> float | None:
    """The mean of a run's top five designs' re-evaluations under ``controller`` (5 seeds
    each), None until all 25 are in."""
    ev = run.evaluations
    ok = np.flatnonzero(ev.ok)
    top = ok[np.lexsort((ev.ids[ok], -ev.fitness[ok]))][:TOP]
    wanted = set(ev.ids[top].tolist())
    scores = [r.fitness for r in run.rescores if r.controller == controller
              and r.evaluation_id in wanted and r.seed_index < SEEDS_PER_DESIGN]
    return float(np.mean(scores)) if len(scores) == TOP * SEEDS_PER_DESIGN else None


def downstream_means(run) -> dict[str, float]:
    """D per task: the mean over the run's picks of each job's best task score, for the
    tasks whose jobs are all done."""
    means = {}
    for task in sorted({j.task for j in run.jobs}):
        jobs = [j for j in run.jobs if j.task == task]
        if all(j.status == "done" and j.best_score is not None for j in jobs):
            means[task] = float(np.mean([j.best_score for j in jobs]))
    return means


def diversity(run) -> dict[str, float]:
    """A run's diversity measures (the protocol's, not confirmatory;
    :func:`are_evo.report.run_diversity`) as the reading prints them: the Shannon entropy
    (bits) of the organ combinations of its final population, the mean sparsity of its
    selection's Pareto front, the median and interquartile range of the voxel counts and
    the mean extents (m) of the final population."""
    from are_evo.report import run_diversity

    measured = run_diversity(run)
    front = measured.front_sparsity
    return {"entropy": measured.organ_entropy,
            "front sparsity": float(np.mean(front)) if front else float("nan"),
            "voxels": measured.voxel_median, "voxel IQR": measured.voxel_iqr,
            **{f"extent {axis}": value
               for axis, value in zip("xyz", measured.extents_mean, strict=True)}}


#: The paper's statements on diversity: (statement, the measure of :func:`diversity` that
#: reads it, whether MEHK's is the larger where it holds).
STATEMENTS = (("MEHK more diverse in components", "entropy", True),
              ("MEFC more diverse in chassis", "voxel IQR", False))


def statements(measures: dict[str, list[dict[str, float]]]) -> list[str]:
    """The paper's diversity statements set against the medians over runs of their
    measures, against each MEFC arm (descriptive: no test).

    Args:
        measures: arm -> each run's :func:`diversity`.
    """
    lines = []
    for statement, key, mehk_larger in STATEMENTS:
        medians = {arm: float(np.nanmedian([m[key] for m in runs]))
                   for arm, runs in measures.items() if runs}
        if "mehk" not in medians:
            continue
        verdicts = []
        for arm in (a for a in MEFC_ARMS if a in medians):
            lead = np.sign(medians["mehk"] - medians[arm]) * (1 if mehk_larger else -1)
            verdicts.append(f"{('not so', 'even', 'holds')[int(lead) + 1]} against {arm}")
        lines.append(f"  the paper's '{statement}' ({key}, medians over runs: "
                     + ", ".join(f"{arm} {value:.3g}" for arm, value in medians.items())
                     + f"): {', '.join(verdicts) or 'no MEFC run yet'}")
    return lines


def bodies(runs) -> str:
    """The organs of the best tenth of the arm's children (every evaluation after the
    initial population), as shares and mean counts."""
    organs = {key: [] for key in ("wheels", "limbs", "sensors", "castors")}
    for run in runs:
        ev = run.evaluations
        children = np.arange(int(run.config["population"]), len(ev))
        tenth = max(1, len(children) // 10)
        best = children[np.argsort(-ev.fitness[children], kind="stable")][:tenth]
        for key in organs:
            organs[key].extend(ev.organs[key][best].tolist())
    if not organs["wheels"]:
        return "-"
    counts = {key: np.asarray(values) for key, values in organs.items()}
    return (f"{len(counts['wheels'])} designs: {np.mean(counts['limbs'] > 0):.0%} limbed, "
            f"{np.mean(counts['wheels'] == 0):.0%} wheelless, "
            f"{np.mean(counts['sensors'] == 0):.0%} sensorless; mean "
            + ", ".join(f"{np.mean(v):.1f} {key}" for key, v in counts.items()))


def _testable(a: list[float] | None, b: list[float] | None) -> bool:
    """Whether two arms' values can be compared: the permutation test needs two runs in
    each."""
    return a is not None and b is not None and min(len(a), len(b)) >= 2


def _verdict(a: list[float], b: list[float], adjusted: float) -> str:
    if adjusted >= 0.05:
        return "not confirmed"
    return "confirmed" if np.mean(a) > np.mean(b) else "reversed"


def _ratio(a: float, b: float) -> str:
    return f"{a / b:.2f}" if b else "-"


def _family(title: str, endpoints: dict[str, dict[str, list[float]]],
            names: tuple[str, ...]) -> tuple[list[str], dict[tuple[str, str], str]]:
    """The lines of one family of tests (MEHK against each MEFC arm on each endpoint),
    exact permutation tests adjusted together with Holm's method, and each tested
    (endpoint, arm)'s verdict."""
    from are_evo.report import holm, permutation_test

    family = [(name, other) for name in names for other in MEFC_ARMS
              if _testable(endpoints["mehk"].get(name), endpoints[other].get(name))]
    raw = [permutation_test(endpoints["mehk"][n], endpoints[o][n]) for n, o in family]
    lines = [f"{title}: {len(family)} of {2 * len(names)} hypotheses testable so far (a "
             "test needs two runs of each arm)"]
    verdicts = {}
    for (name, other), p, adjusted in zip(family, raw, holm(raw) if raw else [], strict=True):
        a, b = endpoints["mehk"][name], endpoints[other][name]
        verdicts[name, other] = _verdict(a, b, adjusted)
        lines.append(f"  {name}, mehk against {other} ({len(a)} against {len(b)} runs): means "
                     f"{np.mean(a):.3f} against {np.mean(b):.3f}, medians {np.median(a):.3f} "
                     f"against {np.median(b):.3f} (ratio {_ratio(np.median(a), np.median(b))}); "
                     f"exact permutation p = {p:.4g}, Holm {adjusted:.4g} over "
                     f"{len(family)}: {verdicts[name, other]}")
    return lines, verdicts


def _hypotheses(exploration: dict[tuple[str, str], str],
                downstream: dict[tuple[str, str], str], tasks: tuple[str, ...]) -> list[str]:
    """The protocol's reading of H1 (P's verdict against an arm) and H2 (confirmed against
    an arm when D is confirmed on every task against it)."""
    lines = []
    for other in MEFC_ARMS:
        verdict = exploration.get(("P", other))
        lines.append(f"H1, mehk against {other}: " + (
            f"{verdict} (P's verdict)" if verdict else "not testable yet (P is not)"))
    for other in MEFC_ARMS:
        verdicts = {t: downstream[t, other] for t in tasks if (t, other) in downstream}
        if len(verdicts) < len(tasks):
            text = f"not testable yet (D testable on {len(verdicts)} of {len(tasks)} tasks)"
        else:
            by_verdict = {v: [t for t in tasks if verdicts[t] == v] for v in
                          ("confirmed", "reversed", "not confirmed")}
            text = ("confirmed" if len(by_verdict["confirmed"]) == len(tasks)
                    else "not confirmed") + " (D " + "; ".join(
                f"{v} on {', '.join(ts)}" for v, ts in by_verdict.items() if ts) + ")"
        lines.append(f"H2, mehk against {other}: {text}")
    return lines


def _interim(runs_per_arm: dict[str, int]) -> list[str]:
    """Where an arm has fewer runs than the protocol's: a line saying that the verdicts
    above are not yet the protocol's."""
    if all(n >= len(SEEDS) for n in runs_per_arm.values()):
        return []
    counts = ", ".join(f"{arm} {n}" for arm, n in runs_per_arm.items())
    return [f"interim: runs so far {counts}, of the protocol's {len(SEEDS)} per arm; the "
            "verdicts are the protocol's once every arm has them all"]


def reading(records: Path) -> list[str]:
    """The reading of the records so far (see the module's description)."""
    from are_evo.downstream import DOWNSTREAM_TASKS
    from are_evo.evolution import METHODS
    from are_evo.report import brunner_munzel, load_runs, permutation_test
    from are_evo.report.evolution import evolution_curve

    runs = load_runs([records])
    endpoints: dict[str, dict[str, list[float]]] = {}
    lines = []
    by_arm = {arm: sorted((r for r in runs if r.method == arm), key=lambda r: r.name)
              for arm in ARMS}
    for arm, mine in by_arm.items():
        values: dict[str, list[float]] = {"P": [], "S": [], **{c: [] for c in CROSS},
                                          **{t: [] for t in DOWNSTREAM_TASKS}}
        cells = []
        for run in mine:
            p = rescored_mean(run, METHODS[arm])
            s = float(evolution_curve(run.evaluations, int(run.config["population"])).median[-1])
            values["S"].append(s)
            if p is not None:
                values["P"].append(p)
            crossed = {c: rescored_mean(run, c) for c in CROSS}
            for controller, cross in crossed.items():
                if cross is not None:
                    values[controller].append(cross)
            d = downstream_means(run)
            for task, mean in d.items():
                values[task].append(mean)
            cells.append(f"{run.name} P {'-' if p is None else f'{p:.3f}'} S {s:.3f}"
                         + "".join(f" {t} {d[t]:.3f}" for t in DOWNSTREAM_TASKS if t in d)
                         + "".join(f" [{c} {v:.3f}]" for c, v in crossed.items()
                                   if v is not None))
        endpoints[arm] = values
        lines.append(f"{arm}: {len(mine)} runs; " + ("; ".join(cells) or "-"))
        for name in ("P", "S", *DOWNSTREAM_TASKS):
            if values[name]:
                lines.append(f"  {name}: median {np.median(values[name]):.3f}, mean "
                             f"{np.mean(values[name]):.3f} over {len(values[name])} runs")
    exploration, explored = _family("exploration family (H1)", endpoints, ("P", "S"))
    downstream, trained = _family("downstream family (H2, D per task)", endpoints,
                                  DOWNSTREAM_TASKS)
    lines += [*exploration, *downstream, *_hypotheses(explored, trained, DOWNSTREAM_TASKS),
              *_interim({arm: len(mine) for arm, mine in by_arm.items()})]
    lines.append("not confirmatory:")
    for task in DOWNSTREAM_TASKS:
        picks = {arm: [j.best_score for r in mine for j in r.jobs if j.task == task
                       and j.status == "done" and j.best_score is not None]
                 for arm, mine in by_arm.items()}
        for other in MEFC_ARMS:
            if picks["mehk"] and picks[other]:
                lines.append(f"  {task}, Brunner-Munzel over the trained picks, mehk against "
                             f"{other} ({len(picks['mehk'])} against {len(picks[other])}): "
                             f"medians {np.median(picks['mehk']):.3f} against "
                             f"{np.median(picks[other]):.3f}, "
                             f"{brunner_munzel(picks['mehk'], picks[other])[1]}")
    for controller in CROSS:
        for other in MEFC_ARMS:
            a, b = endpoints["mehk"][controller], endpoints[other][controller]
            if _testable(a, b):
                lines.append(f"  cross-evaluation under {controller}, mehk against {other}: "
                             f"means {np.mean(a):.3f} against {np.mean(b):.3f}; exact "
                             f"permutation p = {permutation_test(a, b):.4g} (unadjusted)")
    measures = {arm: [diversity(run) for run in mine] for arm, mine in by_arm.items()}
    for arm, mine in by_arm.items():
        if not mine:
            continue
        lines.append(f"  diversity of {arm} (medians over {len(mine)} runs): " + ", ".join(
            f"{key} {np.nanmedian([m[key] for m in measures[arm]]):.3g}"
            for key in measures[arm][0]))
        lines.append(f"  bodies of {arm}'s best tenth of children: {bodies(mine)}")
    return lines + statements(measures)


EXPLORATION_STAGES = ("evolve", *(f"rescore:{c}" for c in ("own", *CROSS)))
DOWNSTREAM_STAGES = ("select", "train")
TRAIN_BUDGET, TRAIN_POPULATION = 500, 20


def planned(arms: tuple[str, ...], seeds: tuple[int, ...]) -> list[tuple[str, int, str]]:
    """The runs as (arm, seed, folder name), replicate-major."""
    return [(arm, seed, f"{arm}-{seed:02d}") for seed in seeds for arm in arms]


def stage_command(runs: Path, arm: str, seed: int, name: str, stage: str) -> list[str]:
    """The toolkit's command of one stage of one run (see the module's description)."""
    run = runs / name
    are = [sys.executable, "-m", "are_evo.cli"]
    if stage == "evolve":
        return evolve_command(run, arm, seed, 500)
    if stage.startswith("rescore:"):
        return [*are, "rescore", str(run), "--top", str(TOP), "--seeds", str(SEEDS_PER_DESIGN),
                "--controller", stage.split(":")[1], "--workers", "1", "-q"]
    if stage == "select":
        return [*are, "select", str(run)]
    if (run / "train.db").exists():
        return [*are, "train", str(run), "--resume", "--workers", "1"]
    return [*are, "train", str(run), "--task", "all", "--budget", str(TRAIN_BUDGET),
            "--population", str(TRAIN_POPULATION), "--seed", str(seed), "--workers", "1"]


class Progress:
    """The stages each run has done, kept in ``RUNS/confirmation-state.json``."""

    def __init__(self, runs: Path, records: Path) -> None:
        self.path = runs / "confirmation-state.json"
        self.done: dict[str, list[str]] = (json.loads(self.path.read_text())
                                           if self.path.exists() else {})
        for record in records.glob("*.run.json"):  # the first driver recorded finished runs
            self.done.setdefault(record.name.removesuffix(".run.json"), ["evolve"])

    def add(self, name: str, stage: str) -> None:
        self.done.setdefault(name, []).append(stage)
        write_text_atomic(self.path, json.dumps(self.done, indent=1) + "\n")

    def next_stage(self, name: str) -> str | None:
        """The run's next stage (None: none left)."""
        mine = self.done.get(name, [])
        if "select:none" in mine:
            return None
        return next((s for s in (*EXPLORATION_STAGES, *DOWNSTREAM_STAGES) if s not in mine),
                    None)


def _log(runs: Path, line: str) -> None:
    with (runs / "confirmation.log").open("a") as log:
        log.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')} {line}\n")
    print(line, flush=True)


def _start(runs: Path, command: list[str], name: str, stage: str) -> subprocess.Popen:
    log = (runs / f"{name}.log").open("a")
    _log(runs, f"started {name} {stage}: {' '.join(command[3:])}")
    return subprocess.Popen(["nice", "-n", "19", *command], stdout=log,
                            stderr=subprocess.STDOUT)


def _selectable(run: Path) -> str | None:
    """Why a run has no selection (no design above its method's threshold), or None."""
    from are_evo.downstream import select_run

    try:
        select_run(run)
    except ValueError as exc:
        return str(exc)
    return None


def _record(runs: Path, records: Path, name: str) -> None:
    record = records / f"{name}.run.json"
    subprocess.run([sys.executable, "-m", "are_evo.cli", "runs", str(runs / name), "--record",
                    str(record)], check=True, stdout=subprocess.DEVNULL)


def _ready(plan, progress: Progress, going: dict) -> list[tuple[str, int, str, str]]:
    """The stages that may start now, in the order they should: every run's exploration
    stages, then every run's downstream ones; one stage of a run at a time."""
    ready = []
    for phase in (EXPLORATION_STAGES, DOWNSTREAM_STAGES):
        for arm, seed, name in plan:
            stage = progress.next_stage(name)
            if stage in phase and name not in going:
                ready.append((arm, seed, name, stage))
    return ready


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=Path, help="where the databases go")
    parser.add_argument("--records", type=Path, default=RECORDS)
    parser.add_argument("--arms", nargs="+", default=ARMS, choices=ARMS)
    parser.add_argument("--seeds", type=int, nargs="+", default=SEEDS)
    parser.add_argument("--parallel", type=int, default=2, help="commands at a time (2)")
    parser.add_argument("--reading", action="store_true",
                        help="print the reading of the records and exit")
    args = parser.parse_args()
    if args.reading:
        from are_evo.report import ReportError

        try:
            print("\n".join(reading(args.records)))
        except ReportError as exc:  # no such folder, a record that cannot be read
            print(f"confirmation.py: {exc}", file=sys.stderr)
            sys.exit(2)
        return
    if args.runs is None:
        parser.error("--runs is needed to run the campaign")
    args.runs.mkdir(parents=True, exist_ok=True)
    args.records.mkdir(parents=True, exist_ok=True)
    plan = planned(tuple(args.arms), tuple(args.seeds))
    progress = Progress(args.runs, args.records)
    going: dict[str, tuple[str, subprocess.Popen]] = {}
    failed = False
    while True:
        for arm, seed, name, stage in [] if failed else _ready(plan, progress, going):
            if len(going) >= args.parallel:
                break
            if stage == "select" and (why := _selectable(args.runs / name)) is not None:
                progress.add(name, "select:none")
                _log(args.runs, f"{name} has no selection, so no training ({why})")
                continue
            command = stage_command(args.runs, arm, seed, name, stage)
            going[name] = stage, _start(args.runs, command, name, stage)
        if not going:
            break
        time.sleep(10)
        for name, (stage, process) in list(going.items()):
            if process.poll() is None:
                continue
            del going[name]
            if process.returncode:
                _log(args.runs, f"{name} {stage} stopped (exit {process.returncode}); see "
                                f"{args.runs / name}.log, then run the same command again")
                failed = True
                continue
            progress.add(name, stage)
            _record(args.runs, args.records, name)
            _log(args.runs, f"finished {name} {stage}: its record in {args.records}")
    _log(args.runs, "stopped after a failure" if failed else "no stage left to start")


if __name__ == "__main__":
    main()
