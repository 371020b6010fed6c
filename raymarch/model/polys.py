"""The trigonometric polynomial a scene draws: a nodal surface's, a formula's, or a blend of a
sham with its true minimal surface."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .minimal import MINIMAL, blend
from .nodal import BUILTINS, CURVATURE_COLORS, curvatures, parsed, surface_points
from .trigpoly import TrigPoly

#: Each sham's true minimal surface (for --color-by true-distance).
TRUE_SURFACES = {surface.sham: name for name, surface in MINIMAL.items()}


def scene_poly(surface: str, formula: str | None, as_solid: bool, blend_value: float = 1.0) -> TrigPoly | None:
    """The polynomial a scene with ``surface`` (and ``formula``, or ``blend_value`` for a true
    minimal surface) draws through the nodal engine; the sham Schwarz surface only when it is
    drawn as a sheet or solid or coloured by its distance to the true surface (``as_solid``)."""
    if surface == "formula":
        return parsed(formula) if formula is not None else None
    if surface in MINIMAL:
        return blend(surface, blend_value)
    if surface in BUILTINS and (surface != "schwarz" or as_solid):
        return BUILTINS[surface].poly()
    return None


def true_poly(surface: str, blend_value: float = 1.0) -> TrigPoly | None:
    """The true minimal surface that a scene's surface approximates (its sham's, or a blend's
    own), for colouring by the distance to it; None where there is none."""
    if surface in MINIMAL:
        return MINIMAL[surface].poly
    if surface in TRUE_SURFACES:
        return MINIMAL[TRUE_SURFACES[surface]].poly
    return None


def default_color_range(scene: Any) -> tuple[float, float]:
    """The range ``--color-by`` maps onto the colormap when none is given: for curvatures the
    2nd to 98th percentile over points of the drawn surfaces (symmetric about 0 for the mean
    curvature), found without drawing; for x, y, z the clip box (or the period cell)."""
    box = scene.clip_box()
    half = float(np.max(np.abs(box))) if box is not None else (scene.period() or 2.0 * math.pi) / 2.0
    if scene.color_by == "true-distance":
        poly, truth = scene.poly(), scene.true_poly()
        points = surface_points(poly, scene.c, half) if poly is not None else np.zeros((0, 3))
        if truth is None or len(points) < 10:
            return (-0.1, 0.1)
        distance = truth.value(points) / np.maximum(np.linalg.norm(truth.gradient(points), axis=-1), 1e-12)
        reach = float(np.quantile(np.abs(distance), 0.98)) or 1e-6
        return (-reach, reach)
    if scene.color_by not in CURVATURE_COLORS:
        if box is not None and scene.color_by in ("x", "y", "z"):
            axis = "xyz".index(scene.color_by)
            return (float(box[0][axis]), float(box[1][axis]))
        return (-half, half)
    poly = scene_poly(scene.surface, scene.formula, True, scene.blend)
    assert poly is not None
    points = np.concatenate([surface_points(poly, level, half) for level in scene.region.levels])
    if len(points) < 10:
        return (-1.0, 1.0)
    mean, gaussian = curvatures(poly, points)
    if scene.color_by == "mean-curvature":
        reach = float(np.quantile(np.abs(mean), 0.98)) or 1.0
        return (-reach, reach)
    low, high = (float(v) for v in np.quantile(gaussian, [0.02, 0.98]))
    return (low, high) if high > low else (low - 1.0, high + 1.0)
