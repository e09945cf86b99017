"""The homeokinetic "Sox" controller of Der and Martius, as fixed by ``spec/homeokinesis.md``.

The controller maps ``n`` sensor values ``x`` to ``m`` motor values
``y = tanh(C x + h)`` and learns, every call, a forward model
``x_next ~ A y + b + S x`` together with the controller parameters ``C, h``. The
controller step follows the gradient of the time-loop error ``E = ||L^-1 xi||^2``,
where ``xi`` is the model's prediction error and ``L = A diag(g'(C x + h)) C + S`` the
Jacobian of the sensorimotor loop. It needs no training and knows nothing of the robot
except its sensor and motor counts.

The step is numpy-first and made for small matrices, where the cost is the number of
numpy calls rather than arithmetic (about 40 per step):

* all parameters live in one array, in column blocks, so that a prediction, the
  controller output, the whole model update and the whole controller update are one
  matrix product each, both updates are clipped and added in three calls, and the
  cubic damping of A and C is five calls (see ``Homeokinesis.__init__``);
* every work array is allocated once; scalars enter as 0-d arrays;
* the inverses are exact closed forms computed by LAPACK directly: ``pinv(L) xi`` and
  ``pinv(L)^T v`` for the square ``L`` are LU solves with ``L`` (``pinv(L) = L^-1``),
  ``pinv(A) xi`` is an LU solve (square A) or LAPACK's least-squares / minimum-norm
  solve (full-rank A), and only where these meet a singular or non-finite case does
  the spec's Gram-matrix rule (with its ``1e-8 I`` regularisation) decide;
* the clip of the damping term, which cannot act until an element of A or C has
  drifted far from its target, is skipped while a running bound proves it idle.

The results agree with the literal formulas of the spec up to rounding; the tests
replay the C++ reference traces to 1e-9 and compare with a literal transcription.

Example:
    >>> import numpy as np
    >>> ctrl = Homeokinesis.mehk(4, 2, rng=np.random.default_rng(0))
    >>> y = ctrl.step(np.zeros(4))
    >>> y.shape
    (2,)
"""

from __future__ import annotations

import difflib
import math
import numbers
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import lapack

__all__ = ["BUFFER_SIZE", "MAX_STEPS", "MEHK_PROFILE", "SOX_DEFAULTS", "Homeokinesis", "pinv"]

#: Number of entries in the sensor and motor ring buffers.
BUFFER_SIZE = 10
#: Largest usable smoothing window and learning delay ("as large as the buffer allows").
MAX_STEPS = BUFFER_SIZE - 1

#: The keyword defaults, which are Sox's. ``causeaware=None`` means
#: ``0.01 if use_extended_model else 0.0``; ``init_noise`` is the amplitude of the
#: uniform noise added to the initial parameters (0 for Sox, 0.4 for MEHK).
SOX_DEFAULTS: dict[str, Any] = {
    "init_feedback_strength": 1.0,
    "use_extended_model": True,
    "eps_c": 0.1,
    "eps_a": 0.1,
    "sense": 1.0,
    "creativity": 0.0,
    "damping": 1e-5,
    "causeaware": None,
    "harmony": 0.0,
    "pseudo": 0,
    "logarithmic": False,
    "steps4averaging": 1,
    "steps4delay": 1,
    "factor_s": 1.0,
    "factor_b": 1.0,
    "factor_h": 1.0,
    "init_noise": 0.0,
}

#: What the ARE homeokinesis experiments set (the MEHK profile); the rest is Sox's.
MEHK_PROFILE: dict[str, Any] = {
    "init_feedback_strength": 1.1,
    "use_extended_model": False,
    "eps_a": 0.1,
    "eps_c": 0.05,
    "harmony": 0.1,
    "causeaware": 0.01,
    "logarithmic": True,
    "creativity": 2.0,
    "init_noise": 0.4,
    "steps4averaging": MAX_STEPS,
    "steps4delay": MAX_STEPS,
}

