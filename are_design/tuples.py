"""Fixed-length tuples of numbers, checked: the typed form of ``tuple(float(v) for v in x)``.

Frozen dataclasses here hold points and sizes as ``tuple[float, float, float]`` (hashable,
immutable); these functions build them from any sequence (a list of a JSON file, a numpy
row) and refuse one of the wrong length instead of storing it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any, TypeVar

__all__ = ["float2", "float3", "int2", "int3"]

_T = TypeVar("_T", int, float)


def _numbers(values: Iterable[Any], count: int, kind: Callable[[Any], _T]) -> tuple[_T, ...]:
    items = tuple(kind(v) for v in values)
    if len(items) != count:
        raise ValueError(f"expected {count} numbers, got {len(items)}")
    return items


def float2(values: Iterable[Any]) -> tuple[float, float]:
    """Two floats from ``values``; raises ValueError for another length."""
    a, b = _numbers(values, 2, float)
    return a, b


def float3(values: Iterable[Any]) -> tuple[float, float, float]:
    """Three floats from ``values``; raises ValueError for another length."""
    a, b, c = _numbers(values, 3, float)
    return a, b, c


def int2(values: Iterable[Any]) -> tuple[int, int]:
    """Two ints from ``values``; raises ValueError for another length."""
    a, b = _numbers(values, 2, int)
    return a, b


def int3(values: Iterable[Any]) -> tuple[int, int, int]:
    """Three ints from ``values``; raises ValueError for another length."""
    a, b, c = _numbers(values, 3, int)
    return a, b, c
