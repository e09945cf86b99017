"""Draw the pictures of the user guide (docs/guide/*.png) with the toolkit's own code.

Run once from the repository root, after a change that alters what they show:

    .venv/bin/python docs/scripts/guide_pictures.py

It takes about two minutes on two cores: besides the pictures of one random robot
(seed 3, the one of the README, whose bundle's preview.png is docs/exported-robot.png),
it runs a tiny evolution, selection, training and report in a temporary directory and
keeps three of the report's figures.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from are_design import Genome, build, decode, query_cppn, random_genome  # noqa: E402
from are_design.catalogue import ORGAN_TYPES  # noqa: E402
from are_evo.cli import main as are  # noqa: E402
from are_sim import get_task, run_episode  # noqa: E402
from exports.bundle import export_bundle  # noqa: E402
from exports.preview import draw_model  # noqa: E402

OUT = ROOT / "docs" / "guide"
SEED = 3
REPRESS_SEED = 7  # a genome that four of the rules change
ORGAN_COLOURS = {"wheel": "black", "limb": "tab:blue", "sensor": "tab:red",
                 "castor": "tab:gray"}


def save(fig: Figure, name: str) -> None:
    fig.savefig(OUT / name, dpi=80)
    print(f"wrote docs/guide/{name}")


def genome_picture(genome: Genome) -> None:
    """The CPPN as a graph: inputs, hidden neurons by depth, outputs; links by weight."""
    depth = {i: 0 for i in range(4)}
    for _ in range(len(genome.hidden) + 2):  # longest path from the inputs (acyclic)
        for link in genome.links:
            if link.source in depth:
                depth[link.target] = max(depth.get(link.target, 0), depth[link.source] + 1)
    last = max(depth.values()) + 1
    for neuron in genome.outputs:
        depth[neuron.id] = last
    names = {0: "x", 1: "y", 2: "z", 3: "d"} | dict(zip(
        (n.id for n in genome.outputs), ("chassis", *ORGAN_TYPES), strict=True))
    kinds = {n.id: n.activation for n in (*genome.hidden, *genome.outputs)}
    columns: dict[int, list[int]] = {}
    for node, level in sorted(depth.items()):
        columns.setdefault(level, []).append(node)
    where = {node: (level, row - (len(nodes) - 1) / 2)
             for level, nodes in columns.items() for row, node in enumerate(nodes)}
    fig = Figure(figsize=(8, 4.5))
    ax = fig.add_subplot()
    for link in genome.links:
        (x0, y0), (x1, y1) = where[link.source], where[link.target]
        ax.plot([x0, x1], [y0, y1], color="tab:red" if link.weight < 0 else "tab:blue",
                lw=0.5 + 1.5 * min(abs(link.weight), 2.0), alpha=0.6, zorder=1)
    for node, (x, y) in where.items():
        ax.scatter([x], [y], s=500, color="white", edgecolors="black", zorder=2)
        ax.annotate(names.get(node, kinds.get(node, "")[:4]), (x, y), ha="center",
                    va="center", fontsize=7, zorder=3)
    ax.set_title(f"random_genome(default_rng({SEED})): {len(genome.hidden)} hidden neurons, "
                 f"{len(genome.links)} links (blue > 0, red < 0)")
    ax.axis("off")
    save(fig, "genome.png")


def _voxels(ax, grid: np.ndarray, colours: str | np.ndarray) -> None:
    ax.voxels(grid, facecolors=colours, edgecolors="k", linewidth=0.1)
    ax.set_box_aspect((1, 1, 1))
    ax.set_axis_off()


def repress_picture(seed: int) -> None:
    """The CPPN's chassis output against the repaired grid: what went, what came."""
    genome = random_genome(np.random.default_rng(seed))
    chassis, _, _ = query_cppn(genome)
    design = decode(genome)
    before = np.where(design.voxels[..., None], [1.0, 0.55, 0.1, 1.0], [0.85, 0.1, 0.1, 0.35])
    after = np.where(chassis[..., None], [1.0, 0.55, 0.1, 1.0], [0.2, 0.7, 0.2, 1.0])
    fig = Figure(figsize=(9, 4.8))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    _voxels(ax, chassis, before)
    ax.set_title(f"CPPN chassis output > 0: {int(chassis.sum())} voxels\n"
                 "(red: removed by the rules)", fontsize=10)
    ax = fig.add_subplot(1, 2, 2, projection="3d")
    _voxels(ax, design.voxels, after)
    ax.set_title(f"after the repress rules: {int(design.voxels.sum())} voxels\n"
                 "(green: added by the rules)", fontsize=10)
    changed = ", ".join(f"{k} {v}" for k, v in design.repairs.items()
                        if v and k not in ("cppn_voxels", "base_replaced"))
    fig.text(0.5, 0.03, f"random_genome(default_rng({seed})): {changed}", ha="center",
             fontsize=8)
    save(fig, "repress.png")


