"""Simulation commands: ``are sim`` (one episode) and ``are view`` (the episode live in
MuJoCo's viewer)."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from contextlib import ExitStack
from pathlib import Path

import numpy as np

from are_evo.cli.common import (
    InputError,
    add_command,
    add_decode_options,
    add_timestep_option,
    catalogue,
    check_output_file,
    load,
    load_robot,
    refused,
    seconds,
    seed,
)
from exports.files import write_npy, write_text_atomic


def _episode(args: argparse.Namespace, check: Callable[[], None]):
    """What ``are sim`` and ``are view`` share: the robot of ``args.robot``, the task of
    ``args.task`` and the ``--params`` file read (in this order), then ``check`` (the
    command's own checks), then the robot built in the task's arena.

    Returns:
        the scene, the task, and a call that runs the episode of ``--controller``,
        ``--duration`` and ``--seed`` in the scene (:func:`are_sim.episode.run_episode`
        with the options it is given).
    """
    from are_design import build
    from are_sim.controllers.params_file import parameter_vector
    from are_sim.episode import run_episode
    from are_sim.scene import build_scene
    from are_sim.tasks import get_task

    design, _ = load_robot(args.robot, args)
    with refused(prefix="--task: ", words=False):
        task = get_task(args.task)
    params = load(args.params, parameter_vector) if args.params else None
    check()
    scene = build_scene(build(design, catalogue=catalogue(args)), task,
                        timestep=args.timestep)

    def run(**options):
        # a refusal: e.g. an Elman vector of the wrong length
        with refused(prefix=f"{args.params or '--controller'}: ", words=False):
            return run_episode(scene, task, args.controller, args.duration, args.seed,
                               params=params, **options)

    return scene, task, run


def cmd_sim(args: argparse.Namespace) -> int:
    def check() -> None:
        for option in ("scene_out", "controls_out", "video", "trajectory_out"):
            if getattr(args, option):
                check_output_file(getattr(args, option), "--" + option.replace("_", "-"))

    scene, task, run = _episode(args, check)
    if args.scene_out:
        write_text_atomic(args.scene_out, scene.to_xml())
    controls: list | None = [] if args.controls_out else None
    with ExitStack() as stack:
        film = None
        if args.video:
            from are_sim.render import RenderError, VideoRecorder

            with refused(RenderError, prefix="--video: ", words=False):
                film = stack.enter_context(VideoRecorder(args.video, scene.model,
                                                         body=scene.base_body))
        result = run(controls_out=controls, on_control_step=film,
                     keep_trajectory=bool(args.trajectory_out))
    if args.trajectory_out and result.trajectory is not None:
        from are_sim.pictures import draw_trajectory

        Path(args.trajectory_out).parent.mkdir(parents=True, exist_ok=True)
        draw_trajectory(task, result.trajectory, title=f"{task.name}, {result.controller}: "
                        f"score {result.score:.3f}").savefig(args.trajectory_out, dpi=110)
    if controls is not None:
        write_npy(args.controls_out, np.array(controls).reshape(len(controls), -1))
    if args.json:
        sys.stdout.write(result.to_json())
    else:
        print(result.line())
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    from are_sim.render import LiveViewer, ViewerClosed

    def check() -> None:
        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise InputError("no display here (neither DISPLAY nor WAYLAND_DISPLAY is set); "
                             "use 'are sim ROBOT --video OUT.mp4' to film the episode instead")

    scene, _, run = _episode(args, check)
    with LiveViewer(body=scene.base_body) as viewer:
        try:
            result = run(on_control_step=viewer)
        except ViewerClosed as closed:
            print(f"are view: {closed}")
            return 0
        print(result.line())
        print("close the viewer window to quit")
        viewer.wait()
    return 0


# -- the parsers --------------------------------------------------------------------------


def _add_episode_options(p: argparse.ArgumentParser) -> None:
    """The options of the episode, shared by ``are sim`` and ``are view``."""
    from are_sim.names import CONTROLLER_NAMES, TASK_NAMES

    names = list(TASK_NAMES)
    p.add_argument("--task", default="explore",
                   help=f"{names[0]} (default), {', '.join(names[1:-1])} or {names[-1]}")
    p.add_argument("--controller", default="hk", choices=list(CONTROLLER_NAMES),
                   help="hk: homeokinesis (default), fixed: random network (the paper's MEFC), "
                        "fixed-are: ARE's MEFC network, elman: --params")
    p.add_argument("--params", metavar="P.json",
                   help="Elman parameters, or fixed-are's weight and bias (a JSON list)")
    p.add_argument("--duration", type=seconds, help="simulated seconds (default: the task's)")
    p.add_argument("--seed", type=seed, default=0, help="seed of controller and noise")
    add_timestep_option(p)


def add_sim(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "sim", cmd_sim, "robot",
                    description="Run one episode in MuJoCo and print the result.")
    _add_episode_options(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--scene-out", metavar="SCENE.xml", help="write the simulated scene MJCF")
    p.add_argument("--controls-out", metavar="CONTROLS.npy",
                   help="write the control vector of every control step")
    p.add_argument("--video", metavar="OUT.mp4", help="film the episode (offscreen OpenGL)")
    p.add_argument("--trajectory-out", metavar="OUT.png",
                   help="draw the arena from above with the robot's path")
    add_decode_options(p)


def add_view(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "view", cmd_view, "robot",
                    description="Run one episode as 'are sim' does and show it in "
                                "MuJoCo's interactive (passive) viewer in real time, the "
                                "camera following the robot; the window stays open on "
                                "the last state until closed, and closing it earlier "
                                "ends the episode. Needs a display.")
    _add_episode_options(p)
    add_decode_options(p)
