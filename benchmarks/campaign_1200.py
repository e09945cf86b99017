"""MEHK against MEFC at the paper's episode length, a few replicates at a time.

Run: ``python benchmarks/campaign_1200.py --replicates 1 2 --runs /scratch/campaign``.
For each replicate r (its seed) both methods evolve side by side, one worker each
(``are evolve RUNS/<method>-<rr> --method M --seed r --budget 500 --population 100
--duration 1200``, tournament 4: the issue's reduced experiment); a run directory that
exists is continued with ``--resume``. When a run is finished its run record
(``are runs RUN --record``) is written to ``--records`` (default
``docs/campaign-1200/runs``), the part to commit: the databases stay where they ran.
Progress goes to each run's ``RUNS/<method>-<rr>.log``. Once every replicate is in,
``are report docs/campaign-1200/runs -o docs/campaign-1200`` draws the campaign, and
``python benchmarks/campaign_1200.py --reading`` prints the reading of the records so far:
each run's best exploration score, the median per method with the two-sided
Brunner-Munzel p (the report's test), the exact two-sided Mann-Whitney p of the runs'
final population medians (a second test, chosen after replicates 1 to 3 showed MEHK's
population ahead in every run; Brunner-Munzel is undefined when the samples do not
overlap), and the organ counts and voxel counts of the
designs that evolution produced, the best tenth of each run's children (its counted
evaluations after the random initial population), against the paper's (MEHK mostly 4 to
5 wheels, MEFC mostly limbs).

The whole experiment does not fit one working session on a 2-core machine (10 runs of 500
episodes of 1200 s: about 10 CPU hours, 0.8 to 1.1 hours of episodes per run),
so it runs in parts of a few replicates, and the records of the parts make the campaign.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
from scipy import stats

METHODS = ("mehk", "mefc")
RECORDS = Path(__file__).resolve().parent.parent / "docs" / "campaign-1200" / "runs"


def evolve_command(run: Path, method: str, replicate: int, budget: int) -> list[str]:
    """The ``are evolve`` call of one run (``--resume`` when its directory exists), on one
    worker either way: with more, the order results arrive in, and so the run, would
    depend on timing."""
    command = [sys.executable, "-m", "are_evo.cli", "evolve", str(run), "--workers", "1"]
    if (run / "run.db").exists():
        return [*command, "--resume"]
    return [*command, "--method", method, "--seed", str(replicate), "--budget", str(budget),
            "--population", "100", "--duration", "1200"]


def reading(records: Path) -> list[str]:
    """The reading lines of the run records in ``records`` (see the module's description)."""
    from are_evo.report import brunner_munzel, load_runs

    runs = load_runs([records])
    lines = []
    best, population = {}, {}
    for method in METHODS:
        mine = sorted((r for r in runs if r.method == method), key=lambda r: r.name)
        best[method] = [r.best_score for r in mine]
        curves = [_curve(r) for r in mine]
        population[method] = [final for _, final in curves]
        cells = ", ".join(f"{r.name} {r.best_score:.3f} ({_curve_text(*curve)})"
                          for r, curve in zip(mine, curves, strict=True))
        median = f"{np.median(best[method]):.3f}" if mine else "-"
        lines.append(f"{method}: {len(mine)} runs, best exploration {cells or '-'}; "
                     f"median {median}")
        children = [(r.evaluations, _best_children(r)) for r in mine]
        for organ in ("wheels", "limbs", "sensors", "castors"):
            counts = Counter(int(v) for ev, best in children for v in ev.organs[organ][best])
            total = sum(counts.values())
            shares = " ".join(f"{k}: {counts[k] / total:.0%}" for k in sorted(counts))
            lines.append(f"  best tenth of the children, {organ:<7} {shares}")
        voxels = np.concatenate([ev.voxel_count[best] for ev, best in children]) \
            if children else []
        if len(voxels):
            lines.append(f"  best tenth of the children, voxels median {np.median(voxels):.0f} "
                         f"[{np.min(voxels):.0f}, {np.max(voxels):.0f}]")
    _, test = brunner_munzel(best["mehk"], best["mefc"])
    lines.append(f"median best exploration, mehk against mefc: Brunner-Munzel {test}")
    if min(len(population["mehk"]), len(population["mefc"])) >= 2:
        exact = stats.mannwhitneyu(population["mehk"], population["mefc"],
                                   alternative="two-sided", method="exact")
        lines.append("final population median, mehk against mefc (second test): exact "
                     f"Mann-Whitney p = {exact.pvalue:.3g}")
    return lines


def _curve(run) -> tuple[int | None, float]:
    """The counted evaluation at which a run's best first reached 0.5 (None: never), and
    its population median at the end."""
    from are_evo.report.evolution import evolution_curve

    curve = evolution_curve(run.evaluations, int(run.config["population"]))
    reached = np.flatnonzero(curve.best >= 0.5)
    return (int(curve.evaluations[reached[0]]) if len(reached) else None,
            float(curve.median[-1]))


def _curve_text(reached: int | None, final: float) -> str:
    when = "never 0.5" if reached is None else f"0.5 at evaluation {reached}"
    return f"{when}, final population median {final:.3f}"


def _best_children(run) -> np.ndarray:
    """Where, in a run's counted evaluations, the best tenth (by exploration score) of its
    ``ok`` children lie: those after its random initial population."""
    ev = run.evaluations
    children = np.arange(len(ev))[int(run.config["population"]):]
    children = children[ev.ok[children]]
    return children[np.argsort(-ev.fitness[children], kind="stable")][:max(1, len(children) // 10)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replicates", type=int, nargs="+")
    parser.add_argument("--runs", type=Path, help="where the run directories go")
    parser.add_argument("--records", type=Path, default=RECORDS)
    parser.add_argument("--budget", type=int, default=500)
    parser.add_argument("--reading", action="store_true",
                        help="print the reading of the records and exit")
    args = parser.parse_args()
    if args.reading:
        print("\n".join(reading(args.records)))
        return
    if not args.replicates or args.runs is None:
        parser.error("--replicates and --runs are needed to run replicates")
    args.runs.mkdir(parents=True, exist_ok=True)
    args.records.mkdir(parents=True, exist_ok=True)
    for replicate in args.replicates:
        runs = {method: args.runs / f"{method}-{replicate:02d}" for method in METHODS}
        workers = []
        for method, run in runs.items():
            log = (args.runs / f"{run.name}.log").open("a")
            workers.append(subprocess.Popen(evolve_command(run, method, replicate, args.budget),
                                            stdout=log, stderr=subprocess.STDOUT))
        if any(worker.wait() for worker in workers):
            sys.exit(f"campaign_1200: replicate {replicate} stopped early; see the logs in "
                     f"{args.runs}, then run the same command again")
        for run in runs.values():
            record = args.records / f"{run.name}.run.json"
            subprocess.run([sys.executable, "-m", "are_evo.cli", "runs", str(run), "--record",
                            str(record)], check=True, stdout=subprocess.DEVNULL)
            print(f"campaign_1200: {run.name} done, its record in {record}", flush=True)


if __name__ == "__main__":
    main()
