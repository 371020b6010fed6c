"""The true Schwarz P, D and gyroid as trigonometric polynomials, beside their nodal shams.

The nodal forms of :data:`raymarch.model.nodal.BUILTINS` (``schwarz`` = cos x + cos y + cos z,
``schwarz-d``, ``gyroid``) are approximations. The true triply periodic minimal surfaces
(Weierstrass–Enneper, docs/math.md §6) were fitted by ``scripts/fit_minimal.py`` as nodal
surfaces of Fourier series (Mackay's method): each is the zero set of a trigonometric polynomial
in the same 2π cell, orientation and symmetry as its sham, stored in ``data/minimal_{p,d,g}.json``
and loaded here. Because they are :class:`~raymarch.model.trigpoly.TrigPoly` fields, the
existing engine traces them with the exact safe steps of §5. docs/minimal.md has the method and
the numbers.

- :data:`MINIMAL` maps ``"minimal-p"``, ``"minimal-d"``, ``"minimal-g"`` to
  :class:`MinimalSurface` records (``.poly``, ``.sham``, ``.fit``, ``.area_per_cell``, the exact
  points ``.points`` and ``.boundary``);
- :func:`blend` gives (1 − b)·sham + b·true, both scaled to unit mean gradient on the surface;
- :func:`sham_table` measures how far each sham is from the truth.

Only numpy and the standard library are used. Lengths are in the units of the 2π cell
("absolute") or divided by 2π ("period units", the cell scaled to edge 1); areas are per cubic
cell of edge 1, i.e. area in [0, 2π]³ divided by (2π)².
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from importlib import resources
from typing import Any

import numpy as np

from .errors import ParameterError
from .measures import level_set_area, mean_curvature
from .nodal import BUILTINS
from .trigpoly import MAX_TERMS, Term, TrigPoly

__all__ = [
    "KNOWN_AREA",
    "MINIMAL",
    "PERIOD",
    "FitStats",
    "MinimalSurface",
    "ShamTable",
    "blend",
    "level_set_area",
    "load",
    "mean_curvature",
    "sham_table",
    "signed_distance",
    "volume_fraction",
]

#: The period of every field here (the edge of the cell).
PERIOD = 2.0 * math.pi
#: Area per cubic cell of edge 1 of the exact surfaces (P: the cell of cos x + cos y + cos z;
#: D: the Fd-3m conventional cell that is the period of ``schwarz-d``; G: the Ia-3d cell).
KNOWN_AREA = {"minimal-p": 2.345103, "minimal-d": 3.837785, "minimal-g": 3.091444}

_FILES = {"minimal-p": "minimal_p.json", "minimal-d": "minimal_d.json", "minimal-g": "minimal_g.json"}
_SHAMS = {"minimal-p": "schwarz", "minimal-d": "schwarz-d", "minimal-g": "gyroid"}
_KEYS = {
    "name",
    "sham",
    "theta_degrees",
    "trigpoly",
    "fit",
    "area_per_cell",
    "surface_points",
    "boundary_points",
    "placement",
    "source",
}
_FIT_KEYS = {"mean_distance", "max_distance", "points", "terms"}


@dataclass(frozen=True)
class FitStats:
    """How closely the stored field's zero set follows the exact points, in period units.

    ``mean_distance`` and ``max_distance`` are over the fit script's validation points (area-
    uniform over the fundamental piece, plus its edges and corners), measured by Newton steps along
    ∇f; ``points`` is how many points the least squares used and ``terms`` the field's terms.
    """

    mean_distance: float
    max_distance: float
    points: int
    terms: int
    extra: dict[str, Any]


@dataclass(frozen=True, eq=False)
class MinimalSurface:
    """One true minimal surface: the fitted field and what it was fitted to.

    ``points`` are exact Weierstrass–Enneper points spread uniformly in area over the fundamental
    piece (the symmetry group maps it onto the whole surface, so averages over it are averages
    over the surface); ``boundary`` are exact points on the piece's edges and corners. Records
    compare by identity (they hold arrays).
    """

    name: str
    sham: str
    theta_degrees: float
    poly: TrigPoly
    fit: FitStats
    area_per_cell: float
    points: np.ndarray
    boundary: np.ndarray
    placement: dict[str, Any]
    source: str

    def sham_poly(self) -> TrigPoly:
        """The nodal approximation's field (``BUILTINS[self.sham]``)."""
        return BUILTINS[self.sham].poly()

    def all_points(self) -> np.ndarray:
        """``points`` and ``boundary`` together (for maxima; use ``points`` alone for means)."""
        return np.concatenate([self.points, self.boundary])

    @functools.cached_property
    def gradient_scale(self) -> float:
        """Mean |∇f| of the true field on the exact points (≈ 1 by the fit's normalisation)."""
        return float(np.mean(np.linalg.norm(self.poly.gradient(self.points), axis=1)))

    @functools.cached_property
    def sham_gradient_scale(self) -> float:
        """Mean |∇f| of the sham's field on the exact points."""
        return float(np.mean(np.linalg.norm(self.sham_poly().gradient(self.points), axis=1)))


