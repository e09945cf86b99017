"""A scripted explorer: the exploration a body allows when it is driven on purpose.

Not a method of the paper: a yardstick for ``benchmarks/bench_exploration.py``, the
ceiling that homeokinesis and the fixed controller are measured against. It knows the
robot's geometry (read from the compiled model) and watches the simulation after every
control step, so it needs no learning:

* **Wheels.** From each wheel joint's anchor ``p`` and axle ``a`` in the base frame
  (after ``mj_forward``), a wheel that rolls without slipping turns at
  ``w = (V d + W z x p) . (a x z) / R`` for a base moving at ``V`` along ``d`` while
  turning at ``W``. The explorer drives along the direction ``d`` (one of 8) that the
  wheels serve best, and turns in place with ``V = 0``; commands are scaled so that the
  fastest wheel gets its full speed.
* **Behaviour.** Drive; when the base has moved slower than 0.02 m/s along ``d`` for 1 s
  (it is stuck against something), reverse for 1 s; when a proximity sensor that faces
  forward sees something within 0.3 m, or after reversing, turn in place for 0.5 to
  2.5 s (drawn from the generator), away from the side that saw it, else either way.
* **Limbs** follow a travelling wave, position targets ``0.8 sin(pi t + pi k / 2)``
  (joint k): a gait, but no steering.

Use it with :func:`are_sim.run_episode` as the controller and its :meth:`observe` as
``on_control_step``::

    scene = build_scene(robot, task)
    explorer = ScriptedExplorer(scene, rng=np.random.default_rng(0))
    run_episode(scene, task, explorer, on_control_step=explorer.observe)
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from are_design.physics import CONTROL_PERIOD, TIMESTEP
from are_design.robot_model import RobotModel
from are_sim.episode import run_episode
from are_sim.scene import Scene, build_scene
from are_sim.tasks import get_task

__all__ = ["HeldCommand", "ScriptedExplorer", "straight_drive_speed"]

STUCK_SPEED = 0.02
"""Speed along the driving direction (m/s) below which the base counts as stuck."""
STUCK_STEPS = 10
"""Control steps (1 s) of being stuck before the explorer reverses."""
REVERSE_STEPS = 10
"""Control steps of reversing."""
NEAR = 0.3
"""Distance (m) at which a forward-facing proximity sensor makes the explorer turn."""
TURN_STEPS = (5, 25)
"""Range of control steps of a turn (0.5 to 2.5 s), drawn uniformly."""
_FACING = 0.5
"""A sensor faces forward when its direction's cosine with ``d`` is at least this."""
_DIRECTIONS = 8


