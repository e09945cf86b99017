"""Tests of the homeokinetic (Sox) controller against docs/method/homeokinesis.md.

* Every reference trace recorded from the original C++ Sox controller
  (``tests/data/homeokinesis/``, see its README) is replayed
  (motor outputs and the internal parameters its ``.keys`` file names, to 1e-9 over
  the first 2000 steps).
* The literal, unoptimised transcription of the spec
  (``are_sim.controllers.reference.Sox``) replays the same traces, and cross-checks the
  fast implementation on the configurations the traces do not cover (wide and tall
  matrices, MEHK, pseudo 1-3, harmony, factors, delays, strong damping).
* The controller step is minus half the gradient of the time-loop error (finite
  differences), plus behaviour, reset and argument checks.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from are_sim.controllers import Homeokinesis as ExportedHomeokinesis
from are_sim.controllers.homeokinesis import ARE_PROFILE, MEHK_PROFILE, Homeokinesis
from are_sim.controllers.reference import Sox, pinv

# --------------------------------------------------------------------------- traces


REFERENCE_DIR = Path(__file__).resolve().parents[1] / "data" / "homeokinesis"
"""The reference traces shipped with the suite (``tests/data/homeokinesis/README.md``)."""


# The traces of the reference README: (n, m, inertia, parameters that differ from Sox's).
TRACES: dict[str, tuple[int, int, float, dict[str, Any]]] = {
    "sox_1d": (1, 1, 0.0, {}),
    "sox01_1d": (1, 1, 0.0, {"init_feedback_strength": 0.1}),
    "sox_2d": (2, 2, 0.0, {}),
    "sox_2d_noext": (2, 2, 0.0, {"use_extended_model": False}),
    "v_creat": (2, 2, 0.0, {"creativity": 0.5}),
    "v_loga": (2, 2, 0.0, {"logarithmic": True}),
}
EXACT_STEPS = 2000  # matched to 1e-9
TOL = 1e-9


def _trace_names() -> list[str]:
    """The known traces plus any other trace found in the directory (which must fail
    until its parameters are added to TRACES)."""
    names = set(TRACES)
    ref = REFERENCE_DIR
    if ref.is_dir():
        names |= {p.name[: -len(".keys")] for p in ref.glob("*.keys")}
    return sorted(names)


def test_reference_directory_is_present() -> None:
    ref = REFERENCE_DIR
    assert ref.is_dir(), f"reference traces not found at {ref}"
    for name in TRACES:
        assert (ref / f"{name}.txt.gz").is_file(), f"missing trace {name}.txt.gz in {ref}"
        assert (ref / f"{name}.keys").is_file(), f"missing {name}.keys in {ref}"


def _state_value(arrays: dict[str, np.ndarray], key: str) -> float:
    """The value a ``.keys`` entry such as ``C[1,0]`` or ``v_avg[0]`` names."""
    name, _, rest = key.partition("[")
    idx = tuple(int(i) for i in rest.rstrip("]").split(","))
    arr = arrays[name]
    if len(idx) == arr.ndim:
        return float(arr[idx])
    return float(arr.reshape(-1)[np.ravel_multi_index(idx, (arr.size,))])


IMPLEMENTATIONS = {"fast": Homeokinesis, "reference": Sox}
"""The compiled controller and the spec's literal transcription replay the same traces."""


