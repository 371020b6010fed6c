"""What a value read from outside may be: the checks behind every schema (PNG metadata, keyframe
files, the API) and behind the parameter declarations (:mod:`raymarch.model.declare`).

The checks only look at plain values (numbers, strings, booleans, lists, dicts, None), so
nothing a file holds is ever called, opened or converted by a constructor before it has passed.
Each failure carries two spellings of one line: for a file (``camera.fov must be a number in
(0, 180), not "x"``) and for an option (``--fov: "x" is not a number in (0, 180)``).
"""

from __future__ import annotations

import json
import math
from typing import TYPE_CHECKING, Any, Iterable, Mapping

from .values import is_integer, is_real, to_float

if TYPE_CHECKING:
    from .surfaces import Parameter

#: ``bounds`` may be this word (one period cell), a half-size B (the box [-B, B]^3) or None.
CELL = "cell"

#: Longest string a file may store in a field (a texture's path, a renderer's name).
MAX_TEXT = 4096
#: Characters of a bad value quoted in an error message.
SHOWN = 40


class SchemaError(ValueError):
    """A value that breaks the schema; the message starts with the field's dotted name.
    ``plain`` says the same with the value first, for an option's message
    (:meth:`raymarch.model.declare.Param.check`)."""

    def __init__(self, field: str, message: str, plain: str | None = None) -> None:
        super().__init__(f"{field} {message}")
        self.field = field
        self.detail = message
        self.plain = plain if plain is not None else message


def show(value: Any) -> str:
    """``value`` as a file would spell it (JSON), cut to a few dozen characters."""
    if isinstance(value, float):
        text = repr(value)
    else:
        try:
            text = json.dumps(value, ensure_ascii=False, default=str)
        except (TypeError, ValueError, RecursionError):
            text = type(value).__name__
    return text if len(text) <= SHOWN else text[: SHOWN - 3] + "..."


class Spec:
    """What one field may hold; :meth:`check` returns the value (lists become tuples) or raises."""

    description = "a value"

    def fail(self, where: str, value: Any) -> SchemaError:
        """The one-line error for a value of the wrong kind."""
        return SchemaError(where, f"must be {self.description}, not {show(value)}",
                           f"{show(value)} is not {self.description}")

    def check(self, where: str, value: Any) -> Any:
        """``value`` if it fits, else a :class:`SchemaError` naming ``where``."""
        raise NotImplementedError


def describe_range(low: float, high: float, low_open: bool, high_open: bool) -> str:
    """An interval as the messages write it: ``[0, 4]``, ``(0, 180)``, ``[1, inf]``."""
    left = f"({low:g}" if low_open else f"[{low:g}"
    right = f"{high:g})" if high_open else f"{high:g}]"
    return f"{left}, {right}"


class Number(Spec):
    """A real number in an interval; infinity only where ``infinity`` allows it (``p``)."""

    def __init__(self, low: float = -math.inf, high: float = math.inf, *, low_open: bool = False,
                 high_open: bool = False, infinity: bool = False) -> None:
        self.low, self.high, self.low_open, self.infinity = low, high, low_open, infinity
        self.high_open = high_open or (math.isinf(high) and not infinity)
        self.range = describe_range(low, high, low_open, self.high_open)
        unbounded = math.isinf(low) and math.isinf(high) and not infinity
        self.description = "a finite number" if unbounded else f"a number in {self.range}"

    @classmethod
    def of(cls, parameter: Parameter) -> "Number":
        """The spec of a surface parameter, with its range."""
        return cls(parameter.low, parameter.high, low_open=parameter.low_open, infinity=parameter.allow_infinity)

    def check(self, where: str, value: Any) -> float:
        """The number as a float."""
        if self.infinity and isinstance(value, str) and value.strip().lower() in ("inf", "infinity"):
            return math.inf  # JSON has no infinity: Scene.to_dict writes p = inf as "inf"
        if not is_real(value):
            raise self.fail(where, value)
        number = to_float(value)
        if math.isnan(number) or (math.isinf(number) and not (self.infinity and number > 0)):
            raise self.fail(where, value)
        too_low = number <= self.low if self.low_open else number < self.low
        too_high = number >= self.high if self.high_open else number > self.high
        if too_low or too_high:
            raise SchemaError(where, f"is {show(value)}, outside {self.range}", f"{show(value)} is outside {self.range}")
        return number


class Integer(Spec):
    """A whole number in ``low..high``."""

    def __init__(self, low: int, high: int) -> None:
        self.low, self.high = low, high
        self.description = f"a whole number in {low}..{high}"

    def check(self, where: str, value: Any) -> int:
        """The number as an int."""
        if not is_integer(value):
            raise self.fail(where, value)
        if not self.low <= value <= self.high:
            raise SchemaError(where, f"is {show(value)}, outside {self.low}..{self.high}",
                              f"{show(value)} is outside {self.low}..{self.high}")
        return int(value)


