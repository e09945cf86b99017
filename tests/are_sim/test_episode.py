"""The episode runner on real robots."""

import numpy as np
import pytest

from are_design import Design, build, decode, random_genome
from are_design.grid import BASE_RING, HEAD_COLUMN, N
from are_design.organs import make_organ
from are_design.physics import TIMESTEP
from are_sim.episode import run_episode
from are_sim.explorer import HeldCommand, straight_drive_speed
from are_sim.tasks import get_task

S = 0.0198


def four_wheeler() -> Design:
    """A two-layer slab around the head with a wheel at each corner of the +-x faces."""
    voxels = np.zeros((N, N, N), dtype=bool)
    voxels[2:9, 2:9, 0:2] = True
    voxels &= ~HEAD_COLUMN
    voxels |= BASE_RING
    organs = tuple(make_organ("wheel", (sx * 3, sy * 3, -4), (sx, 0), S)
                   for sx in (1, -1) for sy in (1, -1))
    return Design(voxels, organs, (), S, True, "", {})


@pytest.fixture(scope="module")
def wheeler():
    return build(four_wheeler())


@pytest.mark.slow
def test_homeokinesis_makes_a_four_wheeler_explore(wheeler):
    task = get_task("explore")
    moving = run_episode(wheeler, task, "hk", 300.0, seed=1)
    still = run_episode(wheeler, task, HeldCommand(np.zeros(4)), 300.0, seed=1)
    assert moving.status == still.status == "ok"
    # the start is the corner of four cells: a still robot's jitter visits those four
    assert still.summary["cells_visited"] <= 4
    assert moving.summary["cells_visited"] >= 2 * still.summary["cells_visited"]
    assert moving.score > still.score


def test_same_seed_same_episode(wheeler):
    task = get_task("explore")
    a = run_episode(wheeler, task, "hk", 20.0, seed=3)
    b = run_episode(wheeler, task, "hk", 20.0, seed=3)
    assert a.score == b.score and a.summary == b.summary
    assert a.control_steps == 200 and a.sim_time_s == pytest.approx(20.0)
    assert a.physics_steps == 200 * round(0.1 / TIMESTEP)


@pytest.mark.parametrize("controller", ["hk", "fixed", "elman"])
@pytest.mark.parametrize("task", ["explore", "locomotion", "rough", "hill", "push"])
def test_every_task_and_controller_runs(task, controller):
    design = decode(random_genome(np.random.default_rng(3)))
    result = run_episode(build(design), get_task(task), controller, 5.0, seed=0)
    assert result.status == "ok", result.error
    assert 0.0 <= result.score <= 1.0


@pytest.mark.parametrize("step", [0.03, 0.0, -0.01, float("nan")])
def test_a_step_that_does_not_divide_the_control_period_is_refused(wheeler, step):
    """Never rounded into another control period: refused where a step is given (the
    episode, the scene) and where a scene was built with one (the episode's loop)."""
    from are_sim.episode import EpisodeSim
    from are_sim.scene import build_scene

    task = get_task("explore")
    with pytest.raises(ValueError, match="physics step"):
        run_episode(wheeler, task, "hk", 1.0, timestep=step)
    with pytest.raises(ValueError, match="physics step"):
        build_scene(wheeler, task, timestep=step)
    scene = build_scene(wheeler, task)
    if step > 0:
        scene.model.opt.timestep = step
        with pytest.raises(ValueError, match="divide the control period"):
            EpisodeSim(scene, task, 1.0, "position")


@pytest.mark.parametrize("duration", [0.01, 0.05, 0.0999, 0.0, -1.0, float("nan")])
def test_an_episode_shorter_than_one_control_period_is_refused(wheeler, duration):
    """It would run no control step and score as if it had run: refused instead."""
    with pytest.raises(ValueError, match=r"shorter than one control period \(0\.1 s\): the "
                                         "episode would have no control step"):
        run_episode(wheeler, get_task("explore"), "hk", duration)
    assert run_episode(wheeler, get_task("explore"), "hk", 0.1).control_steps == 1