@pytest.mark.parametrize("implementation", sorted(IMPLEMENTATIONS))
@pytest.mark.parametrize("name", _trace_names())
def test_reference_trace(name: str, implementation: str) -> None:
    ref = REFERENCE_DIR
    assert ref.is_dir(), f"reference traces not found at {ref}"
    assert name in TRACES, f"trace {name!r} in {ref} has no parameters: add it to TRACES"
    n, m, inertia, params = TRACES[name]
    trace = np.loadtxt(ref / f"{name}.txt.gz", ndmin=2)
    keys = (ref / f"{name}.keys").read_text().split()
    noise = np.loadtxt(ref / f"noise_n{n}.txt.gz", ndmin=2)
    steps = trace.shape[0]
    assert trace.shape[1] == 1 + n + m + len(keys)
    assert noise.shape[0] >= steps and noise.shape[1] == n
    np.testing.assert_array_equal(trace[:, 0], np.arange(steps))

    ctrl = IMPLEMENTATIONS[implementation](n, m, **params)
    x = np.zeros(n)
    idx = np.arange(n) % m
    seen = np.empty((steps, n))
    motors = np.empty((steps, m))
    state = np.empty((steps, len(keys)))
    r_matrix = np.zeros((n, n))  # Sox's R = A C + S (for display), from the prior state
    for t in range(steps):
        if t >= 10:  # a learning step: R is computed from the parameters before it
            r_matrix = ctrl.A @ ctrl.C + ctrl.S
        s = x + noise[t]
        y = ctrl.step(s)
        x = inertia * x + (1.0 - inertia) * y[idx]
        seen[t], motors[t] = s, y
        arrays = {
            "A": ctrl.A,
            "S": ctrl.S,
            "C": ctrl.C,
            "b": ctrl.b,
            "h": ctrl.h,
            "L": ctrl.L,
            "R": r_matrix,
            "v_avg": ctrl.v_avg,
        }
        state[t] = [_state_value(arrays, k) for k in keys]

    ref_seen, ref_motors = trace[:, 1 : 1 + n], trace[:, 1 + n : 1 + n + m]
    ref_state = trace[:, 1 + n + m :]
    k = EXACT_STEPS
    np.testing.assert_allclose(seen[:k], ref_seen[:k], rtol=0, atol=TOL)
    np.testing.assert_allclose(motors[:k], ref_motors[:k], rtol=0, atol=TOL)
    for j, key in enumerate(keys):
        np.testing.assert_allclose(
            state[:k, j], ref_state[:k, j], rtol=0, atol=TOL, err_msg=f"{name}: {key}"
        )
    # ... and it stays close far longer.
    np.testing.assert_allclose(motors, ref_motors, rtol=0, atol=1e-6)


# ------------------------------------- the literal transcription of the spec (reference.Sox)


# name: (n, m, parameters[, steps]). Rounding differences (the fast code solves with
# LU/QR where the spec writes a Gram-matrix inverse, which is exact but rounds
# differently) grow with the condition of L; the violently damped cases are compared
# over fewer steps.
CROSS_CHECKS: dict[str, tuple[Any, ...]] = {
    "tall 12x8": (12, 8, {}),
    "wide 3x5": (3, 5, {}),
    "4x4 no extended model": (4, 4, {"use_extended_model": False, "causeaware": 0.02}),
    "mehk 5x3": (5, 3, dict(MEHK_PROFILE)),
    "mehk 2x4": (2, 4, dict(MEHK_PROFILE)),
    "are 5x3": (5, 3, dict(ARE_PROFILE)),
    "are 2x4": (2, 4, dict(ARE_PROFILE)),
    "are update, sox defaults": (3, 3, {"update": "are"}),
    "pseudo 1": (4, 3, {"pseudo": 1}),
    "pseudo 2": (4, 3, {"pseudo": 2}),
    "pseudo 3": (3, 3, {"pseudo": 3}),
    "harmony, factors, sense": (
        3,
        2,
        {
            "harmony": 0.3,
            "factor_s": 0.5,
            "factor_b": 2.0,
            "factor_h": 0.7,
            "sense": 1.5,
            "eps_c": 0.2,
        },
    ),
    "averaging and delay": (
        3,
        3,
        {"steps4averaging": 3, "steps4delay": 4, "creativity": 0.3, "logarithmic": True},
    ),
    "strong damping (clips)": (3, 2, {"damping": 0.1, "init_noise": 2.0}, 60),
    "strong damping, tall": (4, 2, {"damping": 0.2, "init_noise": 1.5, "eps_c": 0.3}, 60),
    "medium damping": (2, 2, {"damping": 0.01, "init_feedback_strength": 3.0}),
    "no controller learning": (3, 3, {"eps_c": 0.0, "init_noise": 0.3}),
    "no model learning": (3, 3, {"eps_a": 0.0, "init_noise": 0.3}),
}


