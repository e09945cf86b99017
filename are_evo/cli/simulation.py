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
    check_output,
    load,
    load_robot,
    refused,
)
from are_evo.options import count, field_help, real, seconds, seed
from exports.files import write_npy, write_text_atomic


def _episode(args: argparse.Namespace, check: Callable[[], None]):
    """What ``are sim`` and ``are view`` share: the robot of ``args.robot`` (a file, or the
    recorded evaluation of a run directory or bundle: :func:`_recorded`), the task of
    ``args.task`` and the ``--params`` file read (in this order), then ``check`` (the
    command's own checks), then the robot built in the task's arena.

    Returns:
        the scene, the task, a call that runs the episode of ``--controller``,
        ``--duration``, ``--seed`` and ``--profile`` in the scene
        (:func:`are_sim.episode.run_episode` with the options it is given), and the
        recorded evaluation replayed (None for a robot file).
    """
    from are_design import build, decode
    from are_sim.controllers.params_file import parameter_vector
    from are_sim.episode import episode_duration, run_episode
    from are_sim.scene import build_scene
    from are_sim.tasks import get_task

    recorded = _recorded(args)
    design = decode(recorded.genome) if recorded else load_robot(args.robot, args)[0]
    with refused(prefix="--task: ", words=False):
        task = get_task(args.task)
    params = load(args.params, parameter_vector) if args.params else None
    params = np.asarray(recorded.params) if recorded and recorded.params else params
    with refused(prefix="--duration: ", words=False):
        episode_duration(args.duration, task)
    check()
    scene = build_scene(build(design, catalogue=catalogue(args)), task,
                        timestep=args.timestep)

    def run(**options):
        # a refusal: e.g. an Elman vector of the wrong length
        with refused(prefix=f"{args.params or '--controller'}: ", words=False):
            return run_episode(scene, task, args.controller, args.duration, args.seed,
                               params=params, profile=args.profile, **options)

    return scene, task, run, recorded


def _recorded(args: argparse.Namespace):
    """The recorded evaluation that ``args.robot`` names, a run directory's (``--id``) or
    an exported bundle's (:func:`are_evo.evolution.recorded_episode`), its episode set as
    the options (which must not be given); None for a robot file."""
    if not os.path.isdir(args.robot) and Path(args.robot).name != "evaluation.json":
        if args.id is not None:
            raise InputError("--id: replays an evaluation of a run directory, not of a file")
        return None
    from are_evo.evolution import DatabaseError, recorded_episode

    given = [o for o in _RECORDED if getattr(args, o) != args.parser.get_default(o)]
    if given:
        raise InputError(f"{', '.join('--' + o.replace('_', '-') for o in given)}: a replay "
                         "runs the evaluation as it was recorded; leave them out")
    with refused(ValueError, DatabaseError):
        recorded = recorded_episode(args.robot, args.id, trust_task=args.trust_task)
    vars(args).update(recorded.settings)
    return recorded


#: The options a replay takes from its recorded evaluation.
_RECORDED = ("task", "controller", "params", "duration", "seed", "profile", "timestep",
             "voxel_size", "catalogue")


def cmd_sim(args: argparse.Namespace) -> int:
    def check() -> None:
        for option in ("scene_out", "controls_out", "video", "trajectory_out"):
            if getattr(args, option):
                check_output(getattr(args, option), "--" + option.replace("_", "-"))

    scene, task, run, recorded = _episode(args, check)
    if args.scene_out:
        write_text_atomic(args.scene_out, scene.to_xml())
    controls: list | None = [] if args.controls_out else None
    with ExitStack() as stack:
        film = None
        if args.video:
            from are_sim.render import RenderError, VideoRecorder

            with refused(RenderError, prefix="--video: ", words=False):
                film = stack.enter_context(VideoRecorder(
                    args.video, scene.model, body=scene.base_body, fps=args.video_fps,
                    width=args.video_size[0], height=args.video_size[1],
                    distance=args.video_distance, azimuth=args.video_azimuth,
                    elevation=args.video_elevation))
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
    if recorded:
        print(recorded.compared(result.score), file=sys.stderr if args.json else sys.stdout)
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    from are_sim.render import LiveViewer, ViewerClosed

    def check() -> None:
        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise InputError("no display here (neither DISPLAY nor WAYLAND_DISPLAY is set); "
                             "use 'are sim ROBOT --video OUT.mp4' to film the episode instead")

    scene, _, run, recorded = _episode(args, check)
    with LiveViewer(body=scene.base_body) as viewer:
        try:
            result = run(on_control_step=viewer)
        except ViewerClosed as closed:
            print(f"are view: {closed}")
            return 0
        print(result.line())
        if recorded:
            print(recorded.compared(result.score))
        print("close the viewer window to quit")
        viewer.wait()
    return 0


