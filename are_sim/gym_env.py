"""Gymnasium environments of the ARE tasks, for training controllers with RL libraries.

:class:`RobotTaskEnv` runs exactly the simulation of :func:`are_sim.run_episode` (the
same :class:`~are_sim.episode.EpisodeSim`: scene, 0.1 s control period with one
``mj_step(model, data, nstep=k)`` per step, sensor inputs, noise, motor mapping and
score), with the policy in place of the controller, so a policy trained here is measured
the way NCMA-ES measures an Elman network:

* **observation**: the controller inputs (float64, one per input, in the order of the
  profile's embodiment for trained controllers, by default the default profile's,
  :mod:`are_sim.profiles`; ``profile=`` picks another): wheel
  velocities / 6 rad/s and joint angles / (pi/2) clipped to [-1, 1], then per sensor its
  proximity and IR bit, each plus the episode's Gaussian noise (sigma 0.01). The noise is
  not clipped (run_episode does not clip it either), so the space is each channel's range
  widened by 10 sigma: [-1.1, 1.1]; a value leaves [-1, 1] by a few hundredths at most.
* **action**: one command per motor in [-1, 1], read as the fixed and Elman
  controllers' outputs are (``joints="frequency"``: wheel velocity x 6 rad/s, limb joints
  driven by the frequency oscillator) or as homeokinesis' (``joints="position"``: limb
  target x pi/2); the output noise is added and the sum clipped, as in run_episode.
* **reward**: the increase of the task's score over the step, the score before the first
  step counting as 0, so that **the return of an episode is the task's final score**
  (the first reward includes what the start pose already scores, e.g. the start cell of
  the exploration grid). A step that goes unstable (NaN, a MuJoCo warning, the robot
  thrown) scores 0 as in run_episode: its reward takes back everything gained, and the
  episode is ``terminated``; the observation is then zeros.
* **truncated** after ``round(duration / 0.1)`` steps (default: the task's duration).
* **info**: ``score`` (the score so far), ``status`` (``ok`` or ``unstable``), ``time``
  (simulated s) and, on the steps that score, ``summary`` (the task's summary of the
  trajectory so far). With ``score_every=k`` a step scores when its number is a multiple
  of k or it ends the episode; the others have reward 0, no summary, and the score of
  the last step that scored.

``reset(seed=s)`` reseeds gymnasium's ``np_random`` and draws the episode's noise from
it, as run_episode draws it from ``numpy.random.default_rng(s)`` (the same generator):
an episode driven by ``Elman(n, m, params)`` returns the score of
``run_episode(robot, task, "elman", seed=s, params=params)``.

Example (``genome.json`` from ``are random -o genome.json``; more in ``docs/rl.md``)::

    import gymnasium, are_sim
    env = gymnasium.make("are/Locomotion-v0", robot="genome.json", duration=10.0)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import gymnasium
import mujoco
import numpy as np
from gymnasium import spaces

from are_design import Design, FormatError, RobotModel, build, robot_from_json
from are_design.physics import CONTROL_PERIOD, TIMESTEP, control_substeps
from are_sim.controllers.mapping import NOISE_SIGMA
from are_sim.episode import EpisodeSim, episode_duration
from are_sim.profiles import DEFAULT_PROFILE, Profile, get_profile
from are_sim.render import RenderError
from are_sim.scene import Scene, build_scene
from are_sim.tasks import Task, get_task

__all__ = ["OBSERVATION_BOUND", "OBSERVATION_MARGIN", "RobotTaskEnv", "load_robot_model"]

OBSERVATION_MARGIN = 10.0 * NOISE_SIGMA
"""How far the observation space reaches beyond each input's range: 10 noise sigmas."""
OBSERVATION_BOUND = 1.0 + OBSERVATION_MARGIN
"""Bound of the normalised inputs' observations: [-1, 1] widened by the margin (wheel
angles reach +-pi, distances the sensor's range, each widened the same way)."""
JOINT_MODES = ("frequency", "position")