def design_picture(genome: Genome) -> None:
    """The design: repaired voxels and the accepted organs' faces."""
    design = decode(genome)
    fig = Figure(figsize=(6, 5))
    ax = fig.add_subplot(projection="3d")
    _voxels(ax, design.voxels, "bisque")
    for kind, colour in ORGAN_COLOURS.items():
        points = [np.array(o.voxel) + 5.5 + 0.5 * np.array(o.normal3)  # grid -5..5 -> cells
                  for o in design.organs if o.type == kind]
        if points:
            p = np.array(points)
            ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=120, color=colour, depthshade=False,
                       label=f"{kind} x{len(points)}")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"Design: {int(design.voxels.sum())} voxels, {len(design.organs)} organs "
                 "(dots: the faces they mount on)", fontsize=10)
    save(fig, "design.png")


def exported_robot_picture(genome: Genome) -> None:
    """The README's picture: preview.png of the robot's export bundle, as it is."""
    with tempfile.TemporaryDirectory() as temp:
        export_bundle(decode(genome), Path(temp) / "robot", genome=genome)
        shutil.copyfile(Path(temp) / "robot" / "preview.png", ROOT / "docs" / "exported-robot.png")
    print("wrote docs/exported-robot.png")


def robot_model_picture(genome: Genome) -> None:
    """The RobotModel: every link's solid, numbered."""
    model = build(decode(genome))
    fig = Figure(figsize=(8, 6))
    ax = fig.add_axes((0.0, 0.0, 0.62, 0.93))
    labels = {link.name: str(i) for i, link in enumerate(model.links)}
    draw_model(ax, model, labels=labels)
    legend = "\n".join(f"{i}: {link.name} ({link.inertial.mass * 1000:.0f} g)"
                       for i, link in enumerate(model.links))
    fig.text(0.64, 0.5, legend, va="center", fontsize=8, family="monospace")
    fig.suptitle(f"RobotModel: {len(model.links)} links, {len(model.joints)} joints, "
                 f"{model.total_mass:.2f} kg")
    save(fig, "robot-model.png")


def controllers_picture(genome: Genome) -> None:
    """Actuator commands of the same robot under homeokinesis and the fixed network."""
    robot = build(decode(genome))
    task = get_task("locomotion")
    fig = Figure(figsize=(9, 4.5))
    for i, controller in enumerate(("hk", "fixed")):
        controls: list[np.ndarray] = []
        result = run_episode(robot, task, controller, 30.0, seed=0, controls_out=controls)
        ctrl = np.array(controls)
        ax = fig.add_subplot(1, 2, i + 1)
        ax.plot(np.arange(len(ctrl)) * 0.1, ctrl, lw=0.8)
        ax.set_xlabel("time (s)")
        ax.set_title(f"{controller}: score {result.score:.3f}, {result.status}", fontsize=10)
    fig.axes[0].set_ylabel("actuator commands (data.ctrl)")
    fig.tight_layout()
    save(fig, "controllers.png")


def run_pictures() -> None:
    """A tiny run, its selection, a short training and the report; keep three figures."""
    with tempfile.TemporaryDirectory() as temp:
        run = f"{temp}/run"
        steps = [["evolve", run, "--budget", "100", "--population", "20", "--duration", "60",
                  "--executor", "serial", "--seed", "1"],
                 ["select", run, "--threshold", "0.05"],
                 ["train", run, "--task", "locomotion", "--budget", "40", "--population",
                  "10", "--duration", "20", "--executor", "serial"],
                 ["report", run, "-o", f"{temp}/report"]]
        for argv in steps:
            if are(argv) != 0:
                raise SystemExit(f"are {' '.join(argv)} failed")
        for figure, name in (("pareto", "selection"), ("learning", "training"),
                             ("gallery", "report-gallery")):
            shutil.copyfile(f"{temp}/report/{figure}.png", OUT / f"{name}.png")
            print(f"wrote docs/guide/{name}.png")


def main() -> None:
    genome = random_genome(np.random.default_rng(SEED))
    genome_picture(genome)
    repress_picture(REPRESS_SEED)
    design_picture(genome)
    exported_robot_picture(genome)
    robot_model_picture(genome)
    controllers_picture(genome)
    run_pictures()


if __name__ == "__main__":
    main()
