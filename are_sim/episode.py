"""The episode runner: one robot, one task, one controller, control every 0.1 s.

Between two control steps MuJoCo runs all the physics substeps itself
(``mj_step(model, data, nstep=k)``). Once per control step the runner reads the sensors,
steps the controller, writes the actuator targets and records the base position; under
homeokinesis all of that is one compiled call (:func:`are_sim._kernels.hk_control`),
and the recording and the instability checks are another (:func:`are_sim._kernels.record`),
so that an episode costs little more than MuJoCo replaying its controls. The sensor and
motor noise of the whole episode is drawn up front, in the order per-step draws would
take it (each step's inputs, then its outputs), so the same seed gives the same episode.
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
from are_sim import _kernels
from are_sim.controllers import Elman, FixedController, Homeokinesis
from are_sim.controllers.mapping import (
    CONTROL_DT,
    JOINT_LIMIT,
    NOISE_SIGMA,
    OSCILLATOR_AMPLITUDE,
    WHEEL_MAX_VELOCITY,
)
from are_sim.scene import SIM_TIMESTEP, RobotIO, Scene, build_scene
from are_sim.tasks import Trajectory

CONTROL_PERIOD = 0.1
"""Seconds between two controller steps (ARE)."""
CONTROLLERS = ("hk", "fixed", "elman")
_UNSTABLE = np.array([mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL,
                      mujoco.mjtWarning.mjWARN_BADQPOS], dtype=np.int64)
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
    """Where the controller inputs of one scene come from; :func:`_kernels.sense` reads them.

    Wheel velocities / top speed and joint angles / limit, clipped to [-1, 1], then
    (proximity, IR) pairs; proximity is 1 - distance / range (1 = touching, 0 = nothing
    within range).
    """

    def __init__(self, scene: Scene, emitter: int | None) -> None:
        self.io = io = scene.io
        self.model = scene.model
        self.emitter = emitter
        self.ir = np.zeros(len(io.range_adr))
        self.geomid = np.zeros(1, dtype=np.int32)
        self.joints = np.concatenate([io.wheel_vel, io.limb_pos]).astype(np.int64)
        self.scales = np.concatenate([io.wheel_max, io.limb_limit]).astype(np.float64)
        self.range_adr = np.asarray(io.range_adr, dtype=np.int64)
        self.range_max = np.asarray(io.range_max, dtype=np.float64)
        self.with_ir = emitter is not None and len(io.range_adr) > 0

    def kernel_args(self, data: mujoco.MjData) -> tuple:
        """The arguments of :func:`_kernels.sense` before its noise."""
        return (data.sensordata, self.joints, self.scales, self.range_adr, self.range_max,
                self.ir)

    def read(self, data: mujoco.MjData) -> np.ndarray:
        """The inputs now, without noise (the IR bits updated first where there are any)."""
        if self.with_ir:
            self.infrared(data)
        return _kernels.sense_new(*self.kernel_args(data), np.zeros(self.io.n_inputs))

    def infrared(self, data: mujoco.MjData) -> None:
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
        self.ir[:] = inside


class _Motors:
    """How controller outputs become actuator targets; :func:`_kernels.actuate` writes them.

    The rules of :class:`~are_sim.controllers.mapping.MotorMap`: outputs clipped to
    [-1, 1]; a wheel gets ``max_velocity * u``; a limb joint gets ``JOINT_LIMIT * u``
    (``joints="position"``) or the target of its joint oscillator (``"frequency"``).
    """

    def __init__(self, io: RobotIO, joints: str) -> None:
        max_velocity = float(io.wheel_max[0]) if len(io.wheel_max) else WHEEL_MAX_VELOCITY
        n_wheels, n_limbs = len(io.wheel_ctrl), len(io.limb_ctrl)
        self.scale = np.concatenate([np.full(n_wheels, max_velocity),
                                     np.full(n_limbs, JOINT_LIMIT)])
        self.osc_index = np.full(n_wheels + n_limbs, -1, dtype=np.int64)
        if joints == "frequency":
            self.osc_index[n_wheels:] = np.arange(n_limbs)
        self.osc_q = np.zeros(n_limbs)
        self.actuators = np.concatenate([io.wheel_ctrl, io.limb_ctrl]).astype(np.int64)

    def kernel_args(self) -> tuple:
        """The arguments of :func:`_kernels.actuate` between ``noise`` and ``t``."""
        return (self.scale, self.osc_index, self.osc_q, OSCILLATOR_AMPLITUDE * CONTROL_DT,
                OSCILLATOR_AMPLITUDE)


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
    motors = _Motors(io, "frequency" if name in ("fixed", "elman") else "position")
    n_in, n_out = io.n_inputs, io.n_outputs
    # The noise of every step, drawn now as the steps would draw it: inputs, outputs.
    noise = rng.normal(0.0, NOISE_SIGMA, (n_control, n_in + n_out)) if brain is not None \
        else np.zeros((0, 0))
    bodies = np.array([scene.base_body, *tracked.values()], dtype=np.int64)
    traj = np.empty((len(bodies), n_control + 1, 3))
    ctrl, xpos = data.ctrl, data.xpos
    warnings = data.warning.number
    sense, actuate, record = _kernels.sense_new, _kernels.actuate, _kernels.record
    mj_step = mujoco.mj_step
    start_z = float(scene.start[2])
    mujoco.mj_forward(model, data)
    record(0, xpos, bodies, traj, warnings, _UNSTABLE, start_z, FLY_HEIGHT)
    sense_args = sensing.kernel_args(data)
    motor_args = motors.kernel_args()
    fused = None
    if type(brain) is Homeokinesis:  # the whole control step in one compiled call
        if (brain.n_sensors, brain.n_motors) != (n_in, n_out):
            raise ValueError(f"the controller has {brain.n_sensors} inputs and "
                             f"{brain.n_motors} outputs; the robot {n_in} and {n_out}")
        x, y = np.empty(n_in), np.empty(n_out)
        fused = (*sense_args, *motor_args)
        hk_args = (motors.actuators, ctrl, x, y, *brain._kernel_args)
        hk_control = _kernels.hk_control
    status, done = "ok", 0
    for step in range(n_control):
        if brain is not None:
            if sensing.with_ir:
                sensing.infrared(data)
            t = step * CONTROL_PERIOD
            if fused is not None:
                hk_control(step, noise, *fused, t, *hk_args)
            else:
                row = noise[step]
                out = np.asarray(brain.step(sense(*sense_args, row[:n_in])), dtype=np.float64)
                if out.shape != (n_out,):
                    raise ValueError(f"the controller returned {out.shape} outputs for "
                                     f"{n_out} motors")
                actuate(out, row[n_in:], *motor_args, t, motors.actuators, ctrl)
            if controls_out is not None:
                controls_out.append(ctrl.copy())
        mj_step(model, data, nstep=substeps)
        if on_control_step is not None:
            on_control_step(model, data)
        done = step + 1
        if record(done, xpos, bodies, traj, warnings, _UNSTABLE, start_z, FLY_HEIGHT):
            status = "unstable"
            break
    wall = time.perf_counter() - started
    sim_time = done * substeps * model.opt.timestep
    if status != "ok":
        return EpisodeResult(0.0, status, sim_time, wall, done * substeps, done, task.name,
                             name)
    trajectory = Trajectory(np.arange(done + 1) * CONTROL_PERIOD, traj[0, :done + 1],
                            {k: traj[1 + i, :done + 1] for i, k in enumerate(tracked)})
    scored = task.score(trajectory)
    return EpisodeResult(float(scored.score), status, sim_time, wall, done * substeps, done,
                         task.name, name, dict(scored.summary),
                         trajectory=trajectory if keep_trajectory else None)


def _body_id(model: mujoco.MjModel, name: str | None) -> int | None:
    if name is None:
        return None
    return model.body(name).id
