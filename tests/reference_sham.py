"""An independent float64 reference for ``sham_table`` (tests/test_minimal.py).

Nothing here comes from raymarch.model.weierstrass or the package's distance and area code; the
placement, the flat corner X(τ_b) and the shams' fields are those of tests/reference_minimal.py.

- **Points.** x, y, z = Re(e^{iθ}∫₀^τ (1 − t², i(1 + t²), 2t) R dt), vectorised: on the straight
  segment 0 → τ by 96-point Gauss–Legendre where |τ − τ_b| ≥ 0.3, else X(τ_b) (quad's algebraic
  weight, reference_minimal) plus the segment τ_b → τ with t = τ_b + σ²(τ − τ_b), which makes
  the (t − τ_b)^(−1/2) singularity smooth in σ.
- **Quadrature.** Polar coordinates about the flat corner τ_b: τ = τ_b + s²ρ_max(ψ)e^{iψ} for
  ψ ∈ [2π/3, π] (the edges at τ_b meet at π/3), where ρ_max is where the ray leaves the
  triangle: the stereographic image of the ⟨111⟩–⟨110⟩ great circle (a circle through τ_b) for
  ψ up to the direction of the ⟨110⟩ corner τ_c, the line arg τ = π/4 beyond. The substitution s²
  makes both the points (√(τ − τ_b) = s·√ρ_max e^{iψ/2}) and the area density λ²ρ dρ dψ smooth,
  so tensor Gauss–Legendre in (ψ, s) on the two ψ panels converges fast; the gyroid adds the
  mirror triangle τ ↦ τ̄. Different coordinates from the package's (w, v) on the sphere.
- **Distances.** The nearest point q on f = 0 solves q − p + μ∇f(q) = 0, f(q) = 0: Newton on
  that 4 × 4 system (the shams' Hessians written out by hand), started from gradient steps.
- **Maxima.** A uniform (ψ, s) grid, edges included, then scipy's bounded L-BFGS-B and
  Nelder–Mead from the best nodes (the package searches (w, v) by a compass search of its own).
- **Sham area.** The nearest-point image of the true piece parametrised by (ψ, s), its area
  element |q_ψ × q_s| by central differences of the feet.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

import reference_minimal as ref

TAU_B = ref.TAU_B
TAU_C = (math.sqrt(2.0) - 1.0) * complex(math.cos(math.pi / 4), math.sin(math.pi / 4))
#: The ⟨111⟩–⟨110⟩ great circle in the τ plane: m_z|τ|² + 2(m_x a + m_y b) − m_z = 0.
_M = np.cross(ref.N111, ref.N110)
CENTRE = -(_M[0] + 1j * _M[1]) / _M[2]
PSI_T, PSI_C = 2.0 * math.pi / 3.0, float(np.angle(TAU_C - TAU_B))
#: X(τ_b) = Re(e^{iθ}(a, ib, c)): the gyroid's θ from closure, a cos θ = b sin θ (the spec's
#: 38.0147740° is this rounded; 1e-8° moves points by about 1e-10, which the maxima would see).
_A = float(ref._flat_corner(0.0)[0])
_B = -float(ref._flat_corner(math.pi / 2)[1])
THETA = {**ref.THETA, "minimal-g": math.atan2(_A, _B)}
_X96, _W96 = np.polynomial.legendre.leggauss(96)
_U, _WU = 0.5 * (_X96 + 1.0), 0.5 * _W96


def _h(t: np.ndarray) -> np.ndarray:
    """t⁸ − 14t⁴ + 1 = (t − τ_b)·h(t)."""
    return (t + TAU_B) * (t * t + TAU_B * TAU_B) * (t**4 - ref.W2)


def _f(t: np.ndarray, r: np.ndarray) -> np.ndarray:
    return np.stack([(1 - t * t) * r, 1j * (1 + t * t) * r, 2 * t * r], -1)


def weierstrass(tau: np.ndarray, theta: float) -> np.ndarray:
    """X(τ) in the Weierstrass frame (X(0) = 0), shape (m, 3)."""
    tau = np.asarray(tau, complex).ravel()
    out = np.empty((len(tau), 3), complex)
    near = np.abs(tau - TAU_B) < 0.3
    far = ~near
    t = tau[far, None] * _U
    out[far] = (_f(t, 1.0 / np.sqrt(t**8 - 14 * t**4 + 1)) * (tau[far, None] * _WU)[..., None]).sum(1)
    d = tau[near] - TAU_B
    d = np.where(d == 0, 1e-300, d)  # τ_b itself: the leg vanishes
    sigma = _U
    t = TAU_B + d[:, None] * sigma**2
    # R dt = (R√u)(2 d dσ) with u = σ²; R√u = 1/√(d·h(t)), the principal branch (reference_minimal)
    leg = (_f(t, 1.0 / np.sqrt(d[:, None] * _h(t))) * (2.0 * d[:, None] * _WU)[..., None]).sum(1)
    out[near] = leg  # the real part of e^{iθ}·leg is added to X(τ_b) below
    x = np.real(np.exp(1j * theta) * out)
    x[near] += _flat_corner(theta)
    return x


@functools.lru_cache(maxsize=None)
def _flat_corner(theta: float) -> np.ndarray:
    return ref._flat_corner(theta)


@functools.lru_cache(maxsize=None)
def _placement(name: str) -> tuple[float, np.ndarray, np.ndarray]:
    """reference_minimal's placement (scale, Q, origin) with the scale for :data:`THETA`."""
    pl = ref.placement(name)
    delta = np.array(ref.FLAT_SITE[name]) - np.array(ref.AXIAL_SITE[name])
    return float(np.linalg.norm(delta) / np.linalg.norm(_flat_corner(THETA[name]))), pl.q, pl.origin


