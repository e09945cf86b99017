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
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

from campaign_1200 import evolve_command

ARMS = ("mehk", "mefc", "mefc-are")
SEEDS = tuple(range(6, 16))
RECORDS = Path(__file__).resolve().parent.parent / "docs" / "confirmation" / "runs"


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
    parser.add_argument("--runs", type=Path, required=True, help="where the databases go")
    parser.add_argument("--records", type=Path, default=RECORDS)
    parser.add_argument("--arms", nargs="+", default=ARMS, choices=ARMS)
    parser.add_argument("--seeds", type=int, nargs="+", default=SEEDS)
    parser.add_argument("--parallel", type=int, default=2, help="runs at a time (2)")
    args = parser.parse_args()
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