@pytest.mark.parametrize("case", sorted(CROSS_CHECKS))
def test_matches_literal_spec(case: str) -> None:
    n, m, params, *rest = CROSS_CHECKS[case]
    steps = rest[0] if rest else 400
    fast = Homeokinesis(n, m, rng=np.random.default_rng(7), **params)
    slow = Sox(n, m, rng=np.random.default_rng(7), **params)
    np.testing.assert_array_equal(fast.C, slow.C)  # same initial noise, same order
    np.testing.assert_array_equal(fast.S, slow.S)
    noise = np.random.default_rng(3).uniform(-0.05, 0.05, (steps, n))
    x = np.zeros(n)
    idx = np.arange(n) % m
    for t in range(steps):
        y_fast = fast.step(x + noise[t])
        y_slow = slow.step(x + noise[t])
        np.testing.assert_allclose(y_fast, y_slow, rtol=0, atol=1e-9, err_msg=f"t={t}")
        x = y_slow[idx]
    for name in ("A", "S", "C", "b", "h", "v_avg"):
        np.testing.assert_allclose(
            getattr(fast, name), getattr(slow, name), rtol=0, atol=1e-9, err_msg=name
        )


# ------------------------------------------------------------------ gradient check


def _time_loop_error(
    C: np.ndarray, h: np.ndarray, A: np.ndarray, S: np.ndarray, x: np.ndarray, xi: np.ndarray
) -> float:
    g = 1.0 - np.tanh(C @ x + h) ** 2
    L = A @ np.diag(g) @ C + S
    v = np.linalg.solve(L, xi)
    return float(v @ v)


@pytest.mark.parametrize(("n", "m"), [(3, 2), (3, 3), (2, 3)])
def test_controller_step_is_minus_half_gradient(n: int, m: int) -> None:
    """sense 1, harmony 0, EE 1: dC = -eps_c/2 dE/dC, dh = -eps_c f_h/2 dE/dh."""
    eps_c = 1e-3  # small enough that no element of the update is clipped
    ctrl = Homeokinesis(
        n,
        m,
        eps_c=eps_c,
        damping=0.0,
        sense=1.0,
        harmony=0.0,
        logarithmic=False,
        init_noise=0.3,
        rng=np.random.default_rng(11),
    )
    rng = np.random.default_rng(5)
    idx = np.arange(n) % m
    world = np.zeros(n)
    x_prev = y_prev = np.zeros(0)
    for _ in range(40):  # well into the learning phase, in the short-circuit world
        x_prev = world + rng.uniform(-0.05, 0.05, n)
        y_prev = ctrl.step(x_prev)
        world = y_prev[idx]
    A, S, b, C0, h0 = ctrl.A, ctrl.S, ctrl.b, ctrl.C, ctrl.h
    x_new = world + rng.uniform(-0.05, 0.05, n)
    ctrl.step(x_new)
    dC, dh = ctrl.C - C0, ctrl.h - h0
    assert np.abs(dC).max() < 0.05 and np.abs(dh).max() < 0.05  # unclipped
    assert np.abs(dC).max() > 1e-8  # and not trivially zero

    xi = x_new - (A @ y_prev + b + S @ x_prev)  # held fixed
    step = 1e-6
    grad_c = np.zeros_like(C0)
    for i in range(m):
        for j in range(n):
            e = np.zeros_like(C0)
            e[i, j] = step
            grad_c[i, j] = (
                _time_loop_error(C0 + e, h0, A, S, x_prev, xi)
                - _time_loop_error(C0 - e, h0, A, S, x_prev, xi)
            ) / (2 * step)
    grad_h = np.zeros_like(h0)
    for i in range(m):
        e = np.zeros_like(h0)
        e[i] = step
        grad_h[i] = (
            _time_loop_error(C0, h0 + e, A, S, x_prev, xi)
            - _time_loop_error(C0, h0 - e, A, S, x_prev, xi)
        ) / (2 * step)
    scale = np.abs(grad_c).max()
    np.testing.assert_allclose(dC / eps_c, -0.5 * grad_c, rtol=1e-5, atol=1e-6 * scale)
    np.testing.assert_allclose(dh / eps_c, -0.5 * grad_h, rtol=1e-5, atol=1e-6 * scale)


# ------------------------------------------------------------------------ behaviour


def test_three_sensors_two_motors_20000_steps_without_nan() -> None:
    ctrl = Homeokinesis(3, 2)
    noise = np.random.default_rng(0).uniform(-0.05, 0.05, (20000, 3))
    x = np.zeros(3)
    idx = np.arange(3) % 2
    ys = np.empty((20000, 2))
    for t in range(20000):
        ys[t] = ctrl.step(x + noise[t])
        x = ys[t, idx]
    assert np.isfinite(ys).all()
    for name in ("A", "S", "C", "b", "h", "L", "v_avg"):
        assert np.isfinite(getattr(ctrl, name)).all(), name
    assert np.abs(ys[-5000:]).mean() > 0.05  # it moves (homeokinesis does not sit still)


