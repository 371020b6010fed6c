"""The drawn field of a scene in float64 numpy: what shaders/lib/surfaces.glsl's ``field`` and
``gradient`` compute in float32, for the exact geometry of meshes.

The *drawn field* g is the one the tracer finds the zero of:

- a sheet |f − c| < T: g = T − |f − c| (positive inside the sheet);
- a solid f > c: g = f − c; a solid f < c: g = c − f (positive inside);
- a bare surface f = c: the surface's own field (f − c for the trigonometric polynomials and the
  sham Schwarz surface; the triple cos, Lamé and mucube fields of surfaces.glsl for the others).

Sheets and solids exist for the trigonometric polynomials only (:data:`raymarch.model.nodal.SOLID_SURFACES`),
so their fields always come from a :class:`~raymarch.model.trigpoly.TrigPoly`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .errors import UsageError
from .polys import scene_poly
from .scene import Region, Scene
from .trigpoly import TrigPoly

__all__ = ["DrawnField", "drawn_field"]

Evaluate = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class DrawnField:
    """A scene's drawn field g in float64: ``evaluate(points)`` gives g (shape (...)) and ∇g
    (shape (..., 3)) at points of shape (..., 3).

    ``kind`` is 'sheet', 'solid' or 'surface' (a bare surface: its mesh is open); ``lipschitz``
    bounds |∇g| (an upper bound, used to size tolerances); ``poly`` is the trigonometric
    polynomial f where there is one; ``levels`` are the values of f on the drawn boundary
    (c − T and c + T for a sheet, c otherwise), for a polynomial.
    """

    kind: str
    evaluate: Evaluate
    lipschitz: float
    poly: TrigPoly | None
    levels: tuple[float, ...]

    def value(self, points: np.ndarray) -> np.ndarray:
        """g at ``points``."""
        return self.evaluate(np.asarray(points, dtype=np.float64))[0]

    def gradient(self, points: np.ndarray) -> np.ndarray:
        """∇g at ``points``."""
        return self.evaluate(np.asarray(points, dtype=np.float64))[1]


def drawn_field(scene: Scene) -> DrawnField:
    """The drawn field of ``scene``; a UsageError for a surface with no float64 field here."""
    poly = scene_poly(scene.surface, scene.formula, True, scene.blend)
    if scene.capped and poly is None:  # Scene refuses these already; kept for callers that build fields by hand
        raise UsageError(f"sheets and solids are meshed for trigonometric polynomials, not {scene.surface}")
    if poly is not None:
        return _poly_field(poly, scene.region)
    if scene.surface == "triple-cos":
        return DrawnField("surface", _triple_cos(scene.s, scene.r, scene.h), _triple_cos_lipschitz(scene.s, scene.r),
                          None, (0.0,))
    if scene.surface == "lame":
        return DrawnField("surface", _lame(scene.p, scene.r), math.sqrt(3.0), None, (0.0,))
    if scene.surface == "mucube":
        return DrawnField("surface", _mucube, 1.0, None, (0.0,))
    raise UsageError(f"there is no float64 field of the {scene.surface} surface to mesh")


# -- trigonometric polynomials ----------------------------------------------------------------------
def _poly_terms(poly: TrigPoly) -> Evaluate:
    """f and ∇f of ``poly`` from one cosine and one sine per term and point."""
    w = np.array([[float(c) for c in t.frequency] for t in poly.terms], dtype=np.float64).reshape(-1, 3)
    a = np.array([t.amplitude for t in poly.terms], dtype=np.float64)
    phi = np.array([t.phase for t in poly.terms], dtype=np.float64)

    def evaluate(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        theta = points[..., 0, None] * w[:, 0] + points[..., 1, None] * w[:, 1] + points[..., 2, None] * w[:, 2] + phi
        value = poly.constant + np.cos(theta) @ a
        return value, -(np.sin(theta) * a) @ w

    return evaluate


def _poly_field(poly: TrigPoly, region: Region) -> DrawnField:
    terms = _poly_terms(poly)

    def evaluate(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        f, grad = terms(points)
        h = f - region.level
        if region.kind == "sheet":
            inward = np.where(h >= 0.0, -1.0, 1.0)  # w − |h| grows towards h = 0
            return region.inside(h), inward[..., None] * grad
        return region.inside(h), region.sign * grad

    return DrawnField(region.kind, evaluate, poly.lipschitz(), poly, region.levels)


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
