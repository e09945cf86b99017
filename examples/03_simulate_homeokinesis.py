"""Simulate a robot under homeokinesis, film it and draw where it went.

    python examples/03_simulate_homeokinesis.py [ROBOT.json] [--task explore]
        [--duration 120] [-o DIR]

ROBOT.json is a genome or a design file; without one, the robot of seed 4. The episode
runs in MuJoCo with the homeokinetic controller (the MEHK preset) and gives the task's
score. It writes DIR/episode.mp4 (a camera that follows the robot; needs offscreen
OpenGL, e.g. Mesa's EGL: without it the video is skipped with a message),
DIR/trajectory.png (the arena from above, the robot's path coloured by time and, for
exploration, the cells it visited) and DIR/result.json.
"""

from __future__ import annotations

import argparse
import sys
from contextlib import ExitStack
from pathlib import Path

import numpy as np

from are_design import build, decode, load_robot, random_genome
from are_sim import (
    TASKS,
    RenderError,
    VideoRecorder,
    build_scene,
    draw_trajectory,
    get_task,
    run_episode,
)
from exports.files import write_text_atomic


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robot", nargs="?", type=Path,
                        help="a genome or design JSON file (default: the robot of seed 4)")
    parser.add_argument("--task", choices=list(TASKS), default="explore",
                        help="the arena and score (default explore)")
    parser.add_argument("--duration", type=float, default=120.0,
                        help="simulated seconds (default 120, about 40 s with the video "
                             "on 2 cores; the exploration task's own is 1200)")
    parser.add_argument("--seed", type=int, default=0, help="controller and noise seed")
    parser.add_argument("-o", "--output", type=Path, default=Path("03_simulate_homeokinesis"),
                        help="output directory (default ./03_simulate_homeokinesis)")
    parser.add_argument("--quick", action="store_true",
                        help="a 5 s episode and a small video (what the tests run)")
    args = parser.parse_args(argv)
    duration, frame = (5.0, (160, 120)) if args.quick else (args.duration, (640, 480))

    if args.robot is None:
        design = decode(random_genome(np.random.default_rng(4)))
    else:
        design, _ = load_robot(args.robot)  # a design file, or a genome decoded
    task = get_task(args.task)
    scene = build_scene(build(design), task)  # the robot in the task's arena
    args.output.mkdir(parents=True, exist_ok=True)
    video = args.output / "episode.mp4"

    with ExitStack() as stack:
        try:  # one frame per control step (0.1 s), played at 30 frames per second
            film = stack.enter_context(VideoRecorder(video, scene.model, body=scene.base_body,
                                                     width=frame[0], height=frame[1]))
        except RenderError as exc:
            film = None
            print(f"video skipped: {exc}")
        result = run_episode(scene, task, "hk", duration, seed=args.seed,
                             keep_trajectory=True, on_control_step=film)
    print(f"{task.name} under homeokinesis: score {result.score:.3f} ({result.status}), "
          f"{result.sim_time_s:.0f} s simulated in {result.wall_time_s:.2f} s")
    if "cells_visited" in result.summary:
        print(f"visited {result.summary['cells_visited']} of 64 cells")

    picture = args.output / "trajectory.png"
    draw_trajectory(task, result.trajectory, title=f"{task.name} under homeokinesis, "
                    f"{duration:g} s: score {result.score:.3f}").savefig(picture, dpi=110)
    result_json = write_text_atomic(args.output / "result.json", result.to_json())
    if film is not None:
        print(f"wrote {video} ({film.frames} frames)")
    print(f"wrote {picture} and {result_json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
