"""The ``are`` command line.

Every command reads its inputs fully and checks them before it writes anything; bad input
ends with one line on stderr (``are: FILE: problem``) and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable, Sequence
from contextlib import ExitStack
from pathlib import Path

import numpy as np

from are_design import Catalogue, Design, FormatError, Genome, decode
from are_design.grid import DEFAULT_VOXEL_SIZE
from exports.files import atomic_write, write_text_atomic

EXIT_BAD_INPUT = 2


class InputError(Exception):
    """Bad user input: the message is the whole line to print."""


def _read(path: str) -> str:
    try:
        return Path(path).read_text()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, expected a file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read ({exc})") from None


def _load(path: str, parse: Callable[[str], object]) -> object:
    try:
        return parse(_read(path))
    except FormatError as exc:
        raise InputError(f"{path}: {exc}") from None


def load_genome(path: str) -> Genome:
    """Read a genome file, or raise InputError naming the file and the problem."""
    return _load(path, Genome.from_json)  # type: ignore[return-value]


def load_robot(path: str, args: argparse.Namespace) -> tuple[Design, Genome | None]:
    """Read a genome (decoded here) or a design file: the design, and the genome if any."""
    text = _read(path)
    try:
        kind = json.loads(text).get("format") if text.lstrip().startswith("{") else None
    except json.JSONDecodeError:
        kind = None
    if kind == "are-design":
        return _load(path, Design.from_json), None  # type: ignore[return-value]
    genome = _load(path, Genome.from_json)
    return _decode(genome, args), genome  # type: ignore[arg-type]


def _catalogue(args: argparse.Namespace) -> Catalogue | None:
    return _load(args.catalogue, Catalogue.from_json) if args.catalogue else None  # type: ignore


def _decode(genome: Genome, args: argparse.Namespace) -> Design:
    catalogue = _catalogue(args)
    try:
        return decode(genome, voxel_size=args.voxel_size, catalogue=catalogue)
    except ValueError as exc:
        raise InputError(f"--voxel-size: {exc}") from None


def design_summary(design: Design) -> str:
    """A readable summary: voxels, extents, organs by type, viability, repairs."""
    traits = design.traits
    ex = " x ".join(f"{v * 1000:.1f}" for v in traits.extents)
    organs = ", ".join(f"{n} {t}" for t, n in traits.organ_counts.items())
    lines = [
        f"voxels:    {traits.voxel_count} (edge {design.voxel_size * 1000:.1f} mm)",
        f"extents:   {ex} mm (x, y, z)",
        f"organs:    {len(design.organs)}: {organs}",
        "viable:    " + ("yes" if design.viable else f"no ({design.reason})"),
    ]
    r = design.repairs
    lines.append(
        "repress:   CPPN chassis {cppn_voxels} voxels{base}; removed {removed_head_column} in "
        "the head column, {removed_disconnected} disconnected, {removed_overhang} "
        "overhanging; filled {filled_manifold} for manifold contact, {filled_cavity} "
        "cavity".format(**r, base=" (did not touch the base ring: ring only)"
                        if r.get("base_replaced") else ""))
    counts: dict[str, int] = {}
    for rejection in design.rejected:
        counts[rejection.rule] = counts.get(rejection.rule, 0) + 1
    rejected = ", ".join(f"{n} {rule}" for rule, n in sorted(counts.items())) or "none"
    lines.append(f"rejected:  {len(design.rejected)} organ candidates ({rejected})")
    for k, organ in enumerate(design.organs):
        x, y, z = organ.voxel
        lines.append(f"  organ {k}: {organ.type:<6} voxel ({x:+d}, {y:+d}, {z:+d}) "
                     f"normal ({organ.normal[0]:+d}, {organ.normal[1]:+d}, 0)")
    return "\n".join(lines)


# -- commands ---------------------------------------------------------------------------


def cmd_quickstart(args: argparse.Namespace) -> int:
    genome = Genome.random(np.random.default_rng(args.seed))
    design = _decode(genome, args)
    print(f"A random ARE robot (seed {args.seed}):")
    print(design_summary(design))
    if args.output:
        write_text_atomic(Path(args.output) / "genome.json", genome.to_json())
        write_text_atomic(Path(args.output) / "design.json", design.to_json())
        print(f"wrote {args.output}/genome.json and {args.output}/design.json")
    return 0


def cmd_random(args: argparse.Namespace) -> int:
    genome = Genome.random(np.random.default_rng(args.seed))
    write_text_atomic(args.output, genome.to_json())
    print(f"wrote {args.output}: {len(genome.hidden)} hidden neurons, {len(genome.links)} links")
    return 0


def cmd_mutate(args: argparse.Namespace) -> int:
    child = load_genome(args.genome).mutate(np.random.default_rng(args.seed))
    write_text_atomic(args.output, child.to_json())
    print(f"wrote {args.output}: {len(child.hidden)} hidden neurons, {len(child.links)} links")
    return 0


def cmd_design(args: argparse.Namespace) -> int:
    design = _decode(load_genome(args.genome), args)
    if args.output:
        write_text_atomic(args.output, design.to_json())
    if args.json:
        sys.stdout.write(design.to_json())
    else:
        print(design_summary(design))
        if args.output:
            print(f"wrote {args.output}")
    return 0


def _printer(args: argparse.Namespace):
    from are_design.profiles import load_profiles

    try:
        return load_profiles().printer(args.printer)
    except ValueError as exc:
        raise InputError(f"--printer: {exc}") from None


def cmd_check(args: argparse.Namespace) -> int:
    from are_design.printability import check_design

    design, _ = load_robot(args.robot, args)
    _, verdict = check_design(design, catalogue=_catalogue(args), printer=_printer(args))
    print(verdict.to_json() if args.json else verdict.summary(), end="\n" * (not args.json))
    return 0 if verdict.printable else 1


def cmd_export(args: argparse.Namespace) -> int:
    from exports.bundle import ExportError, export_bundle

    design, genome = load_robot(args.robot, args)
    if not design.viable and not args.force:
        raise InputError(f"{args.robot}: the design is not viable ({design.reason}); "
                         "pass --force to export it anyway")
    formats = [f.strip() for f in args.formats.split(",") if f.strip()]
    try:
        bundle = export_bundle(design, args.output, genome=genome, catalogue=_catalogue(args),
                               printer=_printer(args), formats=formats,
                               overwrite=args.overwrite)
    except ExportError as exc:
        raise InputError(str(exc)) from None
    print(f"wrote {len(bundle.files)} files to {bundle.directory}/:")
    for name in bundle.files:
        print(f"  {name}")
    print(bundle.report.summary())
    return 0


def cmd_sim(args: argparse.Namespace) -> int:
    from are_design import build
    from are_sim.episode import run_episode
    from are_sim.scene import build_scene
    from are_sim.tasks import get_task

    design, _ = load_robot(args.robot, args)
    try:
        task = get_task(args.task)
    except ValueError as exc:
        raise InputError(f"--task: {exc}") from None
    params = None
    if args.params:
        params = _load(args.params, _parameter_vector)
    if args.duration is not None and not args.duration > 0:
        raise InputError(f"--duration: must be positive seconds, got {args.duration}")
    scene = build_scene(build(design, catalogue=_catalogue(args)), task)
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
        _save_npy(args.controls_out, np.array(controls).reshape(len(controls), -1))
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

    from are_design import build
    from are_sim.scene import build_scene
    from are_sim.tasks import get_task

    design, _ = load_robot(args.robot, args)
    try:
        task = get_task(args.task)
    except ValueError as exc:
        raise InputError(f"--task: {exc}") from None
    scene = build_scene(build(design, catalogue=_catalogue(args)), task)
    mujoco.viewer.launch(scene.model)
    return 0


def _parameter_vector(text: str) -> np.ndarray:
    try:
        values = json.loads(text)
    except json.JSONDecodeError as exc:
        raise FormatError(f"not JSON ({exc.msg} at line {exc.lineno})") from None
    if isinstance(values, dict):
        values = values.get("params")
    vector = np.asarray(values, dtype=float) if isinstance(values, list) else None
    if vector is None or vector.ndim != 1 or not np.all(np.isfinite(vector)):
        raise FormatError("expected a JSON list of finite numbers (or {\"params\": [...]})")
    return vector


def _save_npy(path: str, array: np.ndarray) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda temp: np.save(temp, array), lambda temp: None)


# -- parser -----------------------------------------------------------------------------


def _decode_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--voxel-size", type=float, default=DEFAULT_VOXEL_SIZE,
                        help="voxel edge in metres (default %(default)s)")
    parser.add_argument("--catalogue", metavar="FILE",
                        help="component catalogue JSON (default: the shipped one)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``are`` and its commands."""
    parser = argparse.ArgumentParser(
        prog="are", description="ARE toolkit: evolve manufacturable voxel robots.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("quickstart", help="make a random robot and print its design",
                       description="Make a random robot on the embedded defaults and print "
                                   "its design summary.")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("-o", "--output", metavar="DIR", help="also write genome.json, design.json")
    _decode_options(p)
    p.set_defaults(func=cmd_quickstart)

    p = sub.add_parser("random", help="write a random genome",
                       description="Write a random CPPN genome (JSON).")
    p.add_argument("--seed", type=int, required=True, help="random seed")
    p.add_argument("-o", "--output", required=True, metavar="GENOME.json")
    p.set_defaults(func=cmd_random)

    p = sub.add_parser("mutate", help="write a mutated copy of a genome",
                       description="Mutate a genome (parameters and structure) into a child.")
    p.add_argument("genome", metavar="GENOME.json")
    p.add_argument("--seed", type=int, required=True, help="random seed")
    p.add_argument("-o", "--output", required=True, metavar="CHILD.json")
    p.set_defaults(func=cmd_mutate)

    p = sub.add_parser("design", help="decode a genome and summarise the design",
                       description="Decode a genome through the repress rules into a design.")
    p.add_argument("genome", metavar="GENOME.json")
    p.add_argument("-o", "--output", metavar="DESIGN.json", help="write the design JSON")
    p.add_argument("--json", action="store_true", help="print the design JSON on stdout")
    _decode_options(p)
    p.set_defaults(func=cmd_design)

    p = sub.add_parser("check", help="print the printability report of a robot",
                       description="Build the printed chassis and check it for printing. "
                                   "Exit status 0: printable, 1: not printable, 2: bad input.")
    p.add_argument("robot", metavar="GENOME_OR_DESIGN.json")
    p.add_argument("--printer", help="printer profile: taz6 (default), mk4, x1c")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    _decode_options(p)
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("export", help="write the export bundle of a robot",
                       description="Write chassis.stl, parts/, robot.urdf, robot.usda, "
                                   "robot.xml, design.json, report.json, report.md and "
                                   "preview.png into a directory.")
    p.add_argument("robot", metavar="GENOME_OR_DESIGN.json")
    p.add_argument("-o", "--output", required=True, metavar="DIR")
    p.add_argument("--printer", help="printer profile: taz6 (default), mk4, x1c")
    p.add_argument("--formats", default="stl,urdf,usd,mjcf",
                   help="comma-separated subset of stl,urdf,usd,mjcf (default: all)")
    p.add_argument("--force", action="store_true", help="export a non-viable design too")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing, non-empty output directory")
    _decode_options(p)
    p.set_defaults(func=cmd_export)

    p = sub.add_parser("sim", help="simulate one episode of a robot on a task",
                       description="Run one episode in MuJoCo and print the result.")
    p.add_argument("robot", metavar="GENOME_OR_DESIGN.json")
    p.add_argument("--task", default="explore",
                   help="explore (default), locomotion, rough, hill or push")
    p.add_argument("--controller", default="hk", choices=["hk", "fixed", "elman"],
                   help="hk: homeokinesis (default), fixed: random network, elman: --params")
    p.add_argument("--params", metavar="P.json", help="Elman parameters (a JSON list)")
    p.add_argument("--duration", type=float, help="simulated seconds (default: the task's)")
    p.add_argument("--seed", type=int, default=0, help="seed of controller and noise")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--scene-out", metavar="SCENE.xml", help="write the simulated scene MJCF")
    p.add_argument("--controls-out", metavar="CONTROLS.npy",
                   help="write the control vector of every control step")
    p.add_argument("--video", metavar="OUT.mp4", help="film the episode (offscreen OpenGL)")
    p.add_argument("--trajectory-out", metavar="OUT.png",
                   help="draw the arena from above with the robot's path")
    _decode_options(p)
    p.set_defaults(func=cmd_sim)

    p = sub.add_parser("view", help="open the interactive MuJoCo viewer on a robot",
                       description="Open MuJoCo's viewer on a robot in a task's arena "
                                   "(needs a display).")
    p.add_argument("robot", metavar="GENOME_OR_DESIGN.json")
    p.add_argument("--task", default="explore", help="the arena (default explore)")
    _decode_options(p)
    p.set_defaults(func=cmd_view)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``are`` command line; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except InputError as exc:
        print(f"are: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