class Boolean(Spec):
    """``true`` or ``false``, and nothing that merely looks like one (``"no"``, ``0``)."""

    description = "true or false"

    def check(self, where: str, value: Any) -> bool:
        """The boolean itself."""
        if not isinstance(value, bool):
            raise self.fail(where, value)
        return value


class Choice(Spec):
    """One of a few words."""

    def __init__(self, words: Iterable[str]) -> None:
        self.words = tuple(words)
        self.description = f"one of {', '.join(self.words)}"

    def check(self, where: str, value: Any) -> str:
        """The word."""
        if not isinstance(value, str) or value not in self.words:
            raise self.fail(where, value)
        return value


class Text(Spec):
    """A string of at most ``limit`` characters; ``path`` strings may not hold NUL."""

    def __init__(self, limit: int = MAX_TEXT, *, path: bool = False) -> None:
        self.limit, self.path = limit, path
        self.description = f"{'a path' if path else 'a string'} of at most {limit} characters"

    def check(self, where: str, value: Any) -> str:
        """The string."""
        if not isinstance(value, str) or len(value) > self.limit or (self.path and ("\0" in value or not value)):
            raise self.fail(where, value)
        return value


class Word(Spec):
    """A short lowercase name (letters, digits, hyphens), for names this layer does not list."""

    description = "a lowercase name of at most 32 letters, digits and hyphens"

    def check(self, where: str, value: Any) -> str:
        """The name."""
        if not isinstance(value, str) or not value or len(value) > 32 or not all(c.isascii() and (c.islower() or c.isdigit()
                                                                                                   or c == "-") for c in value):
            raise self.fail(where, value)
        return value


class Vector(Spec):
    """``length`` items, each checked by ``item``; returned as a tuple."""

    def __init__(self, length: int, item: Spec, description: str, *, nonzero: bool = False) -> None:
        self.length, self.item, self.nonzero = length, item, nonzero
        self.description = description

    def check(self, where: str, value: Any) -> tuple[Any, ...]:
        """The items as a tuple."""
        if not isinstance(value, (list, tuple)) or len(value) != self.length:
            raise self.fail(where, value)
        items = tuple(self.item.check(f"{where}[{i}]", v) for i, v in enumerate(value))
        if self.nonzero and not any(items):
            raise SchemaError(where, f"must not be all zero, not {show(value)}", f"{show(value)} is all zero")
        return items


class Optional(Spec):
    """``None`` (JSON ``null``), or what ``spec`` takes."""

    def __init__(self, spec: Spec) -> None:
        self.spec = spec
        self.description = f"{spec.description} or null"

    def check(self, where: str, value: Any) -> Any:
        """None, or the inner spec's value."""
        if value is None:
            return None
        try:
            return self.spec.check(where, value)
        except SchemaError as error:
            if error.detail.startswith("must be "):
                raise self.fail(where, value) from None
            raise


class Bounds(Spec):
    """``bounds``: a half-size in (0, inf), the word ``cell``, or ``none``/null (unbounded)."""

    description = "a number in (0, inf), 'cell' or 'none'"
    half = Number(0.0, math.inf, low_open=True)

    def check(self, where: str, value: Any) -> Any:
        """The half-size, ``"cell"`` or None."""
        if value is None:
            return None
        if isinstance(value, str):
            word = value.strip().lower()
            if word == CELL:
                return CELL
            if word in ("none", "unbounded"):
                return None
            raise self.fail(where, value)
        if not is_real(value) or math.isnan(to_float(value)):
            raise self.fail(where, value)
        return self.half.check(where, value)


class Record(Spec):
    """A table (a JSON object, a TOML table) of known fields; unknown ones are refused."""

    def __init__(self, fields: Mapping[str, Spec], description: str = "an object (a table of fields)") -> None:
        self.fields = fields
        self.description = description

    def check(self, where: str, value: Any) -> dict[str, Any]:
        """The checked fields, in the file's order (missing ones are left out)."""
        if not isinstance(value, dict):
            raise self.fail(where, value)
        unknown = [k for k in value if k not in self.fields]
        if unknown:
            names = ", ".join(show(k) if not isinstance(k, str) else k[:SHOWN] for k in unknown[:5])
            raise SchemaError(where, f"has unknown field(s) {names}; allowed: {', '.join(self.fields)}")
        prefix = f"{where}." if where else ""
        return {name: self.fields[name].check(f"{prefix}{name}", item) for name, item in value.items()}


def color_spec() -> Vector:
    """An sRGB colour."""
    return Vector(3, Number(0.0, 1.0), "three numbers in [0, 1] (R, G, B)")


def point_spec() -> Vector:
    """A point or direction in space."""
    return Vector(3, Number(), "three numbers [x, y, z]")
