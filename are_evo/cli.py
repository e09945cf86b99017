"""The ``are`` command line.

Every command reads its inputs fully and checks them before it writes anything; bad input
ends with one line on stderr (``are: FILE: problem``) and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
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
    from are_evo.database import FILENAME

    out = Path(args.output)
    run_dir, best_dir = out / "run", out / "best"
    evolve = ["evolve", run_dir, "--method", "mehk", "--budget", args.budget,
              "--population", args.population, "--duration", args.duration,
              "--seed", args.seed, "--executor", "process"]
    evolve += ["--workers", args.workers] if args.workers is not None else []
    evolve += ["--resume"] if (run_dir / FILENAME).exists() else []
    status = run_command(evolve)
    if status != 0:
        return status
    status = run_command(["best", run_dir, "-n", 1, "-o", best_dir, "--overwrite"])
    if status == 0:
        print(f"next: 'are runs {run_dir}' for the run, {best_dir}/ for the printable files "
              f"(chassis.stl, robot.urdf, robot.usda, robot.xml, report.md, "
              "bom.csv, assembly.html)")
    return status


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
    from exports.slicer import SlicerError

    design, genome = load_robot(args.robot, args)
    if not design.viable and not args.force:
        raise InputError(f"{args.robot}: the design is not viable ({design.reason}); "
                         "pass --force to export it anyway")
    formats = [f.strip() for f in args.formats.split(",") if f.strip()]
    try:
        bundle = export_bundle(design, args.output, genome=genome, catalogue=_catalogue(args),
                               printer=_printer(args), formats=formats,
                               overwrite=args.overwrite, use_slicer=args.slice)
    except ExportError as exc:
        raise InputError(str(exc)) from None
    except SlicerError as exc:
        raise InputError(f"--slice: {exc}") from None
    print(f"wrote {len(bundle.files)} files to {bundle.directory}/:")
    for name in bundle.files:
        print(f"  {name}")
    print(bundle.report.summary())
    print(f"assembly: {bundle.plan.verdict()}")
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


# -- evolution --------------------------------------------------------------------------

#: The options of ``are evolve`` that are part of a run's configuration, and their flags.
_CONFIG_FLAGS = {"method": "--method", "budget": "--budget", "population": "--population",
                 "duration": "--duration", "seed": "--seed", "task": "--task",
                 "profile": "--profile"}


def _new_config(run_dir: Path, args: argparse.Namespace):
    """The configuration of a new run in ``run_dir``, or InputError."""
    from are_evo.ame import RunConfig
    from are_evo.database import FILENAME, only_leftovers

    if run_dir.exists() and not run_dir.is_dir():
        raise InputError(f"{run_dir}: is a file, expected a run directory")
    if run_dir.exists() and not only_leftovers(run_dir):
        hint = " (it holds a run: pass --resume to continue it)" if (
            run_dir / FILENAME).exists() else ""
        raise InputError(f"{run_dir}: exists and is not empty{hint}; choose a new RUN_DIR")
    given = {k: getattr(args, k) for k in _CONFIG_FLAGS if getattr(args, k) is not None}
    try:
        return RunConfig(**given)
    except ValueError as exc:
        raise InputError(f"evolve: {exc}") from None


def _resumed_run(run_dir: Path, args: argparse.Namespace) -> tuple:
    """A stored run's database, configuration and loop as last committed, or InputError."""
    import sqlite3

    from are_evo.ame import AME, RunConfig
    from are_evo.database import FILENAME, DatabaseError, RunDatabase

    try:
        database = RunDatabase.open(run_dir / FILENAME)
    except DatabaseError as exc:
        raise InputError(str(exc)) from None
    try:
        config = RunConfig.from_dict(database.run_info().config)
        state = database.state()
        ame = AME.from_state(state, database.genomes(i for i, _ in state["population"]))
        (counted,) = database.query("SELECT count(*) FROM evaluation WHERE counted = 1")[0]
        if counted != ame.counted:
            raise ValueError(f"{counted} counted evaluations recorded, {ame.counted} in the "
                             "saved state")
        for name, flag in _CONFIG_FLAGS.items():
            value = getattr(args, name)
            if value is not None and value != getattr(config, name):
                database.close()
                raise InputError(f"{flag} {value}: the run was started with "
                                 f"{getattr(config, name)}, and a resumed run keeps its "
                                 "configuration")
    except (ValueError, KeyError, TypeError, sqlite3.DatabaseError) as exc:
        database.close()
        raise InputError(f"{database.path}: corrupt run state ({exc})") from None
    return database, config, ame