def test_a_simulation_that_blows_up_is_unstable_not_an_exception(wheeler):
    result = run_episode(wheeler, get_task("explore"), "hk", 10.0, seed=0, timestep=0.1)
    assert result.status in ("ok", "unstable")
    if result.status == "unstable":
        assert result.score == 0.0


# ------------------------------------------------------------ the compiled glue


def test_compiled_actuation_is_the_motor_map():
    """_kernels.actuate follows MotorMap.command (clip, scale, joint oscillator)."""
    from are_sim import _kernels
    from are_sim.controllers import MotorMap
    from are_sim.episode import _Motors

    rng = np.random.default_rng(0)
    for joints in ("position", "frequency"):
        class IO:  # two wheels (top speed 5 rad/s), three limb joints
            wheel_max = np.array([5.0, 5.0])
            wheel_ctrl = np.array([4, 0])
            limb_ctrl = np.array([1, 3, 2])

        motors = _Motors(IO, joints)
        reference = MotorMap(["wheel"] * 2 + ["joint"] * 3, joints=joints, max_velocity=5.0)
        ctrl = np.full(5, np.nan)
        for step in range(40):
            out, noise = rng.uniform(-1.3, 1.3, 5), rng.normal(0.0, 0.01, 5)
            t = step * 0.1
            _kernels.actuate(out, noise, *motors.kernel_args(), t, motors.actuators, ctrl)
            expected = reference.command(out + noise, t)
            np.testing.assert_array_equal(ctrl[motors.actuators], expected)


def test_compiled_sensing_is_the_numpy_rule():
    """Each channel as its kind says (are_sim.controllers.reference.sense): clip(raw /
    scale), an angle wrapped to [-pi, pi), nearness 1 - d / range or distance d (0 out of
    range), the IR bit; plus noise."""
    from are_sim import _kernels
    from are_sim.controllers import reference
    from are_sim.profiles import IN_ANGLE, IN_DISTANCE, IN_IR, IN_NEARNESS, IN_SCALED

    rng = np.random.default_rng(1)
    sensordata = rng.uniform(-8.0, 8.0, 12)
    sensordata[[7, 9, 10]] = [-1.0, 0.05, 0.5]  # nothing in range; close; beyond 0.3 m
    kind = np.array([IN_SCALED, IN_SCALED, IN_ANGLE, IN_NEARNESS, IN_NEARNESS, IN_NEARNESS,
                     IN_DISTANCE, IN_DISTANCE, IN_DISTANCE, IN_IR, IN_IR])
    adr = np.array([0, 3, 5, 7, 9, 10, 7, 9, 10, 0, 1])
    scale = np.array([6.0, 1.57, 1.0, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 1.0, 1.0])
    ir = np.array([1.0, 0.0])
    noise = rng.normal(0.0, 0.01, len(kind))
    x = _kernels.sense_new(sensordata, kind, adr, scale, ir, noise)
    expected = reference.sense(sensordata, kind, adr, scale, ir, noise)
    np.testing.assert_allclose(x, expected, rtol=0, atol=1e-15)
    assert -np.pi <= x[2] - noise[2] < np.pi
    np.testing.assert_array_equal(x[[3, 6, 5, 8]] - noise[[3, 6, 5, 8]], 0.0)  # none in range
    # the wrap's boundary and the range's ends, as the kernel treats them
    edges = np.array([np.pi, -np.pi, 3 * np.pi, 0.0, 0.3, -0.0])
    kind = np.array([IN_ANGLE] * 3 + [IN_NEARNESS] * 3)
    adr, scale, zero = np.arange(6), np.array([1.0] * 3 + [0.3] * 3), np.zeros(6)
    np.testing.assert_array_equal(_kernels.sense_new(edges, kind, adr, scale, ir, zero),
                                  reference.sense(edges, kind, adr, scale, ir, zero))


