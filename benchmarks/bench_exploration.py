"""Exploration benchmark (docs/homeokinesis.md): how much of the arena robots cover.

Run: ``python benchmarks/bench_exploration.py [--seeds 10] [--random 50] [--duration 1200]
[--controllers hk fixed scripted] [--workers 2]``. For each reference robot
(``are_design.REFERENCE_ROBOTS``) it prints the median coverage of the exploration task
(the task's score: the share of the 8 x 8 grid's cells visited) over ``--seeds`` episodes
under each controller: homeokinesis (``hk``), the fixed random controller of MEFC
(``fixed``) and the scripted explorer (``scripted``, :class:`are_sim.explorer.
ScriptedExplorer`: the ceiling the body allows), with the median path length (m) and
the median share of time moving (base faster than 0.02 m/s). Then the same for
``--random`` random viable designs (one episode each, seed 0), as quartiles, and the
share of them that barely move (path under 1 m) under each controller.

Experiments: ``--profile are`` runs ARE's own embodiment and controller
(:mod:`are_sim.profiles`), ``--hk-options '{"eps_c": 0.2}'`` replaces homeokinesis
parameters,
``--arena '{"layout": "pinwheel"}'`` the exploration arena's options, ``--timestep``
the physics step; ``--json FILE`` writes every episode's numbers and ``--from-json FILE``
prints the summary of such a file again. ``--from-json AFTER --compare BEFORE`` sets two
such files (the same episodes, before and after a change of the simulation) side by side:
for each controller, the coverage medians of the reference robots' and of the random
designs' episodes before and after, with the Brunner-Munzel p of the difference (the
episodes are chaotic, so they are compared as samples, not pairs), and the median ratio
of each episode's wall time after to before.
"""

from __future__ import annotations

import json
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from functools import lru_cache

import numpy as np
from _compare import check_same, shift
from scipy.stats import brunnermunzel

from are_design import (
    REFERENCE_ROBOTS,
    Design,
    build,
    decode,
    random_genome,
    reference_design,
)
from are_design.physics import TIMESTEP
from are_evo.cli.common import Parser, timestep
from are_sim import build_scene, get_task, run_episode
from are_sim.explorer import ScriptedExplorer
from are_sim.profiles import DEFAULT_PROFILE, PROFILES, Profile, get_profile

MOVING = 0.02
"""Base speed (m/s) above which a control step counts as moving."""
STILL_PATH = 1.0
"""A design whose path is shorter than this (m) in the whole episode barely moves."""


def random_designs(count: int, seed: int) -> list[Design]:
    """``count`` random viable designs, decoded from genomes of ``default_rng(seed)``."""
    rng, designs = np.random.default_rng(seed), []
    while len(designs) < count:
        design = decode(random_genome(rng))
        if design.viable:
            designs.append(design)
    return designs


@lru_cache(maxsize=64)
def _scene(design_json: str, arena_json: str, timestep: float):
    """The scene of a design in the exploration task (cached per worker process)."""
    task = get_task("explore", **json.loads(arena_json))
    return task, build_scene(build(Design.from_json(design_json)), task, timestep=timestep)


