"""Tests of the fixed (MEFC) and Elman controllers and of the output/sensor mapping.

Hand-computed networks and oscillator steps check the formulas of
``docs/method/simulation.md`` (Controllers, Actuators and sensors); the rest checks shapes,
ranges, seeding, round trips and argument errors.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from are_sim.controllers.elman import Elman
from are_sim.controllers.fixed import FixedController, SharedWeightController
from are_sim.controllers.mapping import (
    JOINT_LIMIT,
    OSCILLATOR_AMPLITUDE,
    WHEEL_MAX_VELOCITY,
    JointOscillator,
    MotorMap,
    Noise,
    denormalise,
    motor_scales,
    normalise,
    sensor_scales,
)

A = math.radians(80.0)  # the oscillator amplitude
DT = 0.1

big_inputs = arrays(np.float64, 5, elements=st.floats(-1e6, 1e6))

# --------------------------------------------------------------------------- fixed


def test_fixed_shapes_and_range() -> None:
    ctrl = FixedController(5, 3, rng=np.random.default_rng(1))
    y = ctrl.step(np.linspace(-1.0, 1.0, 5))
    assert y.shape == (3,)
    assert y.dtype == np.float64
    assert np.all(np.abs(y) <= 1.0)
    assert ctrl.params.shape == (6 * (5 + 1) + 3 * (6 + 1),)


@settings(max_examples=30, deadline=None)
@given(big_inputs)
def test_fixed_outputs_in_range(x: np.ndarray) -> None:
    y = FixedController(5, 4, rng=np.random.default_rng(0)).step(x)
    assert np.all(np.abs(y) <= 1.0)


def test_fixed_draw_is_one_uniform_call_in_range() -> None:
    ctrl = FixedController(4, 2, rng=np.random.default_rng(7))
    expected = np.random.default_rng(7).uniform(-0.5, 0.5, 6 * 5 + 2 * 7)
    np.testing.assert_array_equal(ctrl.params, expected)
    assert np.all(np.abs(ctrl.params) <= 0.5)
    wide = FixedController(4, 2, rng=np.random.default_rng(7), weight_range=2.0)
    np.testing.assert_allclose(wide.params, 4.0 * expected)


def test_fixed_same_seed_same_controller_other_seed_other() -> None:
    x = np.array([0.3, -0.7, 0.1])
    a = FixedController(3, 2, rng=np.random.default_rng(11))
    b = FixedController(3, 2, rng=np.random.default_rng(11))
    c = FixedController(3, 2, rng=np.random.default_rng(12))
    np.testing.assert_array_equal(a.params, b.params)
    np.testing.assert_array_equal(a.step(x), b.step(x))
    assert not np.array_equal(a.params, c.params)
    assert not np.array_equal(a.step(x), c.step(x))


def test_fixed_successive_draws_differ() -> None:
    rng = np.random.default_rng(3)
    a, b = FixedController(3, 2, rng=rng), FixedController(3, 2, rng=rng)
    assert not np.array_equal(a.params, b.params)


def test_fixed_by_hand_and_stateless() -> None:
    # 2 inputs, 1 output, 2 hidden; order W_ih (2x2), b_h (2), W_ho (1x2), b_o (1).
    ctrl = FixedController(2, 1, rng=np.random.default_rng(5), hidden=2)
    w11, w12, w21, w22, b1, b2, v1, v2, c = ctrl.params
    x1, x2 = 0.4, -0.9
    h1 = math.tanh(w11 * x1 + w12 * x2 + b1)
    h2 = math.tanh(w21 * x1 + w22 * x2 + b2)
    expected = math.tanh(v1 * h1 + v2 * h2 + c)
    for _ in range(3):  # no state: the same input gives the same output
        assert ctrl.step([x1, x2])[0] == pytest.approx(expected, abs=1e-15)
    ctrl.reset()
    assert ctrl.step([x1, x2])[0] == pytest.approx(expected, abs=1e-15)


def test_fixed_errors() -> None:
    with pytest.raises(TypeError, match="Generator"):
        FixedController(2, 2, rng=3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="n_inputs"):
        FixedController(0, 2, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="weight_range"):
        FixedController(2, 2, rng=np.random.default_rng(0), weight_range=-1.0)
    ctrl = FixedController(2, 2, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="2 input values"):
        ctrl.step(np.zeros(3))

def _signed_sigmoid(p: float) -> float:
    return 2.0 / (1.0 + math.exp(-p)) - 1.0


def test_shared_weight_by_hand_with_the_hidden_layer_one_step_behind() -> None:
    """ARE's MEFC network without noise: every output is f(w (6 h(t-1) + 1) + b), every
    hidden neuron f(w (sum x + 1) + b), h(-1) = 0; reset forgets the hidden layer."""
    w, b = 0.15, -0.05
    ctrl = SharedWeightController(3, 4, weight=w, bias=b, rng=np.random.default_rng(0),
                                  noise=0.0)
    xs = [np.array([0.2, -0.4, 0.9]), np.array([1.0, 1.0, -1.0]), np.zeros(3)]
    hidden_sum = 0.0
    for x in xs:
        expected = _signed_sigmoid(w * (hidden_sum + 1.0) + b)
        np.testing.assert_allclose(ctrl.step(x), np.full(4, expected), rtol=1e-12)
        hidden_sum = 6 * _signed_sigmoid(w * (x.sum() + 1.0) + b)
    ctrl.reset()
    np.testing.assert_allclose(ctrl.step(xs[0]), _signed_sigmoid(w + b), rtol=1e-12)


def test_shared_weight_noise_is_its_own_stream() -> None:
    """The controller's second noise moves the outputs apart by about its sigma, comes
    from a child of the episode's generator and leaves the generator's own draws as
    they are."""
    rng = np.random.default_rng(4)
    ctrl = SharedWeightController(2, 3, weight=0.1, bias=0.1, rng=rng)
    assert rng.random() == np.random.default_rng(4).random()
    steps = np.array([ctrl.step(np.zeros(2)) for _ in range(400)])
    spread = steps - steps.mean(axis=1, keepdims=True)
    assert 0.005 < spread.std() < 0.02 and np.abs(steps).max() < 0.8
    again = SharedWeightController(2, 3, weight=0.1, bias=0.1, rng=np.random.default_rng(4))
    np.testing.assert_array_equal(again.step(np.zeros(2)), steps[0])


def test_shared_weight_draw_and_errors() -> None:
    draws = np.array([SharedWeightController.draw(np.random.default_rng(s))
                      for s in range(200)])
    assert draws.shape == (200, 2) and np.abs(draws).max() <= 0.2
    assert draws.min() < -0.15 and draws.max() > 0.15
    rng = np.random.default_rng(0)
    with pytest.raises(TypeError, match=r"numpy\.random\.Generator"):
        SharedWeightController(2, 2, weight=0.1, bias=0.1, rng=3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="weight must be a finite number"):
        SharedWeightController(2, 2, weight=math.nan, bias=0.1, rng=rng)
    with pytest.raises(ValueError, match="noise must be finite"):
        SharedWeightController(2, 2, weight=0.1, bias=0.1, rng=rng, noise=-1.0)
    with pytest.raises(ValueError, match="step expects 2 input values"):
        SharedWeightController(2, 2, weight=0.1, bias=0.1, rng=rng).step(np.zeros(3))


# --------------------------------------------------------------------------- Elman


@pytest.mark.parametrize(("n", "m", "k"), [(1, 1, 1), (8, 8, 6), (3, 5, 6), (2, 1, 4)])
def test_elman_n_params_formula(n: int, m: int, k: int) -> None:
    expected = k * n + k * k + k + m * k + m
    assert Elman.n_params(n, m, hidden=k) == expected
    assert Elman.random(n, m, np.random.default_rng(0), hidden=k).params.size == expected


def test_elman_default_hidden_is_six() -> None:
    assert Elman.n_params(8, 8) == 6 * 8 + 36 + 6 + 8 * 6 + 8 == 146


def test_elman_tiny_network_by_hand() -> None:
    # 1 input, 1 output, 1 hidden: [w_ih, w_ch, b_h, w_ho, b_o].
    net = Elman(1, 1, [0.5, -0.3, 0.1, 0.8, -0.2], hidden=1)
    h1 = math.tanh(0.5 * 1.0 + 0.1)  # context 0
    y1 = math.tanh(0.8 * h1 - 0.2)
    assert net.step([1.0])[0] == pytest.approx(y1, abs=1e-15)
    assert net.context[0] == pytest.approx(h1, abs=1e-15)
    h2 = math.tanh(0.5 * -0.5 - 0.3 * h1 + 0.1)  # context h1
    y2 = math.tanh(0.8 * h2 - 0.2)
    assert net.step([-0.5])[0] == pytest.approx(y2, abs=1e-15)
    assert net.context[0] == pytest.approx(h2, abs=1e-15)


def test_elman_block_order_by_hand() -> None:
    # 2 inputs, 1 output, 2 hidden: distinct values show each block's place and the
    # row-major (one row per receiving neuron) layout.
    w_ih = [[0.1, 0.2], [0.3, 0.4]]
    w_ch = [[-0.5, 0.6], [0.7, -0.8]]
    b_h = [0.05, -0.15]
    w_ho = [0.9, -0.35]
    b_o = 0.25
    flat = [*w_ih[0], *w_ih[1], *w_ch[0], *w_ch[1], *b_h, *w_ho, b_o]
    net = Elman(2, 1, flat, hidden=2)
    np.testing.assert_array_equal(net.params, flat)
    ctx = [0.0, 0.0]
    for x in ([1.0, -1.0], [0.2, 0.7], [-0.4, 0.0]):
        h = [
            math.tanh(
                sum(w_ih[i][j] * x[j] for j in range(2))
                + sum(w_ch[i][j] * ctx[j] for j in range(2))
                + b_h[i]
            )
            for i in range(2)
        ]
        y = math.tanh(w_ho[0] * h[0] + w_ho[1] * h[1] + b_o)
        assert net.step(x)[0] == pytest.approx(y, abs=1e-15)
        ctx = h


def test_elman_flat_vector_round_trip_and_reset() -> None:
    rng = np.random.default_rng(4)
    net = Elman.random(4, 3, rng)
    assert np.all(np.abs(net.params) <= 1.0)
    twin = Elman(4, 3, net.params)
    np.testing.assert_array_equal(twin.params, net.params)
    xs = rng.uniform(-1.0, 1.0, (5, 4))
    first = np.array([net.step(x) for x in xs])
    np.testing.assert_array_equal(first, [twin.step(x) for x in xs])
    assert np.any(net.context != 0.0)
    net.reset()
    np.testing.assert_array_equal(net.context, np.zeros(6))
    np.testing.assert_array_equal(first, [net.step(x) for x in xs])


def test_elman_context_matters() -> None:
    net = Elman.random(2, 2, np.random.default_rng(9))
    x = np.array([0.5, -0.5])
    assert not np.array_equal(net.step(x), net.step(x))


def test_elman_params_are_copied() -> None:
    p = np.random.default_rng(0).uniform(-1.0, 1.0, Elman.n_params(2, 2))
    net = Elman(2, 2, p)
    y = net.step([0.1, 0.2])
    p[:] = 0.0
    net.reset()
    np.testing.assert_array_equal(net.step([0.1, 0.2]), y)


@settings(max_examples=30, deadline=None)
@given(big_inputs)
def test_elman_outputs_in_range(x: np.ndarray) -> None:
    net = Elman.random(5, 4, np.random.default_rng(0))
    for _ in range(3):
        y = net.step(x)
        assert y.shape == (4,)
        assert np.all(np.abs(y) <= 1.0)


def test_elman_errors() -> None:
    with pytest.raises(ValueError, match=r"length 80 = 6\*\(4\+6\+1\) \+ 2\*\(6\+1\)"):
        Elman(4, 2, np.zeros(79))
    with pytest.raises(ValueError, match="length 80"):
        Elman(4, 2, np.zeros((8, 10)))
    with pytest.raises(ValueError, match="finite"):
        Elman(1, 1, [0.0, np.nan, 0.0, 0.0, 0.0], hidden=1)
    with pytest.raises(ValueError, match="hidden"):
        Elman.n_params(2, 2, hidden=0)
    with pytest.raises(TypeError, match="Generator"):
        Elman.random(2, 2, 0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="4 input values"):
        Elman.random(4, 2, np.random.default_rng(0)).step([1.0])


# --------------------------------------------------------------------------- oscillator


def test_oscillator_follows_formula_by_hand() -> None:
    osc = JointOscillator(3)
    u = [0.0, 1.0, -1.0]  # f = 1.5, 3, 0
    # t = 0: q = A f dt cos(0)
    q = osc.step(u, 0.0)
    np.testing.assert_allclose(q, [0.15 * A, 0.3 * A, 0.0], atol=1e-15)
    # t = 0.1: q += A f dt cos(0.1 f)
    q = osc.step(u, 0.1)
    expected = [
        0.15 * A + A * 1.5 * DT * math.cos(0.15),
        0.3 * A + A * 3.0 * DT * math.cos(0.3),
        0.0,
    ]
    np.testing.assert_allclose(q, expected, atol=1e-15)
    # t = 0.2 with another output: u = 0.5 gives f = 2.25
    q = osc.step([0.5, 1.0, -1.0], 0.2)
    expected[0] += A * 2.25 * DT * math.cos(0.45)
    expected[1] += A * 3.0 * DT * math.cos(0.6)
    np.testing.assert_allclose(q, expected, atol=1e-15)
    np.testing.assert_array_equal(osc.targets, q)


def test_oscillator_clamps_at_80_degrees() -> None:
    osc = JointOscillator(1)
    steps = [osc.step([1.0], 0.0)[0] for _ in range(5)]  # +0.3 A per step
    np.testing.assert_allclose(steps[:3], [0.3 * A, 0.6 * A, 0.9 * A], atol=1e-15)
    assert steps[3] == steps[4] == pytest.approx(A, abs=1e-15)
    t_down = math.pi / 3  # f = 3: cos(f t) = -1, -0.3 A per step
    for _ in range(10):
        q = osc.step([1.0], t_down)[0]
    assert q == pytest.approx(-A, abs=1e-15)
    assert OSCILLATOR_AMPLITUDE == A


def test_oscillator_tracks_a_sine_and_reset() -> None:
    # For a constant f the targets integrate A sin(f t) (forward Euler).
    osc = JointOscillator(1, dt=0.001)
    for i in range(2000):
        q = osc.step([0.0], i * 0.001)[0]  # f = 1.5
    assert q == pytest.approx(A * math.sin(1.5 * 2.0), abs=2e-3)
    osc.reset()
    np.testing.assert_array_equal(osc.targets, [0.0])


def test_oscillator_clips_outputs_and_checks_shape() -> None:
    osc = JointOscillator(2)
    np.testing.assert_allclose(osc.step([5.0, -5.0], 0.0), [0.3 * A, 0.0], atol=1e-15)
    with pytest.raises(ValueError, match="2 joint outputs"):
        osc.step([0.0], 0.0)
    with pytest.raises(ValueError, match="n_joints"):
        JointOscillator(-1)


def test_oscillator_without_joints() -> None:
    osc = JointOscillator(0)  # a robot with wheels only
    assert osc.step(np.zeros(0), 0.0).shape == (0,)


# --------------------------------------------------------------------------- scales, motors


def test_sensor_scales_and_normalise() -> None:
    kinds = ["wheel", "joint", "proximity", "ir"]
    scales = sensor_scales(kinds)
    np.testing.assert_array_equal(scales, [6.0, math.pi / 2, 1.0, 1.0])
    raw = np.array([3.0, -math.pi / 4, 0.25, 1.0])
    np.testing.assert_allclose(normalise(raw, scales), [0.5, -0.5, 0.25, 1.0], atol=1e-15)
    np.testing.assert_array_equal(
        normalise([12.0, -3.0, 0.0, 0.0], scales), [1.0, -1.0, 0.0, 0.0]
    )  # clipped
    np.testing.assert_allclose(denormalise(normalise(raw, scales), scales), raw, atol=1e-15)


@settings(max_examples=50, deadline=None)
@given(arrays(np.float64, 4, elements=st.floats(-1.0, 1.0)))
def test_normalise_round_trip(u: np.ndarray) -> None:
    for scales in (
        sensor_scales(["wheel", "joint", "joint", "wheel"]),
        motor_scales(["wheel"] * 4),
    ):
        np.testing.assert_allclose(normalise(denormalise(u, scales), scales), u, atol=1e-15)


def test_motor_scales_and_denormalise() -> None:
    scales = motor_scales(["wheel", "joint"], max_velocity=5.0)
    np.testing.assert_array_equal(scales, [5.0, JOINT_LIMIT])
    np.testing.assert_allclose(denormalise([0.5, -2.0], scales), [2.5, -JOINT_LIMIT])
    np.testing.assert_allclose(denormalise(np.array([1, 0]), scales), [5.0, 0.0])


def test_scale_errors() -> None:
    with pytest.raises(ValueError, match="unknown sensor kind 'camera'"):
        sensor_scales(["wheel", "camera"])
    with pytest.raises(ValueError, match="unknown motor kind 'ir'"):
        motor_scales(["ir"])
    with pytest.raises(ValueError, match="sequence of names"):
        motor_scales("wheel")
    with pytest.raises(ValueError, match="max_velocity"):
        sensor_scales(["wheel"], max_velocity=0.0)


def test_motor_map_position_mode() -> None:
    motors = MotorMap(["joint", "wheel", "joint"], joints="position")
    cmd = motors.command([0.5, -0.5, 2.0], t=3.0)
    np.testing.assert_allclose(cmd, [0.25 * math.pi, -0.5 * WHEEL_MAX_VELOCITY, JOINT_LIMIT])
    np.testing.assert_allclose(motors.command([0.5, -0.5, 2.0], t=3.1), cmd)  # no state


def test_motor_map_frequency_mode() -> None:
    motors = MotorMap(["joint", "wheel", "joint"], joints="frequency")
    cmd = motors.command([0.0, 0.5, 1.0], t=0.0)
    np.testing.assert_allclose(cmd, [0.15 * A, 3.0, 0.3 * A], atol=1e-15)
    cmd = motors.command([0.0, -1.0, 1.0], t=0.1)
    expected = [0.15 * A + 0.15 * A * math.cos(0.15), -6.0, 0.3 * A + 0.3 * A * math.cos(0.3)]
    np.testing.assert_allclose(cmd, expected, atol=1e-15)
    motors.reset()
    np.testing.assert_allclose(motors.command([0.0, 0.0, 1.0], t=0.0), [0.15 * A, 0.0, 0.3 * A])
    wheels_only = MotorMap(["wheel", "wheel"], joints="frequency")
    np.testing.assert_allclose(wheels_only.command([1.0, -0.25], t=0.0), [6.0, -1.5])


def test_motor_map_errors() -> None:
    with pytest.raises(ValueError, match="'position' or 'frequency'"):
        MotorMap(["wheel"], joints="angle")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="at least one"):
        MotorMap([], joints="position")
    with pytest.raises(ValueError, match="2 outputs"):
        MotorMap(["wheel", "joint"], joints="frequency").command([0.0], t=0.0)


# --------------------------------------------------------------------------- noise


def test_noise_reproducible_and_sized() -> None:
    a, b = Noise(np.random.default_rng(21)), Noise(np.random.default_rng(21))
    x = np.linspace(-1.0, 1.0, 6)
    seq_a = [a(x), a(x[:3])]
    seq_b = [b(x), b(x[:3])]
    for pa, pb in zip(seq_a, seq_b, strict=True):
        np.testing.assert_array_equal(pa, pb)
    assert not np.array_equal(seq_a[0], x)
    other = Noise(np.random.default_rng(22))(x)
    assert not np.array_equal(other, seq_a[0])


def test_noise_sigma() -> None:
    noise = Noise(np.random.default_rng(0))
    d = noise(np.zeros(20000))
    assert abs(d.std() - 0.01) < 0.0005
    assert abs(d.mean()) < 0.0005
    assert Noise(np.random.default_rng(0), sigma=0.1)(np.zeros(20000)).std() == pytest.approx(
        0.1, rel=0.05
    )


def test_noise_off_draws_nothing() -> None:
    rng = np.random.default_rng(5)
    x = np.array([0.1, 0.2])
    y = Noise(rng, sigma=0.0)(x)
    np.testing.assert_array_equal(y, x)
    assert y is not x
    assert rng.random() == np.random.default_rng(5).random()


def test_noise_errors() -> None:
    with pytest.raises(TypeError, match="Generator"):
        Noise(1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="sigma"):
        Noise(np.random.default_rng(0), sigma=-0.1)
