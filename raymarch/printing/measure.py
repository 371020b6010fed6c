"""What a printer needs to know of a closed mesh and of the exact solid it bounds: volume, area and
relative density with error bars, the thinnest wall and the narrowest channel, and the bodies.

All in world units and float64 here; :mod:`raymarch.printing.export` scales them to the file's.

- **Volume.** The mesh's enclosed volume against a quadrature of the exact solid
  S = {g > 0} ∩ [−B, B]³ on a fine midpoint grid (each cell counts the share
  clip(1/2 + g/(|∇g| h), 0, 1), first-order exact across a smooth boundary): the error bar is their
  difference plus the quadrature's own error, estimated from the same quadrature at half the points
  (second order: |Q(h) − Q(2h)| / 3).
- **Area.** The mesh's area against the area of the mesh of the same solid from a grid of half the
  points (sampled here in float64): chords converge as h², so the error bar is |A(h) − A(2h)| / 3.
- **Walls and channels.** From every level-set vertex (exact on the surface) a ray along the inward
  normal ∇g/|∇g| is sphere-traced through the exact field (steps g/L, L the field's Lipschitz
  bound: no crossing is skipped) to where g returns to 0; its length is the wall there. The same
  outward through {g < 0} gives the channel. Rays whose far end leaves the box are not counted (the
  box cuts that wall or channel; the pieces it cuts off are bodies, see ``min_body``).
- **Bodies.** Connected pieces of the mesh, each with its own enclosed volume; pieces smaller than
  a volume can be dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.fields import DrawnField
from ..model.meshing import Grid, Mesh, build_mesh, enclosed_volume

__all__ = ["Feature", "Measures", "body_labels", "drop_small_bodies", "exact_volume", "mesh_area", "area_error",
           "thinnest", "measure"]

#: Most points per side of the volume quadrature (the cost is M³ evaluations of g and ∇g).
QUADRATURE_POINTS = 160
#: Most surface points a wall or channel is measured from.
RAY_POINTS = 20_000
_MARCH_STEPS = 400
#: How many of the shortest chords are refined around their starts.
REFINED = 16


@dataclass(frozen=True)
class Feature:
    """The shortest wall or channel found: its length, where it starts (on the surface) and ends."""

    length: float
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    rays: int
    refined: bool = True


@dataclass(frozen=True)
class Measures:
    """A closed mesh's measures in world units (see the module's description)."""

    volume: float
    volume_error: float
    exact_volume: float
    area: float
    area_error: float | None
    box_volume: float
    wall: Feature | None
    channel: Feature | None
    bodies: int
    body_volumes: tuple[float, ...]
    dropped: int
    dropped_volume: float
    tolerance: float

    @property
    def density(self) -> float:
        """Volume over the box's volume."""
        return self.volume / self.box_volume

    @property
    def density_error(self) -> float:
        """The density's error bar."""
        return self.volume_error / self.box_volume


def body_labels(faces: np.ndarray, vertex_count: int) -> np.ndarray:
    """Per face, the index (0, 1, ...) of its connected piece (triangles sharing vertices)."""
    if len(faces) == 0:
        return np.zeros(0, dtype=np.int64)
    from scipy.sparse import coo_matrix  # installed with scikit-image, the mesh extra
    from scipy.sparse.csgraph import connected_components

    rows = np.concatenate([faces[:, 0], faces[:, 1]])
    cols = np.concatenate([faces[:, 1], faces[:, 2]])
    graph = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(vertex_count, vertex_count))
    _, labels = connected_components(graph, directed=False)
    _, face_labels = np.unique(labels[faces[:, 0]], return_inverse=True)
    return np.asarray(face_labels, dtype=np.int64).reshape(-1)


