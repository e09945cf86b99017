"""Episode benchmark (docs/method/simulation.md, "Timing"): exploration under homeokinesis.

Run: ``python benchmarks/bench_episode.py [--designs 50] [--duration 1200] [--timestep S]``.
For random viable designs it prints (a) the wall time of a full exploration episode:
median, mean, 90th percentile and max (a run's throughput is set by the mean, its slow
tail by the p90); (b) the ratio of that wall time to bare MuJoCo replaying the same
episode (same scene, the recorded controls set before each ``mj_step(model, data,
nstep=k)``), and the same ratio measured inside the episode itself (its wall time over
the time spent in ``mj_step``: immune to the load of a busy machine drifting between
the two runs, and a little pessimistic: the timer's own call counts as overhead);
(c) physics steps per second and the real-time factor; (d) what the first episode of a
process costs extra (numba loading its compiled kernels from the cache, or compiling
them where there is none); and the statuses. A short episode runs first, so that
(a)-(c) measure the steady state an evolution's worker sees. With ``--repeats R`` each
episode and each replay runs R times, alternating, and the fastest of each counts
(steadier on a busy machine). ``--against S`` also runs every design's episode at the
physics step S, alternating with the one at ``--timestep`` (which goes first on every
other design), and prints (e) the ratio of the two mean wall times: side by side, so
that the load of the machine falls on both alike. With ``--stability N`` it instead
runs N designs and counts unstable episodes.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np
from _timing import wall_line

from are_design import build, decode, random_genome
from are_design.physics import TIMESTEP, control_substeps
from are_evo.cli.common import Parser, timestep
from are_sim import build_scene, get_task, run_episode


def viable_designs(count: int, seed: int):
    rng = np.random.default_rng(seed)
    while count:
        design = decode(random_genome(rng))
        if design.viable:
            count -= 1
            yield design


_MJ_STEP = mujoco.mj_step
_in_mj_step = [0.0]


def _timed_mj_step(model, data, nstep=1):
    """``mujoco.mj_step`` that adds the time it takes to ``_in_mj_step``."""
    start = time.perf_counter()
    _MJ_STEP(model, data, nstep=nstep)
    _in_mj_step[0] += time.perf_counter() - start


def replay(scene, controls: list[np.ndarray]) -> float:
    """Wall time of bare MuJoCo applying the recorded controls, one mj_step call each."""
    model = scene.model
    data = mujoco.MjData(model)
    substeps = control_substeps(model.opt.timestep)
    start = time.perf_counter()
    mujoco.mj_forward(model, data)
    for ctrl in controls:
        data.ctrl[:] = ctrl
        _MJ_STEP(model, data, nstep=substeps)
    return time.perf_counter() - start


def _fastest(robot, task, args) -> float:
    """The fastest of ``--repeats`` episodes of ``robot`` at the ``--against`` step, s."""
    scene = build_scene(robot, task, timestep=args.against)
    return min(run_episode(scene, task, "hk", args.duration, seed=0).wall_time_s
               for _ in range(args.repeats))


def main() -> None:
    parser = Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=50)
    parser.add_argument("--duration", type=float, default=1200.0)
    parser.add_argument("--timestep", type=timestep, default=TIMESTEP)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=1,
                        help="run each episode and replay this often; the fastest counts")
    parser.add_argument("--stability", type=int, default=0,
                        help="run this many designs and only count the unstable episodes")
    parser.add_argument("--against", type=timestep,
                        help="also time every episode at this step, side by side")
    args = parser.parse_args()
    task = get_task("explore")
    warm = build_scene(build(next(viable_designs(1, args.seed + 1))), task,
                       timestep=args.timestep)
    first = run_episode(warm, task, "hk", 1.0, seed=0).wall_time_s
    again = run_episode(warm, task, "hk", 1.0, seed=0).wall_time_s
    if args.stability:
        statuses: dict[str, int] = {}
        for design in viable_designs(args.stability, args.seed):
            result = run_episode(build(design), task, "hk", args.duration, seed=0,
                                 timestep=args.timestep)
            statuses[result.status] = statuses.get(result.status, 0) + 1
        print(f"stability: {args.stability} random viable designs, {args.duration:g} s "
              f"exploration, dt {args.timestep:g} s: {statuses}")
        return
    walls, ratios, inside, rates, scores, statuses = [], [], [], [], [], {}
    against: list[float] = []
    for n, design in enumerate(viable_designs(args.designs, args.seed)):
        robot = build(design)
        if args.against and n % 2:  # the other step first on every other design
            against.append(_fastest(robot, task, args))
        scene = build_scene(robot, task, timestep=args.timestep)
        controls: list[np.ndarray] = []
        _in_mj_step[0] = 0.0
        mujoco.mj_step = _timed_mj_step  # the runner looks it up at the start of an episode
        try:
            result = run_episode(scene, task, "hk", args.duration, seed=0,
                                 controls_out=controls)
        finally:
            mujoco.mj_step = _MJ_STEP
        if args.against and not n % 2:
            against.append(_fastest(robot, task, args))
        inside.append(result.wall_time_s / _in_mj_step[0] if _in_mj_step[0] else np.nan)
        statuses[result.status] = statuses.get(result.status, 0) + 1
        if result.status != "ok":
            continue
        wall, bare = result.wall_time_s, replay(scene, controls)
        for _ in range(args.repeats - 1):
            wall = min(wall, run_episode(scene, task, "hk", args.duration, seed=0,
                                         controls_out=[]).wall_time_s)
            bare = min(bare, replay(scene, controls))
        walls.append(wall)
        ratios.append(wall / bare)
        rates.append(result.physics_steps / wall)
        scores.append(result.score)
    walls_a, ratios_a = np.array(walls), np.array(ratios)
    print(f"designs: {args.designs} random viable (seed {args.seed}); exploration "
          f"{args.duration:g} s, dt {args.timestep:g} s, homeokinesis; statuses {statuses}; "
          f"best of {args.repeats}")
    median, mean = np.median(walls_a), walls_a.mean()
    print(f"(a) episode wall time:   {wall_line(walls)} (targets: mean <= 1.5 s, "
          "p90 <= 2 x median, one core)")
    print(f"(b) toolkit / bare MuJoCo replay: median {np.median(ratios_a):.3f}, max "
          f"{ratios_a.max():.3f} (target <= 1.1); in-run episode / its mj_step time: median "
          f"{np.median(inside):.3f}, max {np.max(inside):.3f}")
    print(f"(c) physics steps/s:     median {np.median(rates):.0f}; real-time factor median "
          f"{args.duration / median:.0f}x")
    print(f"(d) first episode of the process: {first - again:.2f} s extra (numba kernels "
          "loaded from the cache, or compiled)")
    if args.against:
        print(f"(e) side by side at dt {args.against:g} s: {wall_line(against)}; mean at "
              f"{args.timestep:g} s / mean at {args.against:g} s = "
              f"{walls_a.mean() / np.mean(against):.3f} (target <= 0.4 against 0.005 s)")
    print(f"exploration score:       median {np.median(scores):.3f}, max {max(scores):.3f}")
    print(f"paper: 64 CPUs x 40 h / 10000 evaluations = {64 * 40 * 60 / 10000:.1f} "
          f"CPU-minutes per evaluation; here {mean / 60:.3f} CPU-minutes (the mean episode)")


if __name__ == "__main__":
    main()
