"""Convergence benchmark (docs/simulation.md): do the figures hold as the physics step shrinks?

Run: ``python benchmarks/bench_convergence.py [--timesteps 0.02 0.01 0.005 0.0025 0.00125]
[--seeds 5] [--random 30] [--limbed 10] [--duration 1200] [--workers 2] [--json FILE]``.
The robots: every reference robot (``are_design.REFERENCE_ROBOTS``) and the car without
its castors (``car_no_castors``, which rests on its chassis: a robot that drags), with
``--seeds`` episodes each; ``--random`` random viable designs and ``--limbed`` random
viable designs with limbs and no wheel (decoded from genomes of seeded generators; one
episode each, seed 0).
For each robot and physics step it measures:

* **drive**: the scripted explorer's "forward" command held for 12 s on the flat corridor
  (:func:`are_sim.explorer.straight_drive_speed`'s episode): the base's speed from 4 s
  on, the share of the floor's normal load that the base (chassis and head) carries, and
  the deepest penetration of the base into the floor;
* **hk**: a ``--duration`` exploration episode under homeokinesis: path length (m) and
  coverage (the task's score);
* **fixed**: the same under the fixed random controller of MEFC: coverage;
* the wall time of each episode.

It prints each figure per step beside the finest step's (the reference): the reference
robots' drive speed (deviation in %), their coverage over the seeds (median [min, max],
and the exact two-sided permutation test of the mean difference from the reference
step's seeds: "seed noise" is p >= 0.05), and over the random and limbed designs the
paired comparison with the reference step (the median at each step, the median of the
per-design differences as a share of the reference median, the Wilcoxon signed-rank p);
then the mean wall time of an episode per step, and its ratio to the 0.005 s step's.

``--option NAME=NUMBER`` sets a MuJoCo option of every scene (``model.opt``: an
experiment, e.g. ``noslip_iterations=5``). ``--json FILE`` writes every measurement;
while the benchmark runs, each finished job is appended to ``FILE.partial.jsonl``, and a
rerun with the same options skips the jobs found there (a killed benchmark resumes).
``--from-json FILE`` prints the summary of such a file again.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace
from functools import lru_cache

import mujoco
import numpy as np
from bench_exploration import random_designs
from scipy.stats import permutation_test, wilcoxon

from are_design import (
    REFERENCE_ROBOTS,
    Catalogue,
    Design,
    build,
    decode,
    random_genome,
    reference_design,
)
from are_design.ground import ground_contact
from are_evo.cli.common import Parser, timestep
from are_sim import build_scene, get_task, run_episode
from are_sim.explorer import HeldCommand, ScriptedExplorer

TIMESTEPS = (0.02, 0.01, 0.005, 0.0025, 0.00125)
"""The physics steps compared by default, s; the last (finest) is the reference."""
DRIVE_DURATION, DRIVE_SETTLE = 12.0, 4.0
"""The straight drive: its length and when the speed measurement starts, s."""
DRAGGER = "car_no_castors"
"""The car without its castors: it tips onto its chassis, a robot that drags."""
STILL_SPEED = 0.01
"""A drive slower than this (m/s) at the reference step is not compared in %."""


def robot_design(name: str) -> Design:
    """A reference robot's design, or :data:`DRAGGER`'s."""
    if name != DRAGGER:
        return reference_design(name)
    car = reference_design("car")
    return replace(car, organs=tuple(o for o in car.organs if o.type != "castor"))


def limbed_designs(count: int, seed: int) -> list[Design]:
    """``count`` random viable designs with limbs and no wheel, from ``default_rng(seed)``."""
    rng, designs = np.random.default_rng(seed), []
    while len(designs) < count:
        design = decode(random_genome(rng))
        counts = design.traits.organ_counts
        if design.viable and counts["limb"] and not counts["wheel"]:
            designs.append(design)
    return designs


@lru_cache(maxsize=8)
def _robot(design_json: str):
    return build(Design.from_json(design_json))


class _FloorLoad:
    """``on_control_step`` hook: the base's share of the floor's normal load, and its
    deepest penetration of the floor, sampled after each control step from ``settle`` on."""

    def __init__(self, scene, settle: float) -> None:
        self.floor = scene.model.geom("arena_floor").id
        self.base = scene.base_body
        self.settle, self.t = settle, 0.0
        self.base_load = self.total_load = self.depth = 0.0
        self.force = np.zeros(6)

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.t += 0.1
        if self.t < self.settle - 1e-9:
            return
        for i in range(data.ncon):
            contact = data.contact[i]
            geoms = contact.geom
            if self.floor not in geoms:
                continue
            other = geoms[1] if geoms[0] == self.floor else geoms[0]
            mujoco.mj_contactForce(model, data, i, self.force)
            self.total_load += self.force[0]
            if model.geom_bodyid[other] == self.base:
                self.base_load += self.force[0]
                self.depth = max(self.depth, -contact.dist)


def drive(scene, task) -> dict:
    """The straight drive of :func:`are_sim.explorer.straight_drive_speed`, with the floor
    load on the base."""
    forward = ScriptedExplorer(scene, rng=np.random.default_rng(0)).forward
    command = HeldCommand(np.concatenate([forward, np.zeros(len(scene.io.limb_ctrl))]))
    load = _FloorLoad(scene, DRIVE_SETTLE)
    result = run_episode(scene, task, command, DRIVE_DURATION, seed=0, keep_trajectory=True,
                         on_control_step=load)
    speed = float("nan")
    if result.trajectory is not None:
        times, base = result.trajectory.times, result.trajectory.base
        start = int(np.searchsorted(times, DRIVE_SETTLE))
        speed = float(np.linalg.norm(base[-1, :2] - base[start, :2])
                      / (times[-1] - times[start]))
    share = load.base_load / load.total_load if load.total_load > 0 else float("nan")
    return {"speed": speed, "base_share": share, "base_depth_mm": 1000 * load.depth,
            "status": result.status}


def _scene(robot, task, job: dict):
    """The robot in the task's arena at the job's step, with its MuJoCo options set."""
    scene = build_scene(robot, task, timestep=job["timestep"])
    for key, value in job.get("options", {}).items():
        setattr(scene.model.opt, key, value)
    return scene


def measure(job: dict) -> dict:
    """One job: a robot, a step, a kind (drive, hk, fixed) and a seed."""
    robot = _robot(job["design"])
    started = time.perf_counter()
    if job["kind"] == "drive":
        task = get_task("locomotion")
        got = drive(_scene(robot, task, job), task)
    else:
        task = get_task("explore")
        scene = _scene(robot, task, job)
        result = run_episode(scene, task, job["kind"], job["duration"], seed=job["seed"],
                             keep_trajectory=True)
        path = 0.0
        if result.trajectory is not None:
            path = float(np.linalg.norm(np.diff(result.trajectory.base[:, :2], axis=0),
                                        axis=1).sum())
        got = {"coverage": result.score, "path_m": path, "status": result.status}
    return {**{k: v for k, v in job.items() if k != "design"}, **got,
            "wall_s": time.perf_counter() - started}


def _warm_up() -> None:
    """Load (or compile) the numba kernels in a worker before any timed episode."""
    robot = build(reference_design("car"))
    run_episode(robot, get_task("explore"), "hk", 1.0)


def make_jobs(args: argparse.Namespace) -> list[dict]:
    """Every job of the benchmark, the costliest (finest step, longest episode) first."""
    robots = [(name, "reference", robot_design(name), args.seeds)
              for name in args.robots]
    robots += [(f"random{i}", "random", d, 1)
               for i, d in enumerate(random_designs(args.random, args.random_seed))]
    robots += [(f"limbed{i}", "limbed", d, 1)
               for i, d in enumerate(limbed_designs(args.limbed, args.limbed_seed))]
    jobs = []
    options = dict(args.option)
    for name, group, design, seeds in robots:
        text = design.to_json()
        for dt in args.timesteps:
            jobs.append({"robot": name, "group": group, "kind": "drive", "seed": 0,
                         "timestep": dt, "design": text, "options": options})
            jobs += [{"robot": name, "group": group, "kind": kind, "seed": seed,
                      "timestep": dt, "duration": args.duration, "design": text,
                      "options": options}
                     for kind in args.controllers for seed in range(seeds)]
    jobs.sort(key=lambda j: -(j.get("duration", DRIVE_DURATION) / j["timestep"]))
    return jobs


def _key(row: dict) -> tuple:
    return (row["robot"], row["kind"], row["seed"], row["timestep"],
            json.dumps(row.get("options", {}), sort_keys=True))


def run(jobs: list[dict], workers: int, partial: str | None) -> list[dict]:
    """Run ``jobs`` on ``workers`` processes, appending each result to ``partial`` (JSON
    lines) and skipping those already there; prints progress."""
    done: dict[tuple, dict] = {}
    if partial and os.path.exists(partial):
        with open(partial) as saved:
            for line in saved:
                if line.strip():
                    row = json.loads(line)
                    done[_key(row)] = row
    todo = [j for j in jobs if _key(j) not in done]
    print(f"{len(jobs)} jobs, {len(jobs) - len(todo)} done before; {len(todo)} to run on "
          f"{workers} workers", flush=True)
    started, log = time.perf_counter(), open(partial, "a") if partial else None
    try:
        with ProcessPoolExecutor(workers, initializer=_warm_up) as pool:
            futures = [pool.submit(measure, j) for j in todo]
            for n, future in enumerate(as_completed(futures), 1):
                row = future.result()
                done[_key(row)] = row
                if log:
                    log.write(json.dumps(row) + "\n")
                    log.flush()
                if n % 20 == 0 or n == len(todo):
                    print(f"  {n}/{len(todo)} jobs, {time.perf_counter() - started:.0f} s",
                          flush=True)
    finally:
        if log:
            log.close()
    return [done[_key(j)] for j in jobs]


def _exact_p(a: list[float], b: list[float]) -> float:
    """Two-sided exact permutation p of the difference of means (1 where nothing varies)."""
    if np.ptp(np.concatenate([a, b])) == 0:
        return 1.0
    return float(permutation_test((a, b), lambda x, y: np.mean(x) - np.mean(y),
                                  permutation_type="independent", n_resamples=np.inf,
                                  alternative="two-sided").pvalue)


def _deviation(value: float, reference: float) -> str:
    """``+D %`` of ``value`` from ``reference``; ``still`` where the reference barely moves."""
    if reference < STILL_SPEED:
        return "still"
    return f"{100 * (value / reference - 1):+.1f} %"


def _paired(values: dict[float, dict[str, float]], dt: float, ref: float,
            floor: float = 1e-12) -> str:
    """``median M (paired +D % of the reference median, Wilcoxon p = P)`` over designs;
    ``(still)`` where the reference median is below ``floor`` (nothing to compare in %)."""
    names = sorted(values[ref])
    x = np.array([values[dt][n] for n in names])
    y = np.array([values[ref][n] for n in names])
    med = float(np.median(x))
    if dt == ref:
        return f"{med:7.3f} (reference)"
    scale = float(np.median(y))
    if abs(scale) < floor:
        return f"{med:7.3f} (still)"
    diff = x - y
    p = float(wilcoxon(x, y).pvalue) if np.any(diff != 0) else 1.0
    return f"{med:7.3f} ({100 * np.median(diff) / scale:+5.1f} %, p = {p:.2g})"


def bodies(args: argparse.Namespace) -> dict[str, str]:
    """What each random design's body is, by today's rules: ``wheels, standing`` (its
    organs hold the chassis clear of the floor), ``wheels, dragging``, ``limbs, no
    wheel``, or ``wheels and limbs``."""
    least = Catalogue.default().ground_clearance
    out = {}
    for i, design in enumerate(random_designs(args.random, args.random_seed)):
        counts = design.traits.organ_counts
        if counts["limb"]:
            out[f"random{i}"] = "wheels and limbs" if counts["wheel"] else "limbs, no wheel"
        else:
            drags = ground_contact(build(design), least).drags
            out[f"random{i}"] = f"wheels, {'dragging' if drags else 'standing'}"
    return out


def summary(rows: list[dict], timesteps: list[float],
            body: dict[str, str] | None = None) -> list[str]:
    """The benchmark's report lines for the measurements ``rows`` (with ``body``, the
    random designs' hk paths by body too: :func:`bodies`)."""
    ref = min(timesteps)
    table: dict[tuple, dict[float, list[dict]]] = {}
    for r in rows:
        table.setdefault((r["robot"], r["kind"]), {}).setdefault(r["timestep"], []).append(r)
    robots = list(dict.fromkeys(r["robot"] for r in rows if r["group"] == "reference"))
    steps = sorted(timesteps, reverse=True)
    lines = [f"physics steps {', '.join(f'{dt:g}' for dt in steps)} s; reference {ref:g} s",
             "reference robots, straight drive: speed m/s (deviation from the reference), "
             "base's share of the floor load, its penetration (mm)"]
    for name in robots:
        by = {dt: table[(name, "drive")][dt][0] for dt in steps}
        v_ref = by[ref]["speed"]
        cells = [f"{dt:g}: {by[dt]['speed']:.3f} ({_deviation(by[dt]['speed'], v_ref)}, "
                 f"{by[dt]['base_share']:.0%}, {by[dt]['base_depth_mm']:.2f})" for dt in steps]
        lines.append(f"  {name:<13} " + " | ".join(cells))
    for kind, field in (("hk", "coverage"), ("hk", "path_m"), ("fixed", "coverage")):
        if not any(k == kind for _, k in table):
            continue
        lines.append(f"reference robots, {kind} {field}: median over seeds [min, max] "
                     "(exact permutation p against the reference step)")
        for name in robots:
            by = {dt: [r[field] for r in table[(name, kind)][dt]] for dt in steps}
            cells = []
            for dt in steps:
                v = by[dt]
                p = "" if dt == ref else f", p = {_exact_p(v, by[ref]):.2f}"
                cells.append(f"{dt:g}: {np.median(v):.3f} [{min(v):.2f}, {max(v):.2f}{p}]")
            lines.append(f"  {name:<13} " + " | ".join(cells))
    for group in ("random", "limbed"):
        names = sorted({r["robot"] for r in rows if r["group"] == group})
        if not names:
            continue
        lines.append(f"{len(names)} {group} designs, paired with the reference step: median "
                     "(median difference, % of the reference median; Wilcoxon p)")
        for kind, field in (("drive", "speed"), ("drive", "base_share"), ("hk", "path_m"),
                            ("hk", "coverage"), ("fixed", "path_m"), ("fixed", "coverage")):
            if (names[0], kind) not in table:
                continue
            values = {dt: {n: table[(n, kind)][dt][0][field] for n in names} for dt in steps}
            floor = STILL_SPEED if field == "speed" else 1e-12
            cells = [f"{dt:g}: {_paired(values, dt, ref, floor)}" for dt in steps]
            lines.append(f"  {kind:<5} {field:<10} " + " | ".join(cells))
        if group == "random" and body and (names[0], "hk") in table:
            lines.append("  hk path_m by body (today's ground rule):")
            for kind_of_body in sorted(set(body.values())):
                some = [n for n in names if body.get(n) == kind_of_body]
                values = {dt: {n: table[(n, "hk")][dt][0]["path_m"] for n in some}
                          for dt in steps}
                cells = [f"{dt:g}: {_paired(values, dt, ref)}" for dt in steps]
                lines.append(f"    {kind_of_body} ({len(some)}) " + " | ".join(cells))
    walls = {dt: [r["wall_s"] for r in rows if r["kind"] != "drive" and r["timestep"] == dt]
             for dt in steps}
    durations = sorted({r["duration"] for r in rows if r["kind"] != "drive"})
    lines.append(f"wall time of a {'/'.join(f'{d:g}' for d in durations)} s episode (hk and "
                 "fixed), mean over robots and seeds, and its ratio to the 0.005 s step's:")
    base = np.mean(walls[0.005]) if walls.get(0.005) else None
    lines.append("  " + " | ".join(
        f"{dt:g}: {np.mean(w):.2f} s" + (f" ({np.mean(w) / base:.2f} x)" if base else "")
        for dt, w in walls.items() if w))
    statuses = sorted({r["status"] for r in rows})
    bad = [f"{r['robot']} {r['kind']} seed {r['seed']} at {r['timestep']:g} s"
           for r in rows if r["status"] != "ok"]
    lines.append(f"statuses: {', '.join(statuses)}" + (f" ({'; '.join(bad[:8])})" if bad
                                                        else ""))
    return lines


