"""The tests the report and the confirmation's reading print: Brunner-Munzel (the
paper's), the exact permutation test of two means, and Holm's adjustment."""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

EXACT_LIMIT = 2_000_000
"""The most relabellings :func:`permutation_test` enumerates (C(20, 10) is 184,756)."""


def brunner_munzel(a: ArrayLike, b: ArrayLike) -> tuple[float | None, str]:
    """The two-sided Brunner-Munzel test of two samples, for a caption.

    Args:
        a: the first sample.
        b: the second sample.

    Returns:
        the p-value and ``"p = ..."``, or None and ``"n/a (reason)"`` when the test is
        undefined (fewer than 2 values in a sample, all values identical, no spread).
    """
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if min(len(x), len(y)) < 2:
        return None, f"n/a (n = {len(x)} vs {len(y)}; the test needs 2 per method)"
    if np.ptp(np.concatenate([x, y])) == 0:
        return None, "n/a (all scores identical)"
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        p = float(stats.brunnermunzel(x, y).pvalue)
    if not math.isfinite(p):
        return None, "n/a (the samples do not overlap and neither varies: undefined)"
    return p, f"p = {p:.3g}"


def permutation_test(a: ArrayLike, b: ArrayLike) -> float:
    """The exact two-sided permutation test of the difference of two samples' means.

    Every way of splitting the pooled values into groups of the two samples' sizes is
    enumerated (``scipy.stats.permutation_test`` with ``n_resamples=inf``); p is the share
    of splits whose absolute difference of means is at least the observed one (scipy
    counts ties within a relative tolerance).

    Args:
        a: the first sample (at least 1 value).
        b: the second sample (at least 1 value).

    Returns:
        the p-value, in (0, 1].

    Raises:
        ValueError: an empty sample, a value that is not finite, or more than
            :data:`EXACT_LIMIT` splits (use a smaller design).
    """
    x, y = np.asarray(a, dtype=float).ravel(), np.asarray(b, dtype=float).ravel()
    if not len(x) or not len(y):
        raise ValueError(f"both samples need a value, got {len(x)} and {len(y)}")
    pooled = np.concatenate([x, y])
    if not np.isfinite(pooled).all():
        raise ValueError("the samples hold a value that is not finite")
    n, total = len(x), len(pooled)
    if math.comb(total, n) > EXACT_LIMIT:
        raise ValueError(f"{math.comb(total, n)} splits of {n} against {total - n}: more "
                         f"than {EXACT_LIMIT} to enumerate")
    result = stats.permutation_test(
        (x, y), lambda u, v, axis: np.abs(u.mean(axis=axis) - v.mean(axis=axis)),
        permutation_type="independent", vectorized=True, n_resamples=np.inf,
        alternative="greater")
    return float(result.pvalue)


def permutation_text(a: ArrayLike, b: ArrayLike) -> str:
    """:func:`permutation_test` for a caption: ``"exact permutation p = ..."``, or
    ``"n/a (reason)"`` where it is not made (a sample with fewer than 2 values, more
    splits than :data:`EXACT_LIMIT`)."""
    x, y = np.asarray(a, dtype=float).ravel(), np.asarray(b, dtype=float).ravel()
    if min(len(x), len(y)) < 2:
        return f"n/a (n = {len(x)} vs {len(y)}; the test needs 2 per method)"
    if math.comb(len(x) + len(y), len(x)) > EXACT_LIMIT:
        return f"n/a ({len(x)} against {len(y)}: too many splits to enumerate)"
    return f"exact permutation p = {permutation_test(x, y):.3g}"


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm's step-down adjustment of p-values for a family of hypotheses.

    Args:
        pvalues: the unadjusted p-values.

    Returns:
        the adjusted p-values, in the order given (each at most 1); a hypothesis is
        rejected at family-wise level alpha when its adjusted p is below alpha.
    """
    p = np.asarray(pvalues, dtype=float)
    order = np.argsort(p, kind="stable")
    scaled = np.minimum(1.0, p[order] * (len(p) - np.arange(len(p))))
    adjusted = np.empty_like(p)
    adjusted[order] = np.maximum.accumulate(scaled)
    return adjusted.tolist()