# The original (LpzRobots) parameter names, so that a user who passes one is told the
# keyword to use instead.
_SOX_NAMES: dict[str, str] = {
    "initfeedbackstrength": "init_feedback_strength",
    "useextendedmodel": "use_extended_model",
    "epsc": "eps_c",
    "epsa": "eps_a",
    "steps4averaging": "steps4averaging",
    "steps4delay": "steps4delay",
    "factors": "factor_s",
    "factorb": "factor_b",
    "factorh": "factor_h",
    "loga": "logarithmic",
    "logarithmic": "logarithmic",
    "noise": "init_noise",
    "initnoise": "init_noise",
}

_BOOL_KEYS = ("use_extended_model", "logarithmic")
_NONNEG_KEYS = ("eps_c", "eps_a", "damping", "init_noise")
_REAL_KEYS = (
    "init_feedback_strength",
    "sense",
    "creativity",
    "harmony",
    "factor_s",
    "factor_b",
    "factor_h",
)
_STEP_KEYS = ("steps4averaging", "steps4delay")

FloatArray = NDArray[np.float64]


def _is_real(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def _is_int(value: object) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_)


def _validate_params(params: dict[str, Any]) -> dict[str, Any]:
    """Check keyword parameters and fill in the defaults.

    Args:
        params: The keyword arguments given to the controller.

    Returns:
        A complete parameter dictionary with Python scalar values and ``causeaware``
        resolved.

    Raises:
        ValueError: For an unknown keyword (naming the one to pass instead) or a value
            of the wrong type or range.
    """
    unknown = [key for key in params if key not in SOX_DEFAULTS]
    if unknown:
        key = unknown[0]
        hint = _SOX_NAMES.get(key.lower().replace("_", ""))
        if hint is None:
            close = difflib.get_close_matches(key, SOX_DEFAULTS, n=1, cutoff=0.6)
            hint = close[0] if close else None
        suggestion = f"; pass {hint}=... instead" if hint else ""
        raise ValueError(
            f"unknown Homeokinesis parameter {key!r}{suggestion} "
            f"(valid keywords: {', '.join(SOX_DEFAULTS)})"
        )
    out = dict(SOX_DEFAULTS)
    out.update(params)
    for key in _BOOL_KEYS:
        value = out[key]
        if not isinstance(value, bool | np.bool_):
            raise ValueError(f"{key} must be True or False, got {value!r}")
        out[key] = bool(value)
    for key in _REAL_KEYS + _NONNEG_KEYS:
        value = out[key]
        if not _is_real(value) or not math.isfinite(float(value)):
            raise ValueError(f"{key} must be a finite real number, got {value!r}")
        out[key] = float(value)
        if key in _NONNEG_KEYS and out[key] < 0.0:
            raise ValueError(f"{key} must be >= 0, got {value!r}; pass 0 to switch it off")
    if out["causeaware"] is None:
        out["causeaware"] = 0.01 if out["use_extended_model"] else 0.0
    value = out["causeaware"]
    if not _is_real(value) or not math.isfinite(float(value)):
        raise ValueError(
            f"causeaware must be a finite real number or None (for the default), got {value!r}"
        )
    out["causeaware"] = float(value)
    value = out["pseudo"]
    if not _is_int(value) or int(value) not in (0, 1, 2, 3):
        raise ValueError(
            f"pseudo must be 0 (pinv of L) or a motor-space variant 1, 2 or 3, got {value!r}"
        )
    out["pseudo"] = int(value)
    for key in _STEP_KEYS:
        value = out[key]
        if not _is_int(value) or int(value) < 1:
            raise ValueError(
                f"{key} must be an integer >= 1 (values above {MAX_STEPS} are clipped to "
                f"{MAX_STEPS}, the most the buffer allows), got {value!r}"
            )
        out[key] = min(int(value), MAX_STEPS)
    return out


def _positive_int(name: str, value: object) -> int:
    if not _is_int(value) or int(value) < 1:  # type: ignore[call-overload]
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)  # type: ignore[call-overload]


def _as_generator(rng: object) -> np.random.Generator:
    if isinstance(rng, np.random.Generator):
        return rng
    if _is_int(rng):
        return np.random.default_rng(int(rng))  # type: ignore[call-overload]
    raise ValueError(
        f"rng must be a numpy.random.Generator or an integer seed, got {type(rng).__name__}"
    )


