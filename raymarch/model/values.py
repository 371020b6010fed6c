"""What counts as a number: the type tests every constructor and file schema shares."""

from __future__ import annotations

import numbers
from typing import Any


def is_real(value: Any) -> bool:
    """Whether ``value`` is a real number (int, float, numpy scalar); booleans are not numbers here."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def is_integer(value: Any) -> bool:
    """Whether ``value`` is a whole number (int, numpy integer); not a float, not a boolean."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def to_float(value: Any) -> float:
    """A real number as a float; integers too large for one become infinities."""
    try:
        return float(value)
    except OverflowError:
        return float("inf") if value > 0 else float("-inf")


def shown(value: Any, limit: int = 60) -> str:
    """``repr(value)`` for a message, cut to ``limit`` characters (huge values stay one short line)."""
    try:
        text = repr(value)
    except ValueError:  # an int with more digits than Python prints
        text = f"<{type(value).__name__} too large to show>"
    return text if len(text) <= limit else text[: limit - 3] + "..."
