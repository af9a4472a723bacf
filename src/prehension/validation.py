"""Small checks that turn bad input into an :class:`InvalidInputError` naming the field."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from prehension.errors import InvalidInputError


def finite(field: str, value: float) -> float:
    """``value`` as a float, or an error if it is NaN, infinite or not a number."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(field, f"must be a finite number, got {value!r}") from None
    if not math.isfinite(x):
        raise InvalidInputError(field, f"must be a finite number in (-inf, inf), got {x}")
    return x


def _interval(low: float, high: float, low_open: bool, unit: str) -> str:
    lb = "(" if low_open or math.isinf(low) else "["
    rb = ")" if math.isinf(high) else "]"
    return f"{lb}{low:g}, {high:g}{rb}" + (f" {unit}" if unit else "")


def in_range(
    field: str,
    value: float,
    low: float,
    high: float,
    *,
    unit: str = "",
    low_open: bool = False,
) -> float:
    """``value`` checked to lie in ``[low, high]`` (``(low, high]`` with ``low_open``).

    The error message names ``field`` and the allowed interval, also for NaN and infinity.
    """
    allowed = _interval(low, high, low_open, unit)
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(field, f"must be a number in {allowed}, got {value!r}") from None
    if not math.isfinite(x):
        raise InvalidInputError(field, f"must be a finite number in {allowed}, got {x}")
    bad_low = x <= low if low_open else x < low
    if bad_low or x > high:
        raise InvalidInputError(field, f"must be in {allowed}, got {x:g}")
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


def vector(
    field: str,
    value: Sequence[float] | NDArray[np.float64],
    size: int,
    *,
    low: float = -math.inf,
    high: float = math.inf,
    unit: str = "",
    low_open: bool = False,
) -> NDArray[np.float64]:
    """A finite float vector of the given size, each element in ``[low, high]``.

    Elements are checked one by one, so the message names the element (``field[i]``) and the
    allowed interval.
    """
    try:
        v = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError(
            field,
            f"must be {size} numbers in {_interval(low, high, low_open, unit)}, got {value!r}",
        ) from None
    if v.size != size:
        raise InvalidInputError(field, f"must have {size} values, got {v.size}")
    for i, x in enumerate(v):
        in_range(f"{field}[{i}]", x, low, high, unit=unit, low_open=low_open)
    return v


def matrix(field: str, value: ArrayLike, cols: int) -> NDArray[np.float64]:
    """A finite float array of shape ``(n, cols)``; the message names the first bad element."""
    try:
        m = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(field, f"must be rows of {cols} numbers, got {value!r}") from None
    if m.ndim == 1 and m.size == cols:
        m = m[None, :]
    if m.ndim != 2 or m.shape[1] != cols:
        raise InvalidInputError(field, f"must be rows of {cols} numbers, got shape {m.shape}")
    bad = np.argwhere(~np.isfinite(m))
    if len(bad):
        r, c = (int(x) for x in bad[0])
        raise InvalidInputError(f"{field}[{r}, {c}]", f"must be finite, got {m[r, c]}")
    return m
