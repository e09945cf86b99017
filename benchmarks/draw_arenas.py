"""Draw every task's arena from above, with its start pose, for ``docs/arenas.md``.

Run: ``python benchmarks/draw_arenas.py [--out docs]``. Writes ``arena-<task>.png`` per
task (see :func:`are_sim.pictures.draw`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from are_sim.pictures import draw
from are_sim.tasks import TASKS, get_task


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).parents[1] / "docs")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for name in TASKS:
        path = args.out / f"arena-{name}.png"
        draw(get_task(name)).savefig(path, dpi=110)
        print(path)


if __name__ == "__main__":
    main()
