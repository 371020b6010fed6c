"""Triangle meshes of what raymarch draws inside its clip box: marching cubes of the sampled drawn
field, caps on the box faces, and every vertex moved onto the exact geometry in float64 along its
grid edge.

The solid of a sheet or a solid scene is S = {g > 0} ∩ box (the cube [−B, B]³ or any box), g
the drawn field (:mod:`raymarch.model.fields`). Its boundary is the level set g = 0 inside the
box and the caps, the parts of the box faces where g > 0. The mesh is built from samples of g on
a grid whose outer layers lie exactly on the box faces (:class:`Grid`):

1. Marching cubes (scikit-image, Lewiner) of g over the grid gives the level set inside the box,
   an open surface whose boundary lies on the box faces, in the face planes.
2. Each face is capped cell by cell: in a face cell the part where g > 0 is the convex polygon of
   its positive corners and of the crossings on its sides (a saddle cell is split the way marching
   cubes split it: its chords are read from the level-set mesh). The caps share the crossings with
   the level set, and the grid points on the box edges and corners with each other, so the mesh is
   closed, and the box edges and corners are exactly sharp.
3. Every level-set vertex is moved to the root of the float64 field on its own grid edge (a
   safeguarded Newton iteration inside the edge), at least EDGE_MARGIN of the edge from its ends:
   those on a box face stay in the face plane, those on a box edge on the edge; cap corners are
   grid points of the faces, exactly on them.

Samples whose magnitude is below a small fraction of a grid step's change of g are moved off zero
(keeping their sign, or taking their neighbours' where all six have the other). Every vertex stays
inside its grid edge, so every triangle lies in one grid cube, no two vertices coincide (in float32
either) and no triangle has zero area; triangles of different cubes meet only in shared corners
and edges. The result is a closed, consistently oriented 2-manifold with outward normals, which
:func:`closed_and_oriented` checks edge by edge here and :mod:`raymarch.model.meshcheck` in full as
written. A bare surface gives step 1 and 3 only: an open mesh.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import UsageError, install_hint
from .fields import DrawnField
from .meshcheck import bodies, closed_and_oriented, enclosed_volume

__all__ = ["EDGE_MARGIN", "MAX_RESOLUTION", "MIN_RESOLUTION", "MESH_EXTRA", "Grid", "Mesh", "check_resolution",
           "build_mesh", "bodies", "closed_and_oriented", "enclosed_volume"]

#: Most grid points per side: the samples are N³ float32, 512 MiB at N = 512 (the budget is 1 GiB).
MAX_RESOLUTION = 512
#: Fewest grid points per side.
MIN_RESOLUTION = 8
#: How to get marching cubes.
MESH_EXTRA = install_hint("mesh", "scikit-image")
#: Samples are kept at least this fraction of L·h away from zero (L: the field's Lipschitz bound).
_OFF_ZERO = 1e-3
#: Level-set vertices stay at least this fraction of a grid step inside their grid edge (or cube):
#: far enough from the grid points and from each other that float32 keeps them apart and their
#: triangles of positive area, at every resolution up to 512 (a grid step is 2B/511 there, a
#: float32 step about 2B/2^24: a thousandth of a grid step is some 30 of them).
EDGE_MARGIN = 1e-3
_NEWTON_STEPS = 12
_ROOT_STEPS = 60
_SETTLED = 1e-7


def check_resolution(value: object) -> int:
    """``value`` as a grid resolution (points per side of the box), or a UsageError."""
    if isinstance(value, bool) or not isinstance(value, int) or not MIN_RESOLUTION <= value <= MAX_RESOLUTION:
        raise UsageError(f"--resolution: {value!r} is outside {MIN_RESOLUTION}..{MAX_RESOLUTION} grid points per side "
                         f"(the samples take N^3 x 4 bytes: {MAX_RESOLUTION ** 3 * 4 // 2**20} MiB at N = {MAX_RESOLUTION})")
    return value


def _box_shape(sides: np.ndarray, n: int) -> tuple[int, ...]:
    h = float(sides.max()) / (n - 1)
    return tuple(n if side == sides.max() else max(2, int(np.ceil(side / h - 1e-9)) + 1) for side in sides)


@dataclass(frozen=True)
class Grid:
    """Grid points on a box, the first and last of every axis exactly on its faces: the cube
    [−half, half]³ with ``n`` per side, or (``box`` = (x0, y0, z0, x1, y1, z1), :meth:`for_box`)
    any box with ``n`` along its longest side 2·half, of step h = 2·half / (n − 1), and along each
    other side L the fewest whose step is at most h, ⌈L / h⌉ + 1 (at least 2)."""

    half: float
    n: int
    box: tuple[float, ...] | None = None

    @classmethod
    def for_box(cls, low: np.ndarray, high: np.ndarray, n: int) -> "Grid":
        """The grid of ``n`` points along the longest side of the box [low, high]."""
        box = tuple(float(x) for x in (*low, *high))
        return cls(0.5 * max(box[k + 3] - box[k] for k in range(3)), n, box)

    is_cube = property(lambda self: self.box is None, doc="Whether this is the cube [−half, half]³.")
    low = property(lambda self: np.full(3, -self.half) if self.box is None else np.array(self.box[:3]),
                   doc="The low corner (float64).")
    high = property(lambda self: np.full(3, self.half) if self.box is None else np.array(self.box[3:]),
                    doc="The high corner (float64).")
    sides = property(lambda self: self.high - self.low, doc="The side lengths.")
    shape = property(lambda self: (self.n,) * 3 if self.box is None else _box_shape(self.sides, self.n),
                     doc="Grid points along x, y and z.")
    step = property(lambda self: 2.0 * self.half / (self.n - 1), doc="The step along the longest side (the largest).")
    steps = property(lambda self: self.sides / (np.array(self.shape) - 1.0), doc="The step along each axis.")
    extent = property(lambda self: float(np.max(np.abs([self.low, self.high]))), doc="The largest |coordinate|.")
    volume = property(lambda self: (2.0 * self.half) ** 3 if self.box is None else float(np.prod(self.sides)),
                      doc="The box's volume.")

    def axis(self, k: int = 0) -> np.ndarray:
        """The coordinates of the grid points along axis ``k``, float64, the ends exactly on the faces."""
        low, high, count = float(self.low[k]), float(self.high[k]), self.shape[k]
        axis = low + (high - low) / (count - 1) * np.arange(count, dtype=np.float64)
        axis[0], axis[-1] = low, high
        return axis

    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The grid coordinates along x, y and z."""
        return self.axis(0), self.axis(1), self.axis(2)

    def at(self, index: np.ndarray) -> np.ndarray:
        """World positions of whole grid indices (V, 3), float64."""
        index = np.asarray(index, dtype=np.int64).reshape(-1, 3)
        return np.stack([self.axis(k)[index[:, k]] for k in range(3)], axis=-1)

    def positions(self, index: np.ndarray) -> np.ndarray:
        """World positions of (fractional) grid indices (V, 3), float64; whole end indices exactly on the faces."""
        index = np.asarray(index, dtype=np.float64)
        low, high, last = self.low, self.high, np.array(self.shape) - 1.0
        return np.where(index == 0, low, np.where(index == last, high, low + self.steps * index))