def load_robot_model(robot: RobotModel | Design | str | Path) -> RobotModel:
    """The robot model of a robot, a design, or a genome or design JSON file.

    Args:
        robot: a :class:`RobotModel`, a :class:`Design` (built here), or the path of a
            genome document (decoded with the defaults, then built) or of a design
            document (``"format": "are-design"``).

    Returns:
        the robot model.

    Raises:
        ValueError: the file is missing or unreadable, not a genome or design document,
            or its robot cannot be built; the message starts with the path.
        TypeError: ``robot`` is none of those types.
    """
    if isinstance(robot, RobotModel):
        return robot
    if isinstance(robot, Design):
        return build(robot)
    if not isinstance(robot, (str, Path)):
        raise TypeError("robot must be a RobotModel, a Design or the path of a genome or "
                        f"design JSON file, got {type(robot).__name__}")
    path = Path(robot)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ValueError(f"{path}: is a directory, expected a genome or design JSON file"
                         ) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read ({exc})") from None
    try:
        design, _ = robot_from_json(text)
        return build(design)
    except (FormatError, ValueError) as exc:
        raise ValueError(f"{path}: {exc}") from None


class RobotTaskEnv(gymnasium.Env):
    """One robot in one ARE task, stepped every 0.1 s by the policy (module docstring).

    Args:
        robot: the robot: a :class:`RobotModel`, a :class:`Design`, or the path of a
            genome or design JSON file (see :func:`load_robot_model`).
        task: a task name (``locomotion``, ``rough``, ``hill``, ``push``, ``explore``) or
            a :class:`~are_sim.tasks.Task`.
        duration: episode length, simulated s (default: the task's); at least 0.1 s.
        render_mode: None, or ``"rgb_array"``: :meth:`render` returns a (height, width,
            3) uint8 picture from a camera following the robot (offscreen OpenGL).
        joints: ``"frequency"`` (the fixed and Elman controllers' mapping, which NCMA-ES
            trains) or ``"position"`` (homeokinesis' mapping) for the limb outputs.
        score_every: score the trajectory every this many steps (and at the episode's
            end); the steps between get reward 0. Scoring the whole trajectory costs
            0.05-1.3 ms, more than the physics of a step late in a long episode, so a
            value of 10 or so speeds up long episodes; the return is the final score
            whatever the value.
        width: picture width, pixels.
        height: picture height, pixels.
        timestep: the physics step, s (:data:`are_design.physics.TIMESTEP`).
        profile: the controller profile whose embodiment for trained controllers the
            policy gets (its inputs and their order, :data:`are_sim.profiles.PROFILES`),
            as ``run_episode(..., profile=...)`` gives an Elman network.

    Raises:
        ValueError: a bad robot (path named), task name, duration, render mode, joint
            mode, ``score_every``, physics step or profile, or a robot without motors
            (nothing to control).
    """

    # gymnasium.Env annotates metadata as an instance attribute; it is one per class
    metadata: ClassVar[dict[str, Any]] = {  # type: ignore[misc]
        "render_modes": ["rgb_array"], "render_fps": round(1.0 / CONTROL_PERIOD)}

    def __init__(self, robot: RobotModel | Design | str | Path, task: str | Task = "locomotion",
                 *, duration: float | None = None, render_mode: str | None = None,
                 joints: str = "frequency", score_every: int = 1, width: int = 640,
                 height: int = 480, timestep: float = TIMESTEP,
                 profile: str | Profile = DEFAULT_PROFILE) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if joints not in JOINT_MODES:
            raise ValueError(f"joints must be 'frequency' or 'position', got {joints!r}")
        if isinstance(score_every, bool) or not isinstance(score_every, int) or \
                score_every < 1:
            raise ValueError(f"score_every must be an integer >= 1, got {score_every!r}")
        self.score_every = score_every
        self.task = task if isinstance(task, Task) else get_task(task)
        self.duration = episode_duration(duration, self.task)
        control_substeps(timestep)
        model = load_robot_model(robot)
        label = str(robot) if isinstance(robot, (str, Path)) else "robot"
        try:
            self.scene: Scene = build_scene(model, self.task, timestep=timestep)
        except Exception as exc:  # a model MuJoCo refuses
            raise ValueError(f"{label}: cannot build the scene ({type(exc).__name__}: "
                             f"{exc})") from None
        io = self.scene.io
        if not io.n_outputs:
            raise ValueError(f"{label}: the robot has no motors (wheels or limbs): "
                             "nothing for a policy to control")
        self.joints = joints
        self.render_mode = render_mode
        self.size = (int(height), int(width))
        self.embodiment = get_profile(profile).embodiment_for("policy")
        low, high = self.embodiment.bounds(io, OBSERVATION_MARGIN)
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (io.n_outputs,), np.float64)
        self._sim: EpisodeSim | None = None
        self._noise = np.zeros((0, 0))
        self._step = 0
        self._score = 0.0
        self._over = True
        self._renderer: mujoco.Renderer | None = None
        self._camera: mujoco.MjvCamera | None = None

    @property
    def data(self) -> mujoco.MjData | None:
        """The ``MjData`` of the running episode (positions, contacts, ...); None before
        the first :meth:`reset`."""
        return None if self._sim is None else self._sim.data

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode: the robot back at the task's start, new noise.

        Args:
            seed: reseeds ``np_random`` (gymnasium's rule); None keeps drawing from it.
            options: unused (gymnasium's signature).

        Returns:
            the first observation and the info (score 0, status ``ok``, time 0).
        """
        super().reset(seed=seed)
        sim = self._sim = EpisodeSim(self.scene, self.task, self.duration, self.joints,
                                     self.embodiment)
        # every step's noise up front (one row more, for the last observation): the
        # first rows are the ones run_episode draws from the same generator
        self._noise = sim.draw_noise(self.np_random, sim.n_control + 1)
        self._step, self._score, self._over = 0, 0.0, False
        return sim.inputs(self._noise[0, :sim.n_in]), {"score": 0.0, "status": "ok",
                                                       "time": 0.0}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply one action for one control period (0.1 s).

        Args:
            action: one command per motor, nominally in [-1, 1] (clipped after the noise).

        Returns:
            observation, reward (the score's increase), terminated (unstable), truncated
            (the duration reached) and info (see the module docstring).

        Raises:
            ValueError: the action has the wrong shape or a non-finite value.
            RuntimeError: no episode is running (call :meth:`reset`).
        """
        sim = self._sim
        if sim is None or self._over:
            raise RuntimeError("no episode is running: call reset() first")
        u = np.asarray(action, dtype=np.float64)
        if u.shape != (sim.n_out,):
            raise ValueError(f"the action must have shape ({sim.n_out},), got {u.shape}")
        if not np.isfinite(u).all():
            raise ValueError(f"the action must be finite, got {u}")
        k, n_in = self._step, sim.n_in
        sim.actuate(u, self._noise[k, n_in:], k * CONTROL_PERIOD)
        sim.physics()
        unstable = sim.record()
        self._step = done = k + 1
        truncated = not unstable and done == sim.n_control
        score, summary = self._score, None
        if unstable:
            score, summary, status = 0.0, {}, "unstable"
            obs = np.zeros(n_in)
        else:
            if truncated or done % self.score_every == 0:
                scored = sim.score()
                score, summary = scored.score, scored.summary
            status = "ok"
            obs = sim.inputs(self._noise[done, :n_in])
        reward = score - self._score
        self._score = score
        self._over = unstable or truncated
        info = {"score": score, "status": status, "time": sim.sim_time}
        if summary is not None:
            info["summary"] = summary
        return obs, reward, unstable, truncated, info

    def render(self) -> np.ndarray | None:
        """The scene now from a camera following the robot (``render_mode="rgb_array"``).

        Returns:
            a (height, width, 3) uint8 picture, or None when ``render_mode`` is None.

        Raises:
            RenderError: no offscreen OpenGL here.
        """
        if self.render_mode is None:
            return None
        if self._renderer is None:
            height, width = self.size
            try:
                self._renderer = mujoco.Renderer(self.scene.model, height, width)
            except Exception as exc:
                raise RenderError(f"no offscreen OpenGL ({exc}); set MUJOCO_GL=egl or "
                                  "osmesa and install libegl1 (or libosmesa6)") from None
            camera = self._camera = mujoco.MjvCamera()
            camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            camera.trackbodyid = self.scene.base_body
            camera.distance, camera.elevation, camera.azimuth = 1.2, -30.0, 135.0
        data = self._sim.data if self._sim is not None else mujoco.MjData(self.scene.model)
        if self._sim is None:
            mujoco.mj_forward(self.scene.model, data)
        self._renderer.update_scene(data, camera=self._camera)
        return self._renderer.render().copy()

    def close(self) -> None:
        """Free the renderer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
