"""A scene: one task's arena plus one robot, as a MuJoCo model built with ``MjSpec``.

The robot part comes from :func:`are_design.mjspec.robot_mjspec`, the builder the MJCF
export uses, so the simulated robot is the exported one: the same bodies, collision
primitives (merged boxes and convex pieces of the printed solid), masses, inertias,
actuators and sensors. The task adds its arena to the same spec and the robot's base is
placed at the task's start.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

import are_sim.mujoco_log  # noqa: F401  (MuJoCo's warnings to logging)
from are_design.geometry import shape_frame
from are_design.mjspec import lowest_point, robot_mjspec, spec_to_xml
from are_design.physics import TIMESTEP
from are_design.robot_model import ConvexPiece, Link, RobotModel

START_CLEARANCE = 0.002
"""Gap (m) left under the robot's lowest collision point at the start; it settles at once."""
FLOOR_HULL = "base_floor_hull"
"""Name of the geom (and mesh) through which the robot's base meets the floor plane."""
FLOOR_CONTACT = 4
"""The ``contype`` bit that the floor plane's ``conaffinity`` asks for: set on the base's
floor hull and on every other geom that may touch the floor, not on the base's own pieces."""


@dataclass(frozen=True)
class RobotIO:
    """Where the controller's inputs and outputs live in the compiled model.

    Inputs (in the toolkit profile's order, :mod:`are_sim.profiles`): every wheel's joint
    velocity, then every limb joint's angle, then each sensor's proximity reading and IR
    bit (organ order within each group). Outputs: every wheel's velocity target, then
    every limb joint's position target. The arrays index ``data.sensordata``,
    ``data.ctrl`` and the model's sites and bodies.
    """

    wheel_vel: np.ndarray  # sensordata addresses of wheel joint velocities
    wheel_pos: np.ndarray  # sensordata addresses of wheel joint angles
    wheel_max: np.ndarray  # rad/s
    limb_pos: np.ndarray  # sensordata addresses of limb joint angles
    limb_limit: np.ndarray  # rad (upper limit; limits are symmetric)
    range_adr: np.ndarray  # sensordata addresses of the rangefinders
    range_max: np.ndarray  # m
    range_sites: np.ndarray  # site ids of the rangefinders (for IR)
    range_bodies: np.ndarray  # body ids the sensor sites sit on
    ir_radius: np.ndarray  # m
    wheel_ctrl: np.ndarray  # ctrl indices of the wheel actuators
    limb_ctrl: np.ndarray  # ctrl indices of the limb actuators
    labels: tuple[str, ...] = field(default=())  # a label per input, for reports

    @property
    def n_inputs(self) -> int:
        return len(self.wheel_vel) + len(self.limb_pos) + 2 * len(self.range_adr)

    @property
    def n_outputs(self) -> int:
        return len(self.wheel_ctrl) + len(self.limb_ctrl)


@dataclass(frozen=True, eq=False)
class Scene:
    """A compiled scene: the spec it came from, the model, and the robot's I/O map."""

    spec: mujoco.MjSpec
    model: mujoco.MjModel
    robot: RobotModel
    io: RobotIO
    base_body: int
    start: np.ndarray  # base position at the start, world frame (3,)

    def to_xml(self) -> str:
        """The complete scene (arena + robot) as MJCF; it reloads to the same model."""
        return spec_to_xml(self.spec)


def build_scene(robot: RobotModel, task, *, timestep: float = TIMESTEP) -> Scene:
    """Put a robot into a task's arena.

    Args:
        robot: the robot model.
        task (are_sim.tasks.Task): a task of :mod:`are_sim.tasks` (it adds its arena and
            gives the start).
        timestep: the physics step, s (default :data:`are_design.physics.TIMESTEP`).

    Returns:
        the compiled scene, the robot resting just above the floor at the task's start.

    Raises:
        ValueError: a step that is not a finite positive number or does not divide the
            control period (:func:`are_design.physics.control_substeps`).
    """
    spec = robot_mjspec(robot, timestep=timestep)
    lift = START_CLEARANCE - lowest_point(spec.compile())  # the robot alone, at the origin
    task.build(spec)
    _floor_through_hull(spec, robot.base)
    x, y = task.start
    yaw = float(task.yaw)
    start = np.array([x, y, task.floor_height(x, y) + lift])
    base = spec.body(robot.base.name)
    base.pos = start
    base.quat = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
    model = spec.compile()
    return Scene(spec, model, robot, robot_io(robot, model), model.body(robot.base.name).id,
                 start)


