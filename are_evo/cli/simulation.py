"""Simulation commands: ``are sim`` (one episode) and ``are view`` (MuJoCo's viewer)."""

from __future__ import annotations

import argparse
import os
import sys
from contextlib import ExitStack
from pathlib import Path

import numpy as np

from are_evo.cli.common import (
    InputError,
    add_decode_options,
    catalogue,
    check_output_file,
    load,
    load_robot,
    parameter_vector,
    save_npy,
    seconds,
    seed,
)
from exports.files import write_text_atomic


def _robot_and_task(args: argparse.Namespace):
    """The design of ``args.robot`` and the task of ``args.task``."""
    from are_sim.tasks import get_task

    design, _ = load_robot(args.robot, args)
    try:
        return design, get_task(args.task)
    except ValueError as exc:
        raise InputError(f"--task: {exc}") from None


def _scene(design, task, args: argparse.Namespace):
    """The robot in the task's arena."""
    from are_design import build
    from are_sim.scene import build_scene

    return build_scene(build(design, catalogue=catalogue(args)), task)


def cmd_sim(args: argparse.Namespace) -> int:
    from are_sim.episode import run_episode

    design, task = _robot_and_task(args)
    params = load(args.params, parameter_vector) if args.params else None
    for option in ("scene_out", "controls_out", "video", "trajectory_out"):
        if getattr(args, option):
            check_output_file(getattr(args, option), "--" + option.replace("_", "-"))
    scene = _scene(design, task, args)
    if args.scene_out:
        write_text_atomic(args.scene_out, scene.to_xml())
    controls: list | None = [] if args.controls_out else None
    with ExitStack() as stack:
        film = None
        if args.video:
            from are_sim.render import RenderError, VideoRecorder

            try:
                film = stack.enter_context(VideoRecorder(args.video, scene.model,
                                                         body=scene.base_body))
            except RenderError as exc:
                raise InputError(f"--video: {exc}") from None
        try:
            result = run_episode(scene, task, args.controller, args.duration, args.seed,
                                 params=params, controls_out=controls, on_control_step=film,
                                 keep_trajectory=bool(args.trajectory_out))
        except ValueError as exc:  # e.g. an Elman vector of the wrong length
            raise InputError(f"{args.params or '--controller'}: {exc}") from None
    if args.trajectory_out and result.trajectory is not None:
        from are_sim.pictures import draw_trajectory

        Path(args.trajectory_out).parent.mkdir(parents=True, exist_ok=True)
        draw_trajectory(task, result.trajectory, title=f"{task.name}, {result.controller}: "
                        f"score {result.score:.3f}").savefig(args.trajectory_out, dpi=110)
    if args.controls_out:
        save_npy(args.controls_out, np.array(controls).reshape(len(controls), -1))
    if args.json:
        sys.stdout.write(result.to_json())
    else:
        print(f"{result.task} with {result.controller}: score {result.score:.3f} "
              f"({result.status}), {result.sim_time_s:.0f} s simulated in "
              f"{result.wall_time_s:.2f} s, {result.physics_steps} physics steps, "
              f"{result.control_steps} control steps")
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        print("are view: no display here (DISPLAY is not set); use 'are sim ... --video "
              "OUT.mp4' to film an episode instead", file=sys.stderr)
        return 1
    import mujoco.viewer

    scene = _scene(*_robot_and_task(args), args)
    mujoco.viewer.launch(scene.model)
    return 0


# -- the parsers --------------------------------------------------------------------------


def _task_help() -> str:
    from are_sim.tasks import TASKS

    names = list(TASKS)
    return f"{names[0]} (default), {', '.join(names[1:-1])} or {names[-1]}"


def add_sim(sub: argparse._SubParsersAction) -> None:
    from are_sim.episode import CONTROLLERS

    p = sub.add_parser("sim", help="simulate one episode of a robot on a task",
                       description="Run one episode in MuJoCo and print the result.")
    p.add_argument("robot", metavar="GENOME_OR_DESIGN.json")
    p.add_argument("--task", default="explore", help=_task_help())
    p.add_argument("--controller", default="hk", choices=list(CONTROLLERS),
                   help="hk: homeokinesis (default), fixed: random network, elman: --params")
    p.add_argument("--params", metavar="P.json", help="Elman parameters (a JSON list)")
    p.add_argument("--duration", type=seconds, help="simulated seconds (default: the task's)")
    p.add_argument("--seed", type=seed, default=0, help="seed of controller and noise")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--scene-out", metavar="SCENE.xml", help="write the simulated scene MJCF")
    p.add_argument("--controls-out", metavar="CONTROLS.npy",
                   help="write the control vector of every control step")
    p.add_argument("--video", metavar="OUT.mp4", help="film the episode (offscreen OpenGL)")
    p.add_argument("--trajectory-out", metavar="OUT.png",
                   help="draw the arena from above with the robot's path")
    add_decode_options(p)
    p.set_defaults(func=cmd_sim)


def add_view(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("view", help="open the interactive MuJoCo viewer on a robot",
                       description="Open MuJoCo's viewer on a robot in a task's arena "
                                   "(needs a display).")
    p.add_argument("robot", metavar="GENOME_OR_DESIGN.json")
    p.add_argument("--task", default="explore", help="the arena (default explore)")
    add_decode_options(p)
    p.set_defaults(func=cmd_view)