def _option(text: str) -> tuple[str, float]:
    """``NAME=NUMBER`` of ``--option``: a numeric field of ``mujoco.MjOption``."""
    name, _, value = text.partition("=")
    if not hasattr(mujoco.MjOption(), name):
        raise argparse.ArgumentTypeError(f"{name!r} is not a MuJoCo option (mujoco.MjOption)")
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected NAME=NUMBER, got {text!r}") from None
    return name, int(number) if number.is_integer() else number


def main() -> None:
    parser = Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=timestep, nargs="+", default=list(TIMESTEPS))
    parser.add_argument("--seeds", type=int, default=5, help="episodes per reference robot")
    parser.add_argument("--random", type=int, default=30, help="random viable designs")
    parser.add_argument("--random-seed", type=int, default=0)
    parser.add_argument("--limbed", type=int, default=10,
                        help="random viable designs with limbs and no wheel")
    parser.add_argument("--limbed-seed", type=int, default=1)
    parser.add_argument("--robots", nargs="*", default=[*REFERENCE_ROBOTS, DRAGGER],
                        choices=[*REFERENCE_ROBOTS, DRAGGER])
    parser.add_argument("--controllers", nargs="*", default=["hk", "fixed"],
                        choices=["hk", "fixed"])
    parser.add_argument("--duration", type=float, default=1200.0)
    parser.add_argument("--option", type=_option, action="append", default=[],
                        metavar="NAME=NUMBER",
                        help="a MuJoCo option of every scene (model.opt), e.g. "
                             "noslip_iterations=5; may be repeated")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", help="write every measurement to this file")
    parser.add_argument("--from-json", help="print the summary of a --json file and exit")
    args = parser.parse_args()
    if args.from_json:
        with open(args.from_json) as saved:
            doc = json.load(saved)
        saved = argparse.Namespace(**doc["args"])
        print("\n".join(summary(doc["rows"], saved.timesteps, bodies(saved))))
        return
    jobs = make_jobs(args)
    started = time.perf_counter()
    rows = run(jobs, args.workers, f"{args.json}.partial.jsonl" if args.json else None)
    print("\n".join(summary(rows, args.timesteps, bodies(args))))
    print(f"benchmark {time.perf_counter() - started:.0f} s")
    if args.json:
        with open(args.json, "w") as out:
            json.dump({"args": vars(args), "rows": rows}, out)
    sys.stdout.flush()


if __name__ == "__main__":
    main()