def _fitness_line(ame) -> str:
    fitness = sorted(ame.population.values())
    if not fitness:
        return "no population yet"
    return f"best {fitness[-1]:.4f}, median {float(np.median(fitness)):.4f}"


class _Progress:
    """The live progress of ``are evolve``: a bar on a terminal, else a log line every
    ``every_s`` seconds (and at the end).

    Args:
        ame: the loop being driven.
        stream: where to write (default: standard output).
        every_s: seconds between log lines off a terminal.
    """

    def __init__(self, ame, stream=None, every_s: float = 30.0) -> None:
        import time

        stream = stream or sys.stdout
        self._clock = time.monotonic
        self._ame, self._stream, self._every_s = ame, stream, every_s
        self._start, self._start_counted = self._clock(), ame.counted
        self._last_line = self._start
        self._bar = None
        if stream.isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=ame.budget, initial=ame.counted, file=stream,
                             unit="eval", dynamic_ncols=True,
                             bar_format="{n_fmt}/{total_fmt} |{bar}| {percentage:3.0f}% "
                                        "[{elapsed}<{remaining}{postfix}]")

    def rate_per_minute(self) -> float:
        """Counted evaluations per minute in this session."""
        elapsed = self._clock() - self._start
        return 60.0 * (self._ame.counted - self._start_counted) / elapsed if elapsed else 0.0

    def line(self) -> str:
        """The progress as one line: counts, rate, fitness, ETA."""
        ame, rate = self._ame, self.rate_per_minute()
        left = ame.budget - ame.counted
        eta = f"{_duration(60.0 * left / rate)}" if rate > 0 else "unknown"
        return (f"{ame.counted}/{ame.budget} counted ({ame.told} evaluated, "
                f"{ame.told - ame.counted} not counted), {rate:.1f} evaluations/min, "
                f"{_fitness_line(ame)}, ETA {eta}")

    def update(self, _candidate, _result, counted: bool) -> None:
        """After each recorded result (the driver's ``on_record``)."""
        if self._bar is not None:
            self._bar.update(int(counted))
            self._bar.set_postfix_str(f"{self.rate_per_minute():.1f} eval/min, "
                                      f"{_fitness_line(self._ame)}")
        elif self._clock() - self._last_line >= self._every_s:
            self._last_line = self._clock()
            print(f"are evolve: {self.line()}", file=self._stream, flush=True)

    def close(self) -> None:
        """End the bar (or write the last log line)."""
        if self._bar is not None:
            self._bar.close()
        else:
            print(f"are evolve: {self.line()}", file=self._stream, flush=True)


def _duration(seconds: float) -> str:
    seconds = round(seconds)
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"


def cmd_evolve(args: argparse.Namespace) -> int:
    from are_evo.ame import drive
    from are_evo.database import FILENAME, DatabaseError, RunDatabase

    _check_executor_options(args)
    run_dir = Path(args.run_dir)
    with ExitStack() as stack:
        if args.resume:
            database, config, ame = _resumed_run(run_dir, args)
            stack.enter_context(database)
            if ame.done:
                database.set_status("finished")
                print(f"{run_dir}: the run is finished ({ame.counted}/{ame.budget} counted "
                      f"evaluations); see 'are runs {run_dir}'")
                return 0
        else:
            config = _new_config(run_dir, args)
        # after the checks above: this may start a Ray
        executor = stack.enter_context(_open_executor(args))
        if not args.resume:
            ame = config.new_loop()
            try:
                database = stack.enter_context(RunDatabase.create(
                    run_dir / FILENAME, config.to_dict(), ame.state(),
                    executor=args.executor, workers=executor.workers))
            except (DatabaseError, FileExistsError) as exc:
                raise InputError(str(exc)) from None
        database.set_status("running", executor=args.executor, workers=executor.workers)
        print(f"are evolve: {run_dir}: {config.method}, population {config.population}, "
              f"{config.duration:g} s episodes, seed {config.seed}; "
              f"{'resumed at' if args.resume else 'starting'} {ame.counted}/{config.budget} "
              f"counted evaluations on {executor.workers} {args.executor} worker(s)",
              flush=True)
        progress = _Progress(ame)
        try:
            drive(ame, executor, database, config, on_record=progress.update)
        except KeyboardInterrupt:
            executor.close(abandon=True)
            progress.close()
            database.set_status("interrupted")
            print(f"are evolve: interrupted at {ame.counted}/{config.budget} counted "
                  f"evaluations; every finished evaluation is saved. Resume with: "
                  f"are evolve {run_dir} --resume", file=sys.stderr)
            return 130
        progress.close()
        database.set_status("finished")
    print(f"finished: {ame.counted} counted evaluations ({ame.told} evaluated), "
          f"{_fitness_line(ame)}; see 'are runs {run_dir}'")
    return 0


