"""Where the physics time goes, per task and per design (issue: cheaper contacts).

Run: ``python benchmarks/bench_physics.py [--designs 8] [--explore-duration 300]``.
For ``--designs`` random viable designs in every task it runs one episode under the fixed
controller (each task's own duration; the exploration task ``--explore-duration``) and
prints, per task, the median over the designs of: the microseconds of one physics step
(the episode's wall time over its steps, one core), the robot's collision geoms, the
contacts per step by what they touch (``floor``: the plane, ``terrain``: a height field,
``walls``: the arena's boxes, ``object``: the push task's box, ``self``: two parts of the
robot), the constraint rows (``nefc``) and the solver's iterations per step. A second,
short episode (``--timer-duration``) with MuJoCo's timers on (``mujoco.set_mjcb_time``)
gives the share of a step spent in collision detection, in making the constraints and
in the constraint solver; the timer calls slow that episode, so its shares are read, not
its times.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import mujoco
import numpy as np
from bench_exploration import random_designs

from are_design import build
from are_sim import build_scene, get_task, run_episode

TASKS = ("explore", "locomotion", "rough", "hill", "push")
KINDS = ("floor", "terrain", "walls", "object", "self")
TIMERS = {"collision": mujoco.mjtTimer.mjTIMER_POS_COLLISION,
          "making constraints": mujoco.mjtTimer.mjTIMER_POS_MAKE,
          "solver": mujoco.mjtTimer.mjTIMER_CONSTRAINT}


class ContactSampler:
    """The ``on_control_step`` hook: contacts by kind, constraint rows, solver iterations."""

    def __init__(self, model: mujoco.MjModel, base: int) -> None:
        self.robot = model.body_rootid[model.geom_bodyid] == base  # the base and below it
        kind = np.full(model.ngeom, "object", dtype=object)
        world = model.geom_bodyid == 0
        kind[world & (model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE)] = "floor"
        kind[world & (model.geom_type == mujoco.mjtGeom.mjGEOM_HFIELD)] = "terrain"
        kind[world & (model.geom_type == mujoco.mjtGeom.mjGEOM_BOX)] = "walls"
        self.kind = kind
        self.contacts: Counter[str] = Counter()
        self.nefc, self.iterations, self.samples = 0, 0, 0

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        geom1, geom2 = data.contact.geom1[:data.ncon], data.contact.geom2[:data.ncon]
        both = self.robot[geom1] & self.robot[geom2]
        self.contacts["self"] += int(both.sum())
        other = np.where(self.robot[geom1], geom2, geom1)[~both]
        self.contacts.update(self.kind[other].tolist())
        self.nefc += data.nefc
        self.iterations += int(data.solver_niter[0])
        self.samples += 1


def measure(design, task_name: str, duration: float | None, timer_duration: float) -> dict:
    task = get_task(task_name)
    scene = build_scene(build(design), task)
    sampler = ContactSampler(scene.model, scene.base_body)
    result = run_episode(scene, task, "fixed", duration or task.duration, seed=0,
                         on_control_step=sampler)
    row = {"us_per_step": 1e6 * result.wall_time_s / max(result.physics_steps, 1),
           "geoms": int((sampler.robot & ((scene.model.geom_contype
                                            | scene.model.geom_conaffinity) > 0)).sum()),
           "nefc": sampler.nefc / sampler.samples,
           "iterations": sampler.iterations / sampler.samples,
           "status": result.status}
    row |= {k: sampler.contacts[k] / sampler.samples for k in KINDS}
    shares: dict[str, float] = {}

    def read_timers(model: mujoco.MjModel, data: mujoco.MjData) -> None:
        step = data.timer[mujoco.mjtTimer.mjTIMER_STEP].duration
        shares.update({k: data.timer[t].duration / step for k, t in TIMERS.items()})

    mujoco.set_mjcb_time(time.perf_counter)
    try:
        run_episode(build_scene(build(design), task), task, "fixed", timer_duration, seed=0,
                    on_control_step=read_timers)
    finally:
        mujoco.set_mjcb_time(None)
    return row | shares


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=8)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--explore-duration", type=float, default=300.0)
    parser.add_argument("--timer-duration", type=float, default=20.0)
    args = parser.parse_args()
    designs = random_designs(args.designs, args.seed)
    print(f"{args.designs} random viable designs (seed {args.seed}), fixed controller, one "
          f"episode per task (explore {args.explore_duration:g} s); medians over the designs")
    print(f"{'task':<10} {'us/step':>7} {'geoms':>5} "
          + " ".join(f"{k:>7}" for k in KINDS)
          + f" {'nefc':>6} {'iter':>5} " + " ".join(f"{k:>18}" for k in TIMERS))
    for task_name in TASKS:
        duration = args.explore_duration if task_name == "explore" else None
        rows = [measure(d, task_name, duration, args.timer_duration) for d in designs]

        def med(key: str, rows: list[dict] = rows) -> float:
            return float(np.median([r[key] for r in rows]))

        statuses = Counter(r["status"] for r in rows)
        print(f"{task_name:<10} {med('us_per_step'):7.1f} {med('geoms'):5.0f} "
              + " ".join(f"{med(k):7.2f}" for k in KINDS)
              + f" {med('nefc'):6.1f} {med('iterations'):5.1f} "
              + " ".join(f"{med(k):18.0%}" for k in TIMERS)
              + ("" if set(statuses) == {"ok"} else f"  statuses {dict(statuses)}"))


if __name__ == "__main__":
    main()