@dataclass(frozen=True)
class Mesh:
    """Triangles (``faces``, indices into ``vertices``, float64) with what each vertex lies on:
    ``on_level`` the level set g = 0, ``on_box`` (V, 3) which box face planes (per axis), and
    where it is in the grid: ``grid_axis`` 0, 1 or 2 for a vertex inside the grid edge from the
    grid point ``grid_index`` (V, 3) along that axis, −1 for a vertex at the grid point itself
    (a cap corner), 3 for a vertex inside the cube from that grid point (a centre of
    marching cubes' tunnels)."""

    vertices: np.ndarray
    faces: np.ndarray
    on_level: np.ndarray
    on_box: np.ndarray
    closed: bool
    grid_index: np.ndarray
    grid_axis: np.ndarray

    def distances(self, field: DrawnField, half: "float | Grid") -> np.ndarray:
        """Per vertex, the first-order distance from the exact geometry: for a closed mesh from the
        boundary of {g > 0} ∩ box (the cube [−half, half]³ or a Grid's), |min(g/|∇g|, depth in the box)|
        (0 on a cap); for an open one from the surface, |g|/|∇g|, plus how far it lies outside the box."""
        if len(self.vertices) == 0:
            return np.zeros(0)
        value, grad = field.evaluate(self.vertices)
        level = value / np.maximum(np.linalg.norm(grad, axis=-1), 1e-300)
        box = half if isinstance(half, Grid) else Grid(float(half), 2)
        inside = np.minimum(self.vertices - box.low, box.high - self.vertices).min(axis=-1)
        if self.closed:
            return np.abs(np.minimum(level, inside))
        return np.abs(level) + np.maximum(-inside, 0.0)