def run_report(database, *, top: int = 5, driving: bool = False) -> str:
    """A run's status as text: configuration, budget used, timings, the best designs.

    Args:
        database: the run's database (read-only is enough).
        top: how many of the best designs to list.
        driving: whether a driver holds the run now.

    Returns:
        the report, several lines.
    """
    info = database.run_info()
    config = info.config
    status = info.status
    if status == "running" and not driving:
        status = "stopped without finishing (killed?): continue it with --resume"
    counts = dict(database.query("SELECT status, count(*) FROM evaluation GROUP BY status"))
    (counted,) = database.query("SELECT count(*) FROM evaluation WHERE counted = 1")[0]
    walls = [r[0] for r in database.query("SELECT wall_time_s FROM evaluation "
                                          "WHERE status != 'non-viable'")]
    first, last = database.query("SELECT min(recorded_at), max(recorded_at) FROM evaluation")[0]
    lines = [
        f"run:       {config['method']}, budget {config['budget']}, population "
        f"{config['population']}, tournament {config['tournament']}, {config['duration']:g} s "
        f"episodes of {config['task']}, seed {info.seed}",
        f"status:    {status}; started {_stamp(info.started)}, ended {_stamp(info.ended)}; "
        f"last session: {info.executor}, {info.workers} worker(s)",
        "versions:  " + ", ".join(f"{k} {v}" for k, v in info.versions.items()),
        f"budget:    {counted}/{config['budget']} counted evaluations; "
        f"{sum(counts.values())} evaluated: "
        + ", ".join(f"{counts.get(s, 0)} {s}" for s in ("ok", "unstable", "failed",
                                                        "non-viable")),
    ]
    if walls:
        span = (last - first) / 60.0
        rate = f", {counted / span:.1f} counted per minute" if span > 0 else ""
        lines.append(f"timings:   evaluation wall time median {float(np.median(walls)):.2f} s, "
                     f"total {_duration(sum(walls))}; first to last result "
                     f"{_duration(last - first)}{rate}")
    rows = database.query(
        "SELECT id, parent_id, fitness, status, voxel_count, wheels, limbs, sensors, castors "
        "FROM evaluation WHERE counted = 1 ORDER BY fitness DESC, id LIMIT ?", (top,))
    if rows:
        lines.append(f"best {len(rows)}:")
        lines.append(f"  {'id':>6} {'parent':>6} {'fitness':>8} {'voxels':>6} {'wheels':>6} "
                     f"{'limbs':>5} {'sensors':>7} {'castors':>7}")
        for r in rows:
            cells = {k: "-" if r[k] is None else r[k] for k in r.keys()}
            lines.append(f"  {r['id']:>6} {cells['parent_id']:>6} {r['fitness']:>8.4f} "
                         f"{cells['voxel_count']:>6} {cells['wheels']:>6} "
                         f"{cells['limbs']:>5} {cells['sensors']:>7} {cells['castors']:>7}"
                         + ("" if r["status"] == "ok" else f"  ({r['status']})"))
    return "\n".join(lines)


def _stamp(unix_time: float | None) -> str:
    import datetime

    if unix_time is None:
        return "-"
    return datetime.datetime.fromtimestamp(unix_time).strftime("%Y-%m-%d %H:%M:%S")


def cmd_runs(args: argparse.Namespace) -> int:
    from are_evo.database import FILENAME, DatabaseError, RunDatabase, driver_running

    if args.top < 0:
        raise InputError(f"--top: must be at least 0, got {args.top}")
    path = Path(args.run_dir) / FILENAME
    try:
        database = RunDatabase.open(path, readonly=True)
    except DatabaseError as exc:
        raise InputError(str(exc)) from None
    with database:
        print(run_report(database, top=args.top, driving=driver_running(path)))
    return 0


