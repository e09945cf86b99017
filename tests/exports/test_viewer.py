"""The offline 3D view (exports/data/viewer.js) of assembly.html, drawn by headless
Chromium with software WebGL (SwiftShader) and no network (the ``chromium`` fixture of
tests/conftest.py, which skips where Chromium is missing)."""

from __future__ import annotations

import base64
import re

import numpy as np
import pytest
from PIL import Image

from are_design import decode, random_genome
from are_design.build import COLOURS
from exports.bundle import export_bundle
from exports.viewer import viewer_html, viewer_script

DRAWN = re.compile(r'<body[^>]*\bdata-drawn="(\d+) triangles"')


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    design = decode(random_genome(np.random.default_rng(3)))
    return export_bundle(design, tmp_path_factory.mktemp("view") / "robot", formats=["assembly"])


def test_the_page_holds_the_viewer_and_robot_glb_inline(bundle):
    text = (bundle.directory / "assembly.html").read_text()
    data = re.search(r'<script type="application/octet-stream" id="robot-view-0">([^<]*)<', text)
    assert data and base64.b64decode(data[1]) == (bundle.directory / "robot.glb").read_bytes()
    assert viewer_script() in text and "</script" not in viewer_script()
    assert '<canvas class="are-view" id="robot-view" data-model="robot-view-0"' in text


def test_a_view_of_several_robots_has_a_list_and_checks_its_id():
    html = viewer_html([("one", b"1"), ("two <b>", b"2")], element_id="v")
    assert '<select class="are-view-choice" data-canvas="v">' in html
    assert '<option value="v-1">two &lt;b&gt;</option>' in html
    with pytest.raises(ValueError, match="element id"):
        viewer_html([("one", b"1")], element_id='x" onload="')
    with pytest.raises(ValueError, match="at least one robot"):
        viewer_html([])


def part_pixels(image: np.ndarray, rgb: tuple[float, ...]) -> int:
    """How many pixels are the colour ``rgb`` (sRGB in [0, 1]) shaded by a factor in
    [0.3, 1.05] (the viewer's 0.35 to 1), within 0.05 per channel."""
    pixels = image[..., :3].reshape(-1, 3) / 255
    colour = np.asarray(rgb[:3])
    shade = pixels @ colour / (colour @ colour)
    close = np.abs(pixels - shade[:, None] * colour).max(axis=1) < 0.05
    return int(np.sum(close & (shade > 0.3) & (shade < 1.05)))


def test_chromium_draws_the_robot_offline(bundle, tmp_path, chromium):
    """The page as written draws every triangle of robot.glb (its marker in the DOM); the
    canvas alone (the page's other content hidden) shows the chassis' and organs'
    colours, shaded, over the white background."""
    page = bundle.directory / "assembly.html"
    dom = chromium(page, "--dump-dom")
    triangles = sum(len(v.mesh.faces) for link in bundle.model.links for v in link.visuals)
    drawn = DRAWN.search(dom)
    assert drawn and int(drawn[1]) == triangles, dom[:300]
    assert not re.search(r"<(body|canvas)[^>]*data-error", dom)
    only_view = tmp_path / "view.html"  # the same page, its other content hidden
    only_view.write_text(view_only(page.read_text()))
    chromium(only_view, "--window-size=720,440",
             f"--screenshot={tmp_path / 'view.png'}")
    with Image.open(tmp_path / "view.png") as shot:
        image = np.asarray(shot.convert("RGB"))
    white = np.all(image > 245, axis=-1).mean()
    assert 0.3 < white < 0.97, f"{white:.0%} of the canvas is white"
    area = image.shape[0] * image.shape[1]
    assert part_pixels(image, COLOURS["chassis"]) > 0.02 * area
    for kind in {organ.type for organ in bundle.model.organs} & {"limb", "sensor"}:
        assert part_pixels(image, COLOURS[kind]) > 0.002 * area, kind


DRAG_AND_ZOOM = """<script>
setTimeout(function () {  // once the first view is drawn: drag 160 px right, wheel in
  var canvas = document.getElementById("robot-view"), at = {bubbles: true, pointerId: 1};
  canvas.dispatchEvent(new PointerEvent("pointerdown", {...at, clientX: 100, clientY: 100}));
  canvas.dispatchEvent(new PointerEvent("pointermove", {...at, clientX: 260, clientY: 160}));
  canvas.dispatchEvent(new PointerEvent("pointerup", at));
  canvas.dispatchEvent(new WheelEvent("wheel", {deltaY: -300, bubbles: true, cancelable: true}));
}, 500);
</script>
"""


def view_only(page: str, script: str = "") -> str:
    """The page with everything but the 3D view's canvas hidden, and ``script`` added."""
    return page.replace(
        "</style>", "body > :not(.view3d), .view3d > :not(canvas) { display: none; }\n"
        "body { margin: 0; }\n</style>").replace("</body>", f"{script}</body>")


def test_dragging_turns_the_robot_and_the_wheel_zooms_in(bundle, tmp_path, chromium):
    """Pointer events turn the view and a wheel event brings the camera closer: the
    chassis covers more of the canvas than in the first view, and the picture changed."""
    page = (bundle.directory / "assembly.html").read_text()
    shots = []
    for name, script in (("first", ""), ("moved", DRAG_AND_ZOOM)):
        (tmp_path / f"{name}.html").write_text(view_only(page, script))
        chromium(tmp_path / f"{name}.html", "--window-size=720,440",
                 f"--screenshot={tmp_path / name}.png")
        with Image.open(tmp_path / f"{name}.png") as shot:
            shots.append(np.asarray(shot.convert("RGB")))
    first, moved = (part_pixels(image, COLOURS["chassis"]) for image in shots)
    assert moved > 2 * first > 0
    assert not np.array_equal(*shots)


def test_without_webgl_the_page_says_so(bundle, chromium):
    dom = chromium(bundle.directory / "assembly.html", "--dump-dom", "--disable-3d-apis")
    assert re.search(r'<body[^>]*data-error="this browser has no WebGL"', dom), dom[:300]
    assert "The 3D view cannot be shown here (this browser has no WebGL)." in dom
    assert '<canvas class="are-view" id=' not in dom
