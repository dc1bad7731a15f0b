"""A motor position as a frame carries it: one rounding rule and the one clamp into a range."""

from __future__ import annotations

import math


def lround(x: float) -> int:
    """C's lround, as the reference host rounds a position: halves away from zero (Python's
    round() sends halves to even). Raises OverflowError on an infinity, ValueError on nan."""
    if isinstance(x, int):
        return x  # exact: a huge int stays itself
    return math.floor(x + 0.5) if x >= 0 else -math.floor(-x + 0.5)


def clamp(value: float, low: int, high: int, default: int) -> int:
    """`value` as a whole unit in [low, high]: rounded by `lround`, then held to the range.

    nan means "no meaningful target" and gives `default`; +inf gives `high`, -inf `low`;
    an int of any size is compared exactly (a float of it would overflow). Never raises.
    The link applies it once to every target, as the frames are made.
    """
    if isinstance(value, int):
        whole = value
    elif math.isnan(value):
        return default
    elif math.isinf(value):
        return high if value > 0 else low
    else:
        whole = lround(value)
    return low if whole < low else high if whole > high else whole