def _number(value: Any, what: str, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{what} must be a finite number, not {value!r:.40}")
    if positive and value <= 0:
        raise ValueError(f"{what} must be positive, not {value}")
    return float(value)


def _points(value: Any, what: str) -> np.ndarray:
    if not isinstance(value, list) or not value:
        raise ValueError(f"{what} must be a non-empty list of [x, y, z]")
    for q in value:
        if not isinstance(q, list) or len(q) != 3:
            raise ValueError(f"{what} must be a list of [x, y, z]")
        for c in q:
            _number(c, what)
    return np.array(value, dtype=np.float64)


def load(data: dict[str, Any] | str) -> MinimalSurface:
    """A :class:`MinimalSurface` from the parsed JSON object (or its text), validating strictly.

    Any problem is a ``ValueError`` (the field's own problems a
    :class:`~raymarch.model.trigpoly.FormulaError`, which is one).
    """
    if isinstance(data, str):
        data = json.loads(data)
    if not isinstance(data, dict):
        raise ValueError("a minimal surface file holds one JSON object")
    missing = _KEYS - set(data)
    extra = set(data) - _KEYS
    if missing or extra:
        raise ValueError(f"minimal surface keys: missing {sorted(missing)}, unknown {sorted(extra)}")
    name = data["name"]
    if name not in _SHAMS:
        raise ValueError(f"unknown minimal surface {name!r}; known: {sorted(_SHAMS)}")
    if data["sham"] != _SHAMS[name]:
        raise ValueError(f"{name}: the sham must be {_SHAMS[name]!r}, not {data['sham']!r}")
    poly = TrigPoly.from_dict(data["trigpoly"])
    if len(poly) > MAX_TERMS:
        raise ValueError(f"{name}: {len(poly)} terms; the limit is {MAX_TERMS}")
    for t in poly.terms:
        if any(c.denominator != 1 for c in t.frequency):
            raise ValueError(f"{name}: frequencies must be integers")
    fit = data["fit"]
    if not isinstance(fit, dict) or not _FIT_KEYS <= set(fit):
        raise ValueError(f"{name}: 'fit' needs the keys {sorted(_FIT_KEYS)}")
    stats = FitStats(
        _number(fit["mean_distance"], "fit.mean_distance"),
        _number(fit["max_distance"], "fit.max_distance"),
        int(_number(fit["points"], "fit.points", True)),
        int(_number(fit["terms"], "fit.terms", True)),
        {k: v for k, v in fit.items() if k not in _FIT_KEYS},
    )
    if stats.terms != len(poly):
        raise ValueError(f"{name}: fit.terms is {stats.terms} but the field has {len(poly)} terms")
    if not (0 <= stats.mean_distance <= stats.max_distance):
        raise ValueError(f"{name}: the fit's distances are inconsistent")
    theta = _number(data["theta_degrees"], "theta_degrees")
    if not 0 <= theta <= 90:
        raise ValueError(f"{name}: theta_degrees must lie in [0, 90]")
    placement = data["placement"]
    if not isinstance(placement, dict):
        raise ValueError(f"{name}: 'placement' must be an object")
    if not isinstance(data["source"], str):
        raise ValueError(f"{name}: 'source' must be a string")
    return MinimalSurface(
        name,
        data["sham"],
        theta,
        poly,
        stats,
        _number(data["area_per_cell"], "area_per_cell", True),
        _points(data["surface_points"], "surface_points"),
        _points(data["boundary_points"], "boundary_points"),
        placement,
        data["source"],
    )


def _load_builtin(name: str) -> MinimalSurface:
    text = resources.files(__package__).joinpath("data", _FILES[name]).read_text(encoding="utf-8")
    surface = load(text)
    if surface.name != name:
        raise ValueError(f"{_FILES[name]} holds {surface.name!r}, not {name!r}")
    return surface


#: The three true surfaces, by name.
MINIMAL: dict[str, MinimalSurface] = {name: _load_builtin(name) for name in _FILES}


def _surface(name: str) -> MinimalSurface:
    try:
        return MINIMAL[name]
    except KeyError:
        raise ParameterError("minimal", f"unknown surface {name!r}; choose from {', '.join(MINIMAL)}") from None


# ----------------------------------------------------------------------------------------------
# Blending


def blend_weights(name: str, b: float) -> tuple[float, float]:
    """The factors of the sham's field and of the true field in :func:`blend` at ``b``."""
    s = _surface(name)
    if isinstance(b, bool) or not isinstance(b, (int, float)) or not math.isfinite(b) or not 0.0 <= b <= 1.0:
        raise ParameterError("blend", f"must be a number in [0, 1], not {b!r}")
    return (1.0 - float(b)) / s.sham_gradient_scale, float(b) / s.gradient_scale


def blend(name: str, b: float) -> TrigPoly:
    """The field (1 − b)·sham/ḡ_sham + b·true/ḡ_true for b in [0, 1].

    ḡ is each field's mean |∇f| on the exact points, so both have unit mean gradient on the
    surface and their values are comparable (≈ signed distances). b = 0 has exactly the sham's
    zero set, b = 1 the true surface's; in between the surface moves from one to the other.
    A b outside [0, 1] (or not a number) is a :class:`~raymarch.model.errors.ParameterError`
    (a ``ValueError``).
    """
    s = _surface(name)
    a_sham, a_true = blend_weights(name, b)
    terms = [Term(t.amplitude * a_sham, t.frequency, t.phase) for t in s.sham_poly().terms]
    terms += [Term(t.amplitude * a_true, t.frequency, t.phase) for t in s.poly.terms]
    return TrigPoly(tuple(terms), s.sham_poly().constant * a_sham + s.poly.constant * a_true)


# ----------------------------------------------------------------------------------------------
# Measures


def signed_distance(poly: TrigPoly, points: np.ndarray, steps: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance from ``points`` to the zero set of ``poly`` and the nearest points on it.

    Newton steps along the gradient, q ← q − f(q)∇f(q)/|∇f(q)|² (the first step is |f|/|∇f|);
    the sign is that of f at the point (positive on the side ∇f points to). Accurate when the
    points are close to the surface compared with its radii of curvature.
    """
    p = np.asarray(points, dtype=np.float64)
    q = p.copy()
    for _ in range(steps):
        g = poly.gradient(q)
        q = q - (poly.value(q) / np.sum(g * g, axis=-1))[..., None] * g
    return np.sign(poly.value(p)) * np.linalg.norm(q - p, axis=-1), q


def volume_fraction(poly: TrigPoly, n: int = 48) -> float:
    """The fraction of the cell where f > 0: the midpoint rule on an n³ grid.

    Grid points where |f| is within roundoff of 0 (1e-12 of the largest amplitude; there are
    exact zeros such as cos θ + cos(θ + 2π/3) + cos(θ − 2π/3) on the grid) count half.

    For P, D and G, nodal or true, a side-swapping symmetry (an inversion or a translation
    that maps f to −f) makes it exactly 1/2, and for even n the grid of cell midpoints is mapped
    onto itself by those symmetries, so the estimate is then 1/2 too.
    """
    g = (np.arange(n) + 0.5) * PERIOD / n
    x, y = np.meshgrid(g, g, indexing="ij")
    tol = 1e-12 * max(t.amplitude for t in poly.terms)
    count = 0.0
    for z in g:
        v = poly.value(np.stack([x.ravel(), y.ravel(), np.full(n * n, z)], -1))
        count += float(np.sum(v > tol)) + 0.5 * float(np.sum(np.abs(v) <= tol))
    return count / n**3


@dataclass(frozen=True)
class ShamTable:
    """How far a nodal sham is from the true surface. Lengths absolute (2π cell) unless ``_period``.

    ``*_distance``: distance from the sham's surface to the exact points; ``signed_range`` the
    least and greatest signed distance (positive on the side the sham's gradient points to) over
    the fundamental piece (its images under side-swapping symmetries have the opposite sign);
    ``true_fit_*`` the same for the stored true field; ``max_at`` the exact point farthest from the sham and
    ``max_foot`` its nearest point on the sham. Areas per cubic cell of edge 1; mean curvatures
    absolute (1/length in the 2π cell) and ``*_period`` (×2π, cell of edge 1).
    """

    name: str
    sham: str
    max_distance: float
    mean_distance: float
    max_distance_period: float
    mean_distance_period: float
    signed_range: tuple[float, float]
    max_at: tuple[float, float, float]
    max_foot: tuple[float, float, float]
    true_fit_max_distance_period: float
    true_fit_mean_distance_period: float
    area_true: float
    area_sham: float
    area_true_grid: float
    area_method: str
    volume_fraction_true: float
    volume_fraction_sham: float
    max_mean_curvature_sham: float
    max_mean_curvature_sham_period: float
    max_mean_curvature_true: float
    max_mean_curvature_true_period: float

    def rows(self) -> list[tuple[str, str, str]]:
        """(quantity, sham, true) rows for a table."""
        return [
            (
                "max distance to the exact points (period units)",
                f"{self.max_distance_period:.2e}",
                f"{self.true_fit_max_distance_period:.1e}",
            ),
            ("mean distance (period units)", f"{self.mean_distance_period:.2e}", f"{self.true_fit_mean_distance_period:.1e}"),
            ("area per unit cell", f"{self.area_sham:.5f}", f"{self.area_true:.6f}"),
            ("volume fraction f > 0", f"{self.volume_fraction_sham:.4f}", f"{self.volume_fraction_true:.4f}"),
            ("max |H| (cell edge 1)", f"{self.max_mean_curvature_sham_period:.3f}", f"{self.max_mean_curvature_true_period:.1e}"),
        ]


@functools.lru_cache(maxsize=None)
def sham_table(name: str, check_area: bool = False) -> ShamTable:
    """Measure the sham of ``name`` against the true surface (about a second).

    Distances: :func:`signed_distance` from each exact point (``points`` and ``boundary``) to the
    sham's zero set; the mean is over the area-uniform ``points`` only. Area: the exact value from
    the data for the true surface; for the sham :func:`level_set_area` (the same estimate applied
    to the true field is ``area_true_grid``, a check of the method, computed only with
    ``check_area``, else NaN: it takes a few seconds). Volume fractions:
    :func:`volume_fraction` of both fields. Mean curvature: the sham's at the feet of the exact
    points on the sham (they cover its fundamental piece), the true field's at the exact points.
    """
    s = _surface(name)
    sham = s.sham_poly()
    pts = s.all_points()
    d, feet = signed_distance(sham, pts)
    d_mean = float(np.mean(np.abs(d[: len(s.points)])))
    i = int(np.argmax(np.abs(d)))
    true_d, _ = signed_distance(s.poly, pts)
    h_sham = float(np.max(np.abs(mean_curvature(sham, feet))))
    h_true = float(np.max(np.abs(mean_curvature(s.poly, pts))))
    return ShamTable(
        name=name,
        sham=s.sham,
        max_distance=float(np.abs(d[i])),
        mean_distance=d_mean,
        max_distance_period=float(np.abs(d[i])) / PERIOD,
        mean_distance_period=d_mean / PERIOD,
        signed_range=(float(d.min()), float(d.max())),
        max_at=tuple(float(c) for c in pts[i]),  # type: ignore[arg-type]
        max_foot=tuple(float(c) for c in feet[i]),  # type: ignore[arg-type]
        true_fit_max_distance_period=float(np.max(np.abs(true_d))) / PERIOD,
        true_fit_mean_distance_period=float(np.mean(np.abs(true_d[: len(s.points)]))) / PERIOD,
        area_true=s.area_per_cell,
        area_sham=level_set_area(sham, s.sham_gradient_scale),
        area_true_grid=level_set_area(s.poly, s.gradient_scale) if check_area else math.nan,
        area_method=(
            "true: exact (Weierstrass patch area × patches per cell); sham: ∫δ_ε(f)|∇f| dV on a 96³ periodic grid, "
            "extrapolated to ε → 0 (about ±2e-5)"
        ),
        volume_fraction_true=volume_fraction(s.poly),
        volume_fraction_sham=volume_fraction(sham),
        max_mean_curvature_sham=h_sham,
        max_mean_curvature_sham_period=h_sham * PERIOD,
        max_mean_curvature_true=h_true,
        max_mean_curvature_true_period=h_true * PERIOD,
    )