def _run_1d(init: float, steps: int) -> tuple[np.ndarray, np.ndarray]:
    noise = np.random.default_rng(1).uniform(-0.05, 0.05, (steps, 1))
    ctrl = Homeokinesis(1, 1, init_feedback_strength=init)
    c = np.empty(steps)
    xs = np.empty(steps)
    x = np.zeros(1)
    for t in range(steps):
        x = ctrl.step(x + noise[t])
        c[t], xs[t] = ctrl.C[0, 0], x[0]
    return c, xs


def test_feedback_climbs_from_weak_start() -> None:
    """Spec: from 0.1, C passes 0.38 (t=100), 0.60 (500), 0.89 (2000), 1.0 near 2900."""
    c, _ = _run_1d(0.1, 3500)
    assert c[100] == pytest.approx(0.38, abs=0.02)
    assert c[500] == pytest.approx(0.60, abs=0.02)
    assert c[2000] == pytest.approx(0.89, abs=0.02)
    crossing = int(np.argmax(c >= 1.0))
    assert c[crossing] >= 1.0 and 2700 <= crossing <= 3100


def test_plateau_and_bistable_loop_from_one() -> None:
    """Spec: from 1.0, C plateaus near 1.21 with a bistable loop, |x| about 0.59."""
    c, xs = _run_1d(1.0, 6000)
    assert c[-3000:].mean() == pytest.approx(1.21, abs=0.05)
    assert np.abs(xs[-3000:]).mean() == pytest.approx(0.59, abs=0.06)
    assert (xs[-3000:] > 0.3).any() and (xs[-3000:] < -0.3).any()  # both branches


# ---------------------------------------------------------------- reset and presets


def _run(ctrl: Homeokinesis, steps: int = 300) -> np.ndarray:
    noise = np.random.default_rng(2).uniform(-0.05, 0.05, (steps, ctrl.n_sensors))
    idx = np.arange(ctrl.n_sensors) % ctrl.n_motors
    x = np.zeros(ctrl.n_sensors)
    out = np.empty((steps, ctrl.n_motors))
    for t in range(steps):
        out[t] = ctrl.step(x + noise[t])
        x = out[t, idx]
    return out


@pytest.mark.parametrize("preset", ["sox", "mehk"])
def test_reset_reproduces_the_same_run(preset: str) -> None:
    if preset == "mehk":
        ctrl = Homeokinesis.mehk(4, 3, rng=np.random.default_rng(42))
    else:
        ctrl = Homeokinesis(4, 3)
    initial = {k: getattr(ctrl, k) for k in ("A", "S", "C", "b", "h")}
    first = _run(ctrl)
    assert ctrl.t == 300
    assert not np.array_equal(ctrl.C, initial["C"])
    ctrl.reset()
    assert ctrl.t == 0
    for k, v in initial.items():
        np.testing.assert_array_equal(getattr(ctrl, k), v, err_msg=k)
    np.testing.assert_array_equal(ctrl.v_avg, 0.0)
    np.testing.assert_array_equal(ctrl.L, 0.0)
    np.testing.assert_array_equal(_run(ctrl), first)


