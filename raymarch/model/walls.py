"""Sheets of a given perpendicular wall, graded sheets, and density targets: the float64 fields
``raymarch export-mesh --wall/--wall-grade/--thickness-grade/--density`` meshes.

**Walls.** A level offset |f − c| < T is a wall of about 2T/|∇f|, which varies over the surface
(docs/printing.md). The distance-normalised field d₁ = (f − c)/|∇f| is the signed distance to
S = {f = c} to first order; along the normal line x = y + s n(y) from a point y of S,

    f(x) − c = s G + s² K/2 + O(s³),   |∇f(x)| = G + s K + O(s²)   (G = |∇f(y)|, K = nᵀ H n),

so d₁ = s − s² K/(2G) + O(s³), and the corrected

    d = d₁ + d₁² K/(2|∇f|)   (K = nᵀ H(x) n, n = ∇f(x)/|∇f(x)|, H the Hessian of f)

is s + O(s³): the distance along the normal to third order. The sheet of wall w is |d| < w/2,
so its two faces lie w/2 on either side of S (to O(w³)): w apart perpendicularly. Its drawn
field is g = w(x)/2 − min(|d|, cap), with ∇g exact (third derivatives of the trigonometric
polynomial); far from S (|d| ≥ 3/4 of the largest wall, outside the sheet) g is a negative constant, so the
critical points of f, where d is unbounded, never reach the mesh. ``--density`` with the first
order alone (``order=1``) is kept for comparison.

**Grading.** w(x) (or the level offset T(x) of ``--thickness-grade``) goes linearly along one
axis from its value at the box's low face to its value at the high face.

**Density.** The volume fraction of {g > 0} in the box from a midpoint quadrature in float64
(each cell counts clip(1/2 + g/(|∇g| h), 0, 1)), monotone in the thickness, the wall or the level,
is solved by bisection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .errors import UsageError
from .fields import DrawnField
from .trigpoly import TrigPoly

__all__ = ["AXES", "Design", "Derivatives", "box_axes", "derivatives", "design_field", "sample_grid", "volume_fraction",
           "solve_density", "DENSITY_POINTS"]

AXES = "xyz"
#: Points per side of the quadrature the density is solved on.
DENSITY_POINTS = 96
_SLAB = 1 << 16  # points evaluated at a time
#: The second-order factor 1 + d₁K/(2|∇f|) is kept within 1 ± this (far from S, where the expansion
#: fails, it would not be a distance; clipped, d stays continuous and within 25 % of d₁).
_CORRECTION = 0.25
#: Most Newton steps of the closest point from the feet of the third-order estimate (quadratic
#: convergence from an error of O(d³): three or four reach float64 for the walls of a sheet; a
#: point still moving after these is not taken as converged), and the move that ends them.
NEWTON_STEPS = 8
_CONVERGED = 1e-7
#: Steps of the gradient flow's foot where Newton's method finds no closest point.
_FOOT_STEPS = 12

Derivatives = Callable[[np.ndarray, int], tuple[np.ndarray, ...]]


def derivatives(poly: TrigPoly) -> Derivatives:
    """``evaluate(points, order)``: f and ∇f of ``poly`` at points (P, 3) in float64; with order ≥ 2
    also the Hessian H (P, 3, 3) and the weights a_t sin θ_t (P, terms) of the third derivative
    ∂³f = Σ_t a_t sin θ_t ω_t ⊗ ω_t ⊗ ω_t."""
    w = np.array([[float(c) for c in t.frequency] for t in poly.terms], dtype=np.float64).reshape(-1, 3)
    a = np.array([t.amplitude for t in poly.terms], dtype=np.float64)
    phi = np.array([t.phase for t in poly.terms], dtype=np.float64)
    outer = -(w[:, :, None] * w[:, None, :]).reshape(-1, 9)  # −ω ωᵀ per term

    def evaluate(points: np.ndarray, order: int) -> tuple[np.ndarray, ...]:
        # einsum, not matmul: these products are thin, and a BLAS spinning threads on a loaded
        # machine takes ten times longer over them than one plain loop.
        theta = np.einsum("pi,ti->pt", points, w) + phi
        cos, sin = np.cos(theta), np.sin(theta)
        value = poly.constant + np.einsum("pt,t->p", cos, a)
        sa = sin * a
        grad = -np.einsum("pt,ti->pi", sa, w)
        if order < 2:
            return value, grad
        hessian = np.einsum("pt,tk->pk", cos * a, outer).reshape(-1, 3, 3)
        return value, grad, hessian, sa  # ∂³f = Σ_t sa_t w_t ⊗ w_t ⊗ w_t

    return evaluate


@dataclass(frozen=True)
class Design:
    """A sheet of a wall or a level offset, graded or not: ``kind`` 'wall' (``low``/``high`` are
    wall thicknesses in world units, the sheet |d| < w/2) or 'thickness' (level offsets T, the
    sheet |f − c| < T), the value at the box's low and high faces along ``axis`` (None: uniform,
    ``low`` == ``high``), on the box [lo, hi] along that axis. ``order``: 3 the exact distance (the
    default), 2 or 1 its expansions (see the module)."""

    kind: str
    low: float
    high: float
    axis: int | None = None
    lo: float = -1.0
    hi: float = 1.0
    order: int = 3

    def at(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The wall w (or T) at ``points`` and its gradient (constant)."""
        grad = np.zeros(3)
        if self.axis is None or self.high == self.low:
            return np.full(points.shape[:-1], self.low), grad
        slope = (self.high - self.low) / (self.hi - self.lo)
        t = np.clip(points[..., self.axis] - self.lo, 0.0, self.hi - self.lo)
        grad[self.axis] = slope
        return self.low + slope * t, grad

    @property
    def largest(self) -> float:
        """The largest wall (or T) over the box."""
        return max(self.low, self.high)

    def describe(self, scale: float = 1.0, unit: str = "") -> str:
        """``wall 1.2 mm`` or ``wall 0.8 mm at z = ... to 1.6 mm at ...``."""
        name = "wall" if self.kind == "wall" else "thickness"
        k = scale if self.kind == "wall" else 1.0
        u = unit if self.kind == "wall" else ""
        if self.axis is None or self.low == self.high:
            return f"{name} {self.low * k:.6g}{u}"
        a = AXES[self.axis]
        return (f"{name} {self.low * k:.6g}{u} at {a} = {self.lo * scale:.6g} to {self.high * k:.6g}{u} at "
                f"{a} = {self.hi * scale:.6g} (linear)")


