"""What counts as a number: the type tests every constructor and file schema shares."""

from __future__ import annotations

import math
import numbers
import re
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


#: One factor of a number as options write it: a decimal (with an exponent) or pi.
_FACTOR = re.compile(r"(\d+\.?\d*(?:e[-+]?\d+)?|\.\d+(?:e[-+]?\d+)?|pi)")


def parse_number(text: str) -> float:
    """A number as every option writes it: decimals, ``pi``, and products and quotients of them
    (``2pi``, ``pi/2``, ``-3pi/4``, ``2*pi/3``, ``1.5e-3``); ValueError, naming the allowed forms,
    for anything else and for a value that is not finite."""
    t = str(text).strip().lower().replace("π", "pi").replace(" ", "")
    sign = 1.0
    if t[:1] in "+-" and t:
        sign, t = (-1.0 if t[0] == "-" else 1.0), t[1:]
    value, position, operator = None, 0, "*"
    while position < len(t):
        match = _FACTOR.match(t, position)
        if not match:
            break
        factor = math.pi if match.group(1) == "pi" else float(match.group(1))
        value = factor if value is None else (value * factor if operator == "*" else value / factor if factor else math.inf)
        position = match.end()
        operator = "*"
        if position < len(t) and t[position] in "*/":
            operator = t[position]
            position += 1
            if position == len(t):
                value = None
                break
    if value is None or position != len(t) or t == "":
        raise ValueError(f"{text!r} is not a number (decimals and pi: 1.5, 2pi, pi/2, -3pi/4)")
    value *= sign
    if not math.isfinite(value):
        raise ValueError(f"{text!r} is not a finite number")
    return value
