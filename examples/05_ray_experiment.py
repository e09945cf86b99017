"""Run the experiment of example 04 on a Ray cluster and export the best robots.

    python examples/05_ray_experiment.py --address HEAD:6379 [--budget 200] [-o DIR]

Start the cluster first with Ray's own commands (`pip install ".[ray]"` on every
machine, the same version of the toolkit everywhere):

    ray start --head --port 6379          # on the head machine
    ray start --address HEAD:6379         # on every other machine

and run this on any machine of the cluster: the run database stays on this machine,
the workers get genomes and send back small results. Without --address a local Ray is
started (and stopped at the end) on this machine. Everything else, resuming a stopped
run included, is example 04's (this file imports its functions).
"""

from __future__ import annotations

import importlib
import sys

from are_evo.executors import make_executor

local = importlib.import_module("04_local_experiment")  # examples/ is on the import path


def main(argv: list[str] | None = None) -> int:
    parser = local.parser("05_ray_experiment", __doc__)
    parser.add_argument("--address", metavar="ADDR",
                        help="the Ray cluster, e.g. HEAD:6379 or auto (default: start a "
                             "local Ray)")
    args = parser.parse_args(argv)
    config, n_best = local.settings(args)
    run_dir = args.output / "run"
    try:  # one evaluation per cluster CPU, unless --workers says otherwise
        with make_executor("ray", args.workers, args.address) as executor:
            local.run(run_dir, config, executor)
    except KeyboardInterrupt:
        print(f"interrupted; run the same command again to continue {run_dir}",
              file=sys.stderr)
        return 130
    print(f"run database: {run_dir / 'run.db'} (see `are runs {run_dir}`)")
    local.export(run_dir, args.output / "best", n_best)
    return 0


if __name__ == "__main__":
    sys.exit(main())
