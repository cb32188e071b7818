"""Checks on numeric options: finite, in range, of the right kind; each failure is one ``InvalidInputError`` line.

argparse reports its own errors over two lines (usage, then the error) and takes ``nan`` and ``inf`` as
floats, so the commands check their numbers here, before any work.
"""

from __future__ import annotations

import math

from ..errors import InvalidInputError


def number(value: float | None, option: str, low: float | None = None, high: float | None = None,
           low_open: bool = False, high_open: bool = False) -> float | None:
    """``value`` unless it is NaN, infinite or outside ``[low, high]`` (``low_open``/``high_open``: strict).

    ``None`` (an option not given) passes. Raises ``InvalidInputError`` naming ``option`` and the range.
    """
    if value is None:
        return None
    too_low = low is not None and (value <= low if low_open else value < low)
    too_high = high is not None and (value >= high if high_open else value > high)
    if not math.isfinite(value) or too_low or too_high:
        raise InvalidInputError(f"{option} must be a finite number {_range(low, high, low_open, high_open)}, "
                                f"got {value}")
    return value


def integer(value: int | None, option: str, low: int | None = None, high: int | None = None) -> int | None:
    """``value`` unless it is outside ``[low, high]``; ``None`` passes."""
    if value is None:
        return None
    if (low is not None and value < low) or (high is not None and value > high):
        raise InvalidInputError(f"{option} must be a whole number {_range(low, high, False, False)}, got {value}")
    return value


def _range(low, high, low_open, high_open) -> str:
    if low is not None and high is not None:
        return f"in {'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"
    if low is not None:
        return f"{'>' if low_open else '>='} {low}"
    if high is not None:
        return f"{'<' if high_open else '<='} {high}"
    return ""
