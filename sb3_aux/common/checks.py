"""Checks of numeric options, each refusing a bad value with its option's name and the range it needs."""

from __future__ import annotations

import math
import numbers
from typing import Any


def check_count(name: str, value: Any, minimum: int = 1) -> None:
    """Refuse ``value`` unless it is a whole number >= ``minimum``.

    A float is refused even when whole (``2e3``): the option sizes an array or a layer, and a
    float there fails later with an error that names neither.

    :raises ValueError: naming ``name``, the value and the range
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ValueError(f"{name} must be a whole number >= {minimum}, got {value!r}")


def check_number(name: str, value: Any, low: float, high: float | None = None) -> None:
    """Refuse ``value`` unless it is a finite real number in ``[low, high]`` (``>= low`` when
    ``high`` is None): NaN or infinity in a weight or a discount makes every loss NaN.

    :raises ValueError: naming ``name``, the value and the range
    """
    bounds = f">= {low}" if high is None else f"in [{low}, {high}]"
    if (isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value)
            or not (low <= value and (high is None or value <= high))):
        raise ValueError(f"{name} must be a number {bounds}, got {value!r}")