# -- the parsers --------------------------------------------------------------------------


def frame_size(text: str) -> tuple[int, int]:
    """``--video-size WxH``: a frame's width and height in pixels, 16 to 4096 each."""
    width, _, height = text.lower().partition("x")
    try:
        return count(16, 4096)(width), count(16, 4096)(height)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError("expected WIDTHxHEIGHT in pixels, each from 16 to "
                                         f"4096, got {text!r}") from None


def _add_episode_options(p: argparse.ArgumentParser) -> None:
    """The robot and the options of the episode, shared by ``are sim`` and ``are view``."""
    from are_evo.evolution import RunConfig
    from are_sim.names import CONTROLLER_NAMES, DEFAULT_PROFILE, PROFILE_NAMES, TASK_NAMES

    p.add_argument("robot", metavar="ROBOT",
                   help="a genome or design file; or a run directory and --id N, or a "
                        "bundle that 'are best' or 'are select -o' exported: its recorded "
                        "evaluation replayed exactly (its genome, task, controller, "
                        "duration, seed, profile and physics step)")
    p.add_argument("--id", type=count(0), metavar="N",
                   help="the evaluation of the run directory to replay (as 'are runs' "
                        "lists it)")
    p.add_argument("--trust-task", action="store_true",
                   help="replay a run's task that is your own code (package.module:factory)")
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
    p.add_argument("--profile", choices=PROFILE_NAMES, default=DEFAULT_PROFILE,
                   help=field_help(RunConfig, "profile", choices=PROFILE_NAMES))
    add_timestep_option(p)
    p.set_defaults(parser=p)  # a replay refuses the episode options given (_recorded)


def add_sim(sub: argparse._SubParsersAction) -> None:
    from are_design.physics import CONTROL_PERIOD

    p = add_command(sub, "sim", cmd_sim,
                    description="Run one episode in MuJoCo and print the result; a recorded "
                                "evaluation replayed also prints its recorded fitness.")
    _add_episode_options(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--scene-out", metavar="SCENE.xml", help="write the simulated scene MJCF")
    p.add_argument("--controls-out", metavar="CONTROLS.npy",
                   help="write the control vector of every control step")
    p.add_argument("--video", metavar="OUT.mp4", help="film the episode (offscreen OpenGL)")
    p.add_argument("--video-fps", type=real(0.0, 240.0, low_open=True, what="frames per second"),
                   default=round(1 / CONTROL_PERIOD), metavar="FPS",
                   help="the film's frame rate (default %(default)s: real time)")
    p.add_argument("--video-size", type=frame_size, default=(640, 480), metavar="WxH",
                   help="the film's frame size in pixels (default 640x480)")
    p.add_argument("--video-distance", type=real(0.0, 100.0, low_open=True, what="metres"),
                   default=1.2, metavar="M",
                   help="the camera's distance from the robot (default %(default)s m)")
    p.add_argument("--video-azimuth", type=real(-360.0, 360.0, what="degrees"), default=135.0,
                   metavar="DEG", help="the camera's direction about the vertical, from +x "
                                       "(default %(default)g)")
    p.add_argument("--video-elevation", type=real(-90.0, 90.0, what="degrees"), default=-30.0,
                   metavar="DEG", help="the camera's elevation, below 0 looking down "
                                       "(default %(default)g)")
    p.add_argument("--trajectory-out", metavar="OUT.png",
                   help="draw the arena from above with the robot's path")
    add_decode_options(p)


def add_view(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "view", cmd_view,
                    description="Run one episode as 'are sim' does and show it in "
                                "MuJoCo's interactive (passive) viewer in real time, the "
                                "camera following the robot; the window stays open on "
                                "the last state until closed, and closing it earlier "
                                "ends the episode. Needs a display.")
    _add_episode_options(p)
    add_decode_options(p)
