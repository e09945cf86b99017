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
    "are_evo.cli": (2.5, 10.2, 7.0, 1.0, "#f4d6a0",
                    "design · simulation · evolution · downstream\n"
                    "common · config_file  (the `are` command: a shell over the library)"),
    "are_evo.report, are_evo.campaign": (
        0.4, 8.85, 11.2, 0.95, "#f7e7c6",
        "report/: data + record → figures (style, evolution, gallery) → page\n"
        "campaign.py (run_campaign: evolve, select, train each replicate)"),
    "are_evo.evolution": (0.4, 6.95, 5.4, 1.5, "#f7e7c6",
                          "_run (evolve, drive, export_best)\n"
                          "_ame (ask/tell) · _evaluation (worker)\n"
                          "_database (run.db)"),
    "are_evo.downstream": (6.2, 6.95, 5.4, 1.5, "#f7e7c6",
                           "_selection · _export (select_and_export)\n"
                           "_ncmaes (the search) · _training (train)\n"
                           "_train_evaluation (worker) · _train_database"),
    "are_evo (the floor)": (0.4, 5.75, 11.2, 0.8, "#f7e7c6",
                            "executors (serial, process, Ray; Dispatcher) · sqlite_store · "
                            "version · bundle_folders"),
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
#: (importer, imported, the importer's side the arrow leaves from); the imported's side is
#: the opposite one
ARROWS = [("are_evo.cli", "are_evo.report, are_evo.campaign", "bottom"),
          ("are_evo.report, are_evo.campaign", "are_evo.evolution", "bottom"),
          ("are_evo.report, are_evo.campaign", "are_evo.downstream", "bottom"),
          ("are_evo.downstream", "are_evo.evolution", "left"),
          ("are_evo.evolution", "are_evo (the floor)", "bottom"),
          ("are_evo.downstream", "are_evo (the floor)", "bottom"),
          ("are_evo (the floor)", "exports", "bottom"),
          ("are_evo (the floor)", "are_sim", "bottom"),
          ("exports", "are_design", "bottom"), ("are_sim", "are_design", "bottom")]
OPPOSITE = {"bottom": "top", "left": "right"}


def _anchor(name: str, side: str) -> tuple[float, float]:
    x, y, w, h, *_ = BOXES[name]
    return {"bottom": (x + w / 2, y), "top": (x + w / 2, y + h), "left": (x, y + h / 2),
            "right": (x + w, y + h / 2)}[side]


def main() -> None:
    fig = Figure(figsize=(8.4, 8.0))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, 12)
    ax.set_ylim(-0.3, 11.8)
    ax.axis("off")
    for name, (x, y, w, h, colour, modules) in BOXES.items():
        ax.add_patch(FancyBboxPatch((x, y), w, h, boxstyle="round,pad=0.05,rounding_size=0.15",
                                    facecolor=colour, edgecolor="#444444", linewidth=1.0))
        ax.text(x + 0.15, y + h - 0.12, name, ha="left", va="top", fontsize=10,
                fontweight="bold", family="monospace")
        ax.text(x + w / 2, y + (h - 0.35) / 2, modules, ha="center", va="center",
                fontsize=7.6, linespacing=1.45)
    for source, target, side in ARROWS:
        ax.add_patch(FancyArrowPatch(_anchor(source, side), _anchor(target, OPPOSITE[side]),
                                     arrowstyle="-|>", mutation_scale=14, linewidth=1.3,
                                     color="#333333", shrinkA=2, shrinkB=2))
    ax.text(6.0, 11.5, "imports go one way: an arrow A → B means A imports B; the two "
            "into exports and are_sim stand for all of are_evo's parts",
            ha="center", va="center", fontsize=9, style="italic")
    fig.savefig(OUT, dpi=110)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
