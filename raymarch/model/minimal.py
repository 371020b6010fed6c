"""The true Schwarz P, D and gyroid as trigonometric polynomials, beside their nodal shams.

The nodal forms of :data:`raymarch.model.nodal.BUILTINS` (``schwarz`` = cos x + cos y + cos z,
``schwarz-d``, ``gyroid``) are approximations. The true triply periodic minimal surfaces
(Weierstrass–Enneper, docs/minimal.md §1) were fitted by ``scripts/fit_minimal.py`` as nodal
surfaces of Fourier series (Mackay's method): each is the zero set of a trigonometric polynomial
in the same 2π cell, orientation and symmetry as its sham, stored in ``data/minimal_{p,d,g}.json``
and loaded here. Because they are :class:`~raymarch.model.trigpoly.TrigPoly` fields, the
existing engine traces them with the exact safe steps of §5. docs/minimal.md has the method and
the numbers.

- :data:`MINIMAL` maps ``"minimal-p"``, ``"minimal-d"``, ``"minimal-g"`` to
  :class:`MinimalSurface` records (``.poly``, ``.sham``, ``.fit``, ``.area_per_cell``, the exact
  points ``.points`` and ``.boundary``);
- :func:`blend` gives (1 − b)·sham + b·true, both scaled to unit mean gradient on the surface;
- :func:`sham_table` measures how far each sham is from the truth, every number with an error
  bar (area-weighted quadrature over the exact surface, :mod:`raymarch.model.weierstrass`).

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
from .measures import closest_point, level_set_area, mean_curvature, projected_tangents
from .nodal import BUILTINS
from .trigpoly import MAX_TERMS, Term, TrigPoly
from .weierstrass import Piece

__all__ = [
    "KNOWN_AREA",
    "MINIMAL",
    "PERIOD",
    "FitStats",
    "MinimalSurface",
    "ShamTable",
    "blend",
    "closest_point",
    "level_set_area",
    "load",
    "mean_curvature",
    "plus_minus",
    "sham_table",
    "signed_distance",
    "volume_fraction",
]

#: The period of every field here (the edge of the cell).
PERIOD = 2.0 * math.pi
#: Area per cubic cell of edge 1 of the exact surfaces (P: the cell of cos x + cos y + cos z;
#: D: the Fd-3m conventional cell that is the period of ``schwarz-d``; G: the Ia-3d cell).
KNOWN_AREA = {"minimal-p": 2.345103, "minimal-d": 3.837785, "minimal-g": 3.091444}
#: Triangles of the Gauss map per 2π cell (it covers the sphere 2, 8 and 4 times, 48 each).
TRIANGLES_PER_CELL = {"minimal-p": 96, "minimal-d": 384, "minimal-g": 192}
#: The two tensor Gauss–Legendre orders of :func:`sham_table`; their difference is a mean's error.
QUADRATURE = (32, 48)
#: The least relative error of every number of :func:`sham_table` (roundoff, iteration tolerances).
FLOOR = 1e-10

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
    def piece(self) -> Piece:
        """The fundamental piece as exact Weierstrass–Enneper points (two triangles for the gyroid)."""
        return Piece.from_placement(self.theta_degrees, self.placement, TRIANGLES_PER_CELL[self.name],
                                    self.name == "minimal-g")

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


def _round_up(error: float) -> tuple[int, int]:
    """``error`` rounded up to one significant digit, as (digit, decimal place)."""
    place = math.floor(math.log10(error))
    lead = math.ceil(round(error / 10.0**place, 9))
    return (1, place + 1) if lead == 10 else (lead, place)


def plus_minus(value: float, error: float, digits: int = 8) -> str:
    """``value ± error``: the error rounded up to one digit, the value rounded at that digit (at most
    ``digits`` significant digits; the error shown is then at least half a unit of the last digit
    shown). A zero error (an exact value) reads ``value ± 0``."""
    if error == 0:
        return f"{value:g} ± 0"
    lead, place = _round_up(abs(error))
    top = math.floor(math.log10(abs(value))) if value else place
    last = max(place, top - digits + 1)
    if last > place:
        lead, place = _round_up(max(abs(error), 0.5 * 10.0**last))
        last = max(place, top - digits + 1)
    shown = f"{lead}e{place:+03d}" if place < -2 or place > 3 else f"{lead * 10.0**place:g}"
    if -1 <= top < 4:
        return f"{value:.{max(-last, 0)}f} ± {shown}"
    return f"{value:.{max(top - last, 0)}e} ± {shown}"


@dataclass(frozen=True)
class ShamTable:
    """How far a nodal sham is from the true surface, every number with its error bar (``*_error``).

    Lengths absolute (2π cell) unless ``_period`` (divided by 2π). ``*_distance``: Euclidean
    distance from the exact points of the true surface to the sham's surface, the mean over the true
    surface's area and the maximum over it; ``signed_range`` the least and greatest signed distance
    (positive on the side the sham's gradient points to) over the fundamental piece (its images
    under side-swapping symmetries have the opposite sign); ``true_fit_*`` the same for the stored
    true field; ``max_at`` the exact point farthest from the sham (within ``max_at_error``) and
    ``max_foot`` its nearest point on the sham. Areas per cubic cell of edge 1; mean curvatures
    absolute (1/length in the 2π cell) and ``*_period`` (×2π, cell of edge 1). Volume fractions
    are exactly 1/2 by symmetry (``volume_fraction_error`` is 0).
    """

    name: str
    sham: str
    max_distance: float
    max_distance_error: float
    mean_distance: float
    mean_distance_error: float
    signed_range: tuple[float, float]
    max_at: tuple[float, float, float]
    max_at_error: float
    max_foot: tuple[float, float, float]
    true_fit_max_distance_period: float
    true_fit_max_distance_period_error: float
    true_fit_mean_distance_period: float
    true_fit_mean_distance_period_error: float
    area_true: float
    area_true_error: float
    area_sham: float
    area_sham_error: float
    area_true_grid: float
    area_method: str
    volume_fraction_true: float
    volume_fraction_sham: float
    max_mean_curvature_sham: float
    max_mean_curvature_sham_error: float
    max_mean_curvature_true: float
    max_mean_curvature_true_error: float
    volume_fraction_error: float = 0.0

    @property
    def max_distance_period(self) -> float:
        """``max_distance`` / 2π."""
        return self.max_distance / PERIOD

    @property
    def mean_distance_period(self) -> float:
        """``mean_distance`` / 2π."""
        return self.mean_distance / PERIOD

    @property
    def max_mean_curvature_sham_period(self) -> float:
        """``max_mean_curvature_sham`` × 2π (cell of edge 1)."""
        return self.max_mean_curvature_sham * PERIOD

    @property
    def max_mean_curvature_true_period(self) -> float:
        """``max_mean_curvature_true`` × 2π (cell of edge 1)."""
        return self.max_mean_curvature_true * PERIOD

    def rows(self) -> list[tuple[str, str, str]]:
        """(quantity, sham, true) rows for a table, each value ``v ± e``."""
        pm = plus_minus
        return [
            ("max distance to the exact points (period units)", pm(self.max_distance_period, self.max_distance_error / PERIOD),
             pm(self.true_fit_max_distance_period, self.true_fit_max_distance_period_error)),
            ("mean distance (period units)", pm(self.mean_distance_period, self.mean_distance_error / PERIOD),
             pm(self.true_fit_mean_distance_period, self.true_fit_mean_distance_period_error)),
            ("area per unit cell", pm(self.area_sham, self.area_sham_error), pm(self.area_true, self.area_true_error)),
            ("volume fraction f > 0", pm(self.volume_fraction_sham, self.volume_fraction_error),
             pm(self.volume_fraction_true, self.volume_fraction_error)),
            ("max |H| (cell edge 1)", pm(self.max_mean_curvature_sham_period, self.max_mean_curvature_sham_error * PERIOD),
             pm(self.max_mean_curvature_true_period, self.max_mean_curvature_true_error * PERIOD)),
        ]

    def notes(self) -> list[str]:
        """What the table's error bars are and how the areas were found (one line each)."""
        n1, n2 = QUADRATURE
        return [
            "distances: Euclidean, from exact (Weierstrass–Enneper) points of the true surface to the sham (sham) or to "
            "the stored Fourier field of the true surface (true: the fit's error); |H| likewise of the sham and that field",
            f"means and areas: tensor Gauss–Legendre in area over the exact fundamental piece, {n2}² nodes a triangle; "
            f"± is the difference from {n1}² nodes",
            "maxima: reached at exact points, found from 17² and 33² grids refined by compass searches; ± is the two "
            "searches' difference",
            f"areas: {self.area_method}",
            "volume fractions: exactly 1/2, a side-swapping symmetry maps f to -f (the midpoint rule gives 1/2 too)",
            f"every ± is at least {FLOOR:.0e} of its value (roundoff and iteration tolerances)",
        ]


