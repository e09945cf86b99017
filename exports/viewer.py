"""An interactive 3D view of robots for HTML pages that works offline.

:func:`viewer_html` gives the HTML of one view: a canvas, the robots as base64 binary
glTF (the bytes of ``robot.glb``, :func:`exports.glb.glb_bytes`) in script elements that
never run, and the viewer itself, ``exports/data/viewer.js``: a small WebGL program (no
library) inlined into the page. Nothing is fetched when the page is viewed: the page
works from a file, offline. The assembly sheet (``assembly.html``) and the report's
gallery (``gallery.html``) show their robots with it.

Drag turns the robot, the wheel zooms, a double click returns to the first view (the
previews' 3/4 view); with several robots, a list chooses which one is shown. Once a robot
is drawn, its canvas and the page's ``<body>`` carry ``data-drawn="N triangles"``; where
the browser has no WebGL, ``data-error`` says so and the canvas gives way to a sentence.
"""

from __future__ import annotations

import base64
import functools
import html
import re
from collections.abc import Sequence
from importlib import resources

VIEWER_JS = "data/viewer.js"
"""The viewer's script, a data file of the ``exports`` package."""
CANVAS_STYLE = ("width: 100%; max-width: 720px; height: 440px; border: 1px solid #ccc; "
                "touch-action: none; cursor: grab; display: block;")
"""The canvas's inline style (its size on the page, in CSS pixels)."""
_ID = re.compile(r"[A-Za-z][A-Za-z0-9_-]*")


@functools.cache
def viewer_script() -> str:
    """The viewer's JavaScript (:data:`VIEWER_JS`), as inlined into pages.

    Returns:
        the script's text.

    Raises:
        ValueError: the script holds ``</script``, which would end the element early.
    """
    text = resources.files("exports").joinpath(VIEWER_JS).read_text(encoding="utf-8")
    if "</script" in text.lower():
        raise ValueError(f"exports/{VIEWER_JS} must not contain '</script'")
    return text


def viewer_html(robots: Sequence[tuple[str, bytes]], *, element_id: str = "robot-view") -> str:
    """The HTML of a 3D view of one or more robots (a fragment for a page's ``<body>``).

    Args:
        robots: (label, GLB bytes) of each robot, the first shown first; with more than
            one, a list above the canvas (its options the labels) chooses the robot.
        element_id: the canvas's id; the robots' data elements are ``ID-0``, ``ID-1``...
            (letters, digits, ``-`` and ``_``, starting with a letter).

    Returns:
        the canvas, the robots' data (base64, about 4/3 of the GLB bytes) and the inlined
        viewer script.

    Raises:
        ValueError: no robots, or an element id that is not of the form above.
    """
    if not robots:
        raise ValueError("a 3D view needs at least one robot")
    if not _ID.fullmatch(element_id):
        raise ValueError(f"element id {element_id!r}: use letters, digits, '-' and '_', "
                         "starting with a letter")
    esc = html.escape
    ids = [f"{element_id}-{k}" for k in range(len(robots))]
    out = []
    if len(robots) > 1:
        options = "".join(f'<option value="{i}">{esc(label)}</option>'
                          for i, (label, _) in zip(ids, robots, strict=True))
        out.append(f'<p><label>Robot: <select class="are-view-choice" '
                   f'data-canvas="{element_id}">{options}</select></label></p>')
    label = esc(robots[0][0])
    out.append(f'<canvas class="are-view" id="{element_id}" data-model="{ids[0]}" '
               f'style="{CANVAS_STYLE}" aria-label="3D view of the robot {label}"></canvas>')
    out.append("<p><small>Drag to turn the robot, scroll to zoom, double-click for the "
               "first view.</small></p>")
    out += [f'<script type="application/octet-stream" id="{i}">'
            f'{base64.b64encode(glb).decode("ascii")}</script>'
            for i, (_, glb) in zip(ids, robots, strict=True)]
    out.append(f"<script>\n{viewer_script()}</script>")
    return "\n".join(out)


__all__ = ["CANVAS_STYLE", "VIEWER_JS", "viewer_html", "viewer_script"]
