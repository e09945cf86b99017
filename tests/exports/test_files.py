"""``exports.files``: atomic writes and the PNG encoder."""

import io

import numpy as np
import pytest
from PIL import Image

from exports.files import png_bytes, write_png


@pytest.mark.parametrize("channels, mode", [(3, "RGB"), (4, "RGBA")])
def test_png_reads_back_as_the_same_pixels(channels, mode):
    pixels = np.random.default_rng(channels).integers(0, 256, (37, 53, channels), np.uint8)
    data = png_bytes(pixels)
    Image.open(io.BytesIO(data)).verify()  # the chunks' CRCs and structure
    image = Image.open(io.BytesIO(data))
    assert image.mode == mode and image.size == (53, 37)
    np.testing.assert_array_equal(np.asarray(image), pixels)


def test_write_png_writes_the_file_and_a_flat_picture_compresses(tmp_path):
    pixels = np.full((200, 300, 3), 255, np.uint8)
    pixels[50:150, 60:240] = (30, 90, 200)
    path = write_png(tmp_path / "picture.png", pixels)
    assert path.read_bytes() == png_bytes(pixels)
    assert path.stat().st_size < pixels.nbytes / 50
    np.testing.assert_array_equal(np.asarray(Image.open(path)), pixels)
    assert [p.name for p in path.parent.iterdir()] == ["picture.png"]


@pytest.mark.parametrize("pixels", [np.zeros((4, 4, 3)), np.zeros((4, 4), np.uint8),
                                    np.zeros((4, 4, 2), np.uint8), np.zeros((0, 4, 3), np.uint8)])
def test_png_refuses_other_pixels(pixels):
    with pytest.raises(ValueError, match="pass uint8"):
        png_bytes(pixels)
