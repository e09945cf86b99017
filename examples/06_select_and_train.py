"""Select robots from a run and train one of them on a downstream task (NCMA-ES).

    python examples/06_select_and_train.py [RUN_DIR] [--pick fittest] [--task locomotion]
        [--budget 200] [--population 20] [-o DIR]

RUN_DIR is a run directory (`are evolve`, example 04); by default example 04's
(./04_local_experiment/run), evolved first with example 04's settings if it is not
there. The selection keeps the designs above a fitness threshold and takes three picks
on the Pareto front of fitness and sparsity (how unlike the other designs a body is):
the fittest, the sparsest and the one in the middle; it is written to
RUN_DIR/selection.json. One pick is then trained with NCMA-ES (CMA-ES over an Elman
controller's weights, with a novelty bonus that fades out) into DIR/train/train.db; the
best controller goes to DIR/train/trained/ and is replayed once, drawn in DIR/replay.png.
The defaults (200 episodes of 240 s, population 20: 10 generations) take 2 to 4 minutes
on 2 cores; the paper trains 10000 episodes with a population of 50.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

from are_design import Genome, build, decode
from are_evo.downstream import (
    DOWNSTREAM_TASKS,
    TrainConfig,
    TrainJob,
    select_run,
    train,
    write_selection,
)
from are_evo.evolution import RunDatabase
from are_evo.executors import make_executor
from are_sim import draw_trajectory, get_task, run_episode

local = importlib.import_module("04_local_experiment")  # examples/ is on the import path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", nargs="?", type=Path,
                        help="a run directory (default ./04_local_experiment/run)")
    parser.add_argument("--pick", choices=["fittest", "middle", "sparsest"],
                        default="fittest", help="which pick to train (default fittest)")
    parser.add_argument("--task", choices=DOWNSTREAM_TASKS, default="locomotion",
                        help="the downstream task (default locomotion)")
    parser.add_argument("--budget", type=int, default=200,
                        help="training episodes (default 200; the paper: 10000)")
    parser.add_argument("--population", type=int, default=20,
                        help="NCMA-ES population (default 20; the paper: 50)")
    parser.add_argument("--threshold", type=float,
                        help="fitness to exceed (default: the paper's, scaled by the run's "
                             "episode length / 1200 s)")
    parser.add_argument("--workers", type=int, help="episodes at once (default: every core)")
    parser.add_argument("-o", "--output", type=Path, default=Path("06_select_and_train"),
                        help="output directory (default ./06_select_and_train)")
    parser.add_argument("--quick", action="store_true",
                        help="a 4-evaluation run of its own, 4 training episodes of 3 s")
    args = parser.parse_args(argv)

    run_dir = args.run_dir or (args.output / "run" if args.quick
                               else Path("04_local_experiment/run"))
    if not (run_dir / "run.db").exists():
        print(f"{run_dir}: no run yet; evolving one with example 04's settings")
        config, _ = local.settings(local.parser("04_local_experiment", local.__doc__)
                                   .parse_args(["--quick"] if args.quick else []))
        with make_executor("process", args.workers) as executor:
            local.run(run_dir, config, executor)

    # default: the paper's threshold scaled by the episode length (default_threshold)
    threshold = 0.0 if args.quick and args.threshold is None else args.threshold
    try:
        selection = select_run(run_dir, threshold=threshold)
    except ValueError as exc:  # no design above the threshold
        print(f"{exc} (--threshold)", file=sys.stderr)
        return 2
    write_selection(run_dir, selection)
    print(f"selection: {len(selection.ids)} designs above {selection.threshold:.3f}; "
          f"Pareto front of {len(selection.front)} (fitness, sparsity):")
    where = {i: k for k, i in enumerate(selection.ids)}
    for i in selection.front:
        names = [n for n, pick in selection.picks.items() if pick == i]
        print(f"  evaluation {i}: fitness {selection.fitness[where[i]]:.4f}, sparsity "
              f"{selection.sparsity[where[i]]:.2f}  {' '.join(names)}")

    chosen = selection.picks[args.pick]
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        genome: Genome = database.genomes([chosen])[chosen]
    design = decode(genome)
    job = TrainJob(args.pick, args.task, design.to_json(), chosen, selection.method)
    budget, population, duration = (4, 2, 3.0) if args.quick else (
        args.budget, args.population, None)  # None: the task's own duration
    train_dir = args.output / "train"
    every = max(1, budget // 10)

    def progress(state) -> None:
        if state.evaluations % every == 0:
            best = max(state.best.values(), default=0.0)
            print(f"  {state.evaluations}/{state.total} episodes, best score {best:.4f}",
                  flush=True)

    print(f"training {args.pick} (evaluation {chosen}) on {args.task}: {budget} episodes, "
          f"population {population}")
    try:
        config = TrainConfig(budget=budget, population=population, duration=duration)
        (result,) = train(train_dir, [job], config, executor="process", workers=args.workers,
                          resume=(train_dir / "train.db").exists(), on_record=progress)
    except ValueError as exc:  # e.g. a stored training with other settings
        print(f"{exc}; choose another -o", file=sys.stderr)
        return 2
    if result.best_params is None:
        print(f"the training failed: {result.error}", file=sys.stderr)
        return 1
    trained = train_dir / "trained"  # train() wrote the best controller and the design there
    design_file = trained / f"{args.pick}.design.json"
    params_file = trained / f"{args.pick}-{args.task}.params.json"
    print(f"best score {result.best_score:.4f} after {result.evaluations} episodes; "
          f"wrote {design_file} and {params_file}")

    task = get_task(args.task)  # replay the best controller once (new noise: a new score)
    replay = run_episode(build(design), task, "elman", duration, seed=1,
                         params=result.best_params, keep_trajectory=True)
    picture = args.output / "replay.png"
    draw_trajectory(task, replay.trajectory, title=f"{args.pick} on {args.task}, trained "
                    f"Elman controller: score {replay.score:.3f}").savefig(picture, dpi=110)
    print(f"replayed: score {replay.score:.4f} ({replay.status}); wrote {picture}")
    print(f"replay it yourself: are sim {design_file} --task {args.task} --controller elman "
          f"--params {params_file} --duration {duration:g} --seed 1")
    return 0


if __name__ == "__main__":
    sys.exit(main())
