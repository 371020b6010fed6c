"""The classical nodal surfaces: Schwarz P and D, the gyroid, Neovius, I-WP, Fischer-Koch S, the
lidinoid and split P, each with its formula, levels and reference."""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from typing import Any

import numpy as np

from .errors import ParameterError
from .formula import parse
from .trigpoly import FormulaError, TrigPoly
from .values import is_real, shown, to_float

#: The shader id of every trigonometric-polynomial surface (their functions are generated).
NODAL_SHADER_ID = 4
#: What ``--color-by`` can colour hits by; 'side' is the default two colours.
COLOR_BY = ("side", "mean-curvature", "gaussian-curvature", "x", "y", "z", "true-distance")

# ----------------------------------------------------------------------------------------------
# The classical nodal surfaces


@dataclass(frozen=True)
class NodalSurface:
    """A named nodal surface ``f = level``; ``level_range`` holds levels whose set is not empty
    (strictly inside the field's minimum and maximum)."""

    name: str
    formula: str
    level_range: tuple[float, float]
    standard_level: float
    meaning: str
    reference: str

    def poly(self) -> TrigPoly:
        """The parsed field (parsed once: :func:`parsed` caches by formula)."""
        return parsed(self.formula)


_NESPER = "von Schnering & Nesper 1991, Z. Phys. B 83, 407-412 (nodal surfaces)"

# Minimum and maximum of each field over its period cell (2π along each axis), found by float64
# sampling on a 96³ grid and Newton refinement of the 200 best samples; each level range lies
# strictly inside them (by 0.8% to 2% of the span), so every level in it is a surface with
# area: at an extreme the level set is isolated points or curves (schwarz: the points 2πZ³ at 3,
# (π, π, π) + 2πZ³ at -3), where there is nothing to draw.
#   schwarz         [-3, 3]              gyroid          [-1.5, 1.5]
#   schwarz-d       [-√2, √2]            neovius         [-13, 13]    (at (π, π, π) and 0)
#   iwp             [-5, 3]              fischer-koch-s  [-√2, √2]
#   lidinoid        [-1.35, 1.15]        split-p         [-1.8, 1.81]
BUILTINS: dict[str, NodalSurface] = {
    s.name: s
    for s in (
        NodalSurface(
            "schwarz",
            "cos x + cos y + cos z",
            (-2.95, 2.95),
            0.0,
            "Schwarz's primitive (P) surface, nodal approximation; |level| < 1 keeps the P topology",
            f"Schwarz 1890, Gesammelte Mathematische Abhandlungen; {_NESPER}",
        ),
        NodalSurface(
            "gyroid",
            "sin x cos y + sin y cos z + sin z cos x",
            (-1.45, 1.45),
            0.0,
            "Schoen's gyroid, nodal approximation",
            f"Schoen 1970, NASA TN D-5541; {_NESPER}",
        ),
        NodalSurface(
            "schwarz-d",
            "sin x sin y sin z + sin x cos y cos z + cos x sin y cos z + cos x cos y sin z",
            (-1.38, 1.38),
            0.0,
            "Schwarz's diamond (D) surface, nodal approximation",
            f"Schwarz 1890, Gesammelte Mathematische Abhandlungen; {_NESPER}",
        ),
        NodalSurface(
            "neovius",
            "3(cos x + cos y + cos z) + 4 cos x cos y cos z",
            (-12.8, 12.8),
            0.0,
            "Neovius's surface (C(P)), nodal approximation",
            f"Neovius 1883, Bestimmung zweier speciellen periodischen Minimalflächen; {_NESPER}",
        ),
        NodalSurface(
            "iwp",
            "2(cos x cos y + cos y cos z + cos z cos x) - (cos 2x + cos 2y + cos 2z)",
            (-4.9, 2.9),
            0.0,
            "Schoen's I-WP surface, nodal approximation",
            f"Schoen 1970, NASA TN D-5541; {_NESPER}",
        ),
        NodalSurface(
            "fischer-koch-s",
            "cos 2x sin y cos z + cos x cos 2y sin z + sin x cos y cos 2z",
            (-1.38, 1.38),
            0.0,
            "Fischer and Koch's S surface, nodal approximation",
            f"Fischer & Koch 1989, Z. Kristallogr. 179; {_NESPER}",
        ),
        NodalSurface(
            "lidinoid",
            "0.5(sin 2x cos y sin z + sin 2y cos z sin x + sin 2z cos x sin y)"
            " - 0.5(cos 2x cos 2y + cos 2y cos 2z + cos 2z cos 2x) + 0.15",
            (-1.3, 1.1),
            0.0,
            "Lidin's lidinoid, nodal approximation",
            "Lidin & Larsson 1990, J. Chem. Soc. Faraday Trans. 86; "
            "Wohlgemuth et al. 2001, Macromolecules 34, 6083-6089; Lord & Mackay 2003, Current Science 85, 346-362",
        ),
        NodalSurface(
            "split-p",
            "1.1(sin 2x sin z cos y + sin 2y sin x cos z + sin 2z sin y cos x)"
            " - 0.2(cos 2x cos 2y + cos 2y cos 2z + cos 2z cos 2x) - 0.4(cos 2x + cos 2y + cos 2z)",
            (-1.75, 1.76),
            0.0,
            "Split P surface, nodal approximation",
            "Lord & Mackay 2003, Current Science 85, 346-362; Wohlgemuth et al. 2001, Macromolecules 34, 6083-6089",
        ),
    )
}


