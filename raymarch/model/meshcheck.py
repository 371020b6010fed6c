"""What a slicer will find in a mesh as it is written: the vertices rounded to float32 (the STL
and PLY coordinates, and what OBJ and 3MF print), merged by position, then every defect that
keeps a mesh from being a valid closed solid, counted.

- **Coincident vertices**: two vertices at one float32 position (a reader merges them).
- **Degenerate triangles**: two corners at one position, or three on one line, exactly in the
  float32 coordinates (orientation predicates with a float64 error bound and an exact
  integer fallback).
- **Edges**: every edge of a closed, consistently oriented surface belongs to exactly two
  triangles that run along it in opposite directions; open, overused and misoriented edges
  are counted. **Pinched vertices**: the triangles around a vertex must make one fan.
- **Off-grid vertices**: the level-set vertices of :mod:`raymarch.model.meshing` lie inside
  their grid edges (the cap corners on grid points), so every triangle lies in one grid cube
  and two triangles of different cubes can meet only where the cubes do, on the cube faces that
  both meet in shared corners and edges. Checked in float32: every vertex where its grid
  position says, strictly inside its edge.
- **Intersecting triangles**: every pair of triangles of one grid cube that meet other than in
  the corners and edge they share (exact predicates: coplanar pairs by their overlap in the
  plane).
- **Outward**: the signed volume of a closed mesh is positive.

:func:`check_mesh` does it all; :class:`MeshCheck` holds the counts and says what is wrong.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["MeshCheck", "bodies", "check_mesh", "closed_and_oriented", "enclosed_volume", "float32_positions"]

_EPS = float(np.finfo(np.float64).eps)
#: Pairs of triangles tested at once (memory: some hundred bytes a pair).
_CHUNK = 1 << 19


@dataclass(frozen=True)
class MeshCheck:
    """The defects of a mesh as written (float32 vertices, merged by position)."""

    closed: bool
    triangles: int
    vertices: int
    coincident: int = 0
    degenerate: int = 0
    open_edges: int = 0
    overused_edges: int = 0
    misoriented_edges: int = 0
    pinched_vertices: int = 0
    off_grid: int = 0
    intersecting: int = 0
    volume: float = 0.0

    def problems(self) -> list[str]:
        """What is wrong, in words; empty for a valid mesh."""
        counts = [(self.coincident, "vertices at the position of another"),
                  (self.degenerate, "zero-area triangles"),
                  (self.open_edges if self.closed else 0, "open edges"),
                  (self.overused_edges, "edges of more than two triangles"),
                  (self.misoriented_edges, "edges run twice the same way"),
                  (self.pinched_vertices, "pinched vertices"),
                  (self.off_grid, "vertices off their grid edges"),
                  (self.intersecting, "intersecting triangles")]
        found = [f"{count} {what}" for count, what in counts if count]
        if self.closed and not found and self.volume <= 0.0:
            found.append("inward normals")
        return found

    @property
    def valid(self) -> bool:
        """No defect: for a closed mesh, a closed, consistently oriented 2-manifold with outward
        normals and no degenerate or intersecting triangles."""
        return not self.problems()


def float32_positions(vertices: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """The vertices as they are written: scaled, rounded to float32 (−0 written as 0)."""
    points = (np.asarray(vertices, dtype=np.float64) * scale).astype(np.float32)
    points[points == 0] = 0.0
    return points


# -- exact predicates on float32 coordinates ----------------------------------------------------------
_UNIT = 2.0 ** 149  # every float32 is a whole multiple of 2^-149: times this, an integer (and still a float64)


def _integers(*points: np.ndarray) -> list[np.ndarray]:
    """Float32 coordinates (in float64) as exact Python integers in units of 2^-149."""
    out = []
    for p in points:
        ints = np.empty(p.shape, dtype=object)
        ints.ravel()[:] = [int(v) for v in (p * _UNIT).ravel().tolist()]
        out.append(ints)
    return out


def _signs(values: np.ndarray) -> np.ndarray:
    return np.array([(v > 0) - (v < 0) for v in values.tolist()], dtype=np.int8)


def _repeated(*points: np.ndarray) -> np.ndarray:
    """Per row, whether two of the points are one."""
    found = np.zeros(len(points[0]), dtype=bool)
    for i, p in enumerate(points):
        for q in points[i + 1:]:
            found |= np.all(p == q, axis=1)
    return found


def _orient3(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The sign of det[b − a, c − a, d − a] per row: float64 with Shewchuk's error bound, exact
    integers where that cannot decide (none needed for two points alike, or four with a
    coordinate alike: zero)."""
    u, v, w = b - a, c - a, d - a
    minors = (v[:, 1] * w[:, 2] - v[:, 2] * w[:, 1], v[:, 2] * w[:, 0] - v[:, 0] * w[:, 2],
              v[:, 0] * w[:, 1] - v[:, 1] * w[:, 0])
    det = u[:, 0] * minors[0] + u[:, 1] * minors[1] + u[:, 2] * minors[2]
    bound = (np.abs(u[:, 0]) * (np.abs(v[:, 1] * w[:, 2]) + np.abs(v[:, 2] * w[:, 1]))
             + np.abs(u[:, 1]) * (np.abs(v[:, 2] * w[:, 0]) + np.abs(v[:, 0] * w[:, 2]))
             + np.abs(u[:, 2]) * (np.abs(v[:, 0] * w[:, 1]) + np.abs(v[:, 1] * w[:, 0]))) * (8.0 * _EPS)
    sign = np.sign(det).astype(np.int8)
    # A zero bound is a zero determinant: products of float32 differences do not underflow.
    unsure = np.nonzero(np.abs(det) <= bound)[0]
    if len(unsure) == 0:
        return sign
    pa, pb, pc, pd = a[unsure], b[unsure], c[unsure], d[unsure]
    zero = (bound[unsure] == 0) | np.any((pa == pb) & (pa == pc) & (pa == pd), axis=1) | _repeated(pa, pb, pc, pd)
    sign[unsure[zero]] = 0
    rest = ~zero
    if rest.any():
        ia, ib, ic, id_ = _integers(pa[rest], pb[rest], pc[rest], pd[rest])
        U, V, W = ib - ia, ic - ia, id_ - ia
        sign[unsure[rest]] = _signs(U[:, 0] * (V[:, 1] * W[:, 2] - V[:, 2] * W[:, 1])
                                    + U[:, 1] * (V[:, 2] * W[:, 0] - V[:, 0] * W[:, 2])
                                    + U[:, 2] * (V[:, 0] * W[:, 1] - V[:, 1] * W[:, 0]))
    return sign


