"""The numpy rasteriser: coverage and the z-buffer, against shapes drawn by hand."""

import numpy as np
import pytest

from exports.raster import rasterise


def square(x0, y0, side, z):
    """Two triangles (2, 3, 3) covering [x0, x0 + side] x [y0, y0 + side] at depth z."""
    a, b = (x0, y0, z), (x0 + side, y0, z)
    c, d = (x0 + side, y0 + side, z), (x0, y0 + side, z)
    return np.array([[a, b, c], [a, c, d]], dtype=float)


def test_a_square_covers_its_pixels_exactly():
    image = rasterise(square(0.0, 0.0, 0.5, 0.0), np.zeros((2, 3)), (0.0, 1.0), (10, 10), 10.0)
    covered = (image == 0).all(axis=2)
    assert covered.sum() == 25  # 5 x 5 pixel centres inside, none twice, no seam
    assert covered[5:, :5].all() and not covered[:5].any()  # y up: the square is at the bottom


@pytest.mark.parametrize("near_first", [True, False])
def test_the_nearest_triangle_wins_whatever_the_order(near_first):
    far, near = square(0.0, 0.0, 0.6, -1.0), square(0.3, 0.3, 0.6, 1.0)
    tris = np.concatenate([near, far] if near_first else [far, near])
    red, blue = [1.0, 0, 0], [0, 0, 1.0]
    colours = np.array([red, red, blue, blue] if near_first else [blue, blue, red, red])
    image = rasterise(tris, colours, (0.0, 1.0), (10, 10), 10.0)
    assert tuple(image[5, 5]) == (255, 0, 0)  # (0.55, 0.45): in both, the near one shows
    assert tuple(image[8, 1]) == (0, 0, 255)  # only in the far one
    assert tuple(image[0, 9]) == (255, 255, 255)  # in neither