def episode(job: dict) -> dict:
    """One episode of ``job`` (robot, design, controller, seed, duration, arena, timestep,
    profile, hk_options, and optionally embodiment: JSON of the profile's embodiment
    fields to change): its coverage, path length, share of time moving and status."""
    task, scene = _scene(job["design"], job["arena"], job["timestep"])
    seed, duration, base = job["seed"], job["duration"], get_profile(job["profile"])
    changed = json.loads(job.get("embodiment", "{}"))
    profile = Profile(base.name, replace(base.embodiment, **changed), base.homeokinesis)
    started = time.perf_counter()
    if job["controller"] == "scripted":
        explorer = ScriptedExplorer(scene, rng=np.random.default_rng(seed))
        result = run_episode(scene, task, explorer, duration, seed=seed, profile=profile,
                             on_control_step=explorer.observe, keep_trajectory=True)
    else:
        result = run_episode(scene, task, job["controller"], duration, seed=seed,
                             profile=profile, controller_options=json.loads(job["hk_options"]),
                             keep_trajectory=True)
    path, moving = 0.0, 0.0
    if result.trajectory is not None:
        base = result.trajectory.base[:, :2]
        steps = np.linalg.norm(np.diff(base, axis=0), axis=1)
        dt = np.diff(result.trajectory.times)
        path, moving = float(steps.sum()), float(np.mean(steps > MOVING * dt))
    return {"robot": job["robot"], "controller": job["controller"], "seed": seed,
            "score": result.score, "path_m": path, "moving": moving,
            "status": result.status, "wall_s": time.perf_counter() - started}


def make_jobs(*, robots: list[str], randoms: list[Design], controllers: list[str], seeds: int,
              **setting) -> list[dict]:
    """The episodes of one benchmark: every reference robot with ``seeds`` seeds and every
    random design with seed 0, under each controller, with the same ``setting``
    (duration, arena JSON, timestep, profile, hk_options JSON)."""
    jobs = [{"robot": name, "design": reference_design(name).to_json(), "controller": c,
             "seed": seed, **setting}
            for name in robots for c in controllers for seed in range(seeds)]
    jobs += [{"robot": f"random{i}", "design": d.to_json(), "controller": c, "seed": 0,
              **setting} for i, d in enumerate(randoms) for c in controllers]
    return jobs


def summary(rows: list[dict], robots: list[str], controllers: list[str]) -> list[str]:
    """The benchmark's report lines for the episodes ``rows``."""
    def pick(robot: str | None, controller: str) -> list[dict]:
        return [r for r in rows if r["controller"] == controller
                and (r["robot"] == robot if robot else r["robot"].startswith("random"))]

    seeds = len({r["seed"] for r in rows if r["robot"] in robots})
    lines = [f"reference robots, median over {seeds} seeds: coverage [min, max], path (m), "
             "time moving"]
    for name in robots:
        cells = []
        for c in controllers:
            got = pick(name, c)
            s = [r["score"] for r in got]
            cells.append(f"{c} {np.median(s):.3f} [{min(s):.2f}, {max(s):.2f}] "
                         f"{np.median([r['path_m'] for r in got]):5.1f} m "
                         f"{np.median([r['moving'] for r in got]):4.0%}")
        lines.append(f"  {name:<13} " + " | ".join(cells))
    n_random = len({r["robot"] for r in rows if r["robot"].startswith("random")})
    if n_random:
        lines.append(f"{n_random} random viable designs, one episode each: coverage "
                     "quartiles, median path, share with path < 1 m")
        for c in controllers:
            got = pick(None, c)
            q = np.percentile([r["score"] for r in got], [25, 50, 75])
            still = np.mean([r["path_m"] < STILL_PATH for r in got])
            lines.append(f"  {c:<9} {q[0]:.3f} / {q[1]:.3f} / {q[2]:.3f}   path "
                         f"{np.median([r['path_m'] for r in got]):5.1f} m   barely move "
                         f"{still:.0%}")
        by_design = {c: {r["robot"]: r["score"] for r in pick(None, c)} for c in controllers}
        if {"hk", "fixed"} <= set(by_design):
            names = sorted(by_design["hk"])
            hk = [by_design["hk"][n] for n in names]
            fixed = [by_design["fixed"][n] for n in names]
            p = brunnermunzel(fixed, hk, alternative="less").pvalue
            wins = sum(a > b for a, b in zip(hk, fixed, strict=True))
            ties = sum(a == b for a, b in zip(hk, fixed, strict=True))
            lines.append(f"  hk against fixed on the same designs: better on {wins}, equal on "
                         f"{ties}, worse on {len(names) - wins - ties}; Brunner-Munzel "
                         f"p = {p:.3g} (hk greater)")
    episode_s = [r["wall_s"] for r in rows]
    lines.append(f"statuses: {', '.join(sorted({r['status'] for r in rows}))}; episode wall "
                 f"time median {np.median(episode_s):.2f} s, max {max(episode_s):.2f} s")
    return lines