@dataclass(frozen=True)
class Nodes:
    tau: np.ndarray
    weights: np.ndarray  # Weierstrass area of each node
    density: np.ndarray  # Weierstrass area per dψ ds
    psi: np.ndarray
    s: np.ndarray


def _rho_max(psi: np.ndarray) -> np.ndarray:
    arc = -2.0 * np.real((TAU_B - CENTRE) * np.exp(-1j * psi))
    line = TAU_B * math.sin(math.pi / 4) / np.sin(np.maximum(psi, PSI_C) - math.pi / 4)
    return np.where(psi < PSI_C, arc, line)


def _tau(psi: np.ndarray, s: np.ndarray) -> np.ndarray:
    return TAU_B + s * s * _rho_max(psi) * np.exp(1j * psi)


def nodes(n: int, mirrored: bool) -> Nodes:
    """n × n Gauss–Legendre nodes in (ψ, s) on each of the two ψ panels (and the mirror)."""
    x, w = np.polynomial.legendre.leggauss(n)
    x, w = 0.5 * (x + 1), 0.5 * w
    taus, weights, dens_all, psis, ss = [], [], [], [], []
    for lo, hi in ((PSI_T, PSI_C), (PSI_C, math.pi)):
        psi, s = np.meshgrid(lo + (hi - lo) * x, x, indexing="ij")
        rho_m = _rho_max(psi)
        tau = _tau(psi, s)
        # λ² ρ dρ dψ with λ² = (1 + |τ|²)²/|τ − τ_b||h|, ρ = s²ρ_m, dρ = 2sρ_m ds
        dens = (1 + np.abs(tau) ** 2) ** 2 / np.abs(_h(tau)) * 2.0 * s * rho_m
        taus.append(tau.ravel())
        weights.append((dens * np.outer(w, w) * (hi - lo)).ravel())
        dens_all.append(dens.ravel())
        psis.append(psi.ravel())
        ss.append(s.ravel())
    tau, wt, dens, psi, s = (np.concatenate(a) for a in (taus, weights, dens_all, psis, ss))
    if mirrored:
        return Nodes(*(np.concatenate([a, np.conj(a) if a is tau else a]) for a in (tau, wt, dens, psi, s)))
    return Nodes(tau, wt, dens, psi, s)


def cell_points(name: str, tau: np.ndarray) -> np.ndarray:
    scale, q, origin = _placement(name)
    return scale * weierstrass(tau, THETA[name]) @ q.T + origin


