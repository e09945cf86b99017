"""The arena pictures: every task draws, and the floor's colours say its height."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.colors import to_rgba
from matplotlib.patches import Rectangle

from are_sim.pictures import draw
from are_sim.tasks import TASKS, get_task


def _floor(figure) -> Rectangle:
    return next(p for p in figure.axes[0].patches if isinstance(p, Rectangle)
                and p.get_zorder() == 0)


@pytest.mark.parametrize("name", sorted(TASKS))
def test_every_task_draws_its_arena(name: str) -> None:
    task = get_task(name)
    figure = draw(task)
    terrain = task.arena.terrain() is not None
    assert len(figure.axes) == (3 if terrain else 1)  # top, profile and the colour bar
    assert figure.axes[0].get_xlim() == pytest.approx(
        (task.arena.extent.xmin - 0.1, task.arena.extent.xmax + 0.1))


def test_the_rough_start_is_drawn_as_height_zero() -> None:
    """The flat start is the plane, not height field: it is drawn in the colour of 0 cm."""
    figure = draw(get_task("rough"))
    image = figure.axes[0].images[0]
    assert np.allclose(_floor(figure).get_facecolor(), image.cmap(image.norm(0.0)))
    assert np.allclose(_floor(draw(get_task("locomotion"))).get_facecolor(), to_rgba("0.93"))