@np.errstate(divide="ignore", invalid="ignore", over="ignore")  # at critical points of f: flattened by the caller
def _distance(value: np.ndarray, grad: np.ndarray, hessian: np.ndarray | None, sa: np.ndarray | None,
              w: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The signed distance estimate d to f = c from h = f − c, ∇f (and H, ∂³f), its gradient, and
    |∇f| (see the module)."""
    norm = np.sqrt(np.einsum("pi,pi->p", grad, grad))
    safe = np.maximum(norm, 1e-300)
    n = grad / safe[:, None]
    d1 = value / safe
    assert hessian is not None
    hn = np.einsum("pij,pj->pi", hessian, n)
    grad_d1 = n - (d1 / safe)[:, None] * hn  # ∇(h/|∇f|) = n − h H n/|∇f|²
    if order == 1:
        return d1, grad_d1, norm
    assert sa is not None
    k = np.einsum("pi,pi->p", n, hn)  # nᵀ H n
    q = k / safe  # K/G
    half_dq = 0.5 * d1 * q
    factor = 1.0 + np.clip(half_dq, -_CORRECTION, _CORRECTION)
    d = d1 * factor
    # ∇K = ∂³f[n, n] + 2 Hᵀ ∇n n with ∇n = (H − n (Hn)ᵀ)/|∇f|: ∂_k K = T_k + 2 (H H n − K H n)_k / |∇f|.
    wn = np.einsum("pi,ti->pt", n, w)
    third = np.einsum("pt,ti->pi", sa * wn * wn, w)
    grad_k = third + 2.0 * (np.einsum("pij,pj->pi", hessian, hn) - k[:, None] * hn) / safe[:, None]
    grad_q = grad_k / safe[:, None] - (k / (safe * safe))[:, None] * hn  # ∇|∇f| = H n
    free = np.abs(half_dq) < _CORRECTION
    grad_d = np.where(free[:, None], (1.0 + 2.0 * half_dq)[:, None] * grad_d1 + (0.5 * d1 * d1)[:, None] * grad_q,
                      factor[:, None] * grad_d1)
    return d, grad_d, norm


def _inverse3(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The adjugate and determinant of symmetric 3×3 matrices (P, 3, 3)."""
    a00, a01, a02, a11, a12, a22 = a[:, 0, 0], a[:, 0, 1], a[:, 0, 2], a[:, 1, 1], a[:, 1, 2], a[:, 2, 2]
    c00, c01, c02 = a11 * a22 - a12 * a12, a02 * a12 - a01 * a22, a01 * a12 - a02 * a11
    c11, c12, c22 = a00 * a22 - a02 * a02, a01 * a02 - a00 * a12, a00 * a11 - a01 * a01
    adj = np.stack([c00, c01, c02, c01, c11, c12, c02, c12, c22], axis=-1).reshape(-1, 3, 3)
    return adj, a00 * c00 + a01 * c01 + a02 * c02


@np.errstate(divide="ignore", invalid="ignore", over="ignore")
def closest_points(derive: Derivatives, c: float, x: np.ndarray, start: np.ndarray,
                   steps: int = NEWTON_STEPS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The closest points y of S = {f = c} to ``x`` by Newton's method on the Lagrange system
    y − x + λ ∇f(y) = 0, f(y) = c from the feet ``start`` (λ the best for them): the signed
    distance (positive on the side f > c), the unit normal ∇f(y)/|∇f(y)| there (the gradient of
    the signed distance), and whether it converged (a step moved y by less than 1e-7 of the
    distance or of a unit: the convergence is quadratic, so y is then within about 1e-14) to a
    minimum of the distance (I + λH positive definite at y)."""
    y = start.copy()
    _, grad = derive(y, 1)
    lam = np.einsum("pi,pi->p", x - y, grad) / np.einsum("pi,pi->p", grad, grad)
    normal = np.zeros_like(y)
    good = np.zeros(len(y), dtype=bool)
    det = np.ones(len(y))
    active = np.arange(len(y))
    for _ in range(steps):
        if not len(active):
            break
        ya, la = y[active], lam[active]
        value, grad, hessian, _ = derive(ya, 2)
        a = la[:, None, None] * hessian + np.eye(3)
        adj, det_a = _inverse3(a)
        r1 = ya - x[active] + la[:, None] * grad
        ai_r1 = np.einsum("pij,pj->pi", adj, r1) / det_a[:, None]
        ai_g = np.einsum("pij,pj->pi", adj, grad) / det_a[:, None]
        dlam = (value - c - np.einsum("pi,pi->p", grad, ai_r1)) / np.einsum("pi,pi->p", grad, ai_g)
        move = ai_r1 + ai_g * dlam[:, None]
        y[active] = ya - move
        lam[active] = la + dlam
        normal[active] = grad / np.sqrt(np.einsum("pi,pi->p", grad, grad))[:, None]  # within the move of y
        det[active] = det_a
        offset = x[active] - y[active]
        distance = np.sqrt(np.einsum("pi,pi->p", offset, offset))
        moved = np.sqrt(np.einsum("pi,pi->p", move, move))
        done = moved <= _CONVERGED * np.maximum(distance, 1.0)
        good[active[done]] = True
        active = active[~done & np.isfinite(moved)]
    offset = x - y
    distance = np.sqrt(np.einsum("pi,pi->p", offset, offset))
    good &= np.isfinite(distance) & (det > 0.0) & np.isfinite(lam)
    return np.where(lam >= 0.0, distance, -distance), normal, good


def signed_distance(derive: Derivatives, w: np.ndarray, c: float, p: np.ndarray, cap: float,
                    order: int = 3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The signed distance d to f = c at points p (P, 3), its gradient, and whether it is within
    ``cap`` (beyond it, or at a critical point of f, the caller flattens the field): the exact
    distance (``order`` 3: the closest point, where Newton's method converged) or the expansions
    of order 2 or 1 (see the module)."""
    f, grad, hessian, sa = derive(p, 2)
    d, grad_d, norm = _distance(f - c, grad, hessian, sa, w, min(order, 2))
    if order == 3:
        near = np.nonzero(np.abs(d) < cap)[0]  # the others are flat: no need of their feet
        if len(near):
            n = grad[near] / norm[near, None]
            exact, normal, good = closest_points(derive, c, p[near], p[near] - d[near, None] * n)
            at = near[good]
            d[at], grad_d[at] = exact[good], normal[good]
            failed = near[~good]
            if len(failed):
                d[failed], grad_d[failed] = _upper_bound(derive, c, p[failed], f[failed] - c)
    return d, grad_d, (np.abs(d) < cap) & (norm > 0.0)


@np.errstate(divide="ignore", invalid="ignore", over="ignore")
def _upper_bound(derive: Derivatives, c: float, x: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where Newton's method finds no closest point (near a focal point or a medial axis, where
    the wall is wider than the surface's reach): the distance to the foot of the gradient flow
    (y ← y − (f − c) ∇f/|∇f|², a point of S), an upper bound of the true distance, signed by the
    side of x, with its gradient (x − y)/|x − y| signed likewise. Never nearer than the true
    distance, so such points never put a sliver of sheet where the true sheet has none."""
    y = x.copy()
    for _ in range(_FOOT_STEPS):
        value, grad = derive(y, 1)
        y = y - ((value - c) / np.einsum("pi,pi->p", grad, grad))[:, None] * grad
    offset = x - y
    distance = np.sqrt(np.einsum("pi,pi->p", offset, offset))
    sign = np.where(h >= 0.0, 1.0, -1.0)
    unit = offset / np.maximum(distance, 1e-300)[:, None]
    bad = ~np.isfinite(distance)
    return np.where(bad, np.inf, sign * distance), np.where(bad[:, None], 0.0, sign[:, None] * unit)


def design_field(poly: TrigPoly, c: float, design: Design,
                 half: "float | tuple[np.ndarray, np.ndarray]" = math.pi) -> DrawnField:
    """The drawn field g (positive inside the sheet) of ``design`` on f = c, float64, for the box
    [−half, half]³ or ``half`` = (low, high) corners (where its Lipschitz bound is estimated)."""
    derive = derivatives(poly)
    w = np.array([[float(x) for x in t.frequency] for t in poly.terms], dtype=np.float64).reshape(-1, 3)
    # Past every face (|d| = w/2 ≤ largest/2); the exact distance keeps |∇g| = 1 further out.
    cap = (1.0 if design.order == 3 else 0.75) * design.largest + 1e-12

    def evaluate(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        shape = points.shape[:-1]
        flat = points.reshape(-1, 3)
        values = np.empty(len(flat))
        grads = np.empty((len(flat), 3))
        for first in range(0, len(flat), _SLAB):
            p = flat[first:first + _SLAB]
            size, size_grad = design.at(p)
            if design.kind == "thickness":
                f, grad = derive(p, 1)
                h = f - c
                values[first:first + _SLAB] = size - np.abs(h)
                grads[first:first + _SLAB] = -np.where(h >= 0.0, 1.0, -1.0)[:, None] * grad + size_grad
                continue
            d, grad_d, within = signed_distance(derive, w, c, p, cap, design.order)
            far = ~within  # beyond the cap (or at a critical point): flat
            values[first:first + _SLAB] = 0.5 * size - np.where(far, cap, np.abs(d))
            grads[first:first + _SLAB] = (np.where(far[:, None], 0.0, -np.where(d >= 0.0, 1.0, -1.0)[:, None] * grad_d)
                                          + 0.5 * size_grad)
        return values.reshape(shape), grads.reshape(shape + (3,))

    if design.kind == "thickness":
        lipschitz = poly.lipschitz() + abs(design.high - design.low) / max(design.hi - design.lo, 1e-300)
        return DrawnField("sheet", evaluate, lipschitz, poly, (c - design.largest, c + design.largest))
    lipschitz = _wall_lipschitz(evaluate, half)
    return DrawnField("sheet", evaluate, lipschitz, poly, (c,))


def box_axes(half: "float | tuple[np.ndarray, np.ndarray]", m: int) -> list[np.ndarray]:
    """``m`` evenly spaced coordinates from face to face along each axis of the cube [−half, half]³
    or of the box ``half`` = (low, high)."""
    if isinstance(half, tuple):
        low, high = half
        return [np.linspace(float(low[k]), float(high[k]), m) for k in range(3)]
    return [np.linspace(-half, half, m)] * 3


def _wall_lipschitz(evaluate: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
                    half: "float | tuple[np.ndarray, np.ndarray]") -> float:
    """An estimate of max |∇g| for a wall field: 1 on the surface (d is a distance), larger off it
    where the estimate curves; measured on a 40³ grid over the box, with a margin of 1.5."""
    points = np.stack(np.meshgrid(*box_axes(half, 40), indexing="ij"), axis=-1).reshape(-1, 3)
    _, grad = evaluate(points)
    # The 99.9th percentile: the exact distance has |∇| = 1 wherever its Newton iteration converged,
    # and the few points where it did not (or where the nearest foot jumps across a medial axis) are
    # not where a ray measures a wall.
    return 1.5 * max(1.0, float(np.percentile(np.sqrt(np.einsum("pi,pi->p", grad, grad)), 99.9)))


def sample_grid(field: DrawnField, axes: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """``field``'s g at the grid points of ``axes`` (x, y, z coordinates), float64 rounded to
    float32, (len x, len y, len z), a plane of x at a time."""
    x, y, z = axes
    out = np.empty((len(x), len(y), len(z)), dtype=np.float32)
    yy, zz = np.meshgrid(y, z, indexing="ij")
    plane = np.stack([np.zeros_like(yy), yy, zz], axis=-1)
    for i, value in enumerate(x):
        plane[..., 0] = value
        out[i] = field.value(plane)
    return out


# -- density ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Samples:
    """f − c (or f), |∇f|, d and |∇d| at the cells' midpoints; the cell size."""

    f: np.ndarray
    grad: np.ndarray
    d: np.ndarray | None
    grad_d: np.ndarray | None
    h: float


def _density_samples(poly: TrigPoly, c: float, lo: np.ndarray, hi: np.ndarray, m: int, wall: bool,
                     order: int, cap: float | None = None) -> _Samples:
    derive = derivatives(poly)
    w = np.array([[float(x) for x in t.frequency] for t in poly.terms], dtype=np.float64).reshape(-1, 3)
    size = float(np.max(hi - lo))
    counts = [max(1, int(round(m * float(hi[i] - lo[i]) / size))) for i in range(3)]
    axes = [lo[i] + (hi[i] - lo[i]) * (np.arange(counts[i]) + 0.5) / counts[i] for i in range(3)]
    h = float(np.cbrt(np.prod([(hi[i] - lo[i]) / counts[i] for i in range(3)])))
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    f, norm = np.empty(len(points)), np.empty(len(points))
    d = np.empty(len(points)) if wall else None
    grad_d = np.empty(len(points)) if wall else None
    # Distances are found out to ``cap`` (by default a quarter of the box's side: a wall of half of
    # it, more than any density below 1 needs); past that they count as infinite (outside every wall).
    cap = 0.25 * size if cap is None else cap
    for first in range(0, len(points), _SLAB):
        p = points[first:first + _SLAB]
        value, grad = derive(p, 1)
        f[first:first + _SLAB] = value - c
        norm[first:first + _SLAB] = np.linalg.norm(grad, axis=-1)
        if wall:
            assert d is not None and grad_d is not None
            dist, gd, within = signed_distance(derive, w, c, p, cap, order)
            d[first:first + _SLAB] = np.where(within, np.abs(dist), np.inf)
            grad_d[first:first + _SLAB] = np.where(within, np.linalg.norm(gd, axis=-1), 1.0)
    return _Samples(f, norm, d, grad_d, h)


def _fraction(g: np.ndarray, grad: np.ndarray, h: float) -> float:
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.clip(0.5 + g / (np.maximum(grad, 1e-300) * h), 0.0, 1.0)
    return float(np.nan_to_num(share, nan=0.0).mean())


def volume_fraction(samples: _Samples, what: str, value: float, solid: str | None = None) -> float:
    """The volume fraction of the sheet of thickness (``what`` 'thickness': T = ``value``), of wall
    ('wall': w = ``value``) or of the solid ('level': c = ``value``, of the ``solid`` side)."""
    if what == "thickness":
        return _fraction(value - np.abs(samples.f), samples.grad, samples.h)
    if what == "wall":
        assert samples.d is not None and samples.grad_d is not None
        return _fraction(0.5 * value - samples.d, samples.grad_d, samples.h)
    sign = -1.0 if solid == "negative" else 1.0
    return _fraction(sign * (samples.f - value), samples.grad, samples.h)


def solve_density(poly: TrigPoly, c: float, target: float, what: str, lo: np.ndarray, hi: np.ndarray,
                  solid: str | None = None, points: int = DENSITY_POINTS, order: int = 3) -> tuple[float, float]:
    """The thickness, wall or level (``what``: 'thickness', 'wall', 'level'; see
    :func:`volume_fraction`) whose solid fills the fraction ``target`` of the box [lo, hi], by
    bisection on the float64 quadrature; and the fraction reached. A UsageError naming --density
    when the target cannot be reached."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    if what == "wall" and order == 3:
        # The exact distance costs a Newton iteration per sample: first solve on the third-order
        # estimate (within 25 % of it), then find exact distances out to half as far again as that
        # wall's faces, and solve on them (again further out if the wall found comes near that).
        estimate, _ = solve_density(poly, c, target, what, lo, hi, solid, points, 2)
        cap = 0.75 * estimate + 2.0 * float(np.max(hi - lo)) / points
        while True:
            samples = _density_samples(poly, c, lo, hi, points, True, 3, cap)
            value, reached = _bisect(samples, target, what, solid)
            if 1.25 * (0.5 * value + 2.0 * samples.h) < cap or cap >= 0.25 * float(np.max(hi - lo)):
                return value, reached
            cap *= 2.0
    samples = _density_samples(poly, 0.0 if what == "level" else c, lo, hi, points, what == "wall", order)
    return _bisect(samples, target, what, solid)


def _bisect(samples: _Samples, target: float, what: str, solid: str | None) -> tuple[float, float]:
    if what == "level":
        low, high = float(samples.f.min()), float(samples.f.max())
        # the fraction falls as c grows for f > c, rises for f < c: bisection follows either way
        f_low, f_high = volume_fraction(samples, what, low, solid), volume_fraction(samples, what, high, solid)
    elif what == "thickness":
        low, high = 0.0, float(np.abs(samples.f).max()) + samples.h * float(samples.grad.max())
        f_low, f_high = 0.0, volume_fraction(samples, what, high)
    else:
        assert samples.d is not None
        finite = samples.d[np.isfinite(samples.d)]
        low, high = 0.0, 2.0 * float(finite.max()) if len(finite) else 0.0
        f_low, f_high = 0.0, volume_fraction(samples, what, high)
    if not min(f_low, f_high) < target < max(f_low, f_high):
        name = {"thickness": "a sheet |f - c| < T", "wall": "a sheet of uniform wall", "level": "the solid"}[what]
        raise UsageError(f"--density: {target:g} is outside what {name} reaches in this box "
                         f"({min(f_low, f_high):.4g} to {max(f_low, f_high):.4g} of its volume)")
    rising = f_high > f_low
    for _ in range(64):
        mid = 0.5 * (low + high)
        if mid in (low, high):
            break
        below = volume_fraction(samples, what, mid, solid) < target
        if below == rising:
            low = mid
        else:
            high = mid
    value = 0.5 * (low + high)
    return value, volume_fraction(samples, what, value, solid)
