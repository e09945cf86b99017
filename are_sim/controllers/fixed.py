"""The fixed random controllers of the MEFC baseline (``docs/method/simulation.md``,
Controllers): the paper's (:class:`FixedController`) and ARE's (:class:`SharedWeightController`).

A feed-forward network with one hidden layer of tanh neurons and tanh outputs,

    h = tanh(W_ih x + b_h),    y = tanh(W_ho h + b_o),

whose weights and biases are drawn once, from U[-0.5, 0.5], when the controller is
built (one controller per evaluation); it never learns. The outputs lie in [-1, 1]; what
they mean for each actuator (a wheel velocity, a joint frequency) is the business of
``are_sim.controllers.mapping``.

Example:
    >>> import numpy as np
    >>> ctrl = FixedController(4, 2, rng=np.random.default_rng(0))
    >>> ctrl.step(np.zeros(4)).shape
    (2,)
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["FixedController", "SharedWeightController"]

FloatArray = NDArray[np.float64]

_dot, _tanh = np.dot, np.tanh


def checked_inputs(inputs: ArrayLike, n_inputs: int) -> NDArray[np.float64]:
    """``inputs`` as a float array of shape (n_inputs,).

    Raises:
        ValueError: it does not hold exactly ``n_inputs`` values in one dimension.
    """
    x = np.asarray(inputs, dtype=np.float64)
    if x.shape != (n_inputs,):
        raise ValueError(f"step expects {n_inputs} input values (shape ({n_inputs},)), "
                         f"got shape {x.shape}")
    return x


def _count(name: str, value: object) -> int:
    """``value`` as an int >= 1, else ValueError naming the argument."""
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


class FixedController:
    """Feed-forward tanh network with fixed random weights (the MEFC baseline).

    The parameters are drawn by one call ``rng.uniform(-weight_range, weight_range, N)``
    and laid out, in this order (matrices row-major, one row per receiving neuron):
    ``W_ih`` (hidden x n_inputs), ``b_h`` (hidden), ``W_ho`` (n_outputs x hidden),
    ``b_o`` (n_outputs); ``N = hidden (n_inputs + 1) + n_outputs (hidden + 1)``. This is
    the order of :class:`~are_sim.controllers.elman.Elman` without its context block.

    Args:
        n_inputs: Number of input (sensor) values per step, >= 1.
        n_outputs: Number of output (motor) values per step, >= 1.
        rng: The evaluation's seeded ``numpy.random.Generator``; the draw advances it.
        hidden: Number of hidden neurons, >= 1 (6 in ARE).
        weight_range: Half-width of the uniform distribution of weights and biases,
            >= 0 (0.5 in ARE).

    Raises:
        TypeError: If ``rng`` is not a ``numpy.random.Generator``.
        ValueError: For a size below 1 or a negative or non-finite ``weight_range``.
    """

    def __init__(
        self,
        n_inputs: int,
        n_outputs: int,
        *,
        rng: np.random.Generator,
        hidden: int = 6,
        weight_range: float = 0.5,
    ) -> None:
        n = self.n_inputs = _count("n_inputs", n_inputs)
        m = self.n_outputs = _count("n_outputs", n_outputs)
        k = self.hidden = _count("hidden", hidden)
        if not isinstance(rng, np.random.Generator):
            raise TypeError(
                "rng must be a numpy.random.Generator (numpy.random.default_rng(seed)), "
                f"got {type(rng).__name__}"
            )
        r = float(weight_range)
        if not (math.isfinite(r) and r >= 0.0):
            raise ValueError(f"weight_range must be finite and >= 0, got {weight_range!r}")
        self._params = rng.uniform(-r, r, k * (n + 1) + m * (k + 1))
        self._params.flags.writeable = False
        w_ih, b_h, w_ho, b_o = np.split(self._params, np.cumsum([k * n, k, m * k]))
        # Augmented matrices: [W_ih | b_h] acts on [x, 1], [W_ho | b_o] on [h, 1].
        self._w1 = np.hstack([w_ih.reshape(k, n), b_h[:, None]])
        self._w2 = np.hstack([w_ho.reshape(m, k), b_o[:, None]])
        self._u = np.ones(n + 1)  # [x, 1]
        self._x = self._u[:n]
        self._hb = np.ones(k + 1)  # [h, 1]
        self._h = self._hb[:k]

    @property
    def params(self) -> FloatArray:
        """The drawn parameters as one flat vector in the documented order (read-only)."""
        return self._params

    def reset(self) -> None:
        """Start a new episode: nothing to clear (the network has no state)."""

    def step(self, inputs: ArrayLike) -> FloatArray:
        """Map one vector of inputs to outputs.

        Args:
            inputs: The ``n_inputs`` input values (normalised sensors, about [-1, 1]).

        Returns:
            A new array of the ``n_outputs`` output values, each in [-1, 1].

        Raises:
            ValueError: If ``inputs`` does not hold exactly ``n_inputs`` values in one
                dimension.
        """
        self._x[...] = checked_inputs(inputs, self.n_inputs)
        h = self._h
        _dot(self._w1, self._u, out=h)
        _tanh(h, out=h)
        return _tanh(_dot(self._w2, self._hb))


class SharedWeightController:
    """The fixed controller of ARE's MEFC experiment: one weight, one bias, nn2's update.

    ARE (``experiments/meim``) builds nn2's multilayer perceptron with ``hidden`` neurons
    and a constant input of 1 connected to every hidden and every output neuron, sets
    every connection's weight to one value ``w`` and every neuron's bias to one value
    ``b``, draws the two once per run from U[-0.2, 0.2] (:meth:`draw`), and uses the
    signed sigmoid ``f(p) = 2 / (1 + exp(-p)) - 1`` (that is ``tanh(p / 2)``). nn2 updates
    every neuron from its sources' previous outputs, so the outputs lag the hidden layer
    by one control step:

        h(t) = f(w (sum x(t) + 1) + b),    y(t) = f(w (sum h(t - 1) + 1) + b),  h(-1) = 0.

    Every hidden neuron, and every output, computes the same value: only the noise tells
    the actuators apart. ARE adds its sensor and motor noise twice, once in the
    individual and once in this controller; the episode adds the first (as it does for
    every controller), :meth:`step` the second, N(0, ``noise``) on the inputs and on
    the outputs, from a stream of its own spawned from ``rng``.

    Args:
        n_inputs: Number of input (sensor) values per step, >= 1.
        n_outputs: Number of output (motor) values per step, >= 1.
        weight: The one connection weight (the run's, :meth:`draw`).
        bias: The one bias.
        rng: The evaluation's seeded ``numpy.random.Generator``: the controller's noise
            comes from a child of it (``rng.spawn``), so the episode's own draws are those
            of every other controller.
        hidden: Number of hidden neurons, >= 1 (6 in ARE).
        noise: Standard deviation of the controller's own input and output noise, >= 0
            (ARE's 0.01).

    Raises:
        TypeError: If ``rng`` is not a ``numpy.random.Generator``.
        ValueError: For a size below 1, a weight or bias that is not finite, or a
            negative or non-finite ``noise``.
    """

    WEIGHT_RANGE = 0.2
    """Half-width of the uniform distribution ARE draws the weight and the bias from."""

    def __init__(self, n_inputs: int, n_outputs: int, *, weight: float, bias: float,
                 rng: np.random.Generator, hidden: int = 6, noise: float = 0.01) -> None:
        self.n_inputs = _count("n_inputs", n_inputs)
        self.n_outputs = _count("n_outputs", n_outputs)
        self.hidden = _count("hidden", hidden)
        if not isinstance(rng, np.random.Generator):
            raise TypeError(
                "rng must be a numpy.random.Generator (numpy.random.default_rng(seed)), "
                f"got {type(rng).__name__}"
            )
        for name, value in (("weight", weight), ("bias", bias)):
            if not math.isfinite(float(value)):
                raise ValueError(f"{name} must be a finite number, got {value!r}")
        if not (math.isfinite(float(noise)) and noise >= 0.0):
            raise ValueError(f"noise must be finite and >= 0, got {noise!r}")
        self.weight, self.bias, self.noise = float(weight), float(bias), float(noise)
        self._rng = rng.spawn(1)[0]
        self._hidden_sum = 0.0  # sum h(t - 1): every hidden neuron holds the same value

    @classmethod
    def draw(cls, rng: np.random.Generator) -> tuple[float, float]:
        """A run's weight and bias, as ARE draws them: two values from U[-0.2, 0.2]."""
        weight, bias = rng.uniform(-cls.WEIGHT_RANGE, cls.WEIGHT_RANGE, 2)
        return float(weight), float(bias)

    def reset(self) -> None:
        """Start a new episode: the hidden layer's previous outputs are 0 again."""
        self._hidden_sum = 0.0

    def step(self, inputs: ArrayLike) -> FloatArray:
        """Map one vector of inputs to outputs.

        Args:
            inputs: The ``n_inputs`` input values (normalised sensors, about [-1, 1]).

        Returns:
            A new array of the ``n_outputs`` output values: about [-0.66, 0.66] for ARE's
            range of weight and bias, plus the controller's noise.

        Raises:
            ValueError: If ``inputs`` does not hold exactly ``n_inputs`` values in one
                dimension.
        """
        x = checked_inputs(inputs, self.n_inputs)
        x = x + self._rng.normal(0.0, self.noise, self.n_inputs)
        w, b = self.weight, self.bias
        output = math.tanh((w * (self._hidden_sum + 1.0) + b) / 2.0)
        self._hidden_sum = self.hidden * math.tanh((w * (float(x.sum()) + 1.0) + b) / 2.0)
        return output + self._rng.normal(0.0, self.noise, self.n_outputs)