def _off_zero(values: np.ndarray, field: DrawnField, step: float) -> None:
    """Move samples within a small margin of zero to the margin, keeping the sign (in place);
    one whose neighbours in the grid all have the other sign takes theirs. The surface passes
    within a thousandth of a grid step of such a point, and its sign (float32 rounding) would
    make a speck of a body or a pinhole a thousandth of a grid step across, nothing a grid
    resolves (a gyroid solid through a corner of the box had one)."""
    margin = np.float32(_OFF_ZERO * step * max(field.lipschitz, 1e-6))
    found = []
    for i, slab in enumerate(values):  # slab by slab: no full-size temporaries
        near = np.abs(slab) < margin
        slab[near] = np.where(slab[near] < 0, -margin, margin)
        u, v = np.nonzero(near)
        found.append(np.stack([np.full(len(u), i), u, v], axis=1))
    points = np.concatenate(found)
    if len(points) == 0:
        return
    shape = np.array(values.shape)
    sign = values[points[:, 0], points[:, 1], points[:, 2]] > 0
    lonely = np.ones(len(points), dtype=bool)
    for axis in range(3):
        for offset in (-1, 1):
            other = points.copy()
            other[:, axis] += offset
            inside = (other[:, axis] >= 0) & (other[:, axis] < shape[axis])
            other = np.clip(other, 0, shape - 1)
            lonely &= ~inside | ((values[other[:, 0], other[:, 1], other[:, 2]] > 0) != sign)
    flip = points[lonely]
    values[flip[:, 0], flip[:, 1], flip[:, 2]] *= -1


def _marching_cubes(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    try:
        from skimage.measure import marching_cubes  # the mesh extra
    except ImportError:
        raise UsageError(f"meshing needs scikit-image: {MESH_EXTRA}") from None
    vertices, faces, _, _ = marching_cubes(values, level=0.0, method="lewiner")
    return np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64)