# ----------------------------------------------------------------------------------------------
# Nearest points


Field = tuple[Callable[[np.ndarray], np.ndarray], Callable[[np.ndarray], np.ndarray], Callable[[np.ndarray], np.ndarray]]


def sham_hessian(name: str, p: np.ndarray) -> np.ndarray:
    """The Hessian of reference_minimal's :func:`sham_value`, by hand."""
    x, y, z = np.moveaxis(np.asarray(p, float), -1, 0)
    sx, sy, sz, cx, cy, cz = np.sin(x), np.sin(y), np.sin(z), np.cos(x), np.cos(y), np.cos(z)
    zero = np.zeros_like(x)
    if name == "minimal-p":
        rows = ((-cx, zero, zero), (zero, -cy, zero), (zero, zero, -cz))
    elif name == "minimal-d":
        f = sx * sy * sz + sx * cy * cz + cx * sy * cz + cx * cy * sz  # every term is −itself under ∂²/∂x²
        xy = cx * cy * sz - cx * sy * cz - sx * cy * cz + sx * sy * sz
        xz = cx * sy * cz - cx * cy * sz + sx * sy * sz - sx * cy * cz
        yz = sx * cy * cz + sx * sy * sz - cx * cy * sz - cx * sy * cz
        rows = ((-f, xy, xz), (xy, -f, yz), (xz, yz, -f))
    else:
        xy, xz, yz = -cx * sy, -sx * cz, -cy * sz
        rows = ((-sx * cy - sz * cx, xy, xz), (xy, -sx * cy - sy * cz, yz), (xz, yz, -sy * cz - sz * cx))
    return np.stack([np.stack(r, -1) for r in rows], -2)


def sham_field(name: str) -> Field:
    """(f, ∇f, Hessian) of the sham, all hand-written."""
    return (lambda p: ref.sham_value(name, p), lambda p: ref.sham_gradient(name, p), lambda p: sham_hessian(name, p))


def poly_field(poly) -> Field:
    return (poly.value, poly.gradient, poly.hessian)


def nearest(field: Field, p: np.ndarray, rounds: int = 30) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance (sign of f(p)) and the nearest point, by Newton on the Lagrange system."""
    f, grad, hess = field
    q = p.copy()
    for _ in range(12):
        g = grad(q)
        q = q - (f(q) / np.sum(g * g, -1))[:, None] * g
    g = grad(q)
    mu = np.sum((p - q) * g, -1) / np.sum(g * g, -1)
    eye = np.eye(3)
    for _ in range(rounds):
        g = grad(q)
        res = np.concatenate([q - p + mu[:, None] * g, f(q)[:, None]], 1)
        jac = np.zeros((len(q), 4, 4))
        jac[:, :3, :3] = eye + mu[:, None, None] * hess(q)
        jac[:, :3, 3] = g
        jac[:, 3, :3] = g
        step = np.linalg.solve(jac, -res[..., None])[..., 0]
        q = q + step[:, :3]
        mu = mu + step[:, 3]
        if np.max(np.abs(step[:, :3])) < 1e-15:
            break
    return np.sign(f(p)) * np.linalg.norm(p - q, axis=-1), q


def mean_curvature(field: Field, q: np.ndarray) -> np.ndarray:
    _, grad, hess = field
    g = grad(q)
    h = hess(q)
    g2 = np.sum(g * g, -1)
    return (g2 * np.trace(h, axis1=-2, axis2=-1) - np.einsum("...i,...ij,...j->...", g, h, g)) / (2 * g2**1.5)


# ----------------------------------------------------------------------------------------------
# The estimates


def _per_cell(name: str) -> float:
    """Pieces per 2π cell over (2π)²: turns a piece's area into an area per cubic cell of edge 1."""
    return ref.TRIANGLES_PER_CELL[name] // (2 if name == "minimal-g" else 1) / (2 * math.pi) ** 2


