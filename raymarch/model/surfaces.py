"""The surfaces raymarch can draw: their names, parameters, allowed ranges and periods.

This is the host's description of each surface. The field itself lives in
``shaders/lib/surfaces.glsl``; the ids below select it there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Callable, Mapping

from .errors import ParameterError
from .nodal import BUILTINS, NODAL_SHADER_ID, formula_reach
from .own_fields import OwnField, lame_field, mucube_field, triple_cos_field
from .values import is_real, shown, to_float

__all__ = ["ParameterError", "Parameter", "Surface", "SURFACES", "PARAMETERS", "get_surface"]

#: The sham Schwarz surface's levels: cos x + cos y + cos z ranges over [-3, 3], and at c = +-3
#: the level set is a lattice of points with nothing to draw, so the range stops just inside, as
#: every built-in nodal surface's does (``nodal.BUILTINS``, docs/math.md section 1).
SCHWARZ_LEVELS: tuple[float, float] = BUILTINS["schwarz"].level_range
#: The built-in shams whose true minimal surfaces raymarch knows (raymarch.model.minimal).
_KNOWN_TRUE = ("schwarz-d", "gyroid")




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


#: What a surface family can be drawn as, beyond the bare surface: sheets and solids (and exact
#: curvatures: a trigonometric polynomial has its Hessian), the {4,6} pattern through its
#: symmetry fold, and the distance to a known true minimal surface.
CAPABILITIES = ("sheets", "patterns", "true-distance")


def _two_pi(values: Mapping[str, float]) -> float | None:
    return 2.0 * math.pi


def _triple_cos_period(values: Mapping[str, float]) -> float | None:
    s, r = values["s"], values["r"]
    return 2.0 * r / s if s > 0.0 else None


def _no_period(values: Mapping[str, float]) -> float | None:
    return None


@dataclass(frozen=True)
class Surface:
    """A family of implicit surfaces, one plug-in: which parameters it reads, the range of its
    levels, how it repeats (``period_rule`` of its parameters), and what it can be drawn as
    (``capabilities``, of :data:`CAPABILITIES`). Its GLSL field is ``shader_id``'s in
    ``shaders/lib/surfaces.glsl``, or the nodal engine's for a trigonometric polynomial."""

    name: str
    shader_id: int
    parameters: tuple[str, ...]
    title: str
    levels: tuple[float, float] | None = None  # the range of c whose level set is not empty
    period_rule: Callable[[Mapping[str, float]], float | None] = _two_pi
    capabilities: frozenset[str] = frozenset()
    #: its own float64 field, of its parameters (None: a trigonometric polynomial's, or none)
    own_field: Callable[[Mapping[str, float]], OwnField] | None = None
    #: the half-size of the cube around the origin it lies in, of its parameters, for a surface
    #: that is bounded without a clip box (the Lamé surface in [-r, r]^3); None: unbounded
    own_extent: Callable[[Mapping[str, float]], float] | None = None

    def can(self, capability: str) -> bool:
        """Whether the family can be drawn as ``capability`` (:data:`CAPABILITIES`)."""
        return capability in self.capabilities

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
        """Length of the period along each axis, or None for a surface that does not repeat (a
        formula's comes from its polynomial: :meth:`raymarch.Scene.period`)."""
        return self.period_rule(values)


SURFACES: Mapping[str, Surface] = MappingProxyType(
    {
        # Its own GLSL field for the bare surface, and its nodal form (BUILTINS) for sheets and solids.
        "schwarz": Surface("schwarz", 0, ("c",), "sham Schwarz surface cos x + cos y + cos z = c", SCHWARZ_LEVELS,
                           capabilities=frozenset(("sheets", "patterns", "true-distance"))),
        "triple-cos": Surface(
            "triple-cos",
            1,
            ("s", "r", "h"),
            "triple cos surface cos kx + cos ky + cos kz = 2 + cos(s pi) - floor(s) h, k = s pi / r",
            period_rule=_triple_cos_period, capabilities=frozenset(("patterns",)), own_field=triple_cos_field,
        ),
        "lame": Surface("lame", 2, ("p", "r"), "Lame surface |x|^p + |y|^p + |z|^p = r^p", period_rule=_no_period,
                        own_field=lame_field, own_extent=lambda values: float(values["r"])),
        "mucube": Surface("mucube", 3, (), "mucube {4,6|4}: the squares between two congruent jungle gyms of cubes",
                          capabilities=frozenset(("patterns",)), own_field=mucube_field),
        **{
            name: Surface(name, NODAL_SHADER_ID, ("c",), f"{nodal.meaning}: {nodal.formula} = c", nodal.level_range,
                          capabilities=frozenset(("sheets", "true-distance") if name in _KNOWN_TRUE else ("sheets",)))
            for name, nodal in BUILTINS.items()
            if name != "schwarz"
        },
        "formula": Surface("formula", NODAL_SHADER_ID, ("c",), "a formula of your own (--formula): f = c",
                           period_rule=_no_period, capabilities=frozenset(("sheets",))),
        **{
            f"minimal-{kind}": Surface(f"minimal-{kind}", NODAL_SHADER_ID, ("c", "blend"),
                                       f"the true {title} minimal surface, a Fourier nodal form fitted to its "
                                       "Weierstrass points (--blend 0 is its sham)", (-1.0, 1.0),
                                       capabilities=frozenset(("sheets", "true-distance")))
            for kind, title in (("p", "Schwarz P"), ("d", "Schwarz D"), ("g", "gyroid"))
        },
    }
)

def surfaces_that(capability: str) -> tuple[str, ...]:
    """The surfaces that can be drawn as ``capability`` (:data:`CAPABILITIES`), in catalogue order."""
    return tuple(name for name, surface in SURFACES.items() if surface.can(capability))


#: Surfaces that may be drawn as sheets or solids, with exact curvatures: every trigonometric polynomial.
SOLID_SURFACES = surfaces_that("sheets")
#: Surfaces whose symmetry carries the {4,6} tiling, and so can wear a pattern.
TEXTURED_SURFACES = surfaces_that("patterns")
#: The shams whose true minimal surfaces raymarch knows, and the true surfaces themselves.
TRUE_DISTANCE_SURFACES = surfaces_that("true-distance")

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
