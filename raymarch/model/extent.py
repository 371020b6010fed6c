"""Where a scene draws: points that bound its visible geometry (the surface, sheet or solid
cut by the clip box), in float64, for framing (:mod:`raymarch.model.framing`).

The drawn field g (:mod:`raymarch.model.fields`) is sampled on a grid over the box (its outer
layer on the box faces). The points are

- on every grid edge where g changes sign, the crossing by linear interpolation: points of the
  level set, and on the box faces points of its boundary curves;
- for a sheet, also the crossings of its mid-surface f = c (a sheet thinner than a grid step is
  still found);
- for a sheet or a solid, the grid points inside it (g >= 0) that have a neighbour outside or lie
  on the box: the caps where it meets the box, its corners included.

The convex hull of these points is what a camera has to show (a perspective view keeps convex
hulls), and it lies within a fraction of a grid step squared of the true one. What is small
against the box is sampled again over its own bounding box, so a speck is as exact as a box
filler; when the grid sees nothing, the field's Lipschitz bound says where it may still be.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import UsageError
from .fields import DrawnField, drawn_field
from .scene import Scene
from .trigpoly import TrigPoly

__all__ = ["drawn_points", "sample_region", "field_on_grid"]

#: Grid points per side (odd: the box centre is a grid point).
BASE_POINTS = 49
#: Where the grid saw nothing, the cells the Lipschitz bound leaves possible are sampled again
#: only when their box is at most this fraction of the region's size (a speck between the grid
#: points); a bound too loose to rule out more is taken to mean that nothing is drawn.
SHRINK = 0.75
#: Numbers in one slab of a grid's evaluation (:func:`_slabs`).
SLAB = 8192
#: A geometry narrower than this fraction of the sampled region is sampled again over its own box.
ZOOM_BELOW = 0.5
#: Rounds of sampling again (zooming in, or refining where nothing was seen).
MAX_ROUNDS = 5
#: A surface without a clip box (the Lamé surface in [-r, r]³) is sampled this much beyond its box.
UNCLIPPED_SLACK = 0.02

Axes = tuple[np.ndarray, np.ndarray, np.ndarray]


def sample_region(scene: Scene) -> tuple[np.ndarray, np.ndarray] | None:
    """The box (low and high corners) that holds all ``scene`` draws: its clip box, or around a
    Lamé surface's own box [-r, r]³ when that is smaller; None for the unbounded lattice."""
    box = scene.clip_box()
    if scene.family.own_extent is not None:
        own = scene.family.own_extent(scene.parameters) * (1.0 + UNCLIPPED_SLACK)
        if box is None:
            return np.full(3, -own), np.full(3, own)
        return np.maximum(box[0], -own), np.minimum(box[1], own)
    return box


def _axes(low: np.ndarray, high: np.ndarray, n: int) -> Axes:
    """n points per side from ``low`` to ``high``, the ends exact."""
    out = []
    for lo, hi in zip(low, high):
        axis = np.linspace(lo, hi, n)
        axis[0], axis[-1] = lo, hi
        out.append(axis)
    return out[0], out[1], out[2]


def _poly_on_grid(poly: TrigPoly, axes: Axes) -> np.ndarray:
    """f on the tensor grid of ``axes``: Σ a e^{iφ} e^{iω_x x} e^{iω_y y} e^{iω_z z} as one product
    of matrices (a term costs one complex multiply-add per grid point)."""
    x, y, z = axes
    if not poly.terms:
        return np.full((len(x), len(y), len(z)), poly.constant)
    w = np.array([[float(c) for c in t.frequency] for t in poly.terms], dtype=np.float64)
    a = np.array([t.amplitude * complex(math.cos(t.phase), math.sin(t.phase)) for t in poly.terms])
    ex, ey, ez = (np.exp(1j * np.outer(w[:, i], axis)) for i, axis in enumerate(axes))
    out = np.empty((len(x), len(y), len(z)))
    for rows in _slabs(len(x), len(y) * max(len(z), len(a))):
        plane = (a[:, None, None] * ex[:, rows, None] * ey[:, None, :]).reshape(len(a), -1)
        out[rows] = poly.constant + (plane.T @ ez).real.reshape(-1, len(y), len(z))
    return out


