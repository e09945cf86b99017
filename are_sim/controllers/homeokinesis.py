"""The homeokinetic "Sox" controller of Der and Martius.

The method, equation by equation, is ``docs/method/homeokinesis.md``.

The controller maps ``n`` sensor values ``x`` to ``m`` motor values
``y = tanh(C x + h)`` and learns, every call, a forward model
``x_next ~ A y + b + S x`` together with the controller parameters ``C, h``. The
controller step follows the gradient of the time-loop error ``E = ||L^-1 xi||^2``,
where ``xi`` is the model's prediction error and ``L = A diag(g'(C x + h)) C + S`` the
Jacobian of the sensorimotor loop. It needs no training and knows nothing of the robot
except its sensor and motor counts.

The step is compiled (numba, :func:`are_sim._kernels.sox_step`), with the small dense
linear algebra written out, so that one call costs a few microseconds rather than the
tens of microseconds of some forty small numpy calls:

* the inverses are exact closed forms: ``pinv(L) xi`` and ``pinv(L)^T v`` for the
  square ``L`` are LU solves with ``L`` (``pinv(L) = L^-1``), ``pinv(A) xi`` is an LU
  solve (square A) or the least-squares / minimum-norm solution by Householder QR
  (full-rank A), and only where these meet a singular or non-finite case does the
  method's Gram-matrix rule (with its ``1e-8 I`` regularisation) decide;
* every update is element-wise once its vectors are known, so each is clipped and
  applied where it is computed, the cubic damping of A and C right after;
* the state lives in plain arrays the episode runner hands to its own compiled control
  step (:func:`are_sim._kernels.hk_control`) without a Python call in between.

The first call in a fresh environment compiles the kernels (seconds); numba caches
them on disk (``cache=True``), so later processes load them in a fraction of that.

The results agree with the literal formulas of the method up to rounding; the tests
replay the C++ reference traces (``tests/data/homeokinesis/``) to 1e-9 and compare with a
literal transcription.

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

from are_sim import _kernels as _k

__all__ = [
    "ARE_PROFILE",
    "BUFFER_SIZE",
    "MAX_STEPS",
    "MEHK_PROFILE",
    "SOX_DEFAULTS",
    "UPDATES",
    "Homeokinesis",
]

#: Number of entries in the sensor and motor ring buffers.
BUFFER_SIZE = _k.BUFFER_SIZE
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
    "init_bias_noise": None,
    "update": "sox",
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

#: The update orders of ``update``: ``"sox"`` (LpzRobots: act, then learn once the buffer
#: is full; C steps clipped to +-0.05) and ``"are"`` (ARE's C++ port: learn, then act, from
#: the first call; C steps clipped to +-0.1).
UPDATES = ("sox", "are")

#: ARE's own MEHK controller (its C++ port as its MEHK runs used it): the MEHK profile
#: with ARE's update order and the initial noise of its port (uniform in [-1, 1] on b, h).
ARE_PROFILE: dict[str, Any] = {**MEHK_PROFILE, "update": "are", "init_bias_noise": 1.0}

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
_NONNEG_KEYS = ("eps_c", "eps_a", "damping", "init_noise", "init_bias_noise")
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
    if out["init_bias_noise"] is None:
        out["init_bias_noise"] = out["init_noise"]
    for key in _REAL_KEYS + _NONNEG_KEYS:
        value = out[key]
        if not _is_real(value) or not math.isfinite(float(value)):
            raise ValueError(f"{key} must be a finite real number, got {value!r}")
        out[key] = float(value)
        if key in _NONNEG_KEYS and out[key] < 0.0:
            raise ValueError(f"{key} must be >= 0, got {value!r}; pass 0 to switch it off")
    if out["update"] not in UPDATES:
        raise ValueError(f"update must be one of {', '.join(map(repr, UPDATES))}, "
                         f"got {out['update']!r}")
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


class Homeokinesis:
    """Homeokinetic controller (Der and Martius' Sox) for ``n`` sensors and ``m`` motors.

    Every call of :meth:`step` emits ``y = tanh(C (x_s + creativity v_avg) + h)`` for the
    (optionally smoothed) sensors ``x_s`` and, after the first ten calls, learns the
    forward model ``A, S, b`` and the controller ``C, h`` exactly as
    ``docs/method/homeokinesis.md`` describes.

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
            ``factor_s``, ``factor_b``, ``factor_h``, ``init_noise`` (amplitude of
            the uniform noise ``init_noise * U[-1, 1]`` added to A, S, C at the start),
            ``init_bias_noise`` (the same for b and h; None: ``init_noise``; the five
            drawn in the order A, S, C, b, h) and ``update`` (see :data:`UPDATES`).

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
        if p["init_noise"] > 0.0 or p["init_bias_noise"] > 0.0:
            if rng is None:
                raise ValueError(
                    "init_noise > 0 needs a seeded source of noise: pass "
                    "rng=numpy.random.default_rng(seed) or rng=<int seed>"
                )
            gen = _as_generator(rng)
            amp, bias = p["init_noise"], p["init_bias_noise"]
            shapes = {"A": (n, m, amp), "S": (n, n, amp), "C": (m, n, amp), "b": (n, bias),
                      "h": (m, bias)}
            self._noise = {k: shape[-1] * gen.uniform(-1.0, 1.0, shape[:-1])
                           for k, shape in shapes.items()}
        elif rng is not None:
            _as_generator(rng)  # still reject a bad rng argument

        # The state and the parameters, in the arrays the compiled step works on.
        self._A = np.zeros((n, m))
        self._S = np.zeros((n, n))
        self._C = np.zeros((m, n))
        self._b = np.zeros(n)
        self._h = np.zeros(m)
        self._xbuf = np.zeros((BUFFER_SIZE, n))  # ring buffer of the smoothed sensors
        self._ybuf = np.zeros((BUFFER_SIZE, m))  # ... and of the emitted motors
        self._v_avg = np.zeros(n)
        self._L = np.zeros((n, n))
        self._ist = np.zeros(1, dtype=np.int64)  # [t]
        ext = p["use_extended_model"]
        fp = np.zeros(_k.N_FLOAT)
        fp[_k.F_CREATIVITY] = p["creativity"]
        fp[_k.F_EPS_A] = p["eps_a"]
        fp[_k.F_EPS_C] = p["eps_c"]
        fp[_k.F_CAUSEAWARE] = p["causeaware"]
        fp[_k.F_HARMONY] = p["harmony"]
        fp[_k.F_EPS_S] = p["eps_a"] * p["factor_s"] if ext else 0.0
        fp[_k.F_DECAY_S] = 10.0 * p["damping"] if ext else 0.0
        fp[_k.F_W_B] = p["eps_a"] * p["factor_b"]
        fp[_k.F_DECAY_B] = p["damping"]
        fp[_k.F_Q_H0] = p["harmony"] * p["factor_h"]
        fp[_k.F_Q_H1] = -2.0 * p["sense"] * p["factor_h"]
        fp[_k.F_M2SENSE] = -2.0 * p["sense"]
        fp[_k.F_DAMP_A] = p["damping"] if p["eps_a"] > 0.0 else 0.0
        fp[_k.F_DAMP_C] = p["damping"] if p["eps_c"] > 0.0 else 0.0
        fp[_k.F_CLIP_C] = 0.1 if p["update"] == "are" else 0.05
        ip = np.zeros(_k.N_INT, dtype=np.int64)
        ip[_k.I_S4AVG] = p["steps4averaging"]
        ip[_k.I_S4DELAY] = p["steps4delay"]
        ip[_k.I_PSEUDO] = p["pseudo"]
        ip[_k.I_LOGARITHMIC] = int(p["logarithmic"])
        ip[_k.I_LEARN_FIRST] = int(p["update"] == "are")
        big, small = max(n, m), min(n, m)
        #: The arguments of the compiled step after ``(x, y)`` (see ``_kernels.sox_step``).
        self._kernel_args = (
            self._A, self._S, self._C, self._b, self._h, self._xbuf, self._ybuf,
            self._v_avg, self._L, self._ist, fp, ip,
            np.zeros(4 * n + 9 * m + big),  # work vector
            np.zeros((n, n)),  # LU factors
            np.zeros(n, dtype=np.int64),  # pivots
            np.zeros((big, small)),  # QR factors
            np.zeros((big, small)),  # Householder vectors
        )
        self._step = _k.sox_step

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
        self._A[...] = np.eye(n, m)
        self._S[...] = 0.05 * np.eye(n)
        self._C[...] = self._params["init_feedback_strength"] * np.eye(m, n)
        self._b[...] = 0.0
        self._h[...] = 0.0
        if self._noise is not None:
            self._A += self._noise["A"]
            self._S += self._noise["S"]
            self._C += self._noise["C"]
            self._b += self._noise["b"]
            self._h += self._noise["h"]
        self._xbuf[...] = 0.0
        self._ybuf[...] = 0.0
        self._v_avg[...] = 0.0
        self._L[...] = 0.0
        self._ist[0] = 0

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
        return int(self._ist[0])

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
        x = np.array(x, dtype=np.float64)  # a contiguous, writeable copy: one kernel type
        if x.shape != self._v_avg.shape:
            raise ValueError(
                f"step expects {self.n_sensors} sensor values (shape ({self.n_sensors},)), "
                f"got shape {x.shape}"
            )
        y = np.empty(self.n_motors)
        self._step(x, y, *self._kernel_args)
        return y
