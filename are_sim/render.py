"""Episodes on screen: offscreen rendering to MP4 (MuJoCo's renderer, ffmpeg via
imageio-ffmpeg), and live in MuJoCo's passive viewer (:class:`LiveViewer`, needs a display).

Offscreen OpenGL needs ``MUJOCO_GL=egl`` (Debian packages ``libegl1`` and
``libegl-mesa0``: Mesa's software EGL works without a GPU) or ``MUJOCO_GL=osmesa``
(``libosmesa6``), set before MuJoCo is imported; :mod:`are_design.offscreen`, which the
package imports first, sets ``egl`` when there is no display and nothing is set.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import Any

import mujoco
import numpy as np

import are_sim.mujoco_log  # noqa: F401  (MuJoCo's warnings to logging)
from are_design.physics import CONTROL_PERIOD

REAL_TIME_FPS = round(1.0 / CONTROL_PERIOD)
"""Frames per second at which a film of one frame per control step plays in real time."""


class RenderError(RuntimeError):
    """Offscreen rendering or video encoding is not available here; the message says why."""


class VideoRecorder:
    """Renders a frame per call from a camera that follows a body, into an MP4 file.

    Use as a context manager; call the recorder with (model, data) after each step to
    film, e.g. as ``run_episode(..., on_control_step=recorder)``: a frame per control step
    (0.1 s simulated), so the default 10 frames per second play the episode in real time.

    Args:
        path: the MP4 file.
        model: the model to film.
        body: the body the camera follows (the robot's base).
        width: the frame's width in pixels (16 to 4096).
        height: the frame's height in pixels (16 to 4096).
        fps: frames per second of the file; 10 (the control rate) is real time, 30
            plays three times faster.
        distance: the camera's distance from the body, m.
        azimuth: the camera's direction about the vertical from +x, degrees.
        elevation: the camera's elevation, degrees (below 0 it looks down).

    Raises:
        ValueError: a size, frame rate or distance out of range.
        RenderError: no video encoder or offscreen OpenGL here.
    """

    def __init__(self, path: str | Path, model: mujoco.MjModel, *, body: int,
                 width: int = 640, height: int = 480, fps: float = REAL_TIME_FPS,
                 distance: float = 1.2, azimuth: float = 135.0,
                 elevation: float = -30.0) -> None:
        for name, pixels in (("width", width), ("height", height)):
            if isinstance(pixels, bool) or not isinstance(pixels, int) \
                    or not 16 <= pixels <= 4096:
                raise ValueError(f"{name} must be a whole number of pixels from 16 to 4096, "
                                 f"got {pixels!r}")
        for name, value, most in (("fps", fps, 240.0), ("distance", distance, 100.0)):
            if not 0 < value <= most:  # NaN too
                raise ValueError(f"{name} must be above 0 and at most {most:g}, got {value!r}")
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
        self.camera.elevation = elevation
        self.camera.azimuth = azimuth
        self.path = Path(path)
        self.fps = float(fps)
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


class ViewerClosed(Exception):
    """The viewer's window was closed while the episode ran."""


class LiveViewer:
    """Shows an episode in MuJoCo's passive viewer while it runs, at the pace of real time.

    Call it with (model, data) after each control step, e.g. as
    ``run_episode(..., on_control_step=viewer)``: the first call opens the window on that
    data, with a camera following ``body``; every call shows the new state
    (``handle.sync()``) and then waits until as much wall time has passed as simulated
    time. A call after the window was closed raises :class:`ViewerClosed`, which ends the
    episode. Use as a context manager: the window is closed at its end.

    Args:
        body: the body the camera follows (the robot's base).
        realtime: wait for the wall clock; False shows the steps as fast as they come.
        launch: ``launch(model, data)`` opens the viewer and returns its handle (with
            ``sync()``, ``is_running()``, ``close()``, ``lock()`` and ``cam``); default
            ``mujoco.viewer.launch_passive``, looked up when the window opens.
    """

    def __init__(self, *, body: int, realtime: bool = True,
                 launch: Callable[[mujoco.MjModel, mujoco.MjData], Any] | None = None) -> None:
        self.body = body
        self.realtime = realtime
        self.launch = launch
        self.handle: Any = None
        self.frames = 0
        self._start = (0.0, 0.0)  # wall clock and simulated time when the window opened

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if self.handle is None:
            self._open(model, data)
        if not self.handle.is_running():
            raise ViewerClosed(f"the viewer was closed after {self.frames} control steps")
        self.handle.sync()
        self.frames += 1
        if self.realtime:
            wall, simulated = self._start
            time.sleep(max(0.0, wall + (data.time - simulated) - time.perf_counter()))

    def _open(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        launch = self.launch
        if launch is None:
            import mujoco.viewer as passive  # glfw: only once a window is asked for

            launch = passive.launch_passive
        self.handle = launch(model, data)
        with self.handle.lock():
            self.handle.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            self.handle.cam.trackbodyid = self.body
        self._start = (time.perf_counter(), float(data.time))

    def wait(self, poll: float = 0.05) -> None:
        """Keep showing the last state until the window is closed (returns at once when
        it never opened or is closed)."""
        while self.handle is not None and self.handle.is_running():
            self.handle.sync()
            time.sleep(poll)

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, kind: type | None, value: BaseException | None,
                 traceback: TracebackType | None) -> None:
        if self.handle is not None:
            self.handle.close()
