"""MEHK against MEFC at the paper's episode length, a few replicates at a time.

Run: ``python benchmarks/campaign_1200.py --replicates 1 2 --runs /scratch/campaign``.
For each replicate r (its seed) both methods evolve side by side, one worker each
(``are evolve RUNS/<method>-<rr> --method M --seed r --budget 500 --population 100
--duration 1200``, tournament 4: the issue's reduced experiment); a run directory that
exists is continued with ``--resume``. When a run is finished its run record
(``are runs RUN --record``) is written to ``--records`` (default
``docs/campaign-1200/runs``), the part to commit: the databases stay where they ran.
Progress goes to each run's ``RUNS/<method>-<rr>.log``. Once every replicate is in,
``are report docs/campaign-1200/runs -o docs/campaign-1200`` draws the campaign.

The whole experiment does not fit one working session on a 2-core machine (10 runs of 500
episodes of 1200 s, at ``bench_episode.py``'s mean of about 6 s an episode 8.6 CPU hours),
so it runs in parts of a few replicates, and the records of the parts make the campaign.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

METHODS = ("mehk", "mefc")
RECORDS = Path(__file__).resolve().parent.parent / "docs" / "campaign-1200" / "runs"


def evolve_command(run: Path, method: str, replicate: int, budget: int) -> list[str]:
    """The ``are evolve`` call of one run (``--resume`` when its directory exists)."""
    command = [sys.executable, "-m", "are_evo.cli", "evolve", str(run)]
    if (run / "run.db").exists():
        return [*command, "--resume"]
    return [*command, "--method", method, "--seed", str(replicate), "--budget", str(budget),
            "--population", "100", "--duration", "1200", "--workers", "1"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replicates", type=int, nargs="+", required=True)
    parser.add_argument("--runs", type=Path, required=True, help="where the run directories go")
    parser.add_argument("--records", type=Path, default=RECORDS)
    parser.add_argument("--budget", type=int, default=500)
    args = parser.parse_args()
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
