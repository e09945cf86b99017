"""The numpy rasteriser: coverage and the z-buffer, against shapes drawn by hand; the
pictures drawn with it (preview.png, the axes of the report and the guide)."""

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from are_design import build, decode, random_genome
from exports.preview import AZIMUTH, ELEVATION, SIZE, TITLE_BAND, draw_model, write_preview
from exports.raster import Triangles, rasterise, render_views


def square(x0, y0, side, z):
    """Two triangles (2, 3, 3) covering [x0, x0 + side] x [y0, y0 + side] at depth z."""
    a, b = (x0, y0, z), (x0 + side, y0, z)
    c, d = (x0 + side, y0 + side, z), (x0, y0 + side, z)
    return np.array([[a, b, c], [a, c, d]], dtype=float)


def test_a_square_covers_its_pixels_exactly():
    image = rasterise(square(0.0, 0.0, 0.5, 0.0), np.zeros((2, 3)), (0.0, 1.0), (10, 10), 10.0)
    assert image.dtype == np.uint8 and image.shape == (10, 10, 3)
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


def test_coincident_triangles_show_the_last_one():
    tris = np.concatenate([square(0.0, 0.0, 0.6, 0.0), square(0.0, 0.0, 0.6, 0.0)])
    colours = np.array([[1.0, 0, 0], [1.0, 0, 0], [0, 0, 1.0], [0, 0, 1.0]])
    image = rasterise(tris, colours, (0.0, 1.0), (10, 10), 10.0)
    covered = (image != 255).any(axis=2)
    assert covered.sum() == 36  # 6 x 6 pixel centres
    assert (image[covered] == (0, 0, 255)).all()  # equal depths: the last triangle shows


def test_a_shared_scene_draws_the_same_pictures(tmp_path):
    model = build(decode(random_genome(np.random.default_rng(3))))
    scene = Triangles.of(model)
    directions = [(AZIMUTH, ELEVATION), (0.0, 0.0)]
    own = render_views(model, directions, width=200)
    shared = render_views(model, directions, width=200, scene=scene)
    for a, b in zip(own, shared, strict=True):
        assert np.array_equal(a.image, b.image) and a.extent == b.extent
    paths = [write_preview(model, tmp_path / "own.png", title="seed 3"),
             write_preview(model, tmp_path / "shared.png", title="seed 3", scene=scene)]
    own_png, shared_png = (np.asarray(Image.open(p).convert("RGB")) for p in paths)
    assert np.array_equal(own_png, shared_png)


def test_preview_is_the_rasterised_view_under_its_title(tmp_path):
    model = build(decode(random_genome(np.random.default_rng(3))))
    path = write_preview(model, tmp_path / "preview.png", title="seed 3")
    picture = np.asarray(Image.open(path).convert("RGB"))
    width, height = SIZE
    assert picture.shape == (height, width, 3)
    view = render_views(model, [(AZIMUTH, ELEVATION)], width=width,
                        height=height - TITLE_BAND)[0]
    h, w = view.image.shape[:2]
    assert w <= width and h <= height - TITLE_BAND  # fitted: one side fills the space
    assert w == width or h == height - TITLE_BAND
    left, top = (width - w) // 2, TITLE_BAND + (height - TITLE_BAND - h) // 2
    assert np.array_equal(picture[top:top + h, left:left + w], view.image)  # pixel for pixel
    assert (picture[:TITLE_BAND] < 128).any()  # the title is drawn above it


def test_draw_model_shows_the_same_picture_in_an_axes():
    model = build(decode(random_genome(np.random.default_rng(3))))
    ax = Figure().add_subplot()
    draw_model(ax, model, width=200, labels={model.base.name: "0"})
    [image] = ax.get_images()
    view = render_views(model, [(AZIMUTH, ELEVATION)], width=200)[0]
    assert np.array_equal(image.get_array(), view.image)
    assert tuple(image.get_extent()) == pytest.approx(view.extent)
    assert [t.get_text() for t in ax.texts] == ["0"]