def cmd_best(args: argparse.Namespace) -> int:
    from are_evo.database import FILENAME, DatabaseError, RunDatabase
    from exports.bundle import ExportError, export_bundle

    if args.n < 1:
        raise InputError(f"-n: must be at least 1, got {args.n}")
    try:
        database = RunDatabase.open(Path(args.run_dir) / FILENAME, readonly=True)
    except DatabaseError as exc:
        raise InputError(str(exc)) from None
    with database:
        rows = database.query("SELECT id, fitness FROM evaluation WHERE status = 'ok' AND "
                              "counted = 1 ORDER BY fitness DESC, id ASC LIMIT ?", (args.n,))
        genomes = database.genomes([row["id"] for row in rows])
    if not rows:
        raise InputError(f"{args.run_dir}: the run has no evaluated design yet")
    target = Path(args.output)
    if target.exists() and any(target.iterdir()) and not args.overwrite:
        raise InputError(f"{target}: exists and is not empty; pass --overwrite to replace it")
    printer = _printer(args)
    for rank, row in enumerate(rows, 1):
        genome = genomes[row["id"]]
        folder = target / f"{rank:02d}_id{row['id']}"
        try:
            bundle = export_bundle(_decode(genome, args), folder, genome=genome,
                                   printer=printer, overwrite=args.overwrite)
        except ExportError as exc:
            raise InputError(str(exc)) from None
        verdict = "printable" if bundle.report.printable else "NOT printable"
        print(f"{rank}. evaluation {row['id']}: fitness {row['fitness']:.4f} -> {folder}/ "
              f"({verdict})")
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


def _printer_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--printer", help="printer profile: taz6 (default), mk4, x1c")


