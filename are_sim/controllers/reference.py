"""Readable references beside the fast paths: the Sox update and the sensing rule, in numpy.

An episode runs homeokinesis through compiled kernels (:mod:`are_sim._kernels`: the Sox
step with its small linear algebra written out, and the sensing and actuation glue),
which are fast but hard to read. This module states the same computations as
``docs/method/homeokinesis.md`` writes them, one line of numpy per equation, in the way
pycma ships ``purecma`` beside ``cma``: to read, to debug against, and as the oracle the
test suite checks the fast paths with (``tests/are_sim/test_homeokinesis.py`` replays the
C++ reference traces with both to 1e-9 and compares them on every configuration the
traces miss; ``tests/are_sim/test_episode.py`` holds the sensing kernel to
:func:`sense`). It is slow (about 100 us a Sox step, some forty small numpy calls,
against a few microseconds compiled) and validates nothing: give it what
:class:`~are_sim.controllers.homeokinesis.Homeokinesis` accepts.

* :class:`Sox`: the homeokinetic controller, "One call" of the method page, step by step,
  with both update orders (``"sox"`` of LpzRobots and ``"are"`` of ARE's C++ port);
* :func:`pinv`: the method's Gram-matrix pseudo-inverse;
* :func:`sense`: the controller inputs from MuJoCo's ``sensordata``, the rule of
  :func:`are_sim._kernels.sense`.

The actuation kernel (:func:`are_sim._kernels.actuate`) has its readable form in the
package already: :meth:`are_sim.controllers.mapping.MotorMap.command`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from are_sim.controllers.homeokinesis import SOX_DEFAULTS
from are_sim.profiles import IN_ANGLE, IN_DISTANCE, IN_IR, IN_NEARNESS, IN_SCALED

__all__ = ["Sox", "pinv", "sense"]


def pinv(mat: np.ndarray) -> np.ndarray:
    """The method's pseudo-inverse ("The pseudo-inverse" in docs/method/homeokinesis.md).

    ``R = M^T M`` and ``pinv(M) = R^-1 M^T`` for a tall ``M`` (more rows than columns),
    else ``R = M M^T`` and ``pinv(M) = M^T R^-1``. ``R`` is inverted plainly; only where
    that fails or is not finite is ``R + 1e-8 I`` inverted instead (a nearly singular but
    finite ``R`` is kept).

    Args:
        mat: a matrix (rows, cols).

    Returns:
        its pseudo-inverse (cols, rows).
    """
    rows, cols = mat.shape
    r = mat.T @ mat if rows > cols else mat @ mat.T
    try:
        ri = np.linalg.inv(r)
        ok = bool(np.isfinite(ri).all())
    except np.linalg.LinAlgError:
        ok = False
    if not ok:
        ri = np.linalg.inv(r + 1e-8 * np.eye(r.shape[0]))
    return ri @ mat.T if rows > cols else mat.T @ ri


class Sox:
    """The homeokinetic controller of docs/method/homeokinesis.md, literally.

    ``n`` sensors, ``m`` motors. Each :meth:`step` emits ``y = tanh(C (x_s + creativity
    v_avg) + h)`` for the smoothed sensors ``x_s`` and learns the forward model
    ``x_next ~ A y + b + S x`` and the controller ``C, h`` ("One call", steps 1-4).
    Parameters, their defaults and their meaning are those of
    :class:`~are_sim.controllers.homeokinesis.Homeokinesis` (``SOX_DEFAULTS``, the
    method page's table), unchecked; the initial noise is drawn as there, so that the
    same ``rng`` gives the same initial controller as the fast one.

    Attributes (plain arrays, the current state): ``A`` (n, m), ``S`` (n, n), ``C``
    (m, n), ``b`` (n,), ``h`` (m,), ``L`` (n, n; the loop Jacobian of the last learning
    step, zero before), ``v_avg`` (n,), ``x_smooth`` (n,), the ring buffers ``xbuf``
    (10, n) and ``ybuf`` (10, m), ``t`` (calls so far), ``p`` (the parameters).

    Args:
        n: number of sensor values per step.
        m: number of motor values per step.
        rng: the source of the initial noise, needed when ``init_noise`` or
            ``init_bias_noise`` is above 0.
        **params: the keywords of ``Homeokinesis`` (``eps_c``, ``update``, ...).
    """

    def __init__(self, n: int, m: int, rng: np.random.Generator | None = None,
                 **params: Any) -> None:
        p = {**SOX_DEFAULTS, **params}
        if p["init_bias_noise"] is None:
            p["init_bias_noise"] = p["init_noise"]
        if p["causeaware"] is None:
            p["causeaware"] = 0.01 if p["use_extended_model"] else 0.0
        self.p, self.n, self.m = p, n, m
        # "State and initial values": A and C rectangular identities, S = 0.05 I.
        self.A = np.eye(n, m)
        self.S = 0.05 * np.eye(n)
        self.C = p["init_feedback_strength"] * np.eye(m, n)
        self.b = np.zeros(n)
        self.h = np.zeros(m)
        if p["init_noise"] > 0 or p["init_bias_noise"] > 0:
            if rng is None:
                raise ValueError("initial noise needs an rng")
            for name in ("A", "S", "C", "b", "h"):  # U[-1, 1] noise, drawn in this order
                arr = getattr(self, name)
                amp = p["init_bias_noise"] if name in ("b", "h") else p["init_noise"]
                setattr(self, name, arr + amp * rng.uniform(-1, 1, arr.shape))
        self.L = np.zeros((n, n))
        self.v_avg = np.zeros(n)
        self.x_smooth = np.zeros(n)
        self.xbuf = np.zeros((10, n))
        self.ybuf = np.zeros((10, m))
        self.t = 0

    def step(self, x_in: np.ndarray) -> np.ndarray:
        """One call: smooth, emit, count, learn ("One call: y = step(x)").

        Sox (``update="sox"``) acts, then learns from the newest slot once ten calls have
        filled the buffers; ARE's port (``update="are"``) learns first, from the very
        first call, from the slot about to be overwritten, then acts.

        Args:
            x_in: the sensor values (n,), normally in [-1, 1].

        Returns:
            the motor values y (m,), in (-1, 1).
        """
        p = self.p
        if p["update"] == "are":
            self._learn(self.t % 10)
        # 1. Smooth the sensors: s4avg = clip(steps4averaging, 1, 9).
        s4avg = min(max(p["steps4averaging"], 1), 9)
        if s4avg > 1:
            self.x_smooth = self.x_smooth + (x_in - self.x_smooth) / s4avg
        else:
            self.x_smooth = np.array(x_in, dtype=float)
        self.xbuf[self.t % 10] = self.x_smooth
        # 2. Emit the motors with the parameters as they stand.
        y = np.tanh(self.C @ (self.x_smooth + p["creativity"] * self.v_avg) + self.h)
        self.ybuf[self.t % 10] = y
        # 3. Count; 4. learn from the eleventh call on (Sox's order).
        self.t += 1
        if p["update"] == "sox" and self.t > 10:
            self._learn((self.t - 1) % 10)
        return y

    def _learn(self, c: int) -> None:
        """Step 4, "Learn", from buffer slot ``c``, with the delay d = clip(steps4delay, 1, 9).

        Every quantity from ``xi`` to ``epsrel`` uses the parameters as they were before
        this call; then the model (A, S, b; when eps_a > 0) and the controller (C, h;
        when eps_c > 0) are updated, each step clipped element-wise.
        """
        p, n, m = self.p, self.n, self.m
        d = min(max(p["steps4delay"], 1), 9)
        x_f, x, y_e = self.xbuf[c], self.xbuf[(c - d) % 10], self.ybuf[(c - d) % 10]
        A, S, C, b, h = self.A, self.S, self.C, self.b, self.h
        xi = x_f - (A @ y_e + b + S @ x)  # prediction error (n)
        y_h = np.tanh(C @ x + h)  # no creativity here
        g = 1 - y_h**2  # g'(C x + h)
        L = A @ np.diag(g) @ C + S  # Jacobian of the sensorimotor loop (n, n)
        eta = pinv(A) @ xi
        y_hat = y_h + p["causeaware"] * eta
        if p["pseudo"] == 0:  # Li: pinv(L), or a motor-space variant
            Li = pinv(L)
        elif p["pseudo"] == 1:
            Li = C.T @ np.linalg.inv(A.T @ L @ C.T) @ A.T
        elif p["pseudo"] == 2:
            Li = A @ np.linalg.inv(A.T @ L @ A) @ A.T
        else:
            Li = A @ np.linalg.inv(C @ L @ A) @ C
        v = Li @ xi
        chi = Li.T @ v
        mu = np.diag(g) @ A.T @ chi
        epsrel = 2 * p["sense"] * (mu * (C @ v))
        v_hat = v + p["harmony"] * x
        self.v_avg = self.v_avg + 0.1 * (v - self.v_avg)
        ee = 0.1 / (v @ v + 0.001) if p["logarithmic"] else 1.0  # EE
        eps_a, eps_c, damping = p["eps_a"], p["eps_c"], p["damping"]
        if eps_a > 0:  # the model; damping pulls A towards the identity, cubed
            A = A + np.clip(eps_a * np.outer(xi, y_hat), -0.1, 0.1)
            if damping:
                A = A + np.clip(damping * (np.eye(n, m) - A) ** 3, -0.1, 0.1)
            if p["use_extended_model"]:
                S = S + np.clip(
                    eps_a * p["factor_s"] * np.outer(xi, x) - 10 * damping * S, -0.1, 0.1
                )
            b = b + np.clip(eps_a * p["factor_b"] * xi - damping * b, -0.1, 0.1)
        if eps_c > 0:  # the controller; damping pulls C towards 1.2 I, cubed
            clip_c = 0.1 if p["update"] == "are" else 0.05
            C = C + np.clip(
                ee * eps_c * (np.outer(mu, v_hat) - np.outer(epsrel * y_h, x)), -clip_c, clip_c
            )
            if damping:
                C = C + np.clip(damping * (1.2 * np.eye(m, n) - C) ** 3, -0.05, 0.05)
            h = h + np.clip(
                ee * eps_c * p["factor_h"] * (p["harmony"] * mu - epsrel * y_h), -0.05, 0.05
            )
        self.A, self.S, self.C, self.b, self.h, self.L = A, S, C, b, h, L


def sense(sensordata: np.ndarray, kind: np.ndarray, adr: np.ndarray, scale: np.ndarray,
          ir: np.ndarray, noise: np.ndarray) -> np.ndarray:
    """The controller's inputs: one value per channel, by its kind, plus its noise.

    The rule of :func:`are_sim._kernels.sense` (the kinds are ``are_sim.profiles.IN_*``):

    * ``IN_SCALED``: ``clip(sensordata[adr] / scale, -1, 1)`` (a wheel velocity over its
      top speed in rad/s, a joint angle over its limit in rad);
    * ``IN_ANGLE``: the angle ``sensordata[adr]`` (rad) wrapped to [-pi, pi):
      ``v - 2 pi floor((v + pi) / (2 pi))``;
    * ``IN_NEARNESS``: a rangefinder's ``1 - d / scale`` for its distance ``d`` (m) within
      its range ``scale`` (m), 0 when nothing is in range (``d < 0``: MuJoCo's "no hit",
      or ``d > scale``);
    * ``IN_DISTANCE``: the distance ``d`` itself (m), 0 when nothing is in range;
    * ``IN_IR``: the IR bit ``ir[adr]`` (0 or 1).

    Args:
        sensordata: MuJoCo's ``data.sensordata`` (any length).
        kind: each channel's kind (k,), integers.
        adr: each channel's index (k,): into ``sensordata``, or into ``ir`` for IR.
        scale: each channel's scale (k,): top speed, limit or range; 1 where unused.
        ir: the IR bits of the sensor organs.
        noise: the noise added to each channel (k,).

    Returns:
        the inputs (k,).
    """
    x = np.zeros(len(kind))
    for k in (IN_SCALED, IN_ANGLE, IN_NEARNESS, IN_DISTANCE):
        chosen = kind == k
        v, s = sensordata[adr[chosen]], scale[chosen]
        in_range = ~((v < 0.0) | (v > s))  # as the kernel: NaN counts as in range
        if k == IN_SCALED:
            x[chosen] = np.clip(v / s, -1.0, 1.0)
        elif k == IN_ANGLE:
            x[chosen] = v - 2.0 * math.pi * np.floor((v + math.pi) / (2.0 * math.pi))
        elif k == IN_NEARNESS:
            x[chosen] = np.where(in_range, 1.0 - v / s, 0.0)
        else:
            x[chosen] = np.where(in_range, v, 0.0)
    chosen = kind == IN_IR
    x[chosen] = ir[adr[chosen]]
    return x + noise
