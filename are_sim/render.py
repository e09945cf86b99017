"""Offscreen rendering of episodes to MP4 (MuJoCo's renderer, ffmpeg via imageio-ffmpeg).

Offscreen OpenGL needs ``MUJOCO_GL=egl`` (Debian packages ``libegl1`` and
``libegl-mesa0``: Mesa's software EGL works without a GPU) or ``MUJOCO_GL=osmesa``
(``libosmesa6``), set before MuJoCo is imported; :mod:`are_design.offscreen`, which the
package imports first, sets ``egl`` when there is no display and nothing is set.
"""

from __future__ import annotations

from pathlib import Path
from types import TracebackType

import mujoco
import numpy as np


class RenderError(RuntimeError):
    """Offscreen rendering or video encoding is not available here; the message says why."""


class VideoRecorder:
    """Renders a frame per call from a camera that follows a body, into an MP4 file.

    Use as a context manager; call the recorder with (model, data) after each step to
    film, e.g. as ``run_episode(..., on_control_step=recorder)``.
    """

    def __init__(self, path: str | Path, model: mujoco.MjModel, *, body: int,
                 width: int = 640, height: int = 480, fps: int = 30,
                 distance: float = 1.2) -> None:
        try:
            import imageio_ffmpeg
        except ImportError as exc:
            raise RenderError("video needs the imageio-ffmpeg package") from exc
        try:
            self.renderer = mujoco.Renderer(model, height, width)
        except Exception as exc:
            raise RenderError(f"no offscreen OpenGL ({exc}); set MUJOCO_GL=egl or osmesa "
                              "and install libegl1 (or libosmesa6)") from None
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self.camera.trackbodyid = body
        self.camera.distance = distance
        self.camera.elevation = -30.0
        self.camera.azimuth = 135.0
        self.path = Path(path)
        self.writer = imageio_ffmpeg.write_frames(str(self.path), (width, height), fps=fps,
                                                  macro_block_size=1)
        self.writer.send(None)
        self.frames = 0

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.renderer.update_scene(data, camera=self.camera)
        self.writer.send(np.ascontiguousarray(self.renderer.render()))
        self.frames += 1

    def __enter__(self) -> VideoRecorder:
        return self

    def __exit__(self, kind: type | None, value: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.writer.close()
        self.renderer.close()