def _floor_through_hull(spec: mujoco.MjSpec, base: Link) -> None:
    """Let the base meet the floor plane through the convex hull of its collision pieces.

    A plane touches a rigid body only at points of the body's convex hull, so the hull
    gives the floor the same contact geometry as the base's pieces (some 30 boxes of the
    chassis, its convex support pieces and the head), in about 5 contacts where the
    pieces made 10 to 15 (the boxes meet the plane at their corners), and one collision
    test instead of 30. The pieces keep every other contact (walls, height fields, the
    push task's box, the robot's other parts), which a non-convex chassis may meet inside
    its hull. The hull is invisible (alpha 0: rangefinders and the IR rays pass it) and
    weightless (the base's inertia is explicit). A base with a piece other than a box
    or a convex piece keeps its pieces on the floor.

    Args:
        spec: the scene's spec, arena and robot (the floor plane named ``arena_floor``).
        base: the robot's base link.
    """
    points = []
    for piece in base.collisions:
        if isinstance(piece, ConvexPiece):
            points.append(np.asarray(piece.vertices, dtype=float))
        elif piece.kind == "box":
            centre, rotation = shape_frame(piece)
            corners = np.array(np.meshgrid(*[[-0.5, 0.5]] * 3)).reshape(3, -1).T * piece.size
            points.append(centre + corners @ rotation.T)
        else:
            return
    floor = spec.geom("arena_floor")
    pieces = {geom.name for geom in spec.body(base.name).geoms}
    for geom in spec.geoms:
        if (geom.contype or geom.conaffinity) and geom.name not in pieces:
            geom.contype |= FLOOR_CONTACT
    floor.contype, floor.conaffinity = 0, FLOOR_CONTACT
    spec.add_mesh(name=FLOOR_HULL, uservert=np.unique(np.concatenate(points), axis=0).ravel())
    spec.body(base.name).add_geom(name=FLOOR_HULL, type=mujoco.mjtGeom.mjGEOM_MESH,
                                  meshname=FLOOR_HULL, contype=FLOOR_CONTACT, conaffinity=0,
                                  group=3, rgba=[0.0, 0.0, 0.0, 0.0])


def robot_io(robot: RobotModel, model: mujoco.MjModel) -> RobotIO:
    """The controller's view of a compiled robot (see :class:`RobotIO`)."""
    joints = {j.name: j for j in robot.joints}
    wheel_vel, wheel_max, wheel_ctrl, wheel_pos = [], [], [], []
    limb_pos, limb_limit, limb_ctrl = [], [], []
    range_adr, range_max, range_sites, range_bodies, ir_radius = [], [], [], [], []
    labels: dict[str, list[str]] = {"wheel": [], "limb": [], "sensor": []}
    for organ in robot.organs:
        for name in organ.joints:
            joint = joints[name]
            if joint.kind == "continuous":
                labels["wheel"].append(f"{name} velocity")
                wheel_vel.append(model.sensor(f"{name}_vel").adr[0])
                wheel_pos.append(model.sensor(f"{name}_pos").adr[0])
                wheel_max.append(joint.velocity)
                wheel_ctrl.append(model.actuator(name).id)
            else:
                labels["limb"].append(f"{name} angle")
                limb_pos.append(model.sensor(f"{name}_pos").adr[0])
                limb_limit.append(joint.upper)
                limb_ctrl.append(model.actuator(name).id)
        if organ.sensor is not None:
            site = f"{organ.sensor.link}_range"
            labels["sensor"] += [f"{site} proximity", f"{site} IR"]
            range_adr.append(model.sensor(site).adr[0])
            range_max.append(organ.sensor.range)
            range_sites.append(model.site(site).id)
            range_bodies.append(model.body(organ.sensor.link).id)
            ir_radius.append(organ.sensor.ir_radius)
    def ints(values: list) -> np.ndarray:
        return np.array(values, dtype=int)

    return RobotIO(ints(wheel_vel), ints(wheel_pos), np.array(wheel_max, dtype=float),
                   ints(limb_pos), np.array(limb_limit, dtype=float), ints(range_adr),
                   np.array(range_max, dtype=float), ints(range_sites), ints(range_bodies),
                   np.array(ir_radius, dtype=float), ints(wheel_ctrl), ints(limb_ctrl),
                   tuple(labels["wheel"] + labels["limb"] + labels["sensor"]))
