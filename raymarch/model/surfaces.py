"""The surfaces raymarch can draw: their names, parameters, allowed ranges and periods.

This is the host's description of each surface. The field itself lives in
``shaders/lib/surfaces.glsl``; the ids below select it there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

from .errors import ParameterError
from .nodal import BUILTINS, NODAL_SHADER_ID, formula_reach
from .values import is_real, shown, to_float

__all__ = ["ParameterError", "Parameter", "Surface", "SURFACES", "PARAMETERS", "get_surface"]

#: The sham Schwarz surface's levels: cos x + cos y + cos z ranges over [-3, 3], and at c = +-3
#: the level set is a lattice of points with nothing to draw, so the range stops just inside, as
#: every built-in nodal surface's does (``nodal.BUILTINS``, docs/math.md section 1).
SCHWARZ_LEVELS: tuple[float, float] = BUILTINS["schwarz"].level_range




@dataclass(frozen=True)
class Parameter:
    """One real parameter of a surface and the closed or open interval it lives in."""

    name: str
    meaning: str
    low: float
    high: float
    low_open: bool = False
    allow_infinity: bool = False

    def describe_range(self) -> str:
        """The interval as messages write it."""
        low = f"({self.low:g}" if self.low_open else f"[{self.low:g}"
        high = "inf]" if self.allow_infinity else ("inf)" if math.isinf(self.high) else f"{self.high:g}]")
        return f"{low}, {high}"

    def check(self, value: float) -> float:
        """``value`` as a float if it is a number in the parameter's range, else a ParameterError."""
        if not is_real(value):
            raise ParameterError(self.name, f"{shown(value)} is not a number; allowed {self.describe_range()}")
        value = to_float(value)
        if math.isnan(value) or (math.isinf(value) and not (self.allow_infinity and value > 0)):
            raise ParameterError(self.name, f"{value} is not allowed; {self.meaning} must be in {self.describe_range()}")
        too_low = value <= self.low if self.low_open else value < self.low
        if too_low or value > self.high:
            raise ParameterError(
                self.name, f"{value:g} is outside {self.describe_range()} (the {self.meaning})"
            )
        return value


PARAMETERS: Mapping[str, Parameter] = MappingProxyType(
    {
        "c": Parameter("c", "level c of cos x + cos y + cos z = c", *SCHWARZ_LEVELS),
        "s": Parameter("s", "squareness s", 0.0, 1.0),
        "r": Parameter("r", "size r", 0.0, math.inf, low_open=True),
        "h": Parameter("h", "overshoot h", 0.0, 4.0),
        "p": Parameter("p", "Lame power p", 1.0, math.inf, allow_infinity=True),
        "blend": Parameter("blend", "blend B from the sham (0) to the true minimal surface (1)", 0.0, 1.0),
    }
)


@dataclass(frozen=True)
class Surface:
    """A family of implicit surfaces: which parameters it reads and how it repeats."""

    name: str
    shader_id: int
    parameters: tuple[str, ...]
    title: str
    levels: tuple[float, float] | None = None  # the range of c whose level set is not empty

    def level(self, formula: object = None) -> Parameter:
        """The level c as this surface reads it: its own range; a formula's, the values its field
        can take (its constant ± the sum of its amplitudes: outside them the level set is empty),
        any finite c for a formula that does not parse (its own check says why)."""
        if self.name == "formula":
            reach = formula_reach(formula)
            if reach is None:
                return Parameter("c", "level c of f = c", -1e9, 1e9)
            return Parameter("c", "level c of f = c: the values the formula's field can take, its constant "
                                  "± the sum of its amplitudes; beyond them the level set is empty", *reach)
        if self.levels is None or self.name == "schwarz":
            return PARAMETERS["c"]
        return Parameter("c", f"level c of the {self.name} surface", self.levels[0], self.levels[1])

    def period(self, values: Mapping[str, float]) -> float | None:
        """Length of the period along each axis, or None for a surface that does not repeat."""
        if self.name == "schwarz":
            return 2.0 * math.pi
        if self.name == "mucube" or self.name in BUILTINS or self.name.startswith("minimal-"):
            return 2.0 * math.pi
        if self.name == "triple-cos":
            s, r = values["s"], values["r"]
            return 2.0 * r / s if s > 0.0 else None
        return None


SURFACES: Mapping[str, Surface] = MappingProxyType(
    {
        "schwarz": Surface("schwarz", 0, ("c",), "sham Schwarz surface cos x + cos y + cos z = c", SCHWARZ_LEVELS),
        "triple-cos": Surface(
            "triple-cos",
            1,
            ("s", "r", "h"),
            "triple cos surface cos kx + cos ky + cos kz = 2 + cos(s pi) - floor(s) h, k = s pi / r",
        ),
        "lame": Surface("lame", 2, ("p", "r"), "Lame surface |x|^p + |y|^p + |z|^p = r^p"),
        "mucube": Surface("mucube", 3, (), "mucube {4,6|4}: the squares between two congruent jungle gyms of cubes"),
        **{
            name: Surface(name, NODAL_SHADER_ID, ("c",), f"{nodal.meaning}: {nodal.formula} = c", nodal.level_range)
            for name, nodal in BUILTINS.items()
            if name != "schwarz"
        },
        "formula": Surface("formula", NODAL_SHADER_ID, ("c",), "a formula of your own (--formula): f = c"),
        **{
            f"minimal-{kind}": Surface(f"minimal-{kind}", NODAL_SHADER_ID, ("c", "blend"),
                                       f"the true {title} minimal surface, a Fourier nodal form fitted to its "
                                       "Weierstrass points (--blend 0 is its sham)", (-1.0, 1.0))
            for kind, title in (("p", "Schwarz P"), ("d", "Schwarz D"), ("g", "gyroid"))
        },
    }
)

#: The surfaces drawn as trigonometric polynomials (their GLSL is generated per scene).
NODAL_SURFACES = tuple(name for name, surface in SURFACES.items() if surface.shader_id == NODAL_SHADER_ID)


def get_surface(name: str) -> Surface:
    """The surface called ``name``, or a ParameterError listing the surfaces."""
    if not isinstance(name, str):
        raise ParameterError("surface", f"{shown(name)} is not a surface name; choose one of {', '.join(SURFACES)}")
    try:
        return SURFACES[name]
    except KeyError:
        raise ParameterError("surface", f"unknown surface {shown(name)}; choose one of {', '.join(SURFACES)}") from None
