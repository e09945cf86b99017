"""The episode runner: one robot, one task, one controller, control every 0.1 s.

Between two control steps MuJoCo runs all the physics substeps itself
(``mj_step(model, data, nstep=k)``); Python only reads the sensors, steps the controller,
writes the actuator targets and records the base position, once per control step.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import mujoco
import numpy as np

from are_design.robot_model import RobotModel
from are_sim.controllers import (
    Elman,
    FixedController,
    Homeokinesis,
    MotorMap,
    Noise,
    normalise,
)
from are_sim.controllers.mapping import NOISE_SIGMA
from are_sim.scene import SIM_TIMESTEP, Scene, build_scene
from are_sim.tasks import Trajectory

CONTROL_PERIOD = 0.1
"""Seconds between two controller steps (ARE)."""
CONTROLLERS = ("hk", "fixed", "elman")
_UNSTABLE = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL,
             mujoco.mjtWarning.mjWARN_BADQPOS)
FLY_HEIGHT = 1.0
"""A base higher than this above its start (m) has been thrown by the physics: unstable."""


@dataclass(frozen=True)
class EpisodeResult:
    """What one episode gave.

    ``status`` is ``ok``, ``unstable`` (NaN, a MuJoCo warning, or the robot thrown out of
    the arena; the score is then 0) or ``failed`` (an error; ``error`` says which).
    """

    score: float
    status: str
    sim_time_s: float
    wall_time_s: float
    physics_steps: int
    control_steps: int
    task: str
    controller: str
    summary: dict[str, Any] = field(default_factory=dict)
    error: str = ""
    trajectory: Trajectory | None = field(default=None, repr=False, compare=False)

    def to_json(self) -> str:
        """The result as JSON (without the trajectory arrays)."""
        doc = {k: v for k, v in asdict(self).items() if k != "trajectory"}
        return json.dumps(doc, indent=1) + "\n"


def make_controller(kind: str, n_inputs: int, n_outputs: int, *, rng: np.random.Generator,
                    params: np.ndarray | None = None, options: dict | None = None):
    """A controller for ``n_inputs`` sensors and ``n_outputs`` motors.

    Args:
        kind: ``hk`` (homeokinesis, the MEHK preset), ``fixed`` (random feed-forward, the
            MEFC baseline) or ``elman`` (needs ``params``; random in [-1, 1] when None).
        rng: the source of the controller's random draws.
        params: the Elman network's flat parameter vector.
        options: homeokinesis keywords that replace the MEHK preset's values.
    """
    if kind == "hk":
        return Homeokinesis.mehk(n_inputs, n_outputs, rng=rng, **(options or {}))
    if kind == "fixed":
        return FixedController(n_inputs, n_outputs, rng=rng)
    if kind == "elman":
        if params is None:
            return Elman.random(n_inputs, n_outputs, rng)
        return Elman(n_inputs, n_outputs, np.asarray(params, dtype=float))
    raise ValueError(f"unknown controller {kind!r}; use one of {', '.join(CONTROLLERS)}")


class _Sensing:
    """Reads and normalises the controller inputs of one scene to [-1, 1]."""

    def __init__(self, scene: Scene, emitter: int | None) -> None:
        self.io = scene.io
        self.model = scene.model
        self.emitter = emitter
        self.ir = np.zeros(len(self.io.range_adr))
        self.geomid = np.zeros(1, dtype=np.int32)
        self.joints = np.concatenate([self.io.wheel_vel, self.io.limb_pos])
        self.scales = np.concatenate([self.io.wheel_max, self.io.limb_limit])

    def read(self, data: mujoco.MjData) -> np.ndarray:
        """Wheel velocities / top speed, joint angles / limit, then (proximity, IR) pairs;
        proximity is 1 - distance / range (1 = touching, 0 = nothing within range)."""
        io = self.io
        joints = normalise(data.sensordata[self.joints], self.scales)
        dist = data.sensordata[io.range_adr]
        proximity = np.where(dist < 0, 0.0, 1.0 - np.clip(dist / io.range_max, 0.0, 1.0))
        if self.emitter is not None and len(dist):
            self._infrared(data)
        pairs = np.column_stack([proximity, self.ir]).ravel()
        return np.concatenate([joints, pairs])

    def _infrared(self, data: mujoco.MjData) -> None:
        """IR bit: the emitter lies in the sensor's cylinder and the ray to it is clear."""
        io = self.io
        origin = data.site_xpos[io.range_sites]
        axes = data.site_xmat[io.range_sites].reshape(-1, 3, 3)
        target = data.xpos[self.emitter]
        local = np.einsum("nji,nj->ni", axes, target - origin)
        inside = (local[:, 2] > 0) & (local[:, 2] <= io.range_max) & (
            np.hypot(local[:, 0], local[:, 1]) <= io.ir_radius)
        for i in np.flatnonzero(inside):
            vec = target - origin[i]
            mujoco.mj_ray(self.model, data, origin[i], vec / np.linalg.norm(vec), None, 1,
                          io.range_bodies[i], self.geomid)
            inside[i] = self.model.geom_bodyid[self.geomid[0]] == self.emitter
        self.ir = inside.astype(float)


