"""An independent float64 reference for the ``ao`` AOV: ambient occlusion as a measured quantity.

ao(p) is the fraction of the cosine-weighted hemisphere around the normal at p (on the eye's
side) that is open: no drawn geometry (inside the clip box) within R along the direction
(docs/math.md §6). Here it is estimated in float64 numpy, with nothing from the shader:

* hit points from the renderer's depth, placed on the surface by Newton's method along the
  camera ray in float64, normals from the float64 gradient;
* directions cosine-distributed by Malley's method from a jittered grid of the unit square,
  jittered afresh for every point (another sampling than the shader's);
* each direction marched at a fine fixed step from p + lift n to min(R, the exit from the box),
  a sign change of the drawn field anywhere on the way closing it (located by bisection, so a
  crossing at the very end of the reach counts only if it lies before R).

Fields: the surfaces of ``tests/reference.py`` (schwarz, triple-cos, lame) and the nodal
surfaces of ``tests/reference_nodal.py``, bare or as solids and sheets.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

import reference as ref
import reference_nodal as nodal

Field = Callable[[np.ndarray], np.ndarray]


def drawn_field(surface: str, params: dict, c: float = 0.0, thickness: float = 0.0) -> Field:
    """The field whose sign changes on the drawn surface: f - c, or T - |f - c| for a sheet
    (a solid draws +-(f - c), whose sign changes in the same places)."""
    if surface in ("schwarz", "triple-cos", "lame"):
        def level(p: np.ndarray) -> np.ndarray:  # reference.field already subtracts its level c
            return ref.field(surface, {**params, "c": c}, p)
    else:
        f = nodal.BUILTINS[surface]

        def level(p: np.ndarray) -> np.ndarray:
            return nodal.evaluate(f, p) - c
    if thickness > 0.0:
        return lambda p: thickness - np.abs(level(p))
    return level


def numeric_gradient(field: Field, p: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences of ``field`` at points (..., 3), float64."""
    out = np.empty(p.shape, dtype=np.float64)
    for axis in range(3):
        step = np.zeros(3)
        step[axis] = h
        out[..., axis] = (field(p + step) - field(p - step)) / (2.0 * h)
    return out


def box_exit(start: np.ndarray, dirs: np.ndarray, bound: float | None) -> np.ndarray:
    """Where rays from points inside [-B, B]^3 leave it (inf without a box)."""
    if bound is None:
        return np.full(dirs.shape[:-1], np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dirs > 0.0, (bound - start) / dirs, np.where(dirs < 0.0, (-bound - start) / dirs, np.inf))
    return np.maximum(np.min(t, axis=-1), 0.0)


