"""The fields of the surfaces that are not trigonometric polynomials, in float64 numpy: what
``shaders/lib/surfaces.glsl``'s ``field_triple_cos``, ``field_lame`` and ``field_mucube``
compute in float32. Each surface's catalogue entry (:mod:`raymarch.model.surfaces`) names its
own; :func:`raymarch.model.fields.drawn_field` reads it from there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

__all__ = ["OwnField", "triple_cos_field", "lame_field", "mucube_field"]

Evaluate = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class OwnField:
    """A surface's own field g: ``evaluate(points)`` gives g and ∇g; ``lipschitz`` bounds |∇g|."""

    evaluate: Evaluate
    lipschitz: float


# -- the triple cos surface (surfaces.glsl: field_triple_cos) ----------------------------------------
def _sinc(a: np.ndarray | float) -> np.ndarray:
    """sin(a)/a (1 at 0)."""
    return np.sinc(np.asarray(a) / math.pi)


def _triple_cos(s: float, r: float, h: float) -> Evaluate:
    k = s * math.pi / r
    sr = r * float(_sinc(0.5 * k * r))
    gate = 1.0 if s >= 1.0 else 0.0
    offset = sr * sr + (2.0 * gate * h / (k * k) if k > 0.0 else 0.0)

    def evaluate(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        half = points * _sinc(0.5 * k * points)  # sin(k x / 2) / (k / 2)
        return offset - np.sum(half * half, axis=-1), -2.0 * half * np.cos(0.5 * k * points)

    return evaluate


def _triple_cos_lipschitz(s: float, r: float) -> float:
    k = s * math.pi / r
    return 2.0 * math.sqrt(3.0) / k if k > 0.0 else 2.0 * math.sqrt(3.0) * r


def triple_cos_field(values: Mapping[str, float]) -> OwnField:
    """The triple cos surface's field at the parameters s, r, h."""
    return OwnField(_triple_cos(values["s"], values["r"], values["h"]), _triple_cos_lipschitz(values["s"], values["r"]))


# -- the Lamé surface (surfaces.glsl: field_lame) ------------------------------------------------------
def _lame(p: float, r: float) -> Evaluate:
    def evaluate(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = np.abs(points)
        m = np.max(a, axis=-1)
        safe = np.where(m > 0.0, m, 1.0)[..., None]
        if math.isinf(p):
            axis = np.argmax(a, axis=-1)
            grad = np.zeros_like(points)
            np.put_along_axis(grad, axis[..., None], 1.0, axis=-1)
            return m - r, grad * np.sign(points)
        q = np.maximum(a / safe, 1e-30)
        norm = np.sum(q**p, axis=-1) ** (1.0 / p)
        grad = np.sign(points) * (q / norm[..., None]) ** (p - 1.0)
        return np.where(m > 0.0, m * norm, 0.0) - r, np.where(m[..., None] > 0.0, grad, 0.0)

    return evaluate


# -- the mucube {4,6|4} (surfaces.glsl: field_mucube) ---------------------------------------------------
def _rod(u: np.ndarray, v: np.ndarray, offset: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed distance to the nearest rod of a family in its cross-section (u, v), and its gradient."""
    qu = np.mod(u - offset + math.pi, 2.0 * math.pi) - math.pi
    qv = np.mod(v - offset + math.pi, 2.0 * math.pi) - math.pi
    du, dv = np.abs(qu) - 0.5 * math.pi, np.abs(qv) - 0.5 * math.pi
    ou, ov = np.maximum(du, 0.0), np.maximum(dv, 0.0)
    length = np.hypot(ou, ov)
    tu, tv = np.where(qu >= 0.0, 1.0, -1.0), np.where(qv >= 0.0, 1.0, -1.0)
    safe = np.where(length > 0.0, length, 1.0)
    outside = length > 0.0
    first = du >= dv
    dist = np.where(outside, length, np.where(first, du, dv))
    gu = np.where(outside, tu * ou / safe, np.where(first, tu, 0.0))
    gv = np.where(outside, tv * ov / safe, np.where(first, 0.0, tv))
    return dist, gu, gv


def _family(points: np.ndarray, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """The nearest rod of one family (offset 0: the positive side, π: the negative): distance, gradient."""
    x, y, z = points[..., 0], points[..., 1], points[..., 2]
    zero = np.zeros_like(x)
    da, ay, az = _rod(y, z, offset)  # rods along x
    db, bz, bx = _rod(z, x, offset)  # rods along y
    dc, cx, cy = _rod(x, y, offset)  # rods along z
    best = da
    grad = np.stack([zero, ay, az], axis=-1)
    take = db < best
    best = np.where(take, db, best)
    grad = np.where(take[..., None], np.stack([bx, zero, bz], axis=-1), grad)
    take = dc < best
    best = np.where(take, dc, best)
    grad = np.where(take[..., None], np.stack([cx, cy, zero], axis=-1), grad)
    return best, grad


def _mucube(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    positive, positive_grad = _family(points, 0.0)
    negative, negative_grad = _family(points, math.pi)
    inside = positive <= 0.0
    return np.where(inside, negative, -positive), np.where(inside[..., None], negative_grad, -positive_grad)


def lame_field(values: Mapping[str, float]) -> OwnField:
    """The Lamé surface's field at the parameters p, r (a distance-like norm: |∇g| <= sqrt 3)."""
    return OwnField(_lame(values["p"], values["r"]), math.sqrt(3.0))


def mucube_field(values: Mapping[str, float]) -> OwnField:
    """The mucube's signed distance (|∇g| = 1)."""
    return OwnField(_mucube, 1.0)