def _outward(vertices: np.ndarray, faces: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``faces`` turned so that their normals point out of g > 0. Marching cubes orients all
    triangles alike; a vote decides, with the grid's own signs: a vertex on a grid edge lies
    between a positive and a negative sample, and out is towards the negative one."""
    whole = vertices == np.round(vertices)
    on_edge = np.nonzero(whole.sum(axis=1) == 2)[0]
    if len(on_edge) == 0 or len(faces) == 0:
        return faces
    axis = np.argmin(whole[on_edge], axis=1)
    lower = np.floor(vertices[on_edge]).astype(np.int64)
    out = np.zeros((len(vertices), 3))
    out[on_edge, axis] = np.where(values[lower[:, 0], lower[:, 1], lower[:, 2]] > 0, 1.0, -1.0)
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    normal = np.cross(b - a, c - a)
    towards = out[faces[:, 0]] + out[faces[:, 1]] + out[faces[:, 2]]
    agree = np.einsum("ij,ij->i", normal, towards)
    if np.sum(agree < 0.0) > np.sum(agree > 0.0):
        return faces[:, ::-1].copy()
    return faces


# -- caps ---------------------------------------------------------------------------------------------
# A face cell's boundary, counter-clockwise about the face's +axis normal: corners at even positions
# (0: (u, v), 2: (u+1, v), 4: (u+1, v+1), 6: (u, v+1)), crossings on the sides between at odd ones.
def _fan(polygon: list[int]) -> list[tuple[int, int, int]]:
    return [(polygon[0], polygon[i], polygon[i + 1]) for i in range(1, len(polygon) - 1)]


def _cell_triangles() -> dict[tuple[int, bool], np.ndarray]:
    """(corner signs as 4 bits, saddle separated) -> triangles in boundary positions."""
    table: dict[tuple[int, bool], np.ndarray] = {}
    for case in range(16):
        inside = [(case >> i) & 1 for i in range(4)]
        polygon = []
        for corner in range(4):
            if inside[corner]:
                polygon.append(2 * corner)
            if inside[corner] != inside[(corner + 1) % 4]:
                polygon.append(2 * corner + 1)
        for separated in (False, True):
            if separated and case in (5, 10):
                corners = [2 * i for i in range(4) if inside[i]]
                triangles = [((p - 1) % 8, p, p + 1) for p in corners]
            else:
                triangles = _fan(polygon) if len(polygon) >= 3 else []
            table[(case, separated)] = np.array(triangles, dtype=np.int64).reshape(-1, 3)
    return table


_CELL_TRIANGLES = _cell_triangles()


def _sorted_unique(keys: np.ndarray) -> np.ndarray:
    """The distinct values of an integer array, sorted (by sorting: numpy's hashed unique is slow here)."""
    keys = np.sort(keys)
    return keys[np.concatenate([[True], keys[1:] != keys[:-1]])] if len(keys) else keys


def _lookup(sorted_keys: np.ndarray, ids: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """``ids`` of ``wanted`` in ``sorted_keys``, −1 where absent."""
    if len(sorted_keys) == 0:
        return np.full(len(wanted), -1, dtype=np.int64)
    at = np.minimum(np.searchsorted(sorted_keys, wanted), len(sorted_keys) - 1)
    return np.where(sorted_keys[at] == wanted, ids[at], -1)


def _face(values: np.ndarray, axis: int, side: int) -> np.ndarray:
    """The samples of one box face, indexed [u, v] along the axes (axis + 1) % 3 and (axis + 2) % 3."""
    face = np.take(values, side, axis=axis)
    return face.T if axis == 1 else face


def _linear(index: np.ndarray, shape: tuple[int, ...], along: "int | np.ndarray" = 0) -> np.ndarray:
    """Linear keys of grid points (V, 3) of a grid of ``shape`` (with ``along``: of its edges along that axis)."""
    nx, ny, nz = shape
    return ((along * nx + index[:, 0]) * ny + index[:, 1]) * nz + index[:, 2]


def _unlinear(keys: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """The grid points (V, 3) of linear point keys."""
    _, ny, nz = shape
    return np.stack([keys // (ny * nz), (keys // nz) % ny, keys % nz], axis=-1)


def _keys(axis: int, side: int, u: np.ndarray, v: np.ndarray, shape: tuple[int, ...], along: int = 0) -> np.ndarray:
    """Linear keys of the grid points (or, with ``along``, of the grid edges along that axis from
    them) at (u, v) of the face ``side`` of ``axis``."""
    index = np.empty((len(u), 3), dtype=np.int64)
    index[:, axis], index[:, (axis + 1) % 3], index[:, (axis + 2) % 3] = side, u, v
    return _linear(index, shape, along)


@dataclass(frozen=True)
class _Surface:
    """What the caps are made of: the positive grid points of the box surface (keys sorted, ids),
    the marching-cubes vertices on its grid edges (edge keys sorted, ids), and the
    marching-cubes edges (sorted keys a·V + b, a < b)."""

    corner_keys: np.ndarray
    corner_ids: np.ndarray
    edge_keys: np.ndarray
    edge_ids: np.ndarray
    mc_edges: np.ndarray
    vertex_count: int


def _surface(values: np.ndarray, mc_vertices: np.ndarray, mc_faces: np.ndarray, first_id: int) -> _Surface:
    shape = values.shape
    last = np.array(shape) - 1
    keys = []
    for axis in range(3):
        for side in (0, int(last[axis])):
            u, v = np.nonzero(_face(values, axis, side) > 0)
            keys.append(_keys(axis, side, u, v, shape))
    corner_keys = _sorted_unique(np.concatenate(keys))  # box edges and corners are on two or three faces
    whole = mc_vertices == np.round(mc_vertices)
    on_surface = ((whole.sum(axis=1) == 2)
                  & np.any(whole & ((mc_vertices == 0) | (mc_vertices == last[None, :])), axis=1))
    ids = np.nonzero(on_surface)[0]
    along = np.argmin(whole[ids], axis=1)
    lower = np.floor(mc_vertices[ids]).astype(np.int64)
    edge_keys = _linear(lower, shape, along)
    order = np.argsort(edge_keys)
    count = int(mc_vertices.shape[0])
    edges = np.sort(np.concatenate([mc_faces[:, [0, 1]], mc_faces[:, [1, 2]], mc_faces[:, [2, 0]]]), axis=1)
    return _Surface(corner_keys, np.arange(len(corner_keys), dtype=np.int64) + first_id, edge_keys[order], ids[order],
                    _sorted_unique(edges[:, 0] * count + edges[:, 1]), count)


def _face_caps(values: np.ndarray, axis: int, side: int, surface: _Surface) -> list[np.ndarray]:
    """The cap triangles of one face, outward."""
    shape = values.shape
    ua, va = (axis + 1) % 3, (axis + 2) % 3
    face = _face(values, axis, side) > 0
    corners = face[:-1, :-1] * 1 + face[1:, :-1] * 2 + face[1:, 1:] * 4 + face[:-1, 1:] * 8
    cu, cv = np.nonzero(corners > 0)
    if len(cu) == 0:
        return []
    case = corners[cu, cv]

    def point(du: int, dv: int) -> np.ndarray:
        return _lookup(surface.corner_keys, surface.corner_ids, _keys(axis, side, cu + du, cv + dv, shape))

    def crossing(du: int, dv: int, along: int) -> np.ndarray:
        return _lookup(surface.edge_keys, surface.edge_ids, _keys(axis, side, cu + du, cv + dv, shape, along))

    ring = np.stack([point(0, 0), crossing(0, 0, ua), point(1, 0), crossing(1, 0, va),
                     point(1, 1), crossing(0, 1, ua), point(0, 1), crossing(0, 0, va)], axis=1)
    # Saddles are separated where marching cubes cut off the positive corners: a chord 7-1 (case 5) or 1-3 (case 10).
    chord = np.where(case == 5, 0, 2)
    rows = np.arange(len(cu))
    pair = np.sort(np.stack([ring[rows, (chord - 1) % 8], ring[rows, chord + 1]], axis=1), axis=1)
    found = _lookup(surface.mc_edges, surface.mc_edges, pair[:, 0] * surface.vertex_count + pair[:, 1]) >= 0
    separated = ((case == 5) | (case == 10)) & found
    triangles = []
    for (code, split), table in _CELL_TRIANGLES.items():
        chosen = np.nonzero((case == code) & (separated == split))[0]
        if len(table) == 0 or len(chosen) == 0:
            continue
        tri = ring[chosen[:, None, None], table[None, :, :]].reshape(-1, 3)
        triangles.append(tri if side == shape[axis] - 1 else tri[:, ::-1])
    return triangles


def _caps(values: np.ndarray, mc_vertices: np.ndarray, mc_faces: np.ndarray,
          first_id: int) -> tuple[np.ndarray, np.ndarray]:
    """Cap triangles of the six box faces and the grid indices of the new vertices they use (the
    positive grid points of the faces, ids from ``first_id``); the crossings are the
    marching-cubes vertices on the faces."""
    shape = values.shape
    surface = _surface(values, mc_vertices, mc_faces, first_id)
    triangles = [tri for axis in range(3) for side in (0, shape[axis] - 1)
                 for tri in _face_caps(values, axis, side, surface)]
    faces = np.concatenate(triangles) if triangles else np.zeros((0, 3), dtype=np.int64)
    if np.any(faces < 0):
        raise RuntimeError("a cap crossing has no marching-cubes vertex; the mesh would not close")
    return faces, _unlinear(surface.corner_keys, shape)


# -- exact vertices -----------------------------------------------------------------------------------
def _vertex_edges(mc_vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per marching-cubes vertex (grid coordinates), its grid edge: the lower grid point (V, 3)
    and the axis (V,); axis 3 and the cube's lowest grid point for a tunnel's centre vertex."""
    whole = mc_vertices == np.round(mc_vertices)
    count = whole.sum(axis=1)
    if np.any(count == 3):  # the samples are kept off zero, so interpolation never reaches a grid point
        raise RuntimeError("a marching-cubes vertex fell on a grid point")
    axis = np.where(count == 2, np.argmin(whole, axis=1), 3)
    return np.floor(mc_vertices).astype(np.int64), axis


def _edge_roots(lower: np.ndarray, axis: np.ndarray, guess: np.ndarray, values: np.ndarray, grid: Grid,
                field: DrawnField) -> np.ndarray:
    """The vertices on grid edges (``lower``, ``axis`` < 3) at the root of the exact g on their
    edge, as a fraction t of the edge from ``lower``, kept in [m, 1 − m] (m: EDGE_MARGIN).

    The samples at the two ends have opposite signs; where the exact g at the ends agrees, a
    safeguarded Newton iteration inside the bracket finds the root to float64 precision. An end
    where the exact g is zero or of the other sign (a field within the float32 samples' error
    of zero there: the surface passes through or just by that grid point) is the root, which the
    margin keeps the vertex off; where both ends disagree, the vertex stays at marching cubes'
    interpolation ``guess``."""
    rows = np.arange(len(lower))
    upper = lower.copy()
    upper[rows, axis] += 1
    start, end = grid.at(lower), grid.at(upper)  # (V, 3): equal but along the axis
    length = end[rows, axis] - start[rows, axis]
    positive = values[lower[:, 0], lower[:, 1], lower[:, 2]] > 0
    g0, g1 = _at_grid_points(field, grid, lower, upper)
    at0 = (g0 == 0) | ((g0 > 0) != positive)  # the end is on (or past) the exact surface
    at1 = (g1 == 0) | ((g1 > 0) == positive)
    t = np.clip(np.asarray(guess, dtype=np.float64), 0.0, 1.0)
    t[at0 & ~at1] = 0.0
    t[at1 & ~at0] = 1.0
    lo, hi = np.zeros(len(t)), np.ones(len(t))
    active = np.nonzero(~at0 & ~at1)[0]
    sign0 = np.sign(g0)
    # Converged when the vertex moves by less than the float64 noise of the field's value allows,
    # or when a Newton step inside the bracket moved it by less than 1e-7 of the edge: Newton's
    # convergence is quadratic, so that step left it within some 1e-14 of the edge of the root,
    # and a further evaluation only to confirm it would cost a pass over every vertex.
    tolerance = 1e-13 * max(grid.extent, 1.0) / length
    settled = np.maximum(tolerance, _SETTLED)
    for _ in range(_ROOT_STEPS):
        if len(active) == 0:
            break
        ax = axis[active]
        point = start[active].copy()
        point[np.arange(len(active)), ax] = start[active, ax] + t[active] * length[active]
        value, grad = field.evaluate(point)
        same = np.sign(value) == sign0[active]
        lo[active] = np.where(same, t[active], lo[active])
        hi[active] = np.where(same, hi[active], t[active])
        slope = grad[np.arange(len(active)), ax] * length[active]
        with np.errstate(divide="ignore", invalid="ignore"):
            step = t[active] - value / slope
        inside = np.isfinite(step) & (step >= lo[active]) & (step <= hi[active])
        new = np.where(inside, step, 0.5 * (lo[active] + hi[active]))
        moved = np.abs(new - t[active])
        done = ((value == 0) | (moved <= tolerance[active]) | (inside & (moved <= settled[active]))
                | (hi[active] - lo[active] <= tolerance[active]))
        t[active] = np.where(value == 0, t[active], new)
        active = active[~done]
    t = np.clip(t, EDGE_MARGIN, 1.0 - EDGE_MARGIN)
    points = start.copy()
    points[rows, axis] = start[rows, axis] + t * length
    return points


def _at_grid_points(field: DrawnField, grid: Grid, *index: np.ndarray) -> list[np.ndarray]:
    """The exact g at grid points given as index arrays (V, 3), each distinct point evaluated once
    (the ends of neighbouring vertices' edges are shared)."""
    shape = grid.shape
    keys = np.concatenate([_linear(i, shape) for i in index])
    unique, inverse = np.unique(keys, return_inverse=True)
    points = grid.at(_unlinear(unique, shape))
    values = field.value(points)[inverse.reshape(-1)]
    return np.split(values, len(index))


def _centres(points: np.ndarray, lower: np.ndarray, field: DrawnField, grid: Grid) -> np.ndarray:
    """Tunnel centre vertices moved towards g = 0 by Newton steps, each kept inside its cube by
    the margin (they need not reach the level set: they are the tunnels' inner points)."""
    margin = EDGE_MARGIN * grid.steps
    low, high = grid.at(lower) + margin, grid.at(lower + 1) - margin
    p = np.clip(points, low, high)
    for _ in range(_NEWTON_STEPS):
        value, grad = field.evaluate(p)
        norm2 = np.maximum(np.sum(grad * grad, axis=-1), 1e-300)
        p = np.clip(p - (value / norm2)[:, None] * grad, low, high)
    return p


def _level_vertices(mc_vertices: np.ndarray, values: np.ndarray, grid: Grid,
                    field: DrawnField) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The marching-cubes vertices on the exact geometry, each on its own grid edge (or in its
    cube), with their grid edges: points (V, 3), lower grid points (V, 3), axes (V,)."""
    lower, axis = _vertex_edges(mc_vertices)
    points = grid.positions(mc_vertices)
    on_edge = np.nonzero(axis < 3)[0]
    if len(on_edge):
        guess = mc_vertices[on_edge, axis[on_edge]] - lower[on_edge, axis[on_edge]]
        points[on_edge] = _edge_roots(lower[on_edge], axis[on_edge], guess, values, grid, field)
    centre = np.nonzero(axis == 3)[0]
    if len(centre):
        points[centre] = _centres(points[centre], lower[centre], field, grid)
    return points, lower, axis


def build_mesh(values: np.ndarray, grid: Grid, field: DrawnField, closed: bool) -> Mesh:
    """The mesh of the drawn geometry from ``values``, g sampled at the grid points (float32,
    (N, N, N), indexed x, y, z; moved off zero in place). ``closed``: a sheet or solid, capped on
    the box; otherwise the open level set. A UsageError when there is nothing to mesh."""
    if values.shape != grid.shape:
        raise ValueError(f"values must have shape {grid.shape}, not {values.shape}")
    if not np.all(np.isfinite(values)):
        raise UsageError("the field is not finite everywhere in the box; nothing can be meshed")
    _off_zero(values, field, grid.step)
    low, high = float(values.min()), float(values.max())
    if high < 0.0 or (not closed and low > 0.0):
        what = "the solid has no point" if closed else "the surface does not pass"
        raise UsageError(f"{what} inside the clip box at this resolution; nothing to mesh")
    if low < 0.0 < high:
        mc_vertices, mc_faces = _marching_cubes(values)
        mc_faces = _outward(mc_vertices, mc_faces, values)
    else:  # the whole box is inside: only caps
        mc_vertices, mc_faces = np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    last = np.array(grid.shape) - 1
    level_points, lower, axis = _level_vertices(mc_vertices, values, grid, field)
    on_box = (level_points == grid.low) | (level_points == grid.high)
    if not closed:
        return Mesh(level_points, mc_faces, np.ones(len(level_points), bool), on_box, False, lower, axis)
    cap_faces, corner_index = _caps(values, mc_vertices, mc_faces, len(mc_vertices))
    corner_points = grid.at(corner_index)
    vertices = np.concatenate([level_points, corner_points])
    faces = np.concatenate([mc_faces, cap_faces])
    on_level = np.concatenate([np.ones(len(level_points), bool), np.zeros(len(corner_points), bool)])
    on_box = np.concatenate([on_box, (corner_index == 0) | (corner_index == last)])
    grid_index = np.concatenate([lower, corner_index]).astype(np.int64)
    grid_axis = np.concatenate([axis, np.full(len(corner_index), -1, dtype=np.int64)])
    return Mesh(vertices, faces, on_level, on_box, closed_and_oriented(faces), grid_index, grid_axis)
