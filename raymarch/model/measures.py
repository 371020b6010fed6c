"""Measures of a trigonometric polynomial's zero set that need no GL: mean curvature at points,
the repeat length of the set, and its area per unit cell. Shared by the model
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