def _piece_sums(s: MinimalSurface, n: int) -> tuple[float, float, float, float]:
    """Mean distance of the exact points to the sham and to the true field, and the areas of the true
    and the sham surface per unit cell, from n × n nodes a triangle."""
    nodes = s.piece.nodes(n)
    sham = s.sham_poly()
    d, feet = closest_point(sham, nodes.points)
    d_true, _ = closest_point(s.poly, nodes.points)
    # the sham's piece is the nearest-point image of the true piece (the map commutes with the group)
    qw, qv = (projected_tangents(sham, nodes.points, feet, t) for t in (nodes.along_w, nodes.along_v))
    stretch = np.linalg.norm(np.cross(qw, qv), axis=-1) / np.linalg.norm(np.cross(nodes.along_w, nodes.along_v), axis=-1)
    w = nodes.weights
    total = float(np.sum(w))
    return (float(np.sum(np.abs(d) * w)) / total, float(np.sum(np.abs(d_true) * w)) / total,
            s.piece.area_per_cell(w), s.piece.area_per_cell(w * stretch))


def _error(a: float, b: float) -> float:
    return abs(a - b) + FLOOR * abs(b)


@functools.lru_cache(maxsize=None)
def sham_table(name: str, check_area: bool = False) -> ShamTable:
    """Measure the sham of ``name`` against the true surface, with error bars (about a second).

    Means and areas: tensor Gauss–Legendre quadrature in area over the exact fundamental piece
    (:meth:`Piece.nodes <raymarch.model.weierstrass.Piece.nodes>`) at the two orders of
    :data:`QUADRATURE`; the finer is the value, the difference (plus :data:`FLOOR`) the error.
    Distances are Euclidean (:func:`~raymarch.model.measures.closest_point`). The true area is the
    data's exact value, checked by the same quadrature; the sham's is the area of the nearest-point
    image of the true piece. Maxima: :meth:`Piece.maximize <raymarch.model.weierstrass.Piece.maximize>`
    of the distances and of |H| (the sham's at the feet on the sham, the true field's at the exact
    points). Volume fractions: :func:`volume_fraction` of both fields (exactly 1/2 by symmetry).
    ``area_true_grid`` is the grid estimate :func:`level_set_area` on the true field, a check of that
    method, computed only with ``check_area`` (else NaN: it takes a few seconds).
    """
    s = _surface(name)
    sham = s.sham_poly()
    coarse, fine = (_piece_sums(s, n) for n in QUADRATURE)
    piece = s.piece
    upper = piece.maximize(lambda p: closest_point(sham, p)[0])
    lower = piece.maximize(lambda p: -closest_point(sham, p)[0])
    far = max(upper, lower, key=lambda m: m.value)
    far_at = far.point
    foot = closest_point(sham, far_at[None])[1][0]
    true_far = piece.maximize(lambda p: np.abs(closest_point(s.poly, p)[0]))
    h_sham = piece.maximize(lambda p: np.abs(mean_curvature(sham, closest_point(sham, p)[1])))
    h_true = piece.maximize(lambda p: np.abs(mean_curvature(s.poly, p)))
    area_true_error = max(_error(fine[2], coarse[2]), abs(fine[2] - s.area_per_cell) + FLOOR * s.area_per_cell)
    return ShamTable(
        name=name,
        sham=s.sham,
        max_distance=far.value,
        max_distance_error=far.error,
        mean_distance=fine[0],
        mean_distance_error=_error(fine[0], coarse[0]),
        signed_range=(-lower.value, upper.value),
        max_at=tuple(float(c) for c in far_at),  # type: ignore[arg-type]
        max_at_error=far.point_error,
        max_foot=tuple(float(c) for c in foot),  # type: ignore[arg-type]
        true_fit_max_distance_period=true_far.value / PERIOD,
        true_fit_max_distance_period_error=true_far.error / PERIOD,
        true_fit_mean_distance_period=fine[1] / PERIOD,
        true_fit_mean_distance_period_error=_error(fine[1], coarse[1]) / PERIOD,
        area_true=s.area_per_cell,
        area_true_error=area_true_error,
        area_sham=fine[3],
        area_sham_error=_error(fine[3], coarse[3]),
        area_true_grid=level_set_area(s.poly, s.gradient_scale) if check_area else math.nan,
        area_method=(
            "the true surface's is exact (the Weierstrass piece's area × pieces per cell); the sham's is the area of "
            "the nearest-point image of the true piece on the sham"
        ),
        volume_fraction_true=volume_fraction(s.poly, 24),
        volume_fraction_sham=volume_fraction(sham, 24),
        max_mean_curvature_sham=h_sham.value,
        max_mean_curvature_sham_error=h_sham.error,
        max_mean_curvature_true=h_true.value,
        max_mean_curvature_true_error=h_true.error,
    )
