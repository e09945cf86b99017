"""The Elman network of the downstream training (``docs/method/simulation.md``, Controllers).

A hidden layer of tanh neurons that also sees its own previous state (the context),
and tanh outputs:

    h_t = tanh(W_ih x_t + W_ch h_{t-1} + b_h),    y_t = tanh(W_ho h_t + b_o),

with ``h_{-1} = 0`` after :meth:`Elman.reset`. All weights and biases form one flat
vector, the search vector of NCMA-ES (``docs/method/downstream.md``), whose box is [-1, 1]. The
order of that vector (matrices row-major, one row per receiving neuron):

    ===========  ========================  ===================================
    block        shape                     meaning
    ===========  ========================  ===================================
    ``W_ih``     hidden x n_inputs         input -> hidden
    ``W_ch``     hidden x hidden           context (previous hidden) -> hidden
    ``b_h``      hidden                    hidden bias
    ``W_ho``     n_outputs x hidden        hidden -> output
    ``b_o``      n_outputs                 output bias
    ===========  ========================  ===================================

so ``Elman.n_params(n, m, hidden=k) = k (n + k + 1) + m (k + 1)``.

Example:
    >>> import numpy as np
    >>> net = Elman.random(4, 2, np.random.default_rng(0))
    >>> net.step(np.zeros(4)).shape
    (2,)
    >>> Elman.n_params(4, 2)
    80
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from are_sim.controllers.fixed import _count, checked_inputs

__all__ = ["Elman"]

FloatArray = NDArray[np.float64]

_dot, _tanh = np.dot, np.tanh


class Elman:
    """Elman network with a recurrent context, parameters given as one flat vector.

    Args:
        n_inputs: Number of input (sensor) values per step, >= 1.
        n_outputs: Number of output (motor) values per step, >= 1.
        params: The ``Elman.n_params(n_inputs, n_outputs, hidden=hidden)`` weights and
            biases in the order of the module docstring; meant to lie in [-1, 1] (the
            search box), though any finite values work. The vector is copied.
        hidden: Number of hidden (and context) neurons, >= 1 (6 in ARE).

    Raises:
        ValueError: For a size below 1, a ``params`` vector that is not one-dimensional
            of the expected length (the message gives it), or non-finite parameters.
    """

    def __init__(
        self, n_inputs: int, n_outputs: int, params: ArrayLike, *, hidden: int = 6
    ) -> None:
        n = self.n_inputs = _count("n_inputs", n_inputs)
        m = self.n_outputs = _count("n_outputs", n_outputs)
        k = self.hidden = _count("hidden", hidden)
        expected = self.n_params(n, m, hidden=k)
        p = np.array(params, dtype=np.float64)
        if p.shape != (expected,):
            raise ValueError(
                f"Elman({n}, {m}, hidden={k}) needs a flat params vector of length "
                f"{expected} = {k}*({n}+{k}+1) + {m}*({k}+1) "
                f"(W_ih, W_ch, b_h, W_ho, b_o), got shape {p.shape}"
            )
        if not np.isfinite(p).all():
            raise ValueError("Elman params must be finite (found NaN or infinity)")
        p.flags.writeable = False
        self._params = p
        w_ih, w_ch, b_h, w_ho, b_o = np.split(p, np.cumsum([k * n, k * k, k, m * k]))
        # The state vector z = [x, h, 1]: the hidden step is [W_ih | W_ch | b_h] z with
        # the context h of the previous step; once the new h is written into z, the
        # output is [0 | W_ho | b_o] z (zero columns for the inputs, so no copy of h).
        self._w1 = np.hstack([w_ih.reshape(k, n), w_ch.reshape(k, k), b_h[:, None]])
        self._w2 = np.hstack([np.zeros((m, n)), w_ho.reshape(m, k), b_o[:, None]])
        self._z = np.ones(n + k + 1)
        self._x = self._z[:n]
        self._ctx = self._z[n : n + k]
        self._a = np.empty(k)
        self.reset()

    @staticmethod
    def n_params(n_inputs: int, n_outputs: int, *, hidden: int = 6) -> int:
        """Length of the flat parameter vector: ``hidden (n_inputs + hidden + 1) +
        n_outputs (hidden + 1)``.

        Args:
            n_inputs: Number of inputs, >= 1.
            n_outputs: Number of outputs, >= 1.
            hidden: Number of hidden neurons, >= 1.

        Returns:
            The number of weights and biases.

        Raises:
            ValueError: For a size below 1.
        """
        n = _count("n_inputs", n_inputs)
        m = _count("n_outputs", n_outputs)
        k = _count("hidden", hidden)
        return k * (n + k + 1) + m * (k + 1)

    @classmethod
    def random(
        cls, n_inputs: int, n_outputs: int, rng: np.random.Generator, *, hidden: int = 6
    ) -> Elman:
        """A network with parameters drawn from U[-1, 1] (the whole search box).

        Args:
            n_inputs: Number of inputs, >= 1.
            n_outputs: Number of outputs, >= 1.
            rng: The seeded ``numpy.random.Generator`` to draw from (one call of
                ``rng.uniform(-1, 1, n_params)``).
            hidden: Number of hidden neurons, >= 1.

        Returns:
            The new network.

        Raises:
            TypeError: If ``rng`` is not a ``numpy.random.Generator``.
            ValueError: For a size below 1.
        """
        if not isinstance(rng, np.random.Generator):
            raise TypeError(
                "rng must be a numpy.random.Generator (numpy.random.default_rng(seed)), "
                f"got {type(rng).__name__}"
            )
        size = cls.n_params(n_inputs, n_outputs, hidden=hidden)
        return cls(n_inputs, n_outputs, rng.uniform(-1.0, 1.0, size), hidden=hidden)

    @property
    def params(self) -> FloatArray:
        """The flat parameter vector, in the documented order (read-only)."""
        return self._params

    @property
    def context(self) -> FloatArray:
        """The context: the hidden state of the last step (zeros after a reset), a copy."""
        return self._ctx.copy()

    def reset(self) -> None:
        """Start a new episode: zero the context."""
        self._ctx[...] = 0.0

    def step(self, inputs: ArrayLike) -> FloatArray:
        """Map one vector of inputs to outputs and keep the hidden state as context.

        Args:
            inputs: The ``n_inputs`` input values (normalised sensors, about [-1, 1]).

        Returns:
            A new array of the ``n_outputs`` output values, each in [-1, 1].

        Raises:
            ValueError: If ``inputs`` does not hold exactly ``n_inputs`` values in one
                dimension.
        """
        self._x[...] = checked_inputs(inputs, self.n_inputs)
        a = self._a
        _dot(self._w1, self._z, out=a)
        _tanh(a, out=self._ctx)
        return _tanh(_dot(self._w2, self._z))