class ScriptedExplorer:
    """Drive, back off when stuck, turn away from what the sensors see (see the module).

    Args:
        scene: the compiled scene of the robot in its task.
        rng: the source of the turns' lengths and directions.

    Raises:
        TypeError: if ``rng`` is not a ``numpy.random.Generator``.
    """

    def __init__(self, scene: Scene, *, rng: np.random.Generator) -> None:
        if not isinstance(rng, np.random.Generator):
            raise TypeError("rng must be a numpy.random.Generator (numpy.random."
                            f"default_rng(seed)), got {type(rng).__name__}")
        self.rng = rng
        io, model = scene.io, scene.model
        self.n_wheels, self.n_limbs = len(io.wheel_ctrl), len(io.limb_ctrl)
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        base = scene.base_body
        rot, origin = data.xmat[base].reshape(3, 3), data.xpos[base]
        joints = model.actuator_trnid[io.wheel_ctrl, 0]
        anchor = (data.xanchor[joints] - origin) @ rot  # base frame, (w, 3)
        axle = data.xaxis[joints] @ rot
        rolling = np.stack([axle[:, 1], -axle[:, 0]], axis=1)  # a x z, planar
        spin = np.stack([-anchor[:, 1], anchor[:, 0]], axis=1)  # z x p
        angles = 2 * np.pi * np.arange(_DIRECTIONS) / _DIRECTIONS
        choices = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        served = np.abs(rolling @ choices.T).sum(axis=0)
        self.direction = choices[int(np.argmax(served))] if self.n_wheels else choices[0]
        self.forward = _unit_command(rolling @ self.direction)
        self.turn = _unit_command((spin * rolling).sum(axis=1))
        sites = io.range_sites
        ahead = data.site_xmat[sites].reshape(-1, 3, 3)[:, :, 2] @ rot  # base frame
        self.sensor_facing = ahead[:, :2] @ self.direction >= _FACING
        self.sensor_side = np.sign(ahead[:, :2] @ np.array([-self.direction[1],
                                                            self.direction[0]]))
        self.range_adr, self.base = io.range_adr, base
        self.reset()

    def reset(self) -> None:
        """Start a new episode: drive first."""
        self.t = 0
        self.mode, self.left, self.stuck, self.sign = "drive", 0, 0, 1.0

    def observe(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Watch the simulation after a control step (``on_control_step``)."""
        velocity = np.empty(6)
        # World orientation, then the base's frame: "local" would be the inertial frame,
        # whose principal axes need not be the base's.
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, self.base, velocity,
                                 0)
        linear = velocity[3:] @ data.xmat[self.base].reshape(3, 3)
        speed = float(linear[:2] @ self.direction)
        if self.mode == "drive":
            self.stuck = self.stuck + 1 if speed < STUCK_SPEED else 0
            if self.stuck >= STUCK_STEPS:
                self.mode, self.left, self.stuck = "reverse", REVERSE_STEPS, 0
                return
            distance = data.sensordata[self.range_adr]
            seen = self.sensor_facing & (distance >= 0) & (distance < NEAR)
            if seen.any():
                side = float(self.sensor_side[seen].sum())
                self._start_turn(-math.copysign(1.0, side) if side else None)

    def step(self, inputs: ArrayLike) -> NDArray[np.float64]:
        """The outputs of one control step (the inputs are not used: see :meth:`observe`).

        Returns:
            wheel velocity commands then limb position targets, each in [-1, 1].
        """
        del inputs
        if self.mode == "drive":
            wheels = self.forward
        elif self.mode == "reverse":
            wheels = -self.forward
        else:
            wheels = self.sign * self.turn
        if self.mode != "drive":
            self.left -= 1
            if self.left <= 0:
                if self.mode == "reverse":
                    self._start_turn(None)
                else:
                    self.mode = "drive"
        phase = math.pi * self.t * CONTROL_PERIOD + 0.5 * math.pi * np.arange(self.n_limbs)
        self.t += 1
        return np.concatenate([wheels, 0.8 * np.sin(phase)])

    def _start_turn(self, sign: float | None) -> None:
        """Turn in place for a drawn number of steps, towards ``sign`` (None: drawn)."""
        self.mode, self.stuck = "turn", 0
        self.left = int(self.rng.integers(TURN_STEPS[0], TURN_STEPS[1] + 1))
        self.sign = float(self.rng.choice([-1.0, 1.0])) if sign is None else sign


def _unit_command(speeds: np.ndarray) -> np.ndarray:
    """``speeds`` scaled so the largest magnitude is 1 (all zero stays zero)."""
    peak = float(np.abs(speeds).max()) if speeds.size else 0.0
    return speeds / peak if peak > 1e-9 else np.zeros_like(speeds)


class HeldCommand:
    """A controller that gives the same outputs at every step (``reset`` changes nothing).

    Args:
        outputs: one value per motor, in [-1, 1].
    """

    def __init__(self, outputs: ArrayLike) -> None:
        self.outputs = np.asarray(outputs, dtype=np.float64)

    def reset(self) -> None:
        """Nothing to reset."""

    def step(self, inputs: ArrayLike) -> NDArray[np.float64]:
        """The held outputs, whatever the inputs."""
        del inputs
        return self.outputs


def straight_drive_speed(robot: RobotModel, *, timestep: float = TIMESTEP,
                         duration: float = 20.0, settle: float = 4.0) -> float:
    """How fast a robot goes when its wheels are driven straight at full speed, m/s.

    The robot gets the scripted explorer's "forward" command, held for ``duration``
    seconds on the flat corridor; the result is its base's speed from ``settle`` seconds
    on. Wheels that grip give most of their rim speed (6 rad/s x 30 mm = 0.18 m/s).

    Args:
        robot: the robot (with wheels; without, the speed is that of a still robot).
        timestep: physics time step, s.
        duration: length of the drive, s.
        settle: when the measurement starts, s.
    """
    task = get_task("locomotion")
    scene = build_scene(robot, task, timestep=timestep)
    forward = ScriptedExplorer(scene, rng=np.random.default_rng(0)).forward
    n_limbs = len(scene.io.limb_ctrl)
    result = run_episode(scene, task, HeldCommand(np.concatenate([forward, np.zeros(n_limbs)])),
                         duration, seed=0, keep_trajectory=True)
    trajectory = result.trajectory
    if trajectory is None:
        raise RuntimeError(f"the drive episode ended {result.status}: {result.error}")
    start = int(np.searchsorted(trajectory.times, settle))
    moved = np.linalg.norm(trajectory.base[-1, :2] - trajectory.base[start, :2])
    return float(moved / (trajectory.times[-1] - trajectory.times[start]))