def cosine_directions(normals: np.ndarray, per_side: int, rng: np.random.Generator) -> np.ndarray:
    """(P, per_side^2, 3) unit directions around each unit normal, cosine-distributed: a
    per_side x per_side grid of the unit square, jittered afresh for each point, through Malley's
    method."""
    count = len(normals)
    rows = np.arange(per_side)[None, :, None]  # the grid's cell (i, j): u1 in row i, u2 in column j
    columns = np.arange(per_side)[None, None, :]
    u1 = ((rows + rng.random((count, per_side, per_side))) / per_side).reshape(count, -1)
    u2 = ((columns + rng.random((count, per_side, per_side))) / per_side).reshape(count, -1)
    r = np.sqrt(u1)
    local = np.stack([r * np.cos(2 * math.pi * u2), r * np.sin(2 * math.pi * u2), np.sqrt(1.0 - u1)], axis=-1)
    helper = np.where(np.abs(normals[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    t1 = np.cross(normals, helper)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    t2 = np.cross(normals, t1)
    return local[..., :1] * t1[:, None] + local[..., 1:2] * t2[:, None] + local[..., 2:] * normals[:, None]


def open_fraction(field: Field, points: np.ndarray, normals: np.ndarray, radius: float, bound: float | None,
                  lift: float, per_side: int = 16, steps: int = 192, seed: int = 1) -> np.ndarray:
    """ao at each point (P, 3) with unit normals facing the eye (P, 3): the open share of
    per_side^2 cosine-distributed directions, each marched in ``steps`` equal steps up to
    min(radius, the box's exit) from ``points + lift * normals``."""
    rng = np.random.default_rng(seed)
    dirs = cosine_directions(normals, per_side, rng)                  # (P, M, 3)
    start = (points + lift * normals)[:, None, :]                      # (P, 1, 3)
    end = np.minimum(radius, box_exit(np.broadcast_to(start, dirs.shape), dirs, bound))  # (P, M)
    start_value = field(start)[..., 0]                                 # (P,)
    sign = np.where(start_value >= 0.0, 1.0, -1.0)[:, None]
    closed = np.zeros(end.shape, dtype=bool)
    previous = np.zeros(end.shape)
    for k in range(1, steps + 1):
        t = end * (k / steps)
        crossed = (field(start + t[..., None] * dirs) * sign <= 0.0) & ~closed
        if crossed.any():
            # Bisect the step to place the crossing (it lies within the reach by construction).
            lo, hi = previous[crossed], t[crossed]
            s = np.broadcast_to(start, dirs.shape)[crossed]
            d = dirs[crossed]
            sg = np.broadcast_to(sign, end.shape)[crossed]
            for _ in range(30):
                mid = 0.5 * (lo + hi)
                inside = field(s + mid[:, None] * d) * sg <= 0.0
                hi = np.where(inside, mid, hi)
                lo = np.where(inside, lo, mid)
            closed[crossed] = hi <= end[crossed]
        previous = t
    return 1.0 - closed.mean(axis=-1)


def hit_points(field: Field, eye: np.ndarray, dirs: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """Points on the surface for rays eye + t dirs with t from a float32 depth: Newton along each ray in float64."""
    t = depth.astype(np.float64)
    for _ in range(4):
        p = eye + t[:, None] * dirs
        slope = np.sum(numeric_gradient(field, p) * dirs, axis=-1)
        step = np.where(np.abs(slope) > 1e-9, field(p) / np.where(slope == 0.0, 1.0, slope), 0.0)
        t = t - np.clip(step, -1e-3 * (1 + t), 1e-3 * (1 + t))
    return eye + t[:, None] * dirs


def reference_ao(field: Field, camera, size: tuple[int, int], depth: np.ndarray, radius: float,
                 bound: float | None, lift: float, pixels: np.ndarray, **options) -> np.ndarray:
    """ao at the chosen hit ``pixels`` ((K, 2) rows and columns) of a picture of ``size`` drawn by
    ``camera`` (a raymarch Camera, read for its eye, target, up and fov)."""
    eye, dirs = ref.rays(camera.eye, camera.target, camera.up, camera.fov, *size)
    rows, cols = pixels[:, 0], pixels[:, 1]
    ray = dirs[rows, cols]
    points = hit_points(field, eye, ray, depth[rows, cols])
    normals = numeric_gradient(field, points)
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    normals = np.where((np.sum(normals * ray, axis=-1) > 0.0)[:, None], -normals, normals)
    return open_fraction(field, points, normals, radius, bound, lift, **options)


def sphere_ao(radius: float, sphere: float) -> float:
    """The closed form on the inside of a sphere of radius rho: a direction at angle theta from the
    normal meets the sphere after the chord 2 rho cos theta, so ao = 1 - (R / 2 rho)^2 for R <= 2 rho."""
    return 1.0 - min(radius / (2.0 * sphere), 1.0) ** 2


def mucube_ao(camera, size: tuple[int, int], pixels: np.ndarray, radius: float, bound: float | None, lift: float,
              **options) -> np.ndarray:
    """ao of the mucube at ``pixels`` of the picture, its hits, normals and sides from the exact grid
    walk of ``tests/reference_mucube.py`` (the side changes at every face: a crossing)."""
    import reference_mucube as mucube

    eye, dirs = ref.rays(camera.eye, camera.target, camera.up, camera.fov, *size)
    ray = dirs[pixels[:, 0], pixels[:, 1]]
    hits = mucube.trace_rays(eye, ray, bound, far=camera.far)
    points = eye + hits.depth[:, None] * ray
    normals = hits.normal * np.where(np.sum(hits.normal * ray, axis=-1) > 0.0, -1.0, 1.0)[:, None]
    return open_fraction(lambda p: mucube.side(p).astype(np.float64), points, normals, radius, bound, lift, **options)
