"""The episode runner: one robot, one task, one controller, control every 0.1 s.

Between two control steps MuJoCo runs all the physics substeps itself
(``mj_step(model, data, nstep=k)``). Once per control step the runner reads the sensors,
steps the controller, writes the actuator targets and records the base position; under
homeokinesis all of that is one compiled call (:func:`are_sim._kernels.hk_control`),
and the recording and the instability checks are another (:func:`are_sim._kernels.record`),
so that an episode costs little more than MuJoCo replaying its controls. The sensor and
motor noise of the whole episode is drawn up front, in the order per-step draws would
take it (each step's inputs, then its outputs), so the same seed gives the same episode.
The pieces of a control step are :class:`EpisodeSim`'s, shared with the Gymnasium
environment (:mod:`are_sim.gym_env`), which runs the same episode step by step.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import mujoco
import numpy as np

from are_design.physics import CONTROL_PERIOD, TIMESTEP, control_substeps
from are_design.robot_model import RobotModel
from are_sim import _kernels
from are_sim.controllers import Elman, FixedController, Homeokinesis, SharedWeightController
from are_sim.controllers.mapping import (
    JOINT_LIMIT,
    NOISE_SIGMA,
    OSCILLATOR_AMPLITUDE,
    WHEEL_MAX_VELOCITY,
)
from are_sim.names import CONTROLLER_NAMES
from are_sim.profiles import DEFAULT_PROFILE, IN_IR, Embodiment, Profile, get_profile
from are_sim.scene import RobotIO, Scene, build_scene
from are_sim.tasks import Task, TaskScore, Trajectory

CONTROLLERS = CONTROLLER_NAMES
"""Controller names of :func:`make_controller` and :func:`run_episode`."""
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

    def line(self) -> str:
        """The result as one line (what ``are sim`` prints): task, controller, score,
        status, the simulated and the wall time, the steps."""
        return (f"{self.task} with {self.controller}: score {self.score:.3f} ({self.status}), "
                f"{self.sim_time_s:.0f} s simulated in {self.wall_time_s:.2f} s, "
                f"{self.physics_steps} physics steps, {self.control_steps} control steps")

    def to_json(self) -> str:
        """The result as JSON (without the trajectory arrays)."""
        doc = {k: v for k, v in asdict(self).items() if k != "trajectory"}
        return json.dumps(doc, indent=1) + "\n"


def make_controller(kind: str, n_inputs: int, n_outputs: int, *, rng: np.random.Generator,
                    params: np.ndarray | None = None, options: dict | None = None):
    """A controller for ``n_inputs`` sensors and ``n_outputs`` motors.

    Args:
        kind: ``hk`` (homeokinesis, the MEHK preset), ``fixed`` (random feed-forward, the
            MEFC baseline as the paper describes it), ``fixed-are`` (ARE's MEFC network:
            ``params`` is its (weight, bias); drawn from ``rng`` when None) or ``elman``
            (needs ``params``; random in [-1, 1] when None).
        rng: the source of the controller's random draws.
        params: the Elman network's flat parameter vector, or ``fixed-are``'s two values.
        options: homeokinesis keywords that replace the MEHK preset's values (a
            profile's, :mod:`are_sim.profiles`, are such keywords).
    """
    if kind == "hk":
        return Homeokinesis.mehk(n_inputs, n_outputs, rng=rng, **(options or {}))
    if kind == "fixed":
        return FixedController(n_inputs, n_outputs, rng=rng)
    if kind == "fixed-are":
        if params is not None and np.shape(params) != (2,):
            raise ValueError(f"params of fixed-are are its (weight, bias), got shape "
                             f"{np.shape(params)}")
        weight, bias = SharedWeightController.draw(rng) if params is None else params
        return SharedWeightController(n_inputs, n_outputs, weight=weight, bias=bias, rng=rng)
    if kind == "elman":
        if params is None:
            return Elman.random(n_inputs, n_outputs, rng)
        return Elman(n_inputs, n_outputs, np.asarray(params, dtype=float))
    raise ValueError(f"unknown controller {kind!r}; use one of {', '.join(CONTROLLERS)}")


class _Sensing:
    """Where the controller inputs of one scene come from; :func:`_kernels.sense` reads them.

    The channels and their order are the embodiment's (:meth:`Embodiment.channels`);
    the toolkit's: wheel angles (rad), joint angles / limit clipped to [-1, 1], then
    (proximity, IR) pairs, proximity 1 - distance / range (1 = touching, 0 = nothing
    within range).
    """

    def __init__(self, scene: Scene, emitter: int | None, embodiment: Embodiment) -> None:
        self.io = io = scene.io
        self.model = scene.model
        self.emitter = emitter
        self.ir = np.zeros(len(io.range_adr))
        self.geomid = np.zeros(1, dtype=np.int32)
        self.kind, self.adr, self.scale, self.labels = embodiment.channels(io, io.wheel_pos)
        self.n_inputs = len(self.kind)
        self.with_ir = emitter is not None and bool((self.kind == IN_IR).any())

    def kernel_args(self, data: mujoco.MjData) -> tuple:
        """The arguments of :func:`_kernels.sense` before its noise."""
        return (data.sensordata, self.kind, self.adr, self.scale, self.ir)

    def read(self, data: mujoco.MjData) -> np.ndarray:
        """The inputs now, without noise (the IR bits updated first where there are any)."""
        if self.with_ir:
            self.infrared(data)
        return _kernels.sense_new(*self.kernel_args(data), np.zeros(self.n_inputs))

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
        return (self.scale, self.osc_index, self.osc_q, OSCILLATOR_AMPLITUDE * CONTROL_PERIOD,
                OSCILLATOR_AMPLITUDE)


class EpisodeSim:
    """The simulation of one episode, step by step: what :func:`run_episode` and
    :class:`are_sim.gym_env.RobotTaskEnv` both run.

    Construction makes the ``MjData``, runs ``mj_forward`` and records the start pose
    (sample 0). Each control step is then :meth:`inputs` (the noisy controller inputs),
    :meth:`actuate` (outputs to ``data.ctrl``), :meth:`physics` (one
    ``mj_step(model, data, nstep=substeps)``) and :meth:`record` (the base and tracked
    bodies, and the instability test); :meth:`score` scores the samples so far.

    Args:
        scene: the scene, built for ``task``.
        task (are_sim.tasks.Task): a task of :mod:`are_sim.tasks`.
        duration: simulated seconds; the episode has ``round(duration / 0.1)`` control steps.
        joints: how a limb output is read: ``"position"`` (homeokinesis) or
            ``"frequency"`` (the fixed and Elman controllers' joint oscillator).
        embodiment: how the inputs are read (:class:`are_sim.profiles.Embodiment`;
            default: the toolkit profile's for homeokinesis).
    """

    def __init__(self, scene: Scene, task, duration: float, joints: str,
                 embodiment: Embodiment | None = None) -> None:
        self.task = task
        self.model = model = scene.model
        io = scene.io
        self.data = data = mujoco.MjData(model)
        self.substeps = control_substeps(float(model.opt.timestep))
        self.n_control = round(duration / CONTROL_PERIOD)
        self.sensing = _Sensing(scene, _body_id(model, getattr(task, "emitter", None)),
                                embodiment or Embodiment())
        self.tracked = {name: model.body(name).id for name in task.tracked}
        self.motors = _Motors(io, joints)
        self.n_in, self.n_out = self.sensing.n_inputs, io.n_outputs
        self.bodies = np.array([scene.base_body, *self.tracked.values()], dtype=np.int64)
        self.traj = np.empty((len(self.bodies), self.n_control + 1, 3))
        self.start_z = float(scene.start[2])
        self.sense_args = self.sensing.kernel_args(data)
        self.motor_args = self.motors.kernel_args()
        self.done = 0
        # views into data, bound once (each attribute access of MjData makes a new one)
        self._record_args = (data.xpos, self.bodies, self.traj, data.warning.number,
                             _UNSTABLE, self.start_z, FLY_HEIGHT)
        mujoco.mj_forward(model, data)
        _kernels.record(0, *self._record_args)

    def draw_noise(self, rng: np.random.Generator, rows: int) -> np.ndarray:
        """The sensor and motor noise of ``rows`` control steps, (rows, inputs + outputs).

        Row ``k`` holds step ``k``'s input noise, then its output noise, in the order
        per-step draws would take them: the first rows of a longer draw are the same.
        """
        return rng.normal(0.0, NOISE_SIGMA, (rows, self.n_in + self.n_out))

    def inputs(self, noise: np.ndarray) -> np.ndarray:
        """The controller inputs now plus ``noise`` (one value per input), a new array;
        the IR bits are brought up to date first where the task has an emitter."""
        if self.sensing.with_ir:
            self.sensing.infrared(self.data)
        return _kernels.sense_new(*self.sense_args, noise)

    def actuate(self, outputs: np.ndarray, noise: np.ndarray, t: float) -> None:
        """Write the actuator targets of ``outputs`` (float64, one per motor) plus
        ``noise`` at episode time ``t`` into ``data.ctrl``."""
        _kernels.actuate(outputs, noise, *self.motor_args, t, self.motors.actuators,
                         self.data.ctrl)

    def physics(self) -> None:
        """Run the physics of one control period, ``substeps`` physics steps.

        The sensors are read once per control step, so only the last step computes them
        (MuJoCo's sensors never act on the physics): the state and ``sensordata`` are
        bit for bit those of one ``mj_step(model, data, nstep=substeps)``.
        """
        model, data, opt = self.model, self.data, self.model.opt
        if self.substeps > 1:
            flags = opt.disableflags
            opt.disableflags = flags | mujoco.mjtDisableBit.mjDSBL_SENSOR
            try:
                mujoco.mj_step(model, data, nstep=self.substeps - 1)
            finally:
                opt.disableflags = flags
        mujoco.mj_step(model, data)

    def record(self) -> bool:
        """Count the control step and record its sample; True when it went unstable."""
        self.done += 1
        return _kernels.record(self.done, *self._record_args)

    @property
    def sim_time(self) -> float:
        """Simulated seconds of the control steps done."""
        return self.done * self.substeps * self.model.opt.timestep

    def trajectory(self) -> Trajectory:
        """The samples recorded so far (the start and one per control step done)."""
        done, traj = self.done, self.traj
        times = np.arange(done + 1, dtype=np.float64) * CONTROL_PERIOD
        return Trajectory(times, traj[0, :done + 1],
                          {k: traj[1 + i, :done + 1] for i, k in enumerate(self.tracked)})

    def score(self) -> TaskScore:
        """The task's score of the samples so far (valid while no step was unstable)."""
        return self.task.score(self.trajectory())


def episode_duration(duration: float | None, task: Task) -> float:
    """The length of an episode of ``task``, checked as :func:`run_episode` checks it.

    Args:
        duration: simulated seconds (None: the task's own).
        task: the task.

    Returns:
        the duration, s.

    Raises:
        ValueError: a duration shorter than one control period (0.1 s: the episode would
            have no control step), not a number, or infinite.
    """
    duration = float(task.duration if duration is None else duration)
    if not duration >= CONTROL_PERIOD * (1 - 1e-9):  # NaN too
        raise ValueError(f"duration {duration:g} s is shorter than one control period "
                         f"({CONTROL_PERIOD:g} s): the episode would have no control step")
    if not math.isfinite(duration):
        raise ValueError(f"duration {duration:g} s is not a finite number of seconds")
    return duration


def run_episode(robot: RobotModel | Scene, task, controller: str | Any = "hk",
                duration: float | None = None, seed: int = 0, *,
                params: np.ndarray | None = None, controller_options: dict | None = None,
                profile: str | Profile = DEFAULT_PROFILE, timestep: float = TIMESTEP,
                controls_out: list | None = None, keep_trajectory: bool = False,
                on_control_step: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None
                ) -> EpisodeResult:
    """Simulate one episode and score it.

    Args:
        robot: the robot (or a scene already built for this task).
        task (are_sim.tasks.Task): a task of :mod:`are_sim.tasks`.
        controller: ``hk``, ``fixed`` or ``elman`` (see :func:`make_controller`), or any
            object with ``reset()`` and ``step(inputs) -> outputs`` in [-1, 1] whose limb
            outputs are positions (as homeokinesis').
        duration: simulated seconds (default: the task's).
        seed: seeds the controller's draws and the sensor and motor noise.
        params: the Elman parameters, for ``controller="elman"``.
        controller_options: homeokinesis keywords replacing the profile's.
        profile: the controller profile (:data:`are_sim.profiles.PROFILES`, or a
            :class:`~are_sim.profiles.Profile`): the embodiment the controller gets
            (:meth:`~are_sim.profiles.Profile.embodiment_for`) and homeokinesis' keywords.
        timestep: the physics step, s (ignored for a scene, built with its own).
        controls_out: if a list is given, each control step's ``data.ctrl`` is appended.
        keep_trajectory: return the recorded trajectory in the result.
        on_control_step: called with (model, data) after every control step (e.g. to
            render a video frame).

    Returns:
        the episode's result; never raises for a simulation that goes wrong.

    Raises:
        ValueError: a physics step that does not divide the control period (or is not a
            finite positive number), a duration shorter than one control period
            (0.1 s: no control step), an unknown controller or profile.
    """
    control_substeps(timestep)
    started = time.perf_counter()
    duration = episode_duration(duration, task)
    try:
        scene = robot if isinstance(robot, Scene) else build_scene(robot, task,
                                                                   timestep=timestep)
    except Exception as exc:  # a model MuJoCo refuses: this evaluation failed, not the run
        return EpisodeResult(0.0, "failed", 0.0, time.perf_counter() - started, 0, 0,
                             task.name, str(controller),
                             error=f"{type(exc).__name__}: {exc}")
    io = scene.io
    rng = np.random.default_rng(seed)
    name = controller if isinstance(controller, str) else type(controller).__name__
    chosen = get_profile(profile)
    embodiment = chosen.embodiment_for(name)
    sim = EpisodeSim(scene, task, duration, embodiment.limb_mode(name), embodiment)
    if not io.n_outputs:
        brain = None
    elif isinstance(controller, str):
        options = {**chosen.homeokinesis, **(controller_options or {})}
        brain = make_controller(controller, sim.n_in, io.n_outputs, rng=rng, params=params,
                                options=options)
    else:
        brain = controller
        brain.reset()
    model, data, sensing = sim.model, sim.data, sim.sensing
    n_control, n_in, n_out = sim.n_control, sim.n_in, sim.n_out
    # The noise of every step, drawn now as the steps would draw it: inputs, outputs.
    noise = sim.draw_noise(rng, n_control) if brain is not None else np.zeros((0, 0))
    ctrl = data.ctrl
    inputs, actuate, physics, record = sim.inputs, sim.actuate, sim.physics, sim.record
    fused = None
    if type(brain) is Homeokinesis:  # the whole control step in one compiled call
        if (brain.n_sensors, brain.n_motors) != (n_in, n_out):
            raise ValueError(f"the controller has {brain.n_sensors} inputs and "
                             f"{brain.n_motors} outputs; the robot {n_in} and {n_out}")
        x, y = np.empty(n_in), np.empty(n_out)
        fused = (*sim.sense_args, *sim.motor_args)
        hk_args = (sim.motors.actuators, ctrl, x, y, *brain._kernel_args)
        hk_control = _kernels.hk_control
    status = "ok"
    for step in range(n_control):
        if brain is not None:
            t = step * CONTROL_PERIOD
            if fused is not None:
                if sensing.with_ir:
                    sensing.infrared(data)
                hk_control(step, noise, *fused, t, *hk_args)
            else:
                row = noise[step]
                out = np.asarray(brain.step(inputs(row[:n_in])), dtype=np.float64)
                if out.shape != (n_out,):
                    raise ValueError(f"the controller returned {out.shape} outputs for "
                                     f"{n_out} motors")
                actuate(out, row[n_in:], t)
            if controls_out is not None:
                controls_out.append(ctrl.copy())
        physics()
        if on_control_step is not None:
            on_control_step(model, data)
        if record():
            status = "unstable"
            break
    wall = time.perf_counter() - started
    done, sim_time = sim.done, sim.sim_time
    if status != "ok":
        return EpisodeResult(0.0, status, sim_time, wall, done * sim.substeps, done,
                             task.name, name)
    trajectory = sim.trajectory()
    scored = task.score(trajectory)
    return EpisodeResult(float(scored.score), status, sim_time, wall, done * sim.substeps,
                         done, task.name, name, dict(scored.summary),
                         trajectory=trajectory if keep_trajectory else None)


def _body_id(model: mujoco.MjModel, name: str | None) -> int | None:
    if name is None:
        return None
    return model.body(name).id