def test_fused_homeokinesis_step_equals_the_python_path(wheeler, monkeypatch):
    """The one-call control step under homeokinesis gives the episode the generic path
    (controller.step from Python, then the actuation kernel) gives."""
    import are_sim.episode as episode

    task = get_task("explore")
    fused_controls: list = []
    fused = run_episode(wheeler, task, "hk", 30.0, seed=5, controls_out=fused_controls)

    class Wrapped:  # not a Homeokinesis instance: takes the generic path
        def __init__(self, inner):
            self.inner = inner

        def reset(self):
            self.inner.reset()

        def step(self, x):
            return self.inner.step(x)

    real = episode.make_controller
    monkeypatch.setattr(episode, "make_controller",
                        lambda *a, **k: Wrapped(real(*a, **k)))
    generic_controls: list = []
    generic = run_episode(wheeler, task, "hk", 30.0, seed=5, controls_out=generic_controls)
    np.testing.assert_array_equal(np.array(fused_controls), np.array(generic_controls))
    assert fused.score == generic.score and fused.summary == generic.summary


def test_a_controller_of_the_wrong_size_is_refused(wheeler):
    from are_sim.controllers import Homeokinesis

    with pytest.raises(ValueError, match="inputs"):
        run_episode(wheeler, get_task("explore"), Homeokinesis(3, 2), 1.0)


def test_record_flags_warnings_nan_and_flying():
    from are_sim import _kernels
    from are_sim.episode import _UNSTABLE, FLY_HEIGHT

    xpos = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 0.1], [3.0, 4.0, 0.5]])
    bodies = np.array([1, 2])
    traj = np.zeros((2, 3, 3))
    warnings = np.zeros(16, dtype=np.int32)[::2]  # strided, as data.warning.number
    args = (warnings, _UNSTABLE, 0.1, FLY_HEIGHT)
    assert not _kernels.record(1, xpos, bodies, traj, *args)
    np.testing.assert_array_equal(traj[:, 1], xpos[1:])
    warnings[_UNSTABLE[1]] = 1
    assert _kernels.record(2, xpos, bodies, traj, *args)
    warnings[:] = 0
    xpos[1, 2] = 0.1 + FLY_HEIGHT + 1e-6
    assert _kernels.record(2, xpos, bodies, traj, *args)
    xpos[1, 2] = np.nan
    assert _kernels.record(2, xpos, bodies, traj, *args)


@pytest.mark.parametrize("name", ["car", "car_sensors", "four_wheeler"])
def test_wheels_drive_a_robot_near_their_rim_speed(name: str) -> None:
    """At the shipped physics step a wheeled reference robot driven straight at full wheel
    speed keeps at least 90 % of its wheels' rim speed (6 rad/s x 30 mm = 0.18 m/s): its
    wheels grip and its chassis stands clear of the floor. (Before the ground clearance,
    with the tyres 0.3 mm below the chassis, the car made 0.154 m/s at 0.005 s and 0.031
    m/s at 0.02 s.)"""
    from are_design import reference_design

    speed = straight_drive_speed(build(reference_design(name)))
    assert speed >= 0.9 * 6.0 * 0.03


def test_one_control_period_is_bit_for_bit_one_mj_step_call():
    """The substeps skip the sensors but the last: the state and the sensor readings are
    exactly those of ``mj_step(model, data, nstep=substeps)`` (rangefinders included)."""
    import mujoco

    from are_design import reference_design
    from are_sim.episode import EpisodeSim
    from are_sim.scene import build_scene

    task = get_task("explore")
    scene = build_scene(build(reference_design("car_sensors")), task)
    sim = EpisodeSim(scene, task, 2.0, "position")
    plain = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, plain)
    ranges = [i for i in range(scene.model.nsensor)
              if scene.model.sensor_type[i] == mujoco.mjtSensor.mjSENS_RANGEFINDER]
    assert ranges and sim.substeps > 1
    for k in range(8):
        sim.data.ctrl[:] = plain.ctrl[:] = np.sin(k + np.arange(scene.model.nu))
        sim.physics()
        mujoco.mj_step(scene.model, plain, nstep=sim.substeps)
        for field in ("qpos", "qvel", "act", "sensordata"):
            assert np.array_equal(getattr(sim.data, field), getattr(plain, field)), (k, field)
    assert scene.model.opt.disableflags == 0


def test_a_result_as_one_line():
    from are_sim.episode import EpisodeResult

    result = EpisodeResult(0.12345, "ok", 60.0, 1.5, 30000, 3000, "explore", "hk")
    assert result.line() == ("explore with hk: score 0.123 (ok), 60 s simulated in 1.50 s, "
                             "30000 physics steps, 3000 control steps")
