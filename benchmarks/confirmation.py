"""The confirmation campaign (``docs/confirmation.md``, its protocol): its runs, resumably.

Run: ``python benchmarks/confirmation.py --runs /work/runs/confirmation``, again after any
interruption (a run directory that exists is continued with ``--resume``; a run whose
record is in ``--records`` is done). The runs go replicate-major, seeds 6 to 15, each arm
of a seed before the next seed (``mehk-06``, ``mefc-06``, ``mefc-are-06``, ``mehk-07``...),
``--parallel`` at a time with one worker each, at the lowest CPU priority (``nice``), so
that the machine stays usable while they run. Each is ``are evolve RUNS/<arm>-<seed>``
with the protocol's settings (campaign_1200's: 500 counted evaluations of 1200 s, a
population of 100, tournament 4). When a run is finished its run record (``are runs RUN
--record``) is written to ``--records`` (default ``docs/confirmation/runs``), the part to
commit; the databases stay in ``--runs``. Progress: each run's ``RUNS/<name>.log`` (its
``are evolve`` output) and ``RUNS/confirmation.log`` (one line per start and finish).

``python benchmarks/confirmation.py --reading`` prints, from the records in ``--records``,
the protocol's exploration endpoints per run (P: the mean of the re-scored top five under
the run's own controller, 5 fresh seeds each; S: the final population median), the four
tests of the exploration family (exact permutation, Holm), and the cross-evaluation
(the top five under homeokinesis, the paper's fixed controller and the scripted
explorer; unadjusted). A run not yet re-scored has no P (``-``).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from campaign_1200 import evolve_command

ARMS = ("mehk", "mefc", "mefc-are")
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


def reading(records: Path) -> list[str]:
    """The reading of the records so far (see the module's description)."""
    from are_evo.evolution import METHODS
    from are_evo.report import holm, load_runs, permutation_test
    from are_evo.report.evolution import evolution_curve

    runs = load_runs([records])
    endpoints: dict[str, dict[str, list[float]]] = {}
    lines = []
    for arm in ARMS:
        mine = sorted((r for r in runs if r.method == arm), key=lambda r: r.name)
        values = {"P": [], "S": [], **{c: [] for c in CROSS}}
        cells = []
        for run in mine:
            p = rescored_mean(run, METHODS[arm])
            s = float(evolution_curve(run.evaluations, int(run.config["population"])).median[-1])
            values["S"].append(s)
            if p is not None:
                values["P"].append(p)
            for controller in CROSS:
                cross = rescored_mean(run, controller)
                if cross is not None:
                    values[controller].append(cross)
            cells.append(f"{run.name} P {'-' if p is None else f'{p:.3f}'} S {s:.3f}")
        endpoints[arm] = values
        lines.append(f"{arm}: {len(mine)} runs; " + ("; ".join(cells) or "-"))
        for name in ("P", "S"):
            if values[name]:
                lines.append(f"  {name}: median {np.median(values[name]):.3f}, mean "
                             f"{np.mean(values[name]):.3f} over {len(values[name])} runs")
    family = [(name, other) for name in ("P", "S") for other in ("mefc", "mefc-are")
              if endpoints["mehk"][name] and endpoints[other][name]]
    raw = [permutation_test(endpoints["mehk"][n], endpoints[o][n]) for n, o in family]
    for (name, other), p, adjusted in zip(family, raw, holm(raw) if raw else [], strict=True):
        a, b = endpoints["mehk"][name], endpoints[other][name]
        verdict = ("confirmed" if np.mean(a) > np.mean(b) else "reversed") \
            if adjusted < 0.05 else "not confirmed"
        lines.append(f"{name}, mehk against {other} ({len(a)} against {len(b)} runs): means "
                     f"{np.mean(a):.3f} against {np.mean(b):.3f}, ratio of medians "
                     f"{np.median(a) / np.median(b):.2f}; exact permutation p = {p:.4g}, "
                     f"Holm {adjusted:.4g} over {len(family)}: {verdict}")
    for controller in CROSS:
        for other in ("mefc", "mefc-are"):
            a, b = endpoints["mehk"][controller], endpoints[other][controller]
            if a and b:
                lines.append(f"cross-evaluation under {controller}, mehk against {other}: "
                             f"means {np.mean(a):.3f} against {np.mean(b):.3f}; exact "
                             f"permutation p = {permutation_test(a, b):.4g} (unadjusted)")
    return lines


def planned(arms: tuple[str, ...], seeds: tuple[int, ...]) -> list[tuple[str, int, str]]:
    """The runs as (arm, seed, folder name), replicate-major."""
    return [(arm, seed, f"{arm}-{seed:02d}") for seed in seeds for arm in arms]


def _log(runs: Path, line: str) -> None:
    with (runs / "confirmation.log").open("a") as log:
        log.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')} {line}\n")
    print(line, flush=True)


def _start(runs: Path, arm: str, seed: int, name: str) -> subprocess.Popen:
    command = ["nice", "-n", "19", *evolve_command(runs / name, arm, seed, 500)]
    log = (runs / f"{name}.log").open("a")
    _log(runs, f"started {name}: {' '.join(command[3:])}")
    return subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)


def _finish(runs: Path, records: Path, name: str) -> None:
    record = records / f"{name}.run.json"
    subprocess.run([sys.executable, "-m", "are_evo.cli", "runs", str(runs / name), "--record",
                    str(record)], check=True, stdout=subprocess.DEVNULL)
    _log(runs, f"finished {name}: its record in {record}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=Path, help="where the databases go")
    parser.add_argument("--records", type=Path, default=RECORDS)
    parser.add_argument("--arms", nargs="+", default=ARMS, choices=ARMS)
    parser.add_argument("--seeds", type=int, nargs="+", default=SEEDS)
    parser.add_argument("--parallel", type=int, default=2, help="runs at a time (2)")
    parser.add_argument("--reading", action="store_true",
                        help="print the reading of the records and exit")
    args = parser.parse_args()
    if args.reading:
        print("\n".join(reading(args.records)))
        return
    if args.runs is None:
        parser.error("--runs is needed to run the campaign")
    args.runs.mkdir(parents=True, exist_ok=True)
    args.records.mkdir(parents=True, exist_ok=True)
    waiting = [run for run in planned(tuple(args.arms), tuple(args.seeds))
               if not (args.records / f"{run[2]}.run.json").exists()]
    going: dict[str, subprocess.Popen] = {}
    while waiting or going:
        while waiting and len(going) < args.parallel:
            arm, seed, name = waiting.pop(0)
            going[name] = _start(args.runs, arm, seed, name)
        time.sleep(10)
        for name, process in list(going.items()):
            if process.poll() is None:
                continue
            del going[name]
            if process.returncode:
                _log(args.runs, f"{name} stopped (exit {process.returncode}); see "
                                f"{args.runs / name}.log, then run the same command again")
                waiting.clear()
            else:
                _finish(args.runs, args.records, name)
    _log(args.runs, "no run left to start")


if __name__ == "__main__":
    main()