def _slabs(count: int, per_row: int) -> list[slice]:
    """``count`` rows in slabs of at most about :data:`SLAB` numbers (``per_row`` in a row), so no
    intermediate array is large (large ones raise glibc's threshold for returning memory)."""
    step = max(1, SLAB // max(per_row, 1))
    return [slice(start, min(start + step, count)) for start in range(0, count, step)]


def field_on_grid(scene: Scene, field: DrawnField, axes: Axes) -> tuple[np.ndarray, np.ndarray | None]:
    """g on the grid of ``axes`` (shape (Nx, Ny, Nz)) and, for a sheet, f − c there (else None)."""
    if field.poly is None:
        x, y, z = axes
        values = np.empty((len(x), len(y), len(z)))
        for rows in _slabs(len(x), len(y) * len(z)):
            values[rows] = field.value(np.stack(np.meshgrid(x[rows], y, z, indexing="ij"), axis=-1))
        return values, None
    h = _poly_on_grid(field.poly, axes) - scene.c
    return scene.region.inside(h), h if field.kind == "sheet" else None


def _crossings(values: np.ndarray, axes: Axes) -> np.ndarray:
    """The points where ``values`` changes sign (>= 0 against < 0) along the grid edges."""
    found = []
    for k in range(3):
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[k], hi[k] = slice(None, -1), slice(1, None)
        g0, g1 = values[tuple(lo)], values[tuple(hi)]
        index = np.nonzero((g0 >= 0.0) != (g1 >= 0.0))
        if len(index[0]) == 0:
            continue
        a, b = g0[index], g1[index]
        coords = [axes[j][index[j]] for j in range(3)]
        coords[k] = coords[k] + a / (a - b) * (axes[k][index[k] + 1] - axes[k][index[k]])
        found.append(np.stack(coords, axis=-1))
    return np.concatenate(found) if found else np.zeros((0, 3))


def _inside_boundary(values: np.ndarray, axes: Axes) -> np.ndarray:
    """The grid points with g >= 0 that lie on the sampled box or next to one with g < 0."""
    inside = values >= 0.0
    keep = np.zeros_like(inside)
    keep[0], keep[-1], keep[:, 0], keep[:, -1], keep[:, :, 0], keep[:, :, -1] = (True,) * 6
    for k in range(3):
        outside = ~inside
        keep |= np.roll(outside, 1, axis=k) | np.roll(outside, -1, axis=k)
    keep &= inside
    index = np.nonzero(keep)
    return np.stack([axes[k][index[k]] for k in range(3)], axis=-1)


def _points(scene: Scene, field: DrawnField, axes: Axes) -> tuple[np.ndarray, np.ndarray]:
    """The bounding points seen on the grid of ``axes``, and g there."""
    values, middle = field_on_grid(scene, field, axes)
    found = [_crossings(values, axes)]
    if middle is not None:
        found.append(_crossings(middle, axes))
    if field.kind in ("sheet", "solid"):
        found.append(_inside_boundary(values, axes))
    return np.concatenate(found), values


def _possible(values: np.ndarray, axes: Axes, lipschitz: float) -> tuple[np.ndarray, np.ndarray] | None:
    """The box of the grid cells where, by the Lipschitz bound, g may vanish unseen: some corner
    within the bound's reach of zero over half the cell's diagonal; None if there is none."""
    steps = [np.diff(axis).max() for axis in axes]
    reach = lipschitz * 0.5 * math.sqrt(sum(s * s for s in steps))
    near = np.abs(values) <= reach
    cells = np.zeros(tuple(n - 1 for n in values.shape), dtype=bool)
    for corner in np.ndindex(2, 2, 2):
        cells |= near[tuple(slice(c, c + n - 1) for c, n in zip(corner, values.shape))]
    if not cells.any():
        return None
    index = np.nonzero(cells)
    low = np.array([axes[k][index[k].min()] for k in range(3)])
    high = np.array([axes[k][index[k].max() + 1] for k in range(3)])
    return low, high


def _regions(scene: Scene, low: np.ndarray, high: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Where to sample: the box, or for a box more than two periods wide its eight corner cubes
    one period wide. Every drawn point is then in the convex hull of the drawn points in the
    corner cubes: moved by whole periods along each axis towards a face in turn, it lands in one,
    and it lies between the two it reaches moving either way."""
    period = scene.period()
    if period is None or float(np.min(high - low)) <= 2.0 * period:
        return [(low, high)]
    cubes = []
    for corner in np.ndindex(2, 2, 2):
        side = np.array(corner, dtype=bool)
        cube_low = np.where(side, high - period, low)
        cubes.append((cube_low, np.where(side, high, low + period)))
    return cubes


def _sampled(scene: Scene, field: DrawnField, low: np.ndarray, high: np.ndarray) -> np.ndarray | None:
    """The bounding points of what is drawn in the box from ``low`` to ``high``: sampled again over
    their own box while they are small against it, and where the grid saw nothing, again over
    the cells where the Lipschitz bound says the field may vanish, where those are few."""
    box_low, box_high = low, high
    points: np.ndarray | None = None
    for _ in range(MAX_ROUNDS):
        axes = _axes(low, high, BASE_POINTS)
        found, values = _points(scene, field, axes)
        steps = np.array([np.diff(axis).max() for axis in axes])
        if len(found) == 0:
            if points is not None:  # zoomed in and lost it: keep what the coarser grid saw
                return points
            possible = _possible(values, axes, field.lipschitz)
            if possible is None:
                return None
            new_low, new_high = np.maximum(possible[0] - steps, box_low), np.minimum(possible[1] + steps, box_high)
            if np.max(new_high - new_low) > SHRINK * np.max(high - low):
                return None  # the bound says no more than the box: take it that nothing is drawn
            low, high = new_low, new_high
            continue
        points = found
        seen_low, seen_high = points.min(axis=0), points.max(axis=0)
        if np.max(seen_high - seen_low) >= ZOOM_BELOW * np.max(high - low):
            return points
        # Small against the region: sample again over its own box, a grid step and a half wider.
        low, high = np.maximum(seen_low - 1.5 * steps, box_low), np.minimum(seen_high + 1.5 * steps, box_high)
    return points


def drawn_points(scene: Scene) -> np.ndarray | None:
    """Points (K, 3) whose convex hull is, to within a small fraction of a grid step, that of
    what ``scene`` draws inside its clip box; None for the unbounded lattice, a surface with no
    float64 field, or a box in which nothing is drawn."""
    region = sample_region(scene)
    if region is None:
        return None
    try:
        field = drawn_field(scene)
    except UsageError:
        return None
    found = [_sampled(scene, field, low, high) for low, high in _regions(scene, *region)]
    points = [p for p in found if p is not None]
    return np.concatenate(points) if points else None
