"""What the benchmarks print of a set of wall times: the median a single run sees, the mean
that sets a run's throughput, and the slow tail (90th percentile, max)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def wall_line(walls: Sequence[float]) -> str:
    """``median M s, mean A s, p90 P s (R x median), max X s`` of ``walls`` (seconds)."""
    w = np.asarray(walls, dtype=float)
    median, p90 = np.median(w), np.percentile(w, 90)
    return (f"median {median:.3f} s, mean {w.mean():.3f} s, p90 {p90:.3f} s "
            f"({p90 / median:.2f} x median), max {w.max():.3f} s")