def _orient2(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The sign of (b − a) × (c − a) in the plane, per row, exactly (as :func:`_orient3`)."""
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    bound = (np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1])) + np.abs((b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))) * (4.0 * _EPS)
    sign = np.sign(det).astype(np.int8)
    unsure = np.nonzero(np.abs(det) <= bound)[0]
    if len(unsure) == 0:
        return sign
    pa, pb, pc = a[unsure], b[unsure], c[unsure]
    zero = (bound[unsure] == 0) | np.any((pa == pb) & (pa == pc), axis=1) | _repeated(pa, pb, pc)
    sign[unsure[zero]] = 0
    rest = ~zero
    if rest.any():
        ia, ib, ic = _integers(pa[rest], pb[rest], pc[rest])
        sign[unsure[rest]] = _signs((ib[:, 0] - ia[:, 0]) * (ic[:, 1] - ia[:, 1]) - (ib[:, 1] - ia[:, 1]) * (ic[:, 0] - ia[:, 0]))
    return sign


def _collinear(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Whether three float32 points lie on one line: all three planar projections are."""
    result = np.ones(len(a), dtype=bool)
    for keep in ((1, 2), (2, 0), (0, 1)):
        rows = np.nonzero(result)[0]
        k = list(keep)
        result[rows] = _orient2(a[rows][:, k], b[rows][:, k], c[rows][:, k]) == 0
    return result


# -- intersections ------------------------------------------------------------------------------------
def _segment_meets(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Whether segments pq, not in the plane of their triangle abc, meet the closed triangle."""
    sp, sq = _orient3(a, b, c, p), _orient3(a, b, c, q)
    meets = np.zeros(len(p), dtype=bool)
    rows = np.nonzero((sp.astype(np.int64) * sq <= 0) & ((sp != 0) | (sq != 0)))[0]
    if len(rows):
        P, Q = p[rows], q[rows]
        s = np.stack([_orient3(P, Q, a[rows], b[rows]), _orient3(P, Q, b[rows], c[rows]),
                      _orient3(P, Q, c[rows], a[rows])], axis=1)
        meets[rows] = ~((s.max(axis=1) > 0) & (s.min(axis=1) < 0))
    return meets


def _overlap_in_plane(A: np.ndarray, B: np.ndarray, shared: np.ndarray) -> np.ndarray:
    """Whether coplanar triangles (rows of (3, 3) corners) overlap beyond the ``shared`` corners:
    by the separating axis theorem in their plane, no side of either has all corners of the other
    outside it (strictly outside for triangles that share nothing, where touching is meeting)."""
    normal = np.cross(A[:, 1] - A[:, 0], A[:, 2] - A[:, 0])
    drop = np.argmax(np.abs(normal), axis=1)
    keep = np.array([[1, 2], [2, 0], [0, 1]])[drop]
    A2 = np.stack([np.take_along_axis(A[:, i], keep, axis=1) for i in range(3)], axis=1)
    B2 = np.stack([np.take_along_axis(B[:, i], keep, axis=1) for i in range(3)], axis=1)
    apart = np.zeros(len(A), dtype=bool)
    touching = shared == 0
    for X, Y in ((A2, B2), (B2, A2)):
        turn = _orient2(X[:, 0], X[:, 1], X[:, 2]).astype(np.int64)
        for i in range(3):
            rows = np.nonzero(~apart)[0]
            out = np.stack([_orient2(X[rows, i], X[rows, (i + 1) % 3], Y[rows, j]) * turn[rows] for j in range(3)], axis=1)
            apart[rows] = np.where(touching[rows], np.all(out < 0, axis=1), np.all(out <= 0, axis=1))
    return ~apart


def _pairs_meet(points: np.ndarray, fa: np.ndarray, fb: np.ndarray) -> np.ndarray:
    """Whether triangles fa[i] and fb[i] meet other than in the corners and edge they share."""
    same = fa[:, :, None] == fb[:, None, :]
    in_b = same.any(axis=2)  # (P, 3): corner of A that is a corner of B
    shared = in_b.sum(axis=1)
    A = points[fa].astype(np.float64)
    B = points[fb].astype(np.float64)
    meet = shared == 3
    rows = np.arange(len(fa))
    # The corners of B not in A against A's plane: all strictly on one side, B meets that plane only
    # in the corners they share (this settles every pair sharing an edge but a coplanar one).
    other = ~same.any(axis=1)
    has_other = other.any(axis=1)
    side = np.stack([_orient3(A[:, 0], A[:, 1], A[:, 2], B[:, k]) for k in range(3)], axis=1)
    apart = has_other & (np.all(~other | (side > 0), axis=1) | np.all(~other | (side < 0), axis=1))
    coplanar = has_other & np.all(~other | (side == 0), axis=1)
    test = np.nonzero(~apart & ~coplanar & (shared == 1))[0]
    if len(test):  # sharing a corner: an opposite side meets the other triangle
        ia = np.argmax(in_b[test], axis=1)
        ib = np.argmax(same[test].any(axis=1), axis=1)
        t = rows[test]
        meet[test] = (_segment_meets(A[t, (ia + 1) % 3], A[t, (ia + 2) % 3], B[t, 0], B[t, 1], B[t, 2])
                      | _segment_meets(B[t, (ib + 1) % 3], B[t, (ib + 2) % 3], A[t, 0], A[t, 1], A[t, 2]))
    test = np.nonzero(~apart & ~coplanar & (shared == 0))[0]
    if len(test):  # sharing nothing: a side of one meets the other
        hit = np.zeros(len(test), dtype=bool)
        for k in range(3):
            hit |= _segment_meets(A[test, k], A[test, (k + 1) % 3], B[test, 0], B[test, 1], B[test, 2])
            hit |= _segment_meets(B[test, k], B[test, (k + 1) % 3], A[test, 0], A[test, 1], A[test, 2])
        meet[test] = hit
    test = np.nonzero(coplanar)[0]
    if len(test):
        meet[test] = _overlap_in_plane(A[test], B[test], shared[test])
    return meet


def _intersecting(points: np.ndarray, faces: np.ndarray, cells: np.ndarray) -> int:
    """How many triangles meet another triangle of their grid cube other than in shared corners
    and edges."""
    if len(faces) < 2:
        return 0
    key = (cells[:, 0] * (cells[:, 1].max() + 1) + cells[:, 1]) * (cells[:, 2].max() + 1) + cells[:, 2]
    order = np.argsort(key, kind="stable")
    key = key[order]
    starts = np.concatenate([[0], np.nonzero(key[1:] != key[:-1])[0] + 1])
    ends = np.concatenate([starts[1:], [len(key)]])
    group_end = np.repeat(ends, ends - starts)
    position = np.arange(len(key))
    bad = np.zeros(len(faces), dtype=bool)
    for k in range(1, int((ends - starts).max())):
        first = np.nonzero(position + k < group_end)[0]
        for start in range(0, len(first), _CHUNK):
            i = order[first[start:start + _CHUNK]]
            j = order[first[start:start + _CHUNK] + k]
            meet = _pairs_meet(points, faces[i], faces[j])
            bad[i[meet]] = True
            bad[j[meet]] = True
    return int(bad.sum())


# -- topology -----------------------------------------------------------------------------------------
def _merge(points: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Vertices merged by exact position: the distinct positions, the triangles on them, and how
    many vertices were merged away."""
    raw = np.ascontiguousarray(points, dtype=np.float32).view(np.uint32).astype(np.uint64)
    key = (raw[:, 0] << np.uint64(32)) | raw[:, 1]
    order = np.lexsort((raw[:, 2], key))
    first = np.concatenate([[True], (key[order][1:] != key[order][:-1]) | (raw[order, 2][1:] != raw[order, 2][:-1])])
    ids = np.empty(len(points), dtype=np.int64)
    ids[order] = np.cumsum(first) - 1
    return points[order[first]], ids[faces], int(len(points) - first.sum())


def _edges(faces: np.ndarray, count: int) -> tuple[int, int, int, np.ndarray | None]:
    """Open, overused and misoriented edges, and where there are none, each side's twin: side
    3t + i runs from corner i of triangle t to the next; its twin is the other triangle's side
    along the same edge, the other way."""
    directed = np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2)
    real = np.nonzero(directed[:, 0] != directed[:, 1])[0]  # a collapsed triangle's other sides count
    low, high = directed[real].min(axis=1), directed[real].max(axis=1)
    key = low * count + high
    order = np.argsort(key)
    key = key[order]
    forward = (directed[real[order], 0] < directed[real[order], 1]).astype(np.int64)
    starts = np.concatenate([[0], np.nonzero(key[1:] != key[:-1])[0] + 1]) if len(key) else np.zeros(0, np.int64)
    uses = np.diff(np.concatenate([starts, [len(key)]]))
    forwards = np.add.reduceat(forward, starts) if len(key) else np.zeros(0, np.int64)
    open_edges, overused = int(np.sum(uses == 1)), int(np.sum(uses > 2))
    misoriented = int(np.sum((uses == 2) & (forwards != 1)))
    if open_edges or overused or misoriented or len(real) < len(directed):
        return open_edges, overused, misoriented, None
    sides = real[order].reshape(-1, 2)  # every edge twice, the two sides next to each other
    twin = np.empty(len(directed), dtype=np.int64)
    twin[sides[:, 0]], twin[sides[:, 1]] = sides[:, 1], sides[:, 0]
    return open_edges, overused, misoriented, twin


def _pinched(faces: np.ndarray, twin: np.ndarray, count: int) -> int:
    """Vertices of a closed, oriented mesh around which the triangles make more than one fan.
    Corner 3t + i is followed by the corner at the same vertex in the triangle across the side
    that ends there (the twin of side 3t + i − 1, which starts at that vertex); each fan is one
    cycle of corners, counted at its least corner (pointer doubling)."""
    corners = np.arange(faces.size)
    label = np.arange(faces.size)
    jump = twin[3 * (corners // 3) + (corners + 2) % 3]
    for _ in range(64):
        new = np.minimum(label, label[jump])
        if np.array_equal(new, label):
            break  # no window grew the minimum: none will (the windows double)
        label, jump = new, jump[jump]
    fans = np.bincount(faces.ravel()[label == corners], minlength=count)
    return int(np.sum(fans > 1))


def _off_grid(points: np.ndarray, grid_index: np.ndarray, grid_axis: np.ndarray,
              planes: tuple[np.ndarray, np.ndarray, np.ndarray]) -> int:
    """Vertices not where the grid puts them (see :class:`raymarch.model.meshing.Mesh`): on the grid
    planes of their grid point but along their axis, strictly between their edge's (or cube's) ends."""
    n = np.array([len(p) for p in planes])
    inside = np.clip(grid_index, 0, n - 1)
    low = np.stack([planes[k][inside[:, k]] for k in range(3)], axis=-1)
    high = np.stack([planes[k][np.minimum(inside[:, k] + 1, n[k] - 1)] for k in range(3)], axis=-1)
    on_plane = points == low
    between = (points > low) & (points < high) & (grid_index < n - 1)
    axes = np.arange(3)[None, :]
    free = (axes == grid_axis[:, None]) | (grid_axis[:, None] == 3)
    good = np.where(free, between, on_plane) & (grid_index >= 0) & (grid_index < n)
    return int(np.sum(~np.all(good, axis=1)))


def check_mesh(points: np.ndarray, faces: np.ndarray, closed: bool, grid_index: np.ndarray, grid_axis: np.ndarray,
               planes: "np.ndarray | tuple[np.ndarray, np.ndarray, np.ndarray]") -> MeshCheck:
    """The defects of a mesh as written: ``points`` the float32 vertices (:func:`float32_positions`),
    ``faces`` its triangles, ``closed`` whether it should bound a solid; ``grid_index`` and
    ``grid_axis`` where each vertex lies in the grid, ``planes`` the grid's coordinates in the
    same float32 units (one axis where the grid is alike along all three, as for a cube, or the
    three axes' of a box)."""
    points = np.asarray(points, dtype=np.float32)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0:
        return MeshCheck(closed, 0, len(points), open_edges=int(closed))
    if isinstance(planes, tuple):
        axes = tuple(np.asarray(p, dtype=np.float32) for p in planes)
    else:
        axes = (np.asarray(planes, dtype=np.float32),) * 3
    off_grid = _off_grid(points, grid_index, grid_axis, axes)  # type: ignore[arg-type]
    merged, tri, coincident = _merge(points, faces)
    p = merged.astype(np.float64)
    collapsed = (tri[:, 0] == tri[:, 1]) | (tri[:, 1] == tri[:, 2]) | (tri[:, 2] == tri[:, 0])
    degenerate = collapsed.copy()
    rows = np.nonzero(~collapsed)[0]
    degenerate[rows] = _collinear(p[tri[rows, 0]], p[tri[rows, 1]], p[tri[rows, 2]])
    open_edges, overused, misoriented, twin = _edges(tri, len(merged))
    pinched = _pinched(tri, twin, len(merged)) if twin is not None else 0
    good = np.nonzero(~degenerate)[0]
    cells = np.minimum(grid_index[faces].min(axis=1), np.array([len(p) for p in axes]) - 2)
    intersecting = _intersecting(p, tri[good], cells[good])
    a, b, c = (p[tri[:, i]] for i in range(3))
    volume = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)
    return MeshCheck(closed, len(faces), len(merged), coincident, int(degenerate.sum()), open_edges, overused,
                     misoriented, pinched, off_grid, intersecting, volume)


# -- topology and volume of a mesh (float64, as built) ----------------------------------------------
def bodies(faces: np.ndarray, vertex_count: int) -> int:
    """How many connected pieces the triangles make (sharing vertices)."""
    if len(faces) == 0:
        return 0
    from scipy.sparse import coo_matrix  # installed with scikit-image, the mesh extra
    from scipy.sparse.csgraph import connected_components

    rows = np.concatenate([faces[:, 0], faces[:, 1]])
    cols = np.concatenate([faces[:, 1], faces[:, 2]])
    graph = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(vertex_count, vertex_count))
    used = np.zeros(vertex_count, dtype=bool)
    used[faces.ravel()] = True
    _, labels = connected_components(graph, directed=False)
    return int(len(np.unique(labels[used])))


def closed_and_oriented(faces: np.ndarray) -> bool:
    """Whether every edge is shared by exactly two triangles that run along it in opposite
    directions: a closed surface, consistently oriented (no check of vertex links)."""
    if len(faces) == 0:
        return False
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]).astype(np.int64)
    if np.any(directed[:, 0] == directed[:, 1]):
        return False
    count = int(directed.max()) + 1
    keys = np.sort(directed[:, 0] * count + directed[:, 1])
    if np.any(keys[1:] == keys[:-1]):
        return False  # an edge run twice the same way: non-manifold or misoriented
    # Then every edge has its reverse exactly when the reversed edges are the same set.
    return bool(np.array_equal(keys, np.sort(directed[:, 1] * count + directed[:, 0])))


def enclosed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """The signed volume a closed mesh encloses (positive for outward normals)."""
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)
