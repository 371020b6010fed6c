"""Exact points of the true Schwarz P, D and gyroid, and area-weighted sums over their pieces.

The Weierstrass–Enneper representation of docs/minimal.md §1 (the integration of
``scripts/fit_minimal.py``, numpy only): x, y, z = Re e^{iθ} ∫₀^τ (1 − t², i(1 + t²), 2t) R(t) dt
with R = (t⁸ − 14t⁴ + 1)^(−1/2), integrated along 0 → τ_b → τ with the substitutions t = τ_b(1 − s²)
and t = τ_b + (τ − τ_b)s² (64-point Gauss–Legendre in s, roundoff accuracy). The fundamental
spherical triangle of the Gauss map is parametrised by (w, v) ∈ [0, 1]², N = normalise((1 − w²)N₁₁₁
+ w²((1 − v)N₁₀₀ + vN₁₁₀)); in these coordinates both the points and the area density are smooth
(w² absorbs the branch point at the flat corner τ_b), so tensor Gauss–Legendre in (w, v) converges
spectrally for smooth integrands. :class:`Piece` places the triangle (and, for the gyroid, its
mirror image τ ↦ τ̄) in the 2π cell: the fundamental piece, which the symmetry group maps onto the
whole surface, so an area-weighted mean over it is the mean over the surface.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

SQRT3 = math.sqrt(3.0)
#: The flat corner τ_b (normal ⟨111⟩, a square-root branch point of R), and the other root of w² − 14w + 1.
TB = math.sqrt(2.0 - SQRT3)
W2 = 7.0 + 4.0 * SQRT3
#: Unit normals of the triangle's corners in the Weierstrass frame: ⟨111⟩, ⟨100⟩, ⟨110⟩.
N111 = np.array([math.sqrt(2.0 / 3.0), 0.0, -1.0 / SQRT3])
N100 = np.array([0.0, 0.0, -1.0])
N110 = np.array([0.5, 0.5, -1.0 / math.sqrt(2.0)])

_GL_X, _GL_W = np.polynomial.legendre.leggauss(64)
_S = 0.5 * (_GL_X + 1.0)
_WS = 0.5 * _GL_W


def quartic_part(t: Any) -> Any:
    """h(t) with t⁸ − 14t⁴ + 1 = (t − τ_b)·h(t)."""
    return (t**3 + TB * t**2 + TB**2 * t + TB**3) * (t**4 - W2)


def _integrand(t: np.ndarray, r: np.ndarray) -> np.ndarray:
    return np.stack([(1 - t * t) * r, 1j * (1 + t * t) * r, 2 * t * r], -1)


def _leg_to_flat() -> np.ndarray:
    t = TB * (1.0 - _S**2)
    r_times_s = 1.0 / np.sqrt(-TB * quartic_part(t) + 0j)
    return np.asarray((_integrand(t, r_times_s) * (2.0 * TB * _WS)[:, None]).sum(0))


I_FLAT = _leg_to_flat()


def integral(tau: Any) -> np.ndarray:
    """∫₀^τ (1 − t², i(1 + t²), 2t) R dt, shape (..., 3), for τ in the triangle or its mirror image."""
    tau = np.asarray(tau, dtype=complex)
    d = tau - TB
    t = TB + d[..., None] * _S**2
    with np.errstate(divide="ignore", invalid="ignore"):
        r_times_s = 1.0 / np.sqrt(d[..., None] * quartic_part(t))
        principal = 1.0 / np.sqrt(tau**8 - 14 * tau**4 + 1)
        factored = 1.0 / np.sqrt(d * quartic_part(tau))
    sign = np.where(np.abs(factored - principal) <= np.abs(factored + principal), 1.0, -1.0)
    leg = (_integrand(t, r_times_s * sign[..., None]) * (2.0 * d[..., None] * _WS)[..., None]).sum(-2)
    leg = np.where((d == 0)[..., None], 0.0, np.nan_to_num(leg))
    return np.asarray(I_FLAT + leg)


def derivative(tau: Any) -> np.ndarray:
    """d/dτ of :func:`integral`: (1 − τ², i(1 + τ²), 2τ) R(τ), principal branch."""
    tau = np.asarray(tau, dtype=complex)
    with np.errstate(divide="ignore", invalid="ignore"):
        return _integrand(tau, 1.0 / np.sqrt(tau**8 - 14 * tau**4 + 1))


def _tau_parts(w: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    u = w * w
    m = (1 - u)[..., None] * N111 + u[..., None] * ((1 - v)[..., None] * N100 + v[..., None] * N110)
    n = m / np.sqrt((m * m).sum(-1))[..., None]
    return n[..., 0] / (1 - n[..., 2]), n[..., 1] / (1 - n[..., 2])


def patch(w: Any, v: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """τ, ∂τ/∂w, ∂τ/∂v and the area density (Weierstrass units per dw dv) at (w, v).

    w = 0 is the flat corner, (1, 0) the ⟨100⟩ and (1, 1) the ⟨110⟩ corner. The derivatives are
    complex-step derivatives of the real map (w, v) → (Re τ, Im τ); the density is
    |R|²(1 + |τ|²)²·|∂(Re τ, Im τ)/∂(w, v)|, bounded on the whole square.
    """
    w = np.asarray(w, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    hc = 1e-30
    a, b = _tau_parts(w + 1j * hc, v + 0j)
    dw = (a.imag + 1j * b.imag) / hc
    a, b = _tau_parts(w + 0j, v + 1j * hc)
    dv = (a.imag + 1j * b.imag) / hc
    tau = a.real + 1j * b.real
    with np.errstate(divide="ignore", invalid="ignore"):
        metric = (1 + np.abs(tau) ** 2) ** 2 / np.abs((tau - TB) * quartic_part(tau))
        density = np.nan_to_num(metric * np.abs((np.conj(dw) * dv).imag))
    return tau, dw, dv, density


@dataclass(frozen=True)
class Nodes:
    """Quadrature nodes over a piece: cell points, area weights (2π cell units) and the tangents
    ∂X/∂w, ∂X/∂v, each of shape (m, 3) or (m,)."""

    points: np.ndarray
    weights: np.ndarray
    along_w: np.ndarray
    along_v: np.ndarray


@dataclass(frozen=True)
class Maximum:
    """The largest value of a function over a piece, where it is reached, and their errors.

    ``value`` is reached at the exact point ``point`` (so it is a lower bound of the supremum);
    ``error`` is the convergence estimate of :meth:`Piece.maximize`: the difference between the
    searches started from two grids plus the last refinement step's gain, at least a floor;
    ``point_error`` (cell units) how far from ``point`` the value stays within ``error`` of the
    maximum, plus the distance to the other search's point where the two found different values.
    """

    value: float
    error: float
    point: np.ndarray
    point_error: float


@dataclass(frozen=True, eq=False)
class Piece:
    """The fundamental piece of a true surface in the 2π cell: cell = scale·Q·(X − X(τ_b)) + flat site.

    ``mirrored`` adds the mirror triangle τ ↦ τ̄ (the gyroid); ``per_cell`` is how many pieces
    the 2π cell holds (the triangles per cell over the triangles per piece).
    """

    theta: float
    scale: float
    rotation: np.ndarray
    flat_site: np.ndarray
    mirrored: bool
    per_cell: int

    @classmethod
    def from_placement(cls, theta_degrees: float, placement: dict[str, Any], triangles_per_cell: int,
                       mirrored: bool) -> Piece:
        """The piece from a data file's ``theta_degrees`` and ``placement`` (sites in units of π/4)."""
        if placement.get("site_unit") != "π/4":
            raise ValueError(f"placement sites must be in units of π/4, not {placement.get('site_unit')!r}")
        per_piece = 2 if mirrored else 1
        return cls(math.radians(theta_degrees), float(placement["scale"]), np.array(placement["rotation"], float),
                   np.array(placement["flat_site"], float) * (math.pi / 4), mirrored, triangles_per_cell // per_piece)

    def points(self, tau: Any) -> np.ndarray:
        """Cell coordinates of the points τ (shape (..., 3))."""
        x = np.real(np.exp(1j * self.theta) * (integral(tau) - I_FLAT))
        return np.asarray(self.scale * x @ self.rotation.T + self.flat_site)

    def _tangent(self, tau: np.ndarray, dtau: np.ndarray) -> np.ndarray:
        x = np.real(np.exp(1j * self.theta) * derivative(tau) * dtau[..., None])
        return np.asarray(self.scale * x @ self.rotation.T)

    def at(self, w: Any, v: Any, mirror: Any = False) -> np.ndarray:
        """Cell points at (w, v) of the triangle, or of its mirror image where ``mirror``."""
        tau = patch(w, v)[0]
        return self.points(np.where(mirror, np.conj(tau), tau))

    def nodes(self, n: int) -> Nodes:
        """Tensor n × n Gauss–Legendre nodes in (w, v) on every triangle of the piece."""
        x, wt = np.polynomial.legendre.leggauss(n)
        w, v = np.meshgrid(0.5 * (x + 1), 0.5 * (x + 1), indexing="ij")
        tau, dw, dv, density = (a.ravel() for a in patch(w, v))
        weights = (density * np.outer(0.25 * wt, wt).ravel()) * self.scale**2
        parts = [(tau, dw, dv), (np.conj(tau), np.conj(dw), np.conj(dv))][: 2 if self.mirrored else 1]
        return Nodes(
            np.concatenate([self.points(t) for t, _, _ in parts]),
            np.concatenate([weights for _ in parts]),
            np.concatenate([self._tangent(t, a) for t, a, _ in parts]),
            np.concatenate([self._tangent(t, b) for t, _, b in parts]),
        )

    def area_per_cell(self, weights: np.ndarray) -> float:
        """Σ weights over the piece as an area per cubic cell of edge 1."""
        return float(np.sum(weights)) * self.per_cell / (2.0 * math.pi) ** 2

    def maximize(self, fun: Callable[[np.ndarray], np.ndarray], grids: tuple[int, int] = (17, 33),
                 floor: float = 1e-10) -> Maximum:
        """The largest value of ``fun`` (cell points (m, 3) → values (m,)) over the piece.

        From each of two uniform (w, v) grids, edges included, the best local maxima are refined
        by a compass search (a 3 × 3 stencil clipped to the square, shrunk where no neighbour is
        better) down to steps of 1e-10. The error is the two searches' difference plus the last
        step's gain, at least ``floor`` times the value (roundoff and the iterations' tolerances);
        the point's error adds how far the value stays within that error of the maximum, from
        the drop of ``fun`` over steps of 1e-3 on either side.
        """
        found = [self._search(fun, g) for g in grids]
        best = max(found, key=lambda r: r[0])
        other = min(found, key=lambda r: r[0])
        error = abs(best[0] - other[0]) + best[1] + floor * abs(best[0])
        value, _, w, v, mirror = best
        point = self.at(w, v, mirror)
        h = 1e-3
        probe_w = np.clip(np.array([w - h, w + h, w, w]), 0.0, 1.0)
        probe_v = np.clip(np.array([v, v, v - h, v + h]), 0.0, 1.0)
        probes = self.at(probe_w, probe_v, mirror)
        drop = np.maximum(value - fun(probes), 0.0)
        with np.errstate(divide="ignore"):
            frac = np.minimum(np.sqrt(error / drop), 1.0)
        spread = float(np.sum(np.linalg.norm(probes - point, axis=-1) * frac)) / 2.0
        # two searches ending at different values found different peaks: the point is uncertain by
        # their distance (equal values within the floor are one maximum reached at several points)
        moved = 0.0
        if abs(best[0] - other[0]) > floor * abs(best[0]):
            moved = float(np.linalg.norm(point - self.at(other[2], other[3], other[4])))
        return Maximum(value, error, point, spread + moved)

    def _search(self, fun: Callable[[np.ndarray], np.ndarray], grid: int,
                keep: int = 4) -> tuple[float, float, float, float, bool]:
        g = np.linspace(0.0, 1.0, grid)
        w, v = np.meshgrid(g, g, indexing="ij")
        cands: list[tuple[float, bool, float, float]] = []
        for mirror in ([False, True] if self.mirrored else [False]):
            vals = fun(self.at(w.ravel(), v.ravel(), mirror)).reshape(grid, grid)
            padded = np.pad(vals, 1, constant_values=-np.inf)
            peak = np.ones_like(vals, dtype=bool)
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    peak &= vals >= padded[1 + di: 1 + di + grid, 1 + dj: 1 + dj + grid]
            cands += [(float(vals[i, j]), mirror, g[i], g[j]) for i, j in zip(*np.nonzero(peak))]
        cands = sorted(cands, key=lambda c: -c[0])[:keep]
        cw = np.array([c[2] for c in cands])
        cv = np.array([c[3] for c in cands])
        cm = np.array([c[1] for c in cands])
        best = np.array([c[0] for c in cands])
        offsets = np.array([-1.0, 0.0, 1.0])
        h = np.full(len(cands), 1.0 / (grid - 1))
        gain = np.zeros(len(cands))
        rows = np.arange(len(cands))
        for _ in range(400):
            if np.all(h < 1e-10):
                break
            sw = np.clip(cw[:, None, None] + h[:, None, None] * offsets[None, :, None], 0.0, 1.0) + 0 * offsets
            sv = np.clip(cv[:, None, None] + h[:, None, None] * offsets[None, None, :], 0.0, 1.0) + 0 * offsets[:, None]
            sm = np.broadcast_to(cm[:, None, None], sw.shape)
            vals = fun(self.at(sw.ravel(), sv.ravel(), sm.ravel())).reshape(len(cands), 9)
            k = np.argmax(vals, axis=1)
            moved = vals[rows, k] > best
            cw = np.where(moved, sw.reshape(len(cands), 9)[rows, k], cw)
            cv = np.where(moved, sv.reshape(len(cands), 9)[rows, k], cv)
            gain = np.where(moved, vals[rows, k] - best, gain)  # the last step's gain
            best = np.maximum(vals[rows, k], best)
            h = np.where(moved, h, 0.5 * h)  # compass search: shrink only where no neighbour is better
        i = int(np.argmax(best))
        return float(best[i]), float(gain[i]), float(cw[i]), float(cv[i]), bool(cm[i])
