"""The drawn field of a scene in float64 numpy: what shaders/lib/surfaces.glsl's ``field`` and
``gradient`` compute in float32, for the exact geometry of meshes.

The *drawn field* g is the one the tracer finds the zero of:

- a sheet |f − c| < T: g = T − |f − c| (positive inside the sheet);
- a solid f > c: g = f − c; a solid f < c: g = c − f (positive inside);
- a bare surface f = c: the surface's own field (f − c for the trigonometric polynomials and the
  sham Schwarz surface; the others' own fields, :mod:`raymarch.model.own_fields`, named by
  their catalogue entries).

Sheets and solids exist for the trigonometric polynomials only (:data:`raymarch.model.nodal.SOLID_SURFACES`),
so their fields always come from a :class:`~raymarch.model.trigpoly.TrigPoly`.
"""

from __future__ import annotations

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
    #: g alone, where it costs less than g and its gradient (a polynomial's needs no sines)
    value_only: Callable[[np.ndarray], np.ndarray] | None = None

    def value(self, points: np.ndarray) -> np.ndarray:
        """g at ``points``."""
        points = np.asarray(points, dtype=np.float64)
        return self.evaluate(points)[0] if self.value_only is None else self.value_only(points)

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
    own = scene.family.own_field
    if own is None:
        raise UsageError(f"there is no float64 field of the {scene.surface} surface to mesh")
    field = own(scene.parameters)
    return DrawnField("surface", field.evaluate, field.lipschitz, None, (0.0,))


# -- trigonometric polynomials ----------------------------------------------------------------------
def _poly_terms(poly: TrigPoly) -> tuple[Evaluate, Callable[[np.ndarray], np.ndarray]]:
    """f and ∇f of ``poly`` from one cosine and one sine per term and point, and f alone from the
    cosines (the phases of all terms at once as one product with the frequencies)."""
    w = np.array([[float(c) for c in t.frequency] for t in poly.terms], dtype=np.float64).reshape(-1, 3)
    a = np.array([t.amplitude for t in poly.terms], dtype=np.float64)
    phi = np.array([t.phase for t in poly.terms], dtype=np.float64)

    def evaluate(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        theta = points @ w.T + phi
        return poly.constant + np.cos(theta) @ a, -(np.sin(theta) * a) @ w

    def value(points: np.ndarray) -> np.ndarray:
        return poly.constant + np.cos(points @ w.T + phi) @ a

    return evaluate, value


def _poly_field(poly: TrigPoly, region: Region) -> DrawnField:
    terms, values = _poly_terms(poly)

    def value(points: np.ndarray) -> np.ndarray:
        return region.inside(values(points) - region.level)

    def evaluate(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        f, grad = terms(points)
        h = f - region.level
        if region.kind == "sheet":
            inward = np.where(h >= 0.0, -1.0, 1.0)  # w − |h| grows towards h = 0
            return region.inside(h), inward[..., None] * grad
        return region.inside(h), region.sign * grad

    return DrawnField(region.kind, evaluate, poly.lipschitz(), poly, region.levels, value)