def distances(name: str, poly, n: int) -> tuple[float, float, float]:
    """Area-weighted mean |distance| (2π-cell units) of the exact points to the sham and to the zero
    set of ``poly``, and the true surface's area per unit cell, from n × n nodes a ψ panel."""
    nd = nodes(n, name == "minimal-g")
    pts = cell_points(name, nd.tau)
    d, _ = nearest(sham_field(name), pts)
    d_true, _ = nearest(poly_field(poly), pts)
    w = nd.weights
    area = float(np.sum(w)) * _placement(name)[0] ** 2 * _per_cell(name)
    return float(np.sum(np.abs(d) * w) / np.sum(w)), float(np.sum(np.abs(d_true) * w) / np.sum(w)), area


def sham_area(name: str, n: int) -> float:
    """The sham's area per unit cell: the nearest-point image of the true piece, its area element
    |q_ψ × q_s| by central differences of the feet (step 1e-6 in ψ and s)."""
    nd = nodes(n, name == "minimal-g")
    sham = sham_field(name)
    conj = np.arange(len(nd.tau)) >= len(nd.tau) // 2 if name == "minimal-g" else np.zeros(len(nd.tau), bool)

    def feet(psi: np.ndarray, s: np.ndarray) -> np.ndarray:
        tau = _tau(psi, s)
        return nearest(sham, cell_points(name, np.where(conj, np.conj(tau), tau)))[1]

    e = 1e-6
    q_psi = (feet(nd.psi + e, nd.s) - feet(nd.psi - e, nd.s)) / (2 * e)
    q_s = (feet(nd.psi, nd.s + e) - feet(nd.psi, nd.s - e)) / (2 * e)
    # nd.weights is the true area element density·dψ ds (Weierstrass units): swap in the sham's
    area = np.linalg.norm(np.cross(q_psi, q_s), axis=-1) * nd.weights / nd.density
    return float(np.sum(area)) * _per_cell(name)


def maximum(name: str, fun: Callable[[np.ndarray], np.ndarray], k: int = 33, starts: int = 1) -> float:
    """The largest value of ``fun`` over the piece: a uniform (ψ, s) grid of each panel, edges
    included, then bounded L-BFGS-B (scipy, finite-difference gradients) and Nelder–Mead from the
    best nodes."""
    g = np.linspace(0.0, 1.0, k)
    found: list[tuple[float, tuple[float, float], bool, np.ndarray]] = []
    for lo, hi in ((PSI_T, PSI_C), (PSI_C, math.pi)):
        psi, s = np.meshgrid(lo + (hi - lo) * g, g, indexing="ij")
        grid = np.stack([psi.ravel(), s.ravel()], -1)
        for mirror in ([False, True] if name == "minimal-g" else [False]):
            vals = _value(name, fun, grid, mirror)
            found += [(float(vals[i]), (lo, hi), mirror, grid[i]) for i in np.argsort(vals)[-starts:]]
    best = max(v for v, _, _, _ in found)
    for _, bounds, mirror, x0 in sorted(found, key=lambda f: -f[0])[:starts]:
        def neg(x: np.ndarray, mirror: bool = mirror, scale: float = best) -> float:
            return -float(_value(name, fun, x[None], mirror)[0]) / scale

        box = [bounds, (0.0, 1.0)]
        x = minimize(neg, x0, method="L-BFGS-B", bounds=box, options={"ftol": 1e-15, "gtol": 1e-12}).x
        # then Nelder–Mead from a small simplex: L-BFGS-B's finite differences stall on small wiggles
        simplex = np.clip(x + np.array([[0.0, 0.0], [1e-4, 0.0], [0.0, 1e-4]]), [bounds[0], 0.0], [bounds[1], 1.0])
        res = minimize(neg, x, method="Nelder-Mead", bounds=box,
                       options={"initial_simplex": simplex, "xatol": 1e-10, "fatol": 1e-15, "maxiter": 200})
        best = max(best, -float(res.fun) * best, -neg(x) * best)
    return best


def _value(name: str, fun: Callable[[np.ndarray], np.ndarray], x: np.ndarray, mirror: bool) -> np.ndarray:
    tau = _tau(x[..., 0], x[..., 1]).ravel()
    return fun(cell_points(name, np.conj(tau) if mirror else tau))
