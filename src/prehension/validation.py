"""Small checks that turn bad input into an :class:`InvalidInputError` naming the field."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from prehension.errors import InvalidInputError


def finite(field: str, value: float) -> float:
    """``value`` as a float, or an error if it is NaN, infinite or not a number."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(field, f"must be a number, got {value!r}") from None
    if not math.isfinite(x):
        raise InvalidInputError(field, f"must be finite, got {x}")
    return x


def in_range(
    field: str,
    value: float,
    low: float,
    high: float,
    *,
    unit: str = "",
    low_open: bool = False,
) -> float:
    """``value`` checked to lie in ``[low, high]`` (``(low, high]`` with ``low_open``)."""
    x = finite(field, value)
    bad_low = x <= low if low_open else x < low
    if bad_low or x > high:
        lb = "(" if low_open else "["
        raise InvalidInputError(field, f"must be in {lb}{low:g}, {high:g}] {unit}, got {x:g}")
    return x


def positive(field: str, value: float, *, unit: str = "") -> float:
    """``value`` checked to be finite and strictly positive."""
    return in_range(field, value, 0.0, math.inf, unit=unit, low_open=True)


def integer(field: str, value: int, low: int, high: int) -> int:
    """An integer in ``[low, high]``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidInputError(field, f"must be an integer in [{low}, {high}], got {value!r}")
    if not low <= int(value) <= high:
        raise InvalidInputError(field, f"must be in [{low}, {high}], got {value}")
    return int(value)


def vector(field: str, value: Sequence[float] | NDArray[np.float64], size: int) -> NDArray[np.float64]:
    """A finite float vector of the given size."""
    try:
        v = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError(field, f"must be {size} numbers, got {value!r}") from None
    if v.size != size:
        raise InvalidInputError(field, f"must have {size} values, got {v.size}")
    if not np.all(np.isfinite(v)):
        raise InvalidInputError(field, f"must be finite, got {v.tolist()}")
    return v
