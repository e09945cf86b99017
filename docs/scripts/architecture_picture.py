"""Draw docs/architecture.png: the packages, their main modules, and the import arrows.

Run from the repository root after a change of layout:

    .venv/bin/python docs/scripts/architecture_picture.py

An arrow from A to B means "A imports B"; ``tests/test_layering.py`` fails on any import
against them.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

OUT = Path(__file__).resolve().parents[1] / "architecture.png"

#: package -> (x, y, width, height of its box, colour, its modules, one per line)
BOXES = {
    "are_evo.cli": (2.5, 9.5, 7.0, 1.3, "#f4d6a0",
                    "design · simulation · evolution · downstream\n"
                    "views · common · config_file  (the `are` command: a shell over the library)"),
    "are_evo": (0.4, 5.9, 11.2, 3.0, "#f7e7c6",
                "evolution: run.py (evolve, drive, export_best, select_and_export) · "
                "ame.py (ask/tell)\n"
                "evaluation.py (worker) · database.py (run.db) · executors.py (serial, process, "
                "Ray; Dispatcher)\n"
                "downstream: selection.py · ncmaes.py · training.py (train) · "
                "train_evaluation.py (worker)\n"
                "train_database.py (train.db, no simulator) · campaign.py (run_campaign) · "
                "sqlite_store.py\n"
                "report/: data + record → figures (style, evolution, gallery) → page"),
    "exports": (0.3, 2.9, 5.2, 2.3, "#cfe3f5",
                "stl · threemf · urdf · usd · mjcf\n"
                "bundle (the format registry) · files\n"
                "preview · raster · bom · mounting\n"
                "assembly · blueprint · slicer"),
    "are_sim": (6.5, 2.9, 5.2, 2.3, "#d4efd0",
                "scene · arenas · tasks · episode · profiles\n"
                "controllers/ (homeokinesis, fixed, elman,\n"
                "mapping, reference) · _kernels\n"
                "gym_env · render · pictures · explorer"),
    "are_design": (0.9, 0.0, 10.2, 2.3, "#e4dcf3",
                   "genome · variation · grid · repress · decode · organs · overlap · Design\n"
                   "catalogue · placed_shapes + mount_holes (numpy only) · robot_file · "
                   "reference_robots\n"
                   "build → RobotModel · parts · chassis + support · printability · ground · "
                   "print_profiles\n"
                   "physics · geometry · servos (no MuJoCo) · mjspec (MuJoCo builder) · offscreen"),
}
ARROWS = [("are_evo.cli", "are_evo"), ("are_evo", "exports"), ("are_evo", "are_sim"),
          ("exports", "are_design"), ("are_sim", "are_design")]


def _anchor(name: str, side: str) -> tuple[float, float]:
    x, y, w, h, *_ = BOXES[name]
    return (x + w / 2, y) if side == "bottom" else (x + w / 2, y + h)


def main() -> None:
    fig = Figure(figsize=(8.4, 7.6))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, 12)
    ax.set_ylim(-0.3, 11.4)
    ax.axis("off")
    for name, (x, y, w, h, colour, modules) in BOXES.items():
        ax.add_patch(FancyBboxPatch((x, y), w, h, boxstyle="round,pad=0.05,rounding_size=0.15",
                                    facecolor=colour, edgecolor="#444444", linewidth=1.0))
        ax.text(x + 0.15, y + h - 0.12, name, ha="left", va="top", fontsize=10,
                fontweight="bold", family="monospace")
        ax.text(x + w / 2, y + (h - 0.35) / 2, modules, ha="center", va="center",
                fontsize=7.6, linespacing=1.45)
    for source, target in ARROWS:
        ax.add_patch(FancyArrowPatch(_anchor(source, "bottom"), _anchor(target, "top"),
                                     arrowstyle="-|>", mutation_scale=14, linewidth=1.3,
                                     color="#333333", shrinkA=2, shrinkB=2))
    ax.text(6.0, 11.1, "imports go one way: an arrow A → B means A imports B",
            ha="center", va="center", fontsize=9, style="italic")
    fig.savefig(OUT, dpi=110)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
