"""Measures of a trigonometric polynomial's zero set that need no GL: mean curvature at points,
the nearest points of the set and the derivative of that map, the repeat length of the set, and
its area per unit cell. Shared by the model
(:mod:`raymarch.model.minimal`) and the script that fits the true surfaces."""

from __future__ import annotations

import math

import numpy as np

from .trigpoly import TrigPoly

PERIOD = 2.0 * math.pi


def mean_curvature(poly: TrigPoly, points: np.ndarray) -> np.ndarray:
    """Mean curvature of the level set through each point: (|∇f|² tr H − ∇fᵀH∇f)/(2|∇f|³)."""
    p = np.asarray(points, dtype=np.float64)
    g = poly.gradient(p)
    h = poly.hessian(p)
    g2 = np.sum(g * g, axis=-1)
    return (g2 * np.trace(h, axis1=-2, axis2=-1) - np.einsum("...i,...ij,...j->...", g, h, g)) / (2.0 * g2**1.5)


def closest_point(poly: TrigPoly, points: np.ndarray, tol: float = 1e-13) -> tuple[np.ndarray, np.ndarray]:
    """Signed Euclidean distance from ``points`` to the zero set of ``poly`` and the nearest points.

    Newton steps along ∇f reach the surface (until a step is below ``tol``, at most 20); then,
    until p − q is normal to the surface at q (tangential part below ``tol``, at most 60 rounds),
    q moves to the point of its tangent plane nearest p and back onto the surface. The sign is
    that of f(p). Converges where the distance is small compared with the radii of curvature.
    """
    p = np.asarray(points, dtype=np.float64)
    q = p.copy()
    g = poly.gradient(q)
    for _ in range(60):
        for _ in range(20):
            step = (poly.value(q) / np.sum(g * g, axis=-1))[..., None] * g
            q = q - step
            g = poly.gradient(q)
            if not np.any(np.linalg.norm(step, axis=-1) > tol):
                break
        n = g / np.linalg.norm(g, axis=-1, keepdims=True)
        r = p - q
        tangential = r - np.sum(r * n, axis=-1, keepdims=True) * n
        if not np.any(np.linalg.norm(tangential, axis=-1) > tol):
            break
        q = q + tangential
        g = poly.gradient(q)
    return np.sign(poly.value(p)) * np.linalg.norm(p - q, axis=-1), q


def projected_tangents(poly: TrigPoly, points: np.ndarray, feet: np.ndarray, tangents: np.ndarray) -> np.ndarray:
    """The derivative of the nearest-point map onto the zero set along ``tangents`` at ``points``.

    With n = ∇f/|∇f| and the shape operator W = P H_f P/|∇f| (P = I − nnᵀ) at the foot q and
    p − q = d n, the map p ↦ q has derivative (I + dW)⁻¹P. ``feet`` from :func:`closest_point`.
    """
    q = np.asarray(feet, dtype=np.float64)
    g = poly.gradient(q)
    norm = np.linalg.norm(g, axis=-1)
    n = g / norm[..., None]
    proj = np.eye(3) - n[..., :, None] * n[..., None, :]
    shape = proj @ poly.hessian(q) @ proj / norm[..., None, None]
    d = np.sum((np.asarray(points, dtype=np.float64) - q) * n, axis=-1)
    rhs = proj @ np.asarray(tangents, dtype=np.float64)[..., None]
    return np.asarray(np.linalg.solve(np.eye(3) + d[..., None, None] * shape, rhs)[..., 0])


def set_period(poly: TrigPoly) -> float:
    """The smallest L in (2π, π, π/2) such that translating by L along each axis maps f to ±f."""
    p = np.random.default_rng(3).uniform(0, PERIOD, (12, 3))
    f0 = poly.value(p)
    best = PERIOD
    for length in (math.pi, math.pi / 2):
        ok = True
        for axis in np.eye(3):
            f1 = poly.value(p + length * axis)
            ok = ok and bool(np.allclose(f1, f0, atol=1e-9) or np.allclose(f1, -f0, atol=1e-9))
        if ok:
            best = length
    return best


def level_set_area(poly: TrigPoly, scale: float = 1.0, n: int = 96) -> float:
    """Area of the zero set per cubic cell of edge 1 (its area in [0, 2π]³ divided by (2π)²).

    A = ∫ δ(f)|∇f| dV with δ a Gaussian of width ε, f divided by ``scale`` (pass its mean |∇f|
    on the surface so that ε is a length). The periodic trapezoid rule on an n³ grid over the
    cube of edge L that repeats the zero set (π for Schwarz D, 2π otherwise) is spectrally
    accurate for the smooth integrand; seven widths ε = (0.08 … 0.2)·L/2π and a cubic fit in ε²
    extrapolate to ε = 0. On the stored true fields it reproduces the exact areas to about 2e-5.
    The same method as ``scripts/fit_minimal.py``.
    """
    length = set_period(poly)
    g = (np.arange(n) + 0.5) * length / n
    x, y = np.meshgrid(g, g, indexing="ij")
    f = np.empty((n, n * n))
    gn = np.empty((n, n * n))
    for i, z in enumerate(g):
        p = np.stack([x.ravel(), y.ravel(), np.full(n * n, z)], -1)
        f[i] = poly.value(p) / scale
        gn[i] = np.linalg.norm(poly.gradient(p), axis=1) / scale
    eps = np.linspace(0.08, 0.2, 7) * length / PERIOD
    vals = [float(np.mean(np.exp(-0.5 * (f / e) ** 2) / (e * math.sqrt(2 * math.pi)) * gn)) for e in eps]
    coef = np.linalg.lstsq(np.vander(eps**2, 4, increasing=True), np.array(vals), rcond=None)[0]
    return float(coef[0]) * PERIOD