def run_episode(robot: RobotModel | Scene, task, controller: str | Any = "hk",
                duration: float | None = None, seed: int = 0, *,
                params: np.ndarray | None = None, controller_options: dict | None = None,
                timestep: float = SIM_TIMESTEP,
                controls_out: list | None = None, keep_trajectory: bool = False,
                on_control_step: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None
                ) -> EpisodeResult:
    """Simulate one episode and score it.

    Args:
        robot: the robot (or a scene already built for this task).
        task: a task of :mod:`are_sim.tasks`.
        controller: ``hk``, ``fixed`` or ``elman`` (see :func:`make_controller`), or any
            object with ``reset()`` and ``step(inputs) -> outputs`` in [-1, 1] whose limb
            outputs are positions (as homeokinesis').
        duration: simulated seconds (default: the task's).
        seed: seeds the controller's draws and the sensor and motor noise.
        params: the Elman parameters, for ``controller="elman"``.
        controller_options: homeokinesis keywords replacing the MEHK preset's.
        timestep: physics time step, s.
        controls_out: if a list is given, each control step's ``data.ctrl`` is appended.
        keep_trajectory: return the recorded trajectory in the result.
        on_control_step: called with (model, data) after every control step (e.g. to
            render a video frame).

    Returns:
        the episode's result; never raises for a simulation that goes wrong.
    """
    started = time.perf_counter()
    duration = float(task.duration if duration is None else duration)
    try:
        scene = robot if isinstance(robot, Scene) else build_scene(robot, task,
                                                                   timestep=timestep)
    except Exception as exc:  # a model MuJoCo refuses: this evaluation failed, not the run
        return EpisodeResult(0.0, "failed", 0.0, time.perf_counter() - started, 0, 0,
                             task.name, str(controller),
                             error=f"{type(exc).__name__}: {exc}")
    model, io = scene.model, scene.io
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    substeps = max(1, round(CONTROL_PERIOD / model.opt.timestep))
    n_control = round(duration / CONTROL_PERIOD)
    emitter = _body_id(model, getattr(task, "emitter", None))
    sensing = _Sensing(scene, emitter)
    tracked = {name: model.body(name).id for name in task.tracked}
    name = controller if isinstance(controller, str) else type(controller).__name__
    if not io.n_outputs:
        brain = None
    elif isinstance(controller, str):
        brain = make_controller(controller, io.n_inputs, io.n_outputs, rng=rng, params=params,
                                options=controller_options)
    else:
        brain = controller
        brain.reset()
    motors = MotorMap(["wheel"] * len(io.wheel_ctrl) + ["joint"] * len(io.limb_ctrl),
                      joints="frequency" if name in ("fixed", "elman") else "position",
                      max_velocity=float(io.wheel_max[0]) if len(io.wheel_max) else 6.0)
    noise = Noise(rng, sigma=NOISE_SIGMA)
    actuators = np.concatenate([io.wheel_ctrl, io.limb_ctrl])
    base_traj = np.empty((n_control + 1, 3))
    object_traj = {name: np.empty((n_control + 1, 3)) for name in tracked}
    mujoco.mj_forward(model, data)
    base_traj[0] = data.xpos[scene.base_body]
    for name, body in tracked.items():
        object_traj[name][0] = data.xpos[body]
    status, done = "ok", 0
    for step in range(n_control):
        if brain is not None:
            out = noise(brain.step(noise(sensing.read(data))))
            data.ctrl[actuators] = motors.command(out, step * CONTROL_PERIOD)
            if controls_out is not None:
                controls_out.append(data.ctrl.copy())
        mujoco.mj_step(model, data, nstep=substeps)
        if on_control_step is not None:
            on_control_step(model, data)
        done = step + 1
        base = data.xpos[scene.base_body]
        base_traj[done] = base
        for name, body in tracked.items():
            object_traj[name][done] = data.xpos[body]
        if (any(data.warning[w].number for w in _UNSTABLE) or not np.isfinite(base).all()
                or base[2] - scene.start[2] > FLY_HEIGHT):
            status = "unstable"
            break
    wall = time.perf_counter() - started
    sim_time = done * substeps * model.opt.timestep
    if status != "ok":
        return EpisodeResult(0.0, status, sim_time, wall, done * substeps, done, task.name,
                             name)
    trajectory = Trajectory(np.arange(done + 1) * CONTROL_PERIOD, base_traj[:done + 1],
                            {k: v[:done + 1] for k, v in object_traj.items()})
    scored = task.score(trajectory)
    return EpisodeResult(float(scored.score), status, sim_time, wall, done * substeps, done,
                         task.name, name, dict(scored.summary),
                         trajectory=trajectory if keep_trajectory else None)


def _body_id(model: mujoco.MjModel, name: str | None) -> int | None:
    if name is None:
        return None
    return model.body(name).id