def _face_volumes(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    return np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0


def body_volumes(vertices: np.ndarray, faces: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """The enclosed volume of each piece (negative for the shell of a cavity)."""
    if len(faces) == 0:
        return np.zeros(0)
    return np.bincount(labels, weights=_face_volumes(vertices, faces), minlength=int(labels.max()) + 1)


def drop_small_bodies(mesh: Mesh, min_volume: float) -> tuple[Mesh, int, float]:
    """``mesh`` without the pieces whose volume is positive and below ``min_volume`` (slivers the box
    cuts off; cavity shells are kept), the number dropped and their volume."""
    labels = body_labels(mesh.faces, len(mesh.vertices))
    volumes = body_volumes(mesh.vertices, mesh.faces, labels)
    small = (volumes > 0.0) & (volumes < min_volume)
    if not small.any():
        return mesh, 0, 0.0
    faces = mesh.faces[~small[labels]]
    used = np.zeros(len(mesh.vertices), dtype=bool)
    used[faces.ravel()] = True
    renumber = np.cumsum(used) - 1
    kept = Mesh(mesh.vertices[used], renumber[faces].astype(mesh.faces.dtype), mesh.on_level[used], mesh.on_box[used],
                mesh.closed, mesh.grid_index[used], mesh.grid_axis[used])
    return kept, int(small.sum()), float(volumes[small].sum())


def mesh_area(vertices: np.ndarray, faces: np.ndarray) -> float:
    """The total area of the triangles."""
    if len(faces) == 0:
        return 0.0
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    return float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())


def _quadrature(field: DrawnField, half: "float | Grid", m: int) -> float:
    if isinstance(half, Grid) and not half.is_cube:
        # A box: m cells along its longest side, and along each other side the count nearest to
        # the same cell size (at least one); the smoothing width is the cells' mean size.
        low, sides = half.low, half.sides
        counts = [max(1, int(round(m * float(side) / float(sides.max())))) for side in sides]
        cells = sides / np.array(counts, dtype=np.float64)
        xs, ys, zs = (low[k] + cells[k] * (np.arange(counts[k]) + 0.5) for k in range(3))
        h = float(np.cbrt(np.prod(cells)))
        cell_volume = float(np.prod(cells))
    else:
        b = half.half if isinstance(half, Grid) else half
        h = 2.0 * b / m
        xs = ys = zs = -b + h * (np.arange(m) + 0.5)
        cell_volume = h ** 3
    y, x = np.meshgrid(ys, xs, indexing="ij")
    plane = np.stack([x, y, np.zeros_like(x)], axis=-1)
    total = 0.0
    for z in zs:
        plane[..., 2] = z
        g, grad = field.evaluate(plane)
        norm = np.maximum(np.linalg.norm(grad, axis=-1), 1e-300)
        total += float(np.clip(0.5 + g / (norm * h), 0.0, 1.0).sum())
    return total * cell_volume


def exact_volume(field: DrawnField, half: "float | Grid", points: int = QUADRATURE_POINTS) -> tuple[float, float]:
    """The volume of {g > 0} ∩ box by quadrature on ``points`` cells along the box's longest side
    (``half``: the cube [−half, half]³, or a Grid's box), and its error estimated from
    ``points``/2 (second-order convergence)."""
    fine = _quadrature(field, half, points)
    coarse = _quadrature(field, half, max(points // 2, 4))
    return fine, abs(fine - coarse) / 3.0


def area_error(field: DrawnField, grid: Grid, area: float, dropped: float) -> float | None:
    """|A(h) − A(2h)| / 3 from a mesh of half the points per side sampled in float64; None when
    that mesh cannot be made (too coarse to close). Pieces of the coarse mesh below ``dropped``
    volume are dropped as they were from the fine one."""
    n = max((grid.n + 1) // 2, 8)
    if n >= grid.n:
        return None
    coarse_grid = Grid(grid.half, n, grid.box)
    points = np.stack(np.meshgrid(*coarse_grid.axes(), indexing="ij"), axis=-1)
    values = field.value(points).astype(np.float32)
    try:
        coarse = build_mesh(values, coarse_grid, field, closed=True)
    except Exception:  # a grid this coarse may fail where the fine one did not: no estimate then
        return None
    if not coarse.closed:
        return None
    if dropped > 0.0:
        coarse, _, _ = drop_small_bodies(coarse, dropped)
    return abs(area - mesh_area(coarse.vertices, coarse.faces)) / 3.0


def _strictly_inside(box: Grid, points: np.ndarray) -> np.ndarray:
    return np.all((points > box.low) & (points < box.high), axis=1)


def _spread(points: np.ndarray, count: int) -> np.ndarray:
    if len(points) <= count:
        return points
    return points[np.linspace(0, len(points) - 1, count).round().astype(np.int64)]


def _chords(field: DrawnField, box: Grid, starts: np.ndarray, sign: float,
            tolerance: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The chords along the normal from ``starts`` (points on g = 0) through {sign g > 0} to where
    g is 0 again, their far ends inside the box: (starts, lengths, ends) of those found."""
    nothing = (np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3)))
    if len(starts) == 0:
        return nothing
    lipschitz = max(field.lipschitz, 1e-300)
    _, grad = field.evaluate(starts)
    norm = np.linalg.norm(grad, axis=-1)
    ok = norm > 1e-3 * lipschitz  # a clear normal
    starts, norm, direction = starts[ok], norm[ok], sign * grad[ok] / norm[ok, None]
    limit = 2.0 * np.sqrt(3.0) * box.half if box.is_cube else float(np.linalg.norm(box.sides))
    stop = tolerance * lipschitz
    near = 1e3 * stop  # the march stops this close (in g) on the way down; bisection does the rest
    t = 4.0 * stop / norm  # off the start's own surface: g is about 4 stop there
    previous = np.zeros(len(starts))
    active = np.ones(len(starts), dtype=bool)
    hit = np.zeros(len(starts), dtype=bool)
    for step in range(_MARCH_STEPS):
        index = np.nonzero(active)[0]
        if not len(index):
            break
        g = sign * field.value(starts[index] + t[index, None] * direction[index])
        if step == 0:
            done = g <= stop
            active[index[done]] = False  # the start's own surface curves back: no wall measured there
        else:
            done = (g <= near) & (g < previous[index])
            hit[index[done]] = True
            active[index[done]] = False
        moving = index[~done]
        previous[moving] = g[~done]
        t[moving] += g[~done] / lipschitz
        active[moving[t[moving] > limit]] = False
    index = np.nonzero(hit)[0]
    if not len(index):
        return nothing
    # At t, 0 <= g <= near (a sphere tracer never crosses): the root ahead by Newton's method along
    # the ray, safeguarded: inside the bracket [low, high] once g has changed sign (bisection where a
    # step leaves it), growing steps ahead until then.
    origin, ray, start = starts[index], direction[index], t[index]
    low, high, current = start.copy(), np.full(len(index), np.inf), start.copy()
    active = np.arange(len(index))
    eps = 4.0 * np.finfo(np.float64).eps
    for _ in range(100):
        if not len(active):
            break
        cur = current[active]
        g, grad = field.evaluate(origin[active] + cur[:, None] * ray[active])
        g, slope = sign * g, sign * np.einsum("ij,ij->i", grad, ray[active])
        inside = g > 0.0
        lo, hi = np.where(inside, cur, low[active]), np.where(inside, high[active], cur)
        low[active], high[active] = lo, hi
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = cur - g / slope
        bracketed = np.isfinite(hi)
        good = np.isfinite(newton) & (newton > lo) & (newton < hi)
        new = np.where(good, newton, np.where(bracketed, 0.5 * (lo + hi), lo + 2.0 * (lo - start[active]) + tolerance))
        done = ((g == 0.0) | (np.abs(new - cur) <= eps * np.maximum(cur, 1.0))
                | (bracketed & (hi - lo <= eps * np.maximum(hi, 1.0))))
        current[active] = np.where(g == 0.0, cur, new)
        active = active[~done]
    found = np.isfinite(current) & (current < np.inf)
    index, length = index[found], current[found]
    ends = starts[index] + length[:, None] * direction[index]
    in_box = np.all((ends >= box.low) & (ends <= box.high), axis=1)
    return starts[index][in_box], length[in_box], ends[in_box]


def _onto_surface(field: DrawnField, points: np.ndarray) -> np.ndarray:
    """``points`` moved onto g = 0 by Newton steps along the gradient (float64)."""
    for _ in range(8):
        g, grad = field.evaluate(points)
        points = points - (g / np.maximum(np.einsum("ij,ij->i", grad, grad), 1e-300))[:, None] * grad
    return points


def thinnest(field: DrawnField, box: Grid, starts: np.ndarray, inward: bool, tolerance: float,
             spacing: float = 0.0) -> Feature | None:
    """The shortest chord along the normal from ``starts`` (points on g = 0) through {g > 0}
    (``inward``) or {g < 0} to where g is 0 again, with its far end inside the box; None if no
    ray gives one. With a ``spacing`` (of the starts), the best few are then refined: starts
    around each, from ``spacing`` / 2 down, moved onto the surface and traced, keep the least."""
    sign = 1.0 if inward else -1.0
    begin, length, ends = _chords(field, box, starts, sign, tolerance)
    if not len(length):
        return None
    rays = int(len(length))
    refined = spacing > 0.0
    if refined:
        keep = np.argsort(length)[:REFINED]
        begin, length, ends = begin[keep], length[keep], ends[keep]
        radius = 0.5 * spacing
        angles = np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False)
        while radius > 1e-4 * spacing:
            _, grad = field.evaluate(begin)
            normal = grad / np.maximum(np.linalg.norm(grad, axis=-1), 1e-300)[:, None]
            helper = np.where(np.abs(normal[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
            u = np.cross(normal, helper)
            u /= np.linalg.norm(u, axis=-1)[:, None]
            v = np.cross(normal, u)
            offsets = radius * (np.cos(angles)[None, :, None] * u[:, None] + np.sin(angles)[None, :, None] * v[:, None])
            candidates = _onto_surface(field, (begin[:, None] + offsets).reshape(-1, 3))
            owner = np.repeat(np.arange(len(begin)), len(angles))
            fine = _strictly_inside(box, candidates)
            candidates, owner = candidates[fine], owner[fine]
            starts_found, found, far = _chords(field, box, candidates, sign, tolerance)
            if len(found):
                # Map each chord found back to its owner by its start (the chords keep their order).
                index = {tuple(p): o for p, o in zip(candidates.tolist(), owner.tolist())}
                for p, n, e in zip(starts_found, found, far):
                    o = index[tuple(p.tolist())]
                    if n < length[o]:
                        begin[o], length[o], ends[o] = p, n, e
            radius *= 0.5
    best = int(np.argmin(length))
    return Feature(float(length[best]), tuple(map(float, begin[best])), tuple(map(float, ends[best])),  # type: ignore[arg-type]
                   rays, refined)


def measure(mesh: Mesh, grid: Grid, field: DrawnField, dropped: int = 0, dropped_volume: float = 0.0,
            min_body: float = 0.0, rays: int = RAY_POINTS, refine: bool = True) -> Measures:
    """The measures of a closed ``mesh`` of ``field``'s solid on ``grid`` (after ``dropped`` pieces
    of ``dropped_volume`` in all were dropped, those below ``min_body``), walls and channels from
    at most ``rays`` surface points (the shortest then ``refine``d around their starts)."""
    volume = enclosed_volume(mesh.vertices, mesh.faces)
    exact, quadrature_error = exact_volume(field, grid, min(QUADRATURE_POINTS, max(64, 2 * (grid.n - 1))))
    exact -= dropped_volume  # the pieces dropped from the mesh are not in the exact solid either
    area = mesh_area(mesh.vertices, mesh.faces)
    labels = body_labels(mesh.faces, len(mesh.vertices))
    volumes = body_volumes(mesh.vertices, mesh.faces, labels)
    tolerance = 1e-6 * grid.step
    inside = _strictly_inside(grid, mesh.vertices)
    starts = _spread(mesh.vertices[mesh.on_level & inside], rays)
    return Measures(
        volume=volume, volume_error=abs(volume - exact) + quadrature_error, exact_volume=exact,
        area=area, area_error=area_error(field, grid, area, min_body), box_volume=grid.volume,
        wall=thinnest(field, grid, starts, True, tolerance, grid.step if refine else 0.0),
        channel=thinnest(field, grid, starts, False, tolerance, grid.step if refine else 0.0),
        bodies=int(len(volumes)), body_volumes=tuple(sorted(map(float, volumes), reverse=True)),
        dropped=dropped, dropped_volume=dropped_volume, tolerance=tolerance)