# Module-level names for the functions of the step: it makes some forty small numpy
# calls, so the attribute look-ups are worth saving.
_GETRF, _GETRI, _GETRS = lapack.dgetrf, lapack.dgetri, lapack.dgetrs
_GESV, _GELS = lapack.dgesv, lapack.dgels
_dot, _matmul, _tanh = np.dot, np.matmul, np.tanh
_add, _sub, _mul, _div = np.add, np.subtract, np.multiply, np.true_divide
_maximum, _minimum, _abs = np.maximum, np.minimum, np.abs
_isfinite = math.isfinite


def _lu_inverse(r: FloatArray) -> FloatArray | None:
    """Plain (LU) inverse of a square matrix, or None when LAPACK finds it singular."""
    lu, piv, info = _GETRF(r)
    if info != 0:
        return None
    inv, info = _GETRI(lu, piv, overwrite_lu=1)
    return None if info != 0 else inv


def _inverse(r: FloatArray) -> FloatArray:
    """Invert ``r`` plainly; only if that is not finite, invert ``r + 1e-8 I`` instead.

    Args:
        r: A square matrix.

    Returns:
        The inverse. If even the regularised matrix cannot be inverted (a state that
        is already not finite) the result is all NaN, so that the failure shows.
    """
    inv = _lu_inverse(r)
    if inv is None or not np.isfinite(inv).all():
        inv = _lu_inverse(r + 1e-8 * np.eye(r.shape[0]))
        if inv is None:
            inv = np.full_like(r, np.nan)
    return inv


def pinv(m: FloatArray) -> FloatArray:
    """The spec's pseudo-inverse: ``(M^T M)^-1 M^T`` for tall ``M``, else ``M^T (M M^T)^-1``.

    The Gram matrix is inverted plainly and regularised with ``1e-8 I`` only if that
    inverse is not finite (a nearly singular but finite one is kept).

    Args:
        m: A two-dimensional float matrix.

    Returns:
        The pseudo-inverse, of shape ``m.shape[::-1]``.
    """
    rows, cols = m.shape
    if rows > cols:
        return _inverse(m.T @ m) @ m.T
    return m.T @ _inverse(m @ m.T)


