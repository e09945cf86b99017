"""Draw every task's arena from above, with its start pose, for ``docs/arenas.md``.

Run: ``python benchmarks/draw_arenas.py [--out docs] [--tasks explore ...]``. Writes
``arena-<task>.png`` per task (see :func:`are_sim.pictures.draw`), and
``arena-explore-pinwheel.png`` for the exploration arena's other layout.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from are_sim.pictures import draw
from are_sim.tasks import TASKS, get_task


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).parents[1] / "docs")
    parser.add_argument("--tasks", nargs="+", default=list(TASKS), choices=list(TASKS))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    pictures = {name: get_task(name) for name in args.tasks}
    if "explore" in pictures:
        pictures["explore-pinwheel"] = get_task("explore", layout="pinwheel")
    for name, task in pictures.items():
        path = args.out / f"arena-{name}.png"
        draw(task).savefig(path, dpi=110)
        print(path)


if __name__ == "__main__":
    main()