def test_mehk_profile_and_noise() -> None:
    ctrl = Homeokinesis.mehk(4, 3, rng=np.random.default_rng(42))
    p = ctrl.params
    assert p["init_feedback_strength"] == 1.1
    assert p["use_extended_model"] is False
    assert (p["eps_a"], p["eps_c"], p["harmony"], p["causeaware"]) == (0.1, 0.05, 0.1, 0.01)
    assert p["logarithmic"] is True and p["creativity"] == 2.0
    assert p["steps4averaging"] == 9 and p["steps4delay"] == 9
    assert p["init_noise"] == 0.4
    # The noise: 0.4 U[-1, 1] on A, S, C, b, h, drawn in that order from the generator.
    rng = np.random.default_rng(42)
    expected = {
        "A": np.eye(4, 3) + 0.4 * rng.uniform(-1, 1, (4, 3)),
        "S": 0.05 * np.eye(4) + 0.4 * rng.uniform(-1, 1, (4, 4)),
        "C": 1.1 * np.eye(3, 4) + 0.4 * rng.uniform(-1, 1, (3, 4)),
        "b": 0.4 * rng.uniform(-1, 1, 4),
        "h": 0.4 * rng.uniform(-1, 1, 3),
    }
    for k, v in expected.items():
        np.testing.assert_array_equal(getattr(ctrl, k), v, err_msg=k)
    # Same seed, same controller; another seed, another one; an int seed works too.
    twin = Homeokinesis.mehk(4, 3, rng=np.random.default_rng(42))
    np.testing.assert_array_equal(_run(twin, 50), _run(ctrl, 50))
    other = Homeokinesis.mehk(4, 3, rng=np.random.default_rng(43))
    assert not np.array_equal(other.C, twin.C)
    np.testing.assert_array_equal(Homeokinesis.mehk(4, 3, rng=42).C, expected["C"])
    # Overrides win over the profile.
    assert Homeokinesis.mehk(2, 2, rng=0, eps_c=0.3).params["eps_c"] == 0.3


def test_defaults_and_initial_state() -> None:
    ctrl = Homeokinesis(3, 2)
    p = ctrl.params
    assert p["causeaware"] == 0.01
    assert Homeokinesis(3, 2, use_extended_model=False).params["causeaware"] == 0.0
    assert (p["eps_c"], p["eps_a"], p["damping"], p["pseudo"]) == (0.1, 0.1, 1e-5, 0)
    np.testing.assert_array_equal(ctrl.A, np.eye(3, 2))
    np.testing.assert_array_equal(ctrl.S, 0.05 * np.eye(3))
    np.testing.assert_array_equal(ctrl.C, np.eye(2, 3))
    np.testing.assert_array_equal(ctrl.b, np.zeros(3))
    np.testing.assert_array_equal(ctrl.h, np.zeros(2))
    assert Homeokinesis(2, 2, steps4delay=25).params["steps4delay"] == 9  # clipped
    # The state attributes are copies: changing them does not touch the controller.
    ctrl.C[0, 0] = 5.0
    assert ctrl.C[0, 0] == 1.0
    y = ctrl.step([0.1, 0.2, 0.3])
    assert y.shape == (2,) and y.dtype == np.float64
    assert ExportedHomeokinesis is Homeokinesis


# ------------------------------------------------------------------------ arguments


@pytest.mark.parametrize(
    ("kwargs", "hint"),
    [
        ({"epsC": 0.1}, "eps_c"),
        ({"initFeedbackStrength": 1.0}, "init_feedback_strength"),
        ({"useExtendedModel": False}, "use_extended_model"),
        ({"factorS": 1.0}, "factor_s"),
        ({"eps_cc": 0.1}, "eps_c"),
        ({"bogus": 1}, "valid keywords"),
    ],
)
def test_unknown_keyword_says_what_to_pass(kwargs: dict[str, Any], hint: str) -> None:
    with pytest.raises(ValueError, match=hint):
        Homeokinesis(2, 2, **kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"eps_c": -0.1},
        {"eps_a": float("nan")},
        {"damping": -1.0},
        {"sense": "1"},
        {"pseudo": 4},
        {"pseudo": 1.0},
        {"steps4delay": 0},
        {"steps4averaging": 2.5},
        {"use_extended_model": "yes"},
        {"logarithmic": 1},
        {"causeaware": float("inf")},
        {"init_noise": 0.1},  # needs an rng
        {"init_bias_noise": -0.5},
        {"update": "lpz"},
    ],
)
def test_bad_values_raise(kwargs: dict[str, Any]) -> None:
    (key,) = kwargs
    with pytest.raises(ValueError, match=key):  # the message names the keyword
        Homeokinesis(2, 2, **kwargs)


def test_bad_sizes_inputs_and_rng_raise() -> None:
    with pytest.raises(ValueError, match="n_sensors"):
        Homeokinesis(0, 2)
    with pytest.raises(ValueError, match="n_motors"):
        Homeokinesis(2, 1.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="rng"):
        Homeokinesis(2, 2, rng="seed")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="rng"):
        Homeokinesis.mehk(2, 2)
    ctrl = Homeokinesis(2, 2)
    with pytest.raises(ValueError, match="2 sensor values"):
        ctrl.step(np.zeros(3))
    with pytest.raises(ValueError, match="2 sensor values"):
        ctrl.step(np.zeros((2, 1)))