class Homeokinesis:
    """Homeokinetic controller (Der and Martius' Sox) for ``n`` sensors and ``m`` motors.

    Every call of :meth:`step` emits ``y = tanh(C (x_s + creativity v_avg) + h)`` for the
    (optionally smoothed) sensors ``x_s`` and, after the first ten calls, learns the
    forward model ``A, S, b`` and the controller ``C, h`` exactly as
    ``spec/homeokinesis.md`` describes.

    Attributes (read-only copies): ``C`` (m x n), ``h`` (m), ``A`` (n x m), ``S`` (n x n),
    ``b`` (n), ``L`` (n x n, the loop Jacobian of the last learning step, zero before),
    ``v_avg`` (n), ``t`` (number of calls since the last reset), ``params`` (the
    effective parameters).

    Args:
        n_sensors: Number of sensor values per step (n >= 1).
        n_motors: Number of motor values per step (m >= 1).
        rng: Source of the initial parameter noise: a ``numpy.random.Generator`` or an
            integer seed. Required when ``init_noise > 0``, ignored otherwise. The noise
            is drawn once, here, so :meth:`reset` restores the very same controller.
        **params: Keyword parameters, defaults Sox's (see ``SOX_DEFAULTS``):
            ``init_feedback_strength``, ``use_extended_model``, ``eps_c``, ``eps_a``,
            ``sense``, ``creativity``, ``damping``, ``causeaware`` (None: 0.01 with the
            extended model, else 0), ``harmony``, ``pseudo`` (0-3), ``logarithmic``,
            ``steps4averaging``, ``steps4delay`` (integers >= 1, clipped to 9),
            ``factor_s``, ``factor_b``, ``factor_h`` and ``init_noise`` (amplitude of
            the uniform noise ``init_noise * U[-1, 1]`` added to A, S, C, b, h at the
            start, drawn in that order).

    Raises:
        ValueError: For an unknown keyword, a bad value, bad sizes, or
            ``init_noise > 0`` without ``rng``.
    """

    #: The MEHK parameter profile (see :meth:`mehk`).
    MEHK: ClassVar[dict[str, Any]] = MEHK_PROFILE

    def __init__(
        self,
        n_sensors: int,
        n_motors: int,
        *,
        rng: np.random.Generator | int | None = None,
        **params: Any,
    ) -> None:
        n = self.n_sensors = _positive_int("n_sensors", n_sensors)
        m = self.n_motors = _positive_int("n_motors", n_motors)
        p = self._params = _validate_params(params)

        # Initial parameter noise, drawn once so that reset() reproduces it.
        self._noise: dict[str, FloatArray] | None = None
        if p["init_noise"] > 0.0:
            if rng is None:
                raise ValueError(
                    "init_noise > 0 needs a seeded source of noise: pass "
                    "rng=numpy.random.default_rng(seed) or rng=<int seed>"
                )
            gen = _as_generator(rng)
            amp = p["init_noise"]
            shapes = {"A": (n, m), "S": (n, n), "C": (m, n), "b": (n,), "h": (m,)}
            self._noise = {k: amp * gen.uniform(-1.0, 1.0, shape) for k, shape in shapes.items()}
        elif rng is not None:
            _as_generator(rng)  # still reject a bad rng argument

        # Scalars of the step, as attributes (faster than dictionary look-ups).
        self._s4avg: int = p["steps4averaging"]
        self._s4delay: int = p["steps4delay"]
        self._creativity: float = p["creativity"]
        self._eps_a: float = p["eps_a"]
        self._eps_c: float = p["eps_c"]
        self._causeaware: float = p["causeaware"]
        self._harmony: float = p["harmony"]
        self._pseudo: int = p["pseudo"]
        self._logarithmic: bool = p["logarithmic"]
        self._eps_s = p["eps_a"] * p["factor_s"] if p["use_extended_model"] else 0.0
        # The same scalars as 0-d arrays: numpy takes those faster than Python floats.
        self._k_causeaware = np.array(self._causeaware)
        self._k_eps_a = np.array(self._eps_a)
        self._k_eps_s = np.array(self._eps_s)
        self._k_harmony = np.array(self._harmony)
        self._k_creativity = np.array(self._creativity)
        self._k_tenth = np.array(0.1)
        self._k_scale = np.array(0.0)  # EE eps_c, set every step

        # All parameters live in one array P of n+1 rows, in column blocks
        #     [ 0  | 0 | 0 | 0 | h^T ]   (row 0)
        #     [ xi | b | S | A | C^T ]   (rows 1..n)
        # so that (views, no copies):
        # * M = [b | S | A] times a buffer row [1, x, y] is b + S x + A y;
        # * K^T = [h^T; C^T] ((n+1) x m) gives C x + h = [1, x] K^T;
        # * [xi | M] @ W, W = [w; -diag(decay)], is the whole model step
        #   xi w^T - M diag(decay) with w = eps_a [f_b, f_S x, y_hat] (the S part only
        #   with the extended model), decay = damping [1, 10 (S), 0 (A)];
        # * L = [S | A] [I; diag(g') C];
        # * both learning steps land in one array D of P's shape, which is clipped and
        #   added at once; the damping of A and C (both cubic) is computed over all of
        #   P, weighted by zero outside A and C.
        cols = 2 + n + 2 * m
        ca = 2 + n  # first column of A
        cc = 2 + n + m  # first column of C^T
        P = self._P = np.zeros((n + 1, cols))
        self._xi = P[1:, 0]
        self._MX = P[1:, :cc]
        self._M = P[1:, 1:cc]
        self._b = P[1:, 1]
        self._S = P[1:, 2:ca]
        self._A = P[1:, ca:cc]
        self._Ct = P[1:, cc:]
        self._C = self._Ct.T
        self._Kt = P[:, cc:]
        self._h = P[0, cc:]
        self._SA = P[1:, 2:cc]
        self._native = np.zeros_like(P)  # A_native, C_native^T in their blocks
        self._native[1:, ca:cc] = np.eye(n, m)
        self._native[1:, cc:] = 1.2 * np.eye(n, m)
        self._damp_weight = np.zeros_like(P)  # damping where A, C are damped, else 0
        if p["eps_a"] > 0.0:
            self._damp_weight[1:, ca:cc] = p["damping"]
        if p["eps_c"] > 0.0:
            self._damp_weight[1:, cc:] = p["damping"]
        self._damp_on = p["damping"] > 0.0 and (p["eps_a"] > 0.0 or p["eps_c"] > 0.0)
        self._D = np.zeros_like(P)
        self._dM = self._D[1:, 1:cc]
        self._dKt = self._D[:, cc:]
        self._limit = np.zeros_like(P)  # clip bounds of D: 0.1 (model), 0.05 (controller)
        self._limit[:, 1:cc] = 0.1
        self._limit[:, cc:] = 0.05
        self._neg_limit = -self._limit
        self._WL = np.zeros((n + m, n))  # [I; diag(g') C]
        self._WL[:n] = np.eye(n)
        self._gC = self._WL[n:]

        self._W = np.zeros((2 + n + m, 1 + n + m))
        self._w = self._W[0]
        self._wx = self._w[1 : 1 + n]
        self._wy = self._w[1 + n :]
        decay = np.zeros(1 + n + m)
        decay[0] = p["damping"]
        if p["use_extended_model"]:
            decay[1 : 1 + n] = 10.0 * p["damping"]
        self._W[1:][np.diag_indices(1 + n + m)] = -decay
        self._w[0] = p["eps_a"] * p["factor_b"]

        # Ring buffer: row k holds [1, x_smooth_k, y_k]; views per slot.
        self._buf = np.zeros((BUFFER_SIZE, 1 + n + m))
        self._rows = list(self._buf)
        self._rows_x1 = [r[: 1 + n] for r in self._buf]
        self._rows_x = [r[1 : 1 + n] for r in self._buf]
        self._rows_y = [r[1 + n :] for r in self._buf]
        self._v_avg = np.zeros(n)
        self._L = np.zeros((n, n))
        self._t = 0

        # Work arrays, allocated once.
        self._u = np.ones(n + 1)  # controller input with creativity: [1, x_s + c v_avg]
        self._tmp_n = np.empty(n)
        self._pred = np.empty(n)
        self._z = np.empty(m)
        self._yh = np.empty(m)
        self._g = np.empty(m)
        self._g_col = self._g[:, None]
        self._ones_m = np.ones(m)
        self._Cv = np.empty(m)
        self._xi_pad = np.zeros(max(n, m))  # right-hand side for the least squares
        self._e = np.empty_like(P)
        self._e3 = np.empty_like(P)
        # The controller step is K^T += clip(Q^T G) with G = EE eps_c [mu; eps_rel (.)
        # y_h / (2 sense)] and Q = [[harmony f_h, v + harmony x], [-2 sense f_h,
        # -2 sense x]]. v lives in Q[0, 1:].
        self._G = np.empty((2, m))
        self._Q = np.zeros((2, n + 1))
        self._Q[0, 0] = p["harmony"] * p["factor_h"]
        self._Q[1, 0] = -2.0 * p["sense"] * p["factor_h"]
        self._k_m2sense = np.array(-2.0 * p["sense"])
        self._v = self._Q[0, 1:]
        self._Qx = self._Q[1, 1:]

        # The damping terms are clipped (at 0.1 for A, 0.05 for C), but a clip can only
        # act where an element of [A | C^T] - native exceeds cbrt(0.05 / damping). A
        # bound on that deviation is kept (one step moves an element by at most 0.2)
        # and the clip is skipped while the bound proves it idle: same result, bit for
        # bit. (Outside A and C the weight is 0; the xi column, the only one that could
        # hold huge values, is recomputed before every use.)
        if p["damping"] > 0.0:
            self._damp_safe = (0.05 / p["damping"]) ** (1.0 / 3.0) * (1.0 - 1e-9)
        else:
            self._damp_safe = 0.0
        self._damp_bound = math.inf

        self.reset()

    # ------------------------------------------------------------------ construction
    @classmethod
    def mehk(
        cls,
        n_sensors: int,
        n_motors: int,
        *,
        rng: np.random.Generator | int | None = None,
        **overrides: Any,
    ) -> Homeokinesis:
        """A controller with the MEHK profile of the ARE homeokinesis experiments.

        The profile (``MEHK_PROFILE``): init_feedback_strength 1.1, use_extended_model
        False, eps_a 0.1, eps_c 0.05, harmony 0.1, causeaware 0.01, logarithmic True,
        creativity 2.0, init_noise 0.4, steps4averaging and steps4delay 9 (the most the
        buffer allows); everything else is Sox's default.

        Args:
            n_sensors: Number of sensors.
            n_motors: Number of motors.
            rng: Generator (or integer seed) for the initial parameter noise; required
                unless ``init_noise=0`` is among the overrides.
            **overrides: Parameters that replace the profile's values.

        Returns:
            The new controller.

        Raises:
            ValueError: As for the constructor (e.g. no ``rng`` while init_noise > 0).
        """
        return cls(n_sensors, n_motors, rng=rng, **{**MEHK_PROFILE, **overrides})

    def reset(self) -> None:
        """Return to the initial state.

        Parameters (with the same initial noise), buffers, smoothed sensors, ``v_avg``,
        ``L`` and the call counter ``t`` all go back to what the constructor set.
        """
        n, m = self.n_sensors, self.n_motors
        self._P[...] = 0.0
        self._D[...] = 0.0
        self._A[...] = np.eye(n, m)
        self._S[...] = 0.05 * np.eye(n)
        self._C[...] = self._params["init_feedback_strength"] * np.eye(m, n)
        if self._noise is not None:
            self._A += self._noise["A"]
            self._S += self._noise["S"]
            self._C += self._noise["C"]
            self._b += self._noise["b"]
            self._h += self._noise["h"]
        self._buf[...] = 0.0
        self._buf[:, 0] = 1.0
        self._v_avg[...] = 0.0
        self._L[...] = 0.0
        self._damp_bound = math.inf
        self._t = 0

    # ------------------------------------------------------------------ state access
    @property
    def A(self) -> FloatArray:
        """Model matrix A (n x m), a copy."""
        return self._A.copy()

    @property
    def S(self) -> FloatArray:
        """Model sensor-to-sensor matrix S (n x n), a copy."""
        return self._S.copy()

    @property
    def b(self) -> FloatArray:
        """Model bias b (n), a copy."""
        return self._b.copy()

    @property
    def C(self) -> FloatArray:
        """Controller matrix C (m x n), a copy."""
        return self._C.copy()

    @property
    def h(self) -> FloatArray:
        """Controller bias h (m), a copy."""
        return self._h.copy()

    @property
    def L(self) -> FloatArray:
        """Loop Jacobian ``A diag(g') C + S`` of the last learning step (zeros before)."""
        return self._L.copy()

    @property
    def v_avg(self) -> FloatArray:
        """Running average of the reconstructed sensor shift ``v`` (n), a copy."""
        return self._v_avg.copy()

    @property
    def t(self) -> int:
        """Number of :meth:`step` calls since construction or the last :meth:`reset`."""
        return self._t

    @property
    def params(self) -> dict[str, Any]:
        """The effective parameters (causeaware resolved, step counts clipped), a copy."""
        return dict(self._params)

    def __repr__(self) -> str:
        changed = {k: v for k, v in self._params.items() if v != SOX_DEFAULTS[k]}
        extra = "".join(f", {k}={v!r}" for k, v in changed.items())
        return f"Homeokinesis({self.n_sensors}, {self.n_motors}{extra})"

    # ------------------------------------------------------------------ the step
    def step(self, x: ArrayLike) -> FloatArray:
        """Emit motor values for the sensor values ``x`` and learn (after ten calls).

        Args:
            x: The n sensor values. Non-finite values are not checked; they make the
                state non-finite.

        Returns:
            A new array of the m motor values, each in [-1, 1].

        Raises:
            ValueError: If ``x`` does not hold exactly n values in one dimension.
        """
        x = np.asarray(x, dtype=np.float64)
        if x.shape != self._v_avg.shape:
            raise ValueError(
                f"step expects {self.n_sensors} sensor values (shape ({self.n_sensors},)), "
                f"got shape {x.shape}"
            )
        slot = self._t % BUFFER_SIZE
        xs = self._rows_x[slot]
        s4avg = self._s4avg
        if s4avg > 1:  # x_smooth += (x - x_smooth) / s4avg, into this slot
            prev = self._rows_x[slot - 1]
            _sub(x, prev, out=xs)
            _div(xs, s4avg, out=xs)
            _add(xs, prev, out=xs)
        else:
            xs[...] = x
        if self._creativity != 0.0:
            u = self._u
            un = u[1:]
            _mul(self._v_avg, self._k_creativity, out=un)
            _add(un, xs, out=un)
            y = _tanh(_dot(u, self._Kt))
        else:
            y = _tanh(_dot(self._rows_x1[slot], self._Kt))
        self._rows_y[slot][...] = y
        self._t += 1
        if self._t > BUFFER_SIZE:
            self._learn(slot)
        return y

    def _learn(self, c: int) -> None:
        """One learning step with the newest buffer slot ``c`` (spec, step 4).

        Every quantity is computed with the parameters as they were before the update.
        """
        A, C, Kt = self._A, self._C, self._Kt
        d = (c - self._s4delay) % BUFFER_SIZE
        x = self._rows_x[d]  # the delayed (smoothed) sensors

        # Prediction error xi = x_f - (A y_e + b + S x), and the loop Jacobian L.
        xi, yh, g = self._xi, self._yh, self._g
        _dot(self._M, self._rows[d], out=self._pred)
        _sub(self._rows_x[c], self._pred, out=xi)
        _dot(self._rows_x1[d], Kt, out=self._z)
        _tanh(self._z, out=yh)
        _mul(yh, yh, out=g)
        _sub(self._ones_m, g, out=g)
        L = self._L
        _mul(C, self._g_col, out=self._gC)
        _matmul(self._SA, self._WL, out=L)

        # v = L^+ xi and chi = L^+T v (pinv(L) = L^-1 for an invertible square L).
        v = self._v
        pseudo = self._pseudo
        vv = math.nan
        if pseudo == 0:
            lu, piv, sol, info = _GESV(L, xi)
            if info == 0:
                v[...] = sol
                vv = float(_dot(v, v))
                if _isfinite(vv):
                    chi = _GETRS(lu, piv, v, trans=1)[0]
        if not _isfinite(vv):  # a motor-space variant, or the spec's rule for a bad L
            chi, vv = self._v_chi_general(L, xi, v)

        # mu = g (.) A^T chi into G[0]; eps_rel (.) y_h / (2 sense) into G[1].
        G = self._G
        mu, ey = G[0], G[1]
        _dot(chi, A, out=mu)
        _mul(mu, g, out=mu)
        _dot(v, self._Ct, out=self._Cv)
        _mul(mu, self._Cv, out=ey)
        _mul(ey, yh, out=ey)

        # v_avg += 0.1 (v - v_avg)
        tmp = self._tmp_n
        v_avg = self._v_avg
        _sub(v, v_avg, out=tmp)
        _mul(tmp, self._k_tenth, out=tmp)
        _add(v_avg, tmp, out=v_avg)

        # Model step: D[b | S | A] = xi w^T - M diag(decay).
        eps_a = self._eps_a
        if eps_a > 0.0:
            wy = self._wy
            if self._causeaware != 0.0:  # y_hat = y_h + causeaware eta
                _mul(self._eta(xi), self._k_causeaware, out=wy)
                _add(wy, yh, out=wy)
                _mul(wy, self._k_eps_a, out=wy)
            else:
                _mul(yh, self._k_eps_a, out=wy)
            if self._eps_s != 0.0:
                _mul(x, self._k_eps_s, out=self._wx)
            _matmul(self._MX, self._W, out=self._dM)

        # Controller step: D[K^T] = Q^T G (see __init__).
        eps_c = self._eps_c
        if eps_c > 0.0:
            k_scale = self._k_scale
            k_scale[...] = eps_c * 0.1 / (vv + 0.001) if self._logarithmic else eps_c
            _mul(G, k_scale, out=G)
            if self._harmony != 0.0:
                _mul(x, self._k_harmony, out=tmp)
                _add(v, tmp, out=v)  # v_hat = v + harmony x
            _mul(x, self._k_m2sense, out=self._Qx)
            _matmul(self._Q.T, G, out=self._dKt)

        # Both steps clipped (0.1 model, 0.05 controller) and applied.
        D, P = self._D, self._P
        _maximum(D, self._neg_limit, out=D)
        _minimum(D, self._limit, out=D)
        _add(P, D, out=P)

        # Damping: A += clip_0.1(damping (A_native - A)^3), C likewise with clip 0.05,
        # each after its learning step as the spec orders it (neither reads the other).
        if self._damp_on:
            e, e3 = self._e, self._e3
            _sub(self._native, P, out=e)
            _mul(e, e, out=e3)
            _mul(e3, e, out=e3)
            _mul(e3, self._damp_weight, out=e3)
            bound = self._damp_bound + 0.2 + 1e-9
            if not bound <= self._damp_safe:  # the bound proves nothing (or is NaN): look
                bound = self._damp_clip(e, e3)
            self._damp_bound = bound
            _add(P, e3, out=P)

    def _damp_clip(self, e: FloatArray, e3: FloatArray) -> float:
        """Clip the damping terms ``e3`` of A and C where needed; returns ``max |e|``."""
        n, m = self.n_sensors, self.n_motors
        ca, cc = 2 + n, 2 + n + m
        bound = float(np.max(_abs(e[1:, ca:])))
        if not bound <= self._damp_safe:
            ea, ec = e3[1:, ca:cc], e3[1:, cc:]
            _maximum(ea, -0.1, out=ea)
            _minimum(ea, 0.1, out=ea)
            _maximum(ec, -0.05, out=ec)
            _minimum(ec, 0.05, out=ec)
        return bound

    def _v_chi_general(
        self, L: FloatArray, xi: FloatArray, v: FloatArray
    ) -> tuple[FloatArray, float]:
        """``v = Li xi`` (into ``v``) and ``chi = Li^T v`` with the spec's ``Li``.

        Used for the motor-space variants (pseudo 1-3) and, for pseudo 0, when L is
        singular or ``L^-1 xi`` not finite.

        Returns:
            ``chi`` and ``v^T v``.
        """
        A, C = self._A, self._C
        pseudo = self._pseudo
        if pseudo == 0:
            Li = pinv(L)
        elif pseudo == 1:
            Li = C.T @ _inverse(A.T @ L @ C.T) @ A.T
        elif pseudo == 2:
            Li = A @ _inverse(A.T @ L @ A) @ A.T
        else:
            Li = A @ _inverse(C @ L @ A) @ C
        _dot(Li, xi, out=v)
        return _dot(Li.T, v), float(_dot(v, v))

    def _eta(self, xi: FloatArray) -> FloatArray:
        """``eta = pinv(A) xi`` (length m), pinv as the spec defines it.

        For a square invertible A, ``pinv(A) = A^-1`` (an LU solve); otherwise, for an A
        of full rank, ``pinv(A) xi`` is the least-squares (tall A) or minimum-norm (wide
        A) solution of ``A eta = xi``, which LAPACK's QR solver gives in one call. Only
        where that fails (rank deficiency) or is not finite does the spec's rule, with
        its regularisation, decide.
        """
        n, m = self.n_sensors, self.n_motors
        A = self._A
        if n == m:
            _, _, eta, info = _GESV(A, xi)
        else:
            rhs = self._xi_pad
            rhs[:n] = xi
            sol, info = _GELS(A, rhs)[1:]
            eta = sol[:m]
        if info == 0 and _isfinite(float(_dot(eta, eta))):
            return eta
        return pinv(A) @ xi
