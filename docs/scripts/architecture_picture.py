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
    "are_evo.cli": (3.0, 8.2, 6.0, 1.3, "#f4d6a0",
                    "design · simulation · evolution · downstream · common\n"
                    "(the `are` command: a shell over the library)"),
    "are_evo": (1.0, 5.4, 10.0, 2.2, "#f7e7c6",
                "run.py (evolve, export_best) · ame.py (ask/tell, drive)\n"
                "executors.py (serial, process, Ray; Dispatcher) · evaluation.py\n"
                "database.py (run.db) · training.py + ncmaes.py (train.db) · selection.py\n"
                "campaign.py · report/ (data → figures → page)"),
    "exports": (0.3, 2.6, 5.0, 2.0, "#cfe3f5",
                "stl · urdf · usd · mjcf · bundle\n"
                "bom · mounting · assembly · blueprint\n"
                "preview · raster · slicer"),
    "are_sim": (6.7, 2.6, 5.0, 2.0, "#d4efd0",
                "scene · arenas · tasks · episode\n"
                "controllers/ (homeokinesis, fixed, elman,\n"
                "reference) · _kernels · gym_env · render"),
    "are_design": (1.5, 0.0, 9.0, 1.9, "#e4dcf3",
                   "genome · decode + repress · organs · Design · robot_file\n"
                   "build → RobotModel · chassis + support · printability · profiles\n"
                   "geometry · servos (no MuJoCo) · mjspec (MuJoCo builder) · offscreen"),
}
ARROWS = [("are_evo.cli", "are_evo"), ("are_evo", "exports"), ("are_evo", "are_sim"),
          ("exports", "are_design"), ("are_sim", "are_design")]


def _anchor(name: str, side: str) -> tuple[float, float]:
    x, y, w, h, *_ = BOXES[name]
    return (x + w / 2, y) if side == "bottom" else (x + w / 2, y + h)


def main() -> None:
    fig = Figure(figsize=(8.0, 6.6))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, 12)
    ax.set_ylim(-0.3, 10.0)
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
    ax.text(6.0, 9.65, "imports go one way: an arrow A → B means A imports B",
            ha="center", va="center", fontsize=9, style="italic")
    fig.savefig(OUT, dpi=110)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