def _executor_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--executor``, ``--workers`` and ``--address`` (read by :func:`_open_executor`)."""
    parser.add_argument("--executor", choices=["serial", "process", "ray"], default="process",
                        help="process: a pool of worker processes (default), serial: in "
                             "process, ray: a Ray cluster (pip install 'are-toolkit[ray]')")
    parser.add_argument("--workers", type=int,
                        help="evaluations at once (default: one per core; ray: the "
                             "cluster's CPUs)")
    parser.add_argument("--address", metavar="ADDR",
                        help="the Ray cluster to join, e.g. auto or HEAD:6379 (default: "
                             "start a local Ray)")


def _check_executor_options(args: argparse.Namespace) -> None:
    """Check the options of :func:`_executor_options`, and let Ctrl-C stop the work.

    Raises:
        InputError: ``--workers`` below 1, or above 1 with the serial executor.
    """
    # Ctrl-C must stop the work cleanly even when the shell that started it ignores SIGINT
    # (background jobs of non-interactive shells do, and Python then installs no handler)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers: must be at least 1, got {args.workers}")
    if args.executor == "serial" and args.workers not in (None, 1):
        raise InputError(f"--workers {args.workers}: the serial executor runs one "
                         "evaluation at a time")


def executor_argv(args: argparse.Namespace) -> list[str]:
    """The options of :func:`_executor_options` as given, to pass on to another command."""
    argv = ["--executor", args.executor]
    argv += ["--workers", str(args.workers)] if args.workers is not None else []
    return argv + (["--address", args.address] if args.address else [])


def _open_executor(args: argparse.Namespace):
    """The executor that the options of :func:`_executor_options` name, started (a Ray
    may start: call it after every other check).

    Returns:
        an :class:`are_evo.executors.Executor` (close it, or use it as a context manager).

    Raises:
        InputError: the executor cannot start (e.g. Ray is not installed).
    """
    from are_evo.executors import make_executor

    try:
        return make_executor(args.executor, args.workers, args.address)
    except ValueError as exc:
        raise InputError(f"--executor {args.executor}: {exc}") from None


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``are`` and its commands."""
    parser = argparse.ArgumentParser(
        prog="are", description="ARE toolkit: evolve manufacturable voxel robots.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("quickstart", help="a small MEHK run, then export its best robot",
                       description="Evolve robots with MEHK on the embedded defaults (a "
                                   "small budget, a local process pool, DIR/run/run.db), then "
                                   "export the best one as a bundle in DIR/best/. Run it "
                                   "again to continue a stopped run.")
    p.add_argument("-o", "--output", default="are-quickstart", metavar="DIR",
                   help="where the run and the exported robot go (default %(default)s)")
    p.add_argument("--budget", type=int, default=200,
                   help="counted evaluations (default %(default)s)")
    p.add_argument("--population", type=int, default=20,
                   help="population size (default %(default)s)")
    p.add_argument("--duration", type=float, default=300.0,
                   help="simulated seconds per evaluation (default %(default)g)")
    p.add_argument("--workers", type=int, help="evaluations at once (default: one per core)")
    p.add_argument("--seed", type=int, default=0, help="the run's seed (default 0)")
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
    _printer_option(p)
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    _decode_options(p)
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("export", help="write the export bundle of a robot",
                       description="Write chassis.stl, parts/, robot.urdf, robot.usda, "
                                   "robot.xml, design.json, report.json, report.md, "
                                   "preview.png, bom.csv, blueprint.csv and the assembly "
                                   "sheet (assembly.html, assembly.pdf, assembly/) into a "
                                   "directory.")
    p.add_argument("robot", metavar="GENOME_OR_DESIGN.json")
    p.add_argument("-o", "--output", required=True, metavar="DIR")
    _printer_option(p)
    p.add_argument("--formats", default="stl,urdf,usd,mjcf,bom,blueprint,assembly",
                   help="comma-separated subset of stl,urdf,usd,mjcf,bom,blueprint,assembly "
                        "(default: all)")
    p.add_argument("--slice", action="store_true",
                   help="the bill of materials takes print time and filament from an "
                        "installed slicer (PrusaSlicer or CuraEngine)")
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

    p = sub.add_parser("best", help="export the best designs of a run as bundles",
                       description="Export the K fittest evaluated designs of a run, each "
                                   "as an export bundle in DIR/<rank>_id<id>/.")
    p.add_argument("run_dir", metavar="RUN_DIR")
    p.add_argument("-n", type=int, default=3, help="how many designs (default 3)")
    p.add_argument("-o", "--output", required=True, metavar="DIR")
    _printer_option(p)
    p.add_argument("--overwrite", action="store_true", help="replace existing bundles")
    _decode_options(p)
    p.set_defaults(func=cmd_best)

    p = sub.add_parser("view", help="open the interactive MuJoCo viewer on a robot",
                       description="Open MuJoCo's viewer on a robot in a task's arena "
                                   "(needs a display).")
    p.add_argument("robot", metavar="GENOME_OR_DESIGN.json")
    p.add_argument("--task", default="explore", help="the arena (default explore)")
    _decode_options(p)
    p.set_defaults(func=cmd_view)

    p = sub.add_parser("evolve", help="run (or resume) an evolution: MEHK or MEFC",
                       description="Asynchronous morpho-evolution on the exploration task; "
                                   "every result goes to RUN_DIR/run.db (SQLite). A run "
                                   "stopped in any way continues with --resume.")
    p.add_argument("run_dir", metavar="RUN_DIR", help="a new (or empty) run directory")
    p.add_argument("--method", choices=["mehk", "mefc"],
                   help="mehk: homeokinetic controller (default), mefc: fixed random one")
    p.add_argument("--budget", type=int, help="counted evaluations (default 10000)")
    p.add_argument("--population", type=int, help="population size (default 100)")
    p.add_argument("--duration", type=float,
                   help="simulated seconds per evaluation (default 1200)")
    p.add_argument("--task", help="the task scored: explore (default: the paper's), another "
                                  "shipped task, or your own as package.module:factory")
    p.add_argument("--seed", type=int, help="the run's seed (default 0)")
    from are_sim.profiles import DEFAULT_PROFILE, PROFILES

    p.add_argument("--profile", choices=list(PROFILES),
                   help="how the controllers see and drive the body: " + ", ".join(PROFILES)
                   + f" (default {DEFAULT_PROFILE}; docs/homeokinesis.md)")
    _executor_options(p)
    p.add_argument("--resume", action="store_true",
                   help="continue the run in RUN_DIR where it stopped")
    p.set_defaults(func=cmd_evolve)

    p = sub.add_parser("runs", help="print a run's status, timings and best designs",
                       description="Print a run's configuration, budget used, timings and "
                                   "best designs (also while it runs).")
    p.add_argument("run_dir", metavar="RUN_DIR")
    p.add_argument("-n", "--top", type=int, default=5,
                   help="how many of the best designs to list (default 5)")
    p.set_defaults(func=cmd_runs)

    for register in command_groups():
        register(sub)
    return parser


def command_groups() -> list[Callable[[argparse._SubParsersAction], None]]:
    """The ``register(sub)`` functions of the command modules beside this file.

    Each module adds its own sub-commands; they import this module's helpers
    (``InputError``, ``load_robot``...), hence the import here rather than at the top.
    """
    groups: list[Callable[[argparse._SubParsersAction], None]] = []
    from are_evo.report_cli import register as register_report
    groups.append(register_report)
    from are_evo.select_cli import register as register_select
    groups.append(register_select)
    from are_evo.train_cli import register as register_train
    groups.append(register_train)
    from are_evo.campaign_cli import register as register_campaign
    groups.append(register_campaign)
    from are_evo.bom_cli import register as register_bom
    groups.append(register_bom)
    return groups


def run_command(argv: Sequence[object]) -> int:
    """Run one ``are`` command from inside another, parsed exactly as on the command line
    (so every option gets its default); an InputError goes on to the outer :func:`main`."""
    args = build_parser().parse_args([str(a) for a in argv])
    return args.func(args)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``are`` command line; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except InputError as exc:
        print(f"are: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # the reader of stdout left (`are runs RUN | head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