# ---------------------------------------------------------------- the pseudo-inverse


@pytest.mark.parametrize("shape", [(4, 4), (6, 3), (3, 6), (1, 1)])
def test_pinv_matches_numpy(shape: tuple[int, int]) -> None:
    mat = np.random.default_rng(4).standard_normal(shape)
    np.testing.assert_allclose(pinv(mat), np.linalg.pinv(mat), atol=1e-10)


def test_pinv_regularises_only_a_singular_gram_matrix() -> None:
    singular = np.array([[1.0, 2.0], [2.0, 4.0]])
    result = pinv(singular)
    assert np.isfinite(result).all()
    r = singular @ singular.T + 1e-8 * np.eye(2)
    np.testing.assert_allclose(result, singular.T @ np.linalg.inv(r), rtol=1e-6)


# ------------------------------------------------------- the compiled kernel's corners


@pytest.mark.parametrize(("n", "m"), [(3, 2), (2, 2), (2, 3)])
@pytest.mark.parametrize("pseudo", [0, 1, 2, 3])
def test_degenerate_state_takes_the_spec_rule(n: int, m: int, pseudo: int) -> None:
    """A = S = C = 0 at the first learning step: L and A (and the motor-space matrices)
    are singular, so v, chi and eta come from the spec's regularised inverse; here that
    makes them 0: the model learns, C only feels its damping. (The steps after it are
    ill-conditioned on purpose, so the comparison stops here.)"""
    fast = Homeokinesis(n, m, pseudo=pseudo, causeaware=0.05)
    slow = Sox(n, m, pseudo=0, causeaware=0.05)  # every Li is 0 here
    for name in ("A", "S", "C"):
        getattr(fast, f"_{name}")[...] = 0.0
        setattr(slow, name, np.zeros_like(getattr(slow, name)))
    noise = np.random.default_rng(8).uniform(-0.05, 0.05, (11, n))
    for t in range(11):  # the eleventh call is the first learning step
        np.testing.assert_allclose(fast.step(noise[t]), slow.step(noise[t]), atol=1e-12)
    np.testing.assert_array_equal(fast.v_avg, 0.0)
    np.testing.assert_allclose(fast.C, 1e-5 * 1.2**3 * np.eye(m, n), rtol=1e-12)  # damping
    assert np.abs(fast.A).max() > 0.0
    for name in ("A", "S", "C", "b", "h"):
        np.testing.assert_allclose(
            getattr(fast, name), getattr(slow, name), rtol=0, atol=1e-12, err_msg=name
        )


@pytest.mark.parametrize("shape", [(4, 4), (6, 3), (3, 6), (1, 1), (2, 2)])
def test_compiled_pinv_is_the_spec_pinv(shape: tuple[int, int]) -> None:
    from are_sim import _kernels

    mat = np.random.default_rng(4).standard_normal(shape)
    np.testing.assert_allclose(_kernels.pinv(mat), pinv(mat), rtol=1e-10, atol=1e-12)
    singular = np.zeros(shape)
    singular[0, 0] = 1.0  # rank 1: the Gram matrix is singular unless 1 x 1
    np.testing.assert_allclose(_kernels.pinv(singular), pinv(singular), rtol=1e-9)


def test_non_finite_input_gives_a_non_finite_state_not_a_crash() -> None:
    ctrl = Homeokinesis(3, 2)
    for t in range(15):
        ctrl.step(np.full(3, np.nan if t == 12 else 0.1))
    assert not np.isfinite(ctrl.C).all()
    assert ctrl.step(np.zeros(3)).shape == (2,)


def test_step_takes_any_array_like_and_copies() -> None:
    ctrl, twin = Homeokinesis(3, 2), Homeokinesis(3, 2)
    strided = np.arange(6.0)[::2] * 0.1  # a non-contiguous view
    readonly = strided.copy()
    readonly.flags.writeable = False
    for _ in range(12):
        np.testing.assert_array_equal(ctrl.step(strided), twin.step([0.0, 0.2, 0.4]))
        np.testing.assert_array_equal(ctrl.step(readonly), twin.step(readonly.tolist()))
    np.testing.assert_array_equal(strided, np.arange(6.0)[::2] * 0.1)  # untouched