@lru_cache(maxsize=64)
def parsed(formula: str) -> TrigPoly:
    """``formula`` parsed (cached: scenes are rebuilt often, formulas rarely change)."""
    return parse(formula)


def common_period(poly: TrigPoly) -> float:
    """One length that is a period along every axis: the least common multiple of the axes'
    periods (each 2π/q for a rational q, so the multiple is 2π over the gcd of the q's)."""
    periods = poly.period()
    quotients = [Fraction(2.0 * math.pi / value).limit_denominator(10**6) for value in periods]
    numerator = math.gcd(*(q.numerator for q in quotients))
    denominator = math.lcm(*(q.denominator for q in quotients))
    return 2.0 * math.pi * denominator / numerator


#: --color-by values that need the field's Hessian (the cosine family and polynomials have it).
CURVATURE_COLORS = ("mean-curvature", "gaussian-curvature")


def check_nodal(scene: Any) -> None:
    """Refuse, with one ParameterError, what a scene's sheet, solid, formula or colouring cannot be."""
    if scene.surface == "formula":
        if not isinstance(scene.formula, str):
            raise ParameterError("formula", "the formula surface needs --formula EXPR (e.g. 'sin x cos y + cos z')")
        try:
            parsed(scene.formula).period()  # a formula must repeat along all three axes
        except FormulaError as error:
            raise ParameterError("formula", str(error)) from None
    elif scene.formula is not None:
        raise ParameterError("formula", f"a formula is drawn with --surface formula, not {scene.surface}")
    if scene.color_range is not None:
        low_high = scene.color_range
        if (not isinstance(low_high, (tuple, list)) or len(low_high) != 2 or not all(is_real(v) for v in low_high)
                or not all(math.isfinite(to_float(v)) for v in low_high) or not to_float(low_high[0]) < to_float(low_high[1])):
            raise ParameterError("color-range", f"{shown(low_high)} is not LOW,HIGH with LOW < HIGH")
        object.__setattr__(scene, "color_range", (to_float(low_high[0]), to_float(low_high[1])))


def formula_reach(formula: Any) -> tuple[float, float] | None:
    """The values a formula's field can take, (constant − Σ|a|, constant + Σ|a|)
    (:meth:`TrigPoly.value_range`): the range of levels whose level set may not be empty; None
    for anything that is not a formula that parses."""
    if not isinstance(formula, str):
        return None
    try:
        return parsed(formula).value_range()
    except FormulaError:
        return None


def check_tiling(scene: Any) -> None:
    """Refuse a pattern where the symmetry fold does not draw the {4,6} tiling: the triple cos
    surface only at s = 1 with 0 < h < 2, the sham Schwarz surface only for |c| < 1."""
    if scene.surface == "triple-cos" and not (scene.s == 1.0 and 0.0 < scene.h < 2.0):
        raise ParameterError("texture", f"the triple cos surface carries the {{4,6}} tiling only at s = 1 with 0 < h < 2 "
                                        f"(here s = {scene.s:g}, h = {scene.h:g})")
    if scene.surface == "schwarz" and not abs(scene.c) < 1.0:
        raise ParameterError("texture", f"the sham Schwarz surface carries the {{4,6}} tiling only for |c| < 1 "
                                        f"(here c = {scene.c:g})")
    if scene.capped:
        raise ParameterError("texture", "patterns are drawn on bare surfaces, not on sheets or solids")


def surface_points(poly: TrigPoly, level: float, half_size: float, count: int = 4000, seed: int = 0) -> np.ndarray:
    """Points of ``poly = level`` in the box [-half_size, half_size]^3: random points moved onto
    the surface by Newton's method along the gradient (float64), those that converged."""
    rng = np.random.default_rng(seed)
    p = rng.uniform(-half_size, half_size, (count, 3))
    for _ in range(12):
        g = poly.gradient(p)
        p = p - ((poly.value(p) - level) / np.maximum(np.sum(g * g, axis=-1), 1e-12))[:, None] * g
    keep = (np.abs(poly.value(p) - level) < 1e-9) & np.all(np.abs(p) <= half_size, axis=-1)
    return p[keep]


def curvatures(poly: TrigPoly, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and Gaussian curvature of the level sets of ``poly`` through ``points`` (docs/math.md §5)."""
    g = poly.gradient(points)
    h = poly.hessian(points)
    g2 = np.sum(g * g, axis=-1)
    mean = (g2 * np.trace(h, axis1=-2, axis2=-1) - np.einsum("ni,nij,nj->n", g, h, g)) / (2.0 * g2 ** 1.5)
    cofactor = np.empty_like(h)
    for i in range(3):
        for j in range(3):
            rows, cols = [r for r in range(3) if r != j], [c for c in range(3) if c != i]
            cofactor[:, i, j] = (-1) ** (i + j) * np.linalg.det(h[:, rows][:, :, cols])
    gaussian = np.einsum("ni,nij,nj->n", g, cofactor, g) / g2 ** 2
    return mean, gaussian
