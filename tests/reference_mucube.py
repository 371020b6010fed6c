"""Independent float64 reference for the mucube {4,6|4}, for the tests.

Self-contained on purpose: it imports nothing from ``raymarch`` and does not read the GLSL, and it
uses a different method from the shader. The shader evaluates a signed distance to rods and
sphere-traces it; this module walks each ray through the grid of cubes and reports where the
cube's class changes.

The structure (docs/math.md §3): space is tiled by cubes of side pi centred on the lattice
pi Z^3. The cube centred at pi (a, b, c) belongs to the positive side when at most one of the
integers a, b, c is odd (there cos x + cos y + cos z is 3 or 1 at the centre, > 0), to the
negative side otherwise (-1 or -3). The mucube is the set of square faces shared by a positive and
a negative cube; the faces lie in the planes x, y or z = pi/2 + m pi. Its square centres are the
points like (pi, pi/2, 0), its vertices the points like (pi/2, pi/2, pi/2): all on the sham
Schwarz surface.

* :func:`side` gives the class (+1 / -1) of the cube containing each point.
* :func:`signed_distance` is the exact Euclidean distance to the faces, signed by the side,
  computed by brute force over the cubes of the other class nearby.
* :func:`trace_rays` casts rays with an exact grid walk (Amanatides and Woo): the first face
  crossed where the class changes is the hit; depth is exact to float64 rounding, the normal is
  the face's axis oriented towards the positive side, ``side`` the class at the ray's start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

PI = math.pi


@dataclass
class Reference:
    depth: np.ndarray   # (...) float64, +inf on a miss
    normal: np.ndarray  # (..., 3) float64, NaN on a miss
    side: np.ndarray    # (...) int8, 0 on a miss


def cube_index(points) -> np.ndarray:
    """Integer (a, b, c) of the cube centred at pi (a, b, c) that contains each point."""
    return np.floor(np.asarray(points, dtype=np.float64) / PI + 0.5).astype(np.int64)


def index_side(index) -> np.ndarray:
    odd = (np.asarray(index) % 2 != 0).sum(axis=-1)
    return np.where(odd <= 1, 1, -1).astype(np.int8)


def side(points) -> np.ndarray:
    """+1 where the point's cube is on the positive side, -1 on the negative side."""
    return index_side(cube_index(points))


def _box_distance(points, centres) -> np.ndarray:
    """Distance from points (N, 3) to the closed cubes of side pi at centres (N, K, 3)."""
    outside = np.maximum(np.abs(points[:, None, :] - centres) - PI / 2, 0.0)
    return np.sqrt((outside * outside).sum(axis=-1))


def signed_distance(points) -> np.ndarray:
    """Exact signed distance to the mucube: + on the positive side, by brute force."""
    p = np.asarray(points, dtype=np.float64)
    shape = p.shape[:-1]
    p = p.reshape(-1, 3)
    own = cube_index(p)
    here = index_side(own)
    offsets = np.stack(np.meshgrid(*(np.arange(-2, 3),) * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    neighbours = own[:, None, :] + offsets[None, :, :]                  # (N, 125, 3)
    other = index_side(neighbours) != here[:, None]
    distance = np.where(other, _box_distance(p, neighbours * PI), np.inf).min(axis=1)
    return (here * distance).reshape(shape)


def _box_interval(o, d, bound):
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = (-bound - o) / d
        tb = (bound - o) / d
    lo = np.where(d == 0.0, np.where(np.abs(o) <= bound, -np.inf, np.inf), np.minimum(ta, tb))
    hi = np.where(d == 0.0, np.where(np.abs(o) <= bound, np.inf, -np.inf), np.maximum(ta, tb))
    return lo.max(axis=-1), hi.min(axis=-1)


def trace_rays(origin, dirs, bounds, far: float = 100.0) -> Reference:
    """Cast rays from origin (3,) along dirs (..., 3) against the mucube clipped to [-B, B]^3
    (``bounds`` = B, or None for the unbounded lattice)."""
    dirs = np.asarray(dirs, dtype=np.float64)
    shape = dirs.shape[:-1]
    d = dirs.reshape(-1, 3)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    n = d.shape[0]
    o = np.broadcast_to(np.asarray(origin, dtype=np.float64), d.shape).copy()
    t0, t1 = np.zeros(n), np.full(n, float(far))
    if bounds is not None:
        lo, hi = _box_interval(o, d, float(bounds))
        t0, t1 = np.maximum(lo, 0.0), np.minimum(hi, float(far))
    depth = np.full(n, np.inf)
    normal = np.full((n, 3), np.nan)
    start_side = np.zeros(n, dtype=np.int8)

    live = np.nonzero(t0 < t1)[0]
    start = o[live] + t0[live, None] * d[live]
    index = cube_index(start)
    first = index_side(index)
    start_side[live] = first
    step = np.where(d[live] >= 0.0, 1, -1)
    with np.errstate(divide="ignore"):
        # Parameter of the next face plane along each axis, and the spacing between them.
        plane = (index + 0.5 * step) * PI
        t_next = np.where(d[live] != 0.0, (plane - o[live]) / d[live], np.inf)
        t_delta = np.where(d[live] != 0.0, PI / np.abs(d[live]), np.inf)
    end = t1[live]
    rows = np.arange(live.size)
    while live.size:
        axis = t_next.argmin(axis=1)
        t = t_next[rows, axis]
        inside = t < end
        index[rows, axis] += step[rows, axis]
        t_next[rows, axis] += t_delta[rows, axis]
        new_side = index_side(index)
        hit = inside & (new_side != first)
        if hit.any():
            which = live[hit]
            depth[which] = t[hit]
            face = np.zeros((hit.sum(), 3))
            face[np.arange(hit.sum()), axis[hit]] = (new_side[hit] * step[hit, axis[hit]]).astype(np.float64)
            normal[which] = face
        keep = inside & ~hit
        live, index, first, step, t_next, t_delta, end = (
            live[keep], index[keep], first[keep], step[keep], t_next[keep], t_delta[keep], end[keep])
        rows = np.arange(live.size)
    start_side[~np.isfinite(depth)] = 0
    return Reference(depth=depth.reshape(shape), normal=normal.reshape(shape + (3,)), side=start_side.reshape(shape))