def comparison(before: list[dict], after: list[dict], controllers: list[str]) -> list[str]:
    """Lines setting the episodes ``after`` a change beside the same episodes ``before``."""
    check_same(before, after, ("robot", "controller", "seed"), "bench_exploration")
    lines = ["coverage before -> after, medians (Brunner-Munzel p of the difference)"]
    for c in controllers:
        cells = []
        for label, random in (("reference robots", False), ("random designs", True)):
            chosen = [k for k, r in enumerate(before) if r["controller"] == c
                      and r["robot"].startswith("random") == random]
            if not chosen:
                continue
            a = [before[k]["score"] for k in chosen]
            b = [after[k]["score"] for k in chosen]
            cells.append(f"{label} ({len(chosen)}) {shift(a, b)}")
        lines.append(f"  {c:<9} " + " | ".join(cells))
    ratio = [b["wall_s"] / a["wall_s"] for a, b in zip(before, after, strict=True)]
    lines.append(f"episode wall time after / before: median {np.median(ratio):.3f}, "
                 f"quartiles {np.percentile(ratio, 25):.3f} / {np.percentile(ratio, 75):.3f}")
    return lines


def main() -> None:
    parser = Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--random", type=int, default=50, help="random viable designs")
    parser.add_argument("--random-seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=1200.0)
    parser.add_argument("--controllers", nargs="+", default=["hk", "fixed", "scripted"],
                        choices=["hk", "fixed", "scripted"])
    parser.add_argument("--robots", nargs="*", default=list(REFERENCE_ROBOTS),
                        choices=list(REFERENCE_ROBOTS))
    parser.add_argument("--profile", default=DEFAULT_PROFILE, choices=list(PROFILES))
    parser.add_argument("--hk-options", default="{}", help="homeokinesis keywords, JSON")
    parser.add_argument("--arena", default="{}", help="exploration arena options, JSON")
    parser.add_argument("--timestep", type=timestep, default=TIMESTEP)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", help="write every episode's numbers to this file")
    parser.add_argument("--from-json", help="print the summary of a --json file and exit")
    parser.add_argument("--compare", help="with --from-json: a --json file of the same "
                        "episodes before a change, to set beside it")
    args = parser.parse_args()
    if args.from_json:
        with open(args.from_json) as saved:
            doc = json.load(saved)
        print("\n".join(summary(doc["episodes"], doc["args"]["robots"],
                                doc["args"]["controllers"])))
        if args.compare:
            with open(args.compare) as saved:
                before = json.load(saved)["episodes"]
            print("\n".join(comparison(before, doc["episodes"], doc["args"]["controllers"])))
        return
    setting = {"duration": args.duration, "timestep": args.timestep, "profile": args.profile,
               "arena": json.dumps(json.loads(args.arena), sort_keys=True),
               "hk_options": json.dumps(json.loads(args.hk_options), sort_keys=True)}
    randoms = random_designs(args.random, args.random_seed)
    jobs = make_jobs(robots=args.robots, randoms=randoms, controllers=args.controllers,
                     seeds=args.seeds, **setting)
    print(f"exploration: {setting}; {len(jobs)} episodes on {args.workers} workers",
          flush=True)
    started = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(episode, jobs, chunksize=1))
    print("\n".join(summary(rows, args.robots, args.controllers)))
    print(f"benchmark {time.perf_counter() - started:.0f} s")
    if args.json:
        with open(args.json, "w") as out:
            json.dump({"args": vars(args), "episodes": rows}, out, indent=1)


if __name__ == "__main__":
    main()
