"""The live viewer (:class:`are_sim.render.LiveViewer`) driven headless, with a fake handle
in place of MuJoCo's passive viewer window."""

from __future__ import annotations

import contextlib
import time
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from are_design import build, decode, random_genome
from are_sim.episode import run_episode
from are_sim.render import LiveViewer, ViewerClosed
from are_sim.scene import build_scene
from are_sim.tasks import get_task


class FakeHandle:
    """What ``mujoco.viewer.launch_passive`` returns, without a window: records each sync
    (the simulated time it showed) and reports the window open for ``open_for`` syncs."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData,
                 open_for: int | None = None) -> None:
        self.model, self.data, self.open_for = model, data, open_for
        self.shown: list[float] = []
        self.closed = False
        self.cam = SimpleNamespace(type=mujoco.mjtCamera.mjCAMERA_FREE, trackbodyid=-1)

    def lock(self):
        return contextlib.nullcontext()

    def is_running(self) -> bool:
        return not self.closed and (self.open_for is None or len(self.shown) < self.open_for)

    def sync(self) -> None:
        self.shown.append(float(self.data.time))

    def close(self) -> None:
        self.closed = True


class Launcher:
    def __init__(self, open_for: int | None = None) -> None:
        self.open_for = open_for
        self.handles: list[FakeHandle] = []

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> FakeHandle:
        self.handles.append(FakeHandle(model, data, self.open_for))
        return self.handles[-1]


@pytest.fixture(scope="module")
def scene():
    return build_scene(build(decode(random_genome(np.random.default_rng(3)))),
                       get_task("explore"))


def test_each_control_step_is_shown_on_the_episode_data(scene) -> None:
    task, launch = get_task("explore"), Launcher()
    with LiveViewer(body=scene.base_body, realtime=False, launch=launch) as viewer:
        shown = run_episode(scene, task, "hk", 0.5, seed=4, on_control_step=viewer)
        (handle,) = launch.handles  # one window, opened at the first step
        assert handle.model is scene.model and not handle.closed
    assert handle.closed  # the context closes the window
    assert handle.shown == pytest.approx([0.1, 0.2, 0.3, 0.4, 0.5])
    assert viewer.frames == shown.control_steps == 5
    assert (handle.cam.type, handle.cam.trackbodyid) == (mujoco.mjtCamera.mjCAMERA_TRACKING,
                                                         scene.base_body)
    plain = run_episode(scene, task, "hk", 0.5, seed=4)
    assert (shown.score, shown.summary) == (plain.score, plain.summary)  # watching changes nothing


@pytest.mark.parametrize("controller", ["fixed", "elman"])
def test_closing_the_window_ends_the_episode(scene, controller: str) -> None:
    launch = Launcher(open_for=2)
    with (LiveViewer(body=scene.base_body, realtime=False, launch=launch) as viewer,
          pytest.raises(ViewerClosed, match="closed after 2 control steps")):
        run_episode(scene, get_task("explore"), controller, 1.0, on_control_step=viewer)
    assert len(launch.handles[0].shown) == viewer.frames == 2


def test_real_time_pace_and_waiting_for_the_window(scene) -> None:
    launch = Launcher(open_for=5)
    with LiveViewer(body=scene.base_body, launch=launch) as viewer:
        started = time.perf_counter()
        run_episode(scene, get_task("explore"), "hk", 0.3, on_control_step=viewer)
        elapsed = time.perf_counter() - started
        viewer.wait(poll=0.0)  # the window stays on the last state until it is closed
    # the window opens at 0.1 s simulated: the two steps after it take 0.1 s of wall each
    assert elapsed >= 0.19
    assert launch.handles[0].shown == pytest.approx([0.1, 0.2, 0.3, 0.3, 0.3])


def test_waiting_without_a_window_returns() -> None:
    LiveViewer(body=1, launch=Launcher()).wait()


def test_pictures_show_the_visual_meshes_only(scene) -> None:
    """Collision geoms sit in group 3 (Menagerie's), which MuJoCo's renderer hides: a
    frame is the same with every collision geom made transparent, and changes when group
    3 is switched on (so they are there, hidden)."""
    import copy

    try:
        renderer = mujoco.Renderer(scene.model, 120, 160)
    except Exception as exc:  # no offscreen OpenGL here
        pytest.skip(f"no offscreen OpenGL ({exc})")
    model = scene.model
    camera = mujoco.MjvCamera()
    camera.type, camera.trackbodyid = mujoco.mjtCamera.mjCAMERA_TRACKING, scene.base_body
    camera.distance, camera.elevation, camera.azimuth = 0.8, -30.0, 135.0

    def frame(m: mujoco.MjModel, option: mujoco.MjvOption | None = None) -> np.ndarray:
        data = mujoco.MjData(m)
        mujoco.mj_forward(m, data)
        with mujoco.Renderer(m, 120, 160) as r:
            r.update_scene(data, camera=camera, scene_option=option)
            return r.render().copy()

    robot = model.geom_bodyid >= scene.base_body
    touching = (model.geom_contype | model.geom_conaffinity) > 0
    collision = robot & (model.geom_group == 3) & touching
    assert collision.any() and (model.geom_group[robot & ~collision] == 2).any()
    hidden = copy.deepcopy(model)
    hidden.geom_rgba[collision, 3] = 0.0
    shown = mujoco.MjvOption()
    shown.geomgroup[3] = 1
    renderer.close()
    assert np.array_equal(frame(model), frame(hidden))
    assert not np.array_equal(frame(model), frame(model, shown))


def test_a_film_plays_in_real_time_at_the_size_asked(scene, tmp_path) -> None:
    """A frame per control step at 10 frames per second: 2 s simulated play for 2 s."""
    import imageio_ffmpeg

    from are_sim.render import REAL_TIME_FPS, VideoRecorder

    path = tmp_path / "film.mp4"
    base = scene.base_body
    with VideoRecorder(path, scene.model, body=base, width=160, height=96) as film:
        run_episode(scene, get_task("explore"), "hk", 2.0, on_control_step=film)
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert REAL_TIME_FPS == 10 and (frames, film.frames) == (20, 20)
    assert seconds == pytest.approx(2.0, abs=0.11)
    reader = imageio_ffmpeg.read_frames(str(path))
    assert next(reader)["size"] == (160, 96)
    reader.close()
    for bad, message in (({"width": 8}, "width must be a whole number of pixels"),
                         ({"height": 96.5}, "height must be a whole number"),
                         ({"fps": 0}, "fps must be above 0"),
                         ({"distance": float("nan")}, "distance must be above 0")):
        with pytest.raises(ValueError, match=message):
            VideoRecorder(tmp_path / "bad.mp4", scene.model, body=base, **bad)
    assert not (tmp_path / "bad.mp4").exists()
