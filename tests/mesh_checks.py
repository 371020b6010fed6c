"""Independent checks of a written mesh, as a slicer reads it: the triangles with their float32
corners, vertices merged by exact position, then edge and vertex manifoldness, orientation,
zero-area triangles (exactly, in the float32 coordinates) and self-intersections (exact
orientation predicates for every pair of triangles whose boxes meet). Only numpy: nothing here
comes from raymarch, so the checks do not share the code they check.

Also the outside judges where they are installed: manifold3d (its status) and admesh (what it
would fix).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")
#: What admesh must not find: nothing to fix or remove.
ADMESH_ZERO = ("Degenerate facets", "Edges fixed", "Facets removed", "Facets added", "Facets reversed",
               "Backwards edges", "Normals fixed")


def judge(what: str, found: object) -> None:
    """A missing outside judge skips here and fails in CI."""
    if found is None:
        message = f"{what} is not installed (pip install manifold3d; apt-get install admesh)"
        if IN_CI:
            pytest.fail(f"{message}: CI must have it")
        pytest.skip(message)


# -- reading -----------------------------------------------------------------------------------------
def read_soup(path: Path) -> np.ndarray:
    """The triangles of a mesh file, (F, 3, 3) float32 corners as a slicer reads them."""
    suffix = path.suffix.lower()
    if suffix == ".stl":
        data = path.read_bytes()
        count = int(np.frombuffer(data, "<u4", 1, 80)[0])
        record = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])
        assert len(data) == 84 + count * record.itemsize, "STL size does not match its triangle count"
        return np.frombuffer(data, record, count, 84)["corners"].copy()
    vertices, faces = read_indexed(path)
    return vertices[faces]


def read_indexed(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (float32, as the file gives them) and triangles of a PLY, OBJ or 3MF file."""
    suffix = path.suffix.lower()
    if suffix == ".ply":
        data = path.read_bytes()
        end = data.index(b"end_header\n") + len(b"end_header\n")
        header = data[:end].decode("ascii")
        nv = int(re.search(r"element vertex (\d+)", header).group(1))  # type: ignore[union-attr]
        nf = int(re.search(r"element face (\d+)", header).group(1))  # type: ignore[union-attr]
        vertices = np.frombuffer(data, "<f4", nv * 3, end).reshape(nv, 3)
        record = np.dtype([("count", "u1"), ("index", "<i4", 3)])
        rows = np.frombuffer(data, record, nf, end + nv * 12)
        assert np.all(rows["count"] == 3)
        return vertices.copy(), rows["index"].astype(np.int64)
    if suffix == ".obj":
        v, f = [], []
        for line in path.read_text().splitlines():
            if line.startswith("v "):
                v.append([float(t) for t in line.split()[1:4]])
            elif line.startswith("f "):
                f.append([int(t.split("/")[0]) - 1 for t in line.split()[1:4]])
        return np.array(v, dtype=np.float32).reshape(-1, 3), np.array(f, dtype=np.int64).reshape(-1, 3)
    if suffix == ".3mf":
        with zipfile.ZipFile(path) as archive:
            root = ET.fromstring(archive.read("3D/3dmodel.model"))
        ns = {"m": "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"}
        v = [[float(e.get(k, "nan")) for k in "xyz"] for e in root.iterfind(".//m:vertex", ns)]
        f = [[int(e.get(k, "-1")) for k in ("v1", "v2", "v3")] for e in root.iterfind(".//m:triangle", ns)]
        return np.array(v, dtype=np.float32).reshape(-1, 3), np.array(f, dtype=np.int64).reshape(-1, 3)
    raise ValueError(f"not a mesh file: {path}")


def merge(soup: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertices merged by exact float32 position, and the triangles as indices into them."""
    soup = np.ascontiguousarray(soup, dtype=np.float32)
    flat = soup.reshape(-1, 3)
    keys = flat.view(np.uint32).reshape(-1, 3).astype(np.uint64)
    keys = np.where(flat == 0, np.uint64(0), keys)  # -0.0 and 0.0 are one position
    key = (keys[:, 0] << np.uint64(32)) | keys[:, 1]
    order = np.lexsort((keys[:, 2], key))
    sk, sz = key[order], keys[order, 2]
    new = np.concatenate([[True], (sk[1:] != sk[:-1]) | (sz[1:] != sz[:-1])])
    ids = np.empty(len(flat), dtype=np.int64)
    ids[order] = np.cumsum(new) - 1
    vertices = flat[order[new]]
    return vertices, ids.reshape(-1, 3)


# -- exact predicates -------------------------------------------------------------------------------
_EPS = np.finfo(np.float64).eps
_O3D_BOUND = (7.0 + 56.0 * _EPS) * _EPS


UNSURE = 0
_SCALE = 2.0 ** 149  # every float32 times this is an integer, and still a float64


def _ints(x: np.ndarray) -> np.ndarray:
    """Float32 values (held in float64) as exact Python integers, in units of 2^-149."""
    global UNSURE
    UNSURE += x.size
    scaled = np.asarray(x, dtype=np.float64) * _SCALE
    out = np.empty(scaled.shape, dtype=object)
    out.ravel()[:] = [int(v) for v in scaled.ravel().tolist()]
    return out


def _sign(values: np.ndarray) -> np.ndarray:
    return np.array([(v > 0) - (v < 0) for v in values.tolist()], dtype=np.int64)


def _two_sum(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """a + b = s + e exactly (Knuth)."""
    s = a + b
    bv = s - a
    e = (a - (s - bv)) + (b - bv)
    return s, e


_SPLITTER = 2.0 ** 27 + 1.0


def _two_product(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """a · b = p + e exactly (Dekker, Veltkamp's split)."""
    p = a * b
    t = _SPLITTER * a
    ah = t - (t - a)
    al = a - ah
    t = _SPLITTER * b
    bh = t - (t - b)
    bl = b - bh
    e = al * bl - (((p - ah * bh) - al * bh) - ah * bl)
    return p, e


def _expansion_sign(terms: list[np.ndarray]) -> np.ndarray:
    """The exact sign of a sum of float64 terms (Shewchuk's grow-expansion: the sign of the
    largest nonzero component of the nonoverlapping expansion)."""
    expansion: list[np.ndarray] = []
    for term in terms:
        q = term
        grown = []
        for component in expansion:
            q, h = _two_sum(q, component)
            grown.append(h)
        grown.append(q)
        expansion = grown
    sign = np.zeros(len(terms[0]), dtype=np.int64)
    for component in expansion:  # increasing magnitude: the last nonzero decides
        sign = np.where(component != 0, np.sign(component).astype(np.int64), sign)
    return sign


def _exact_orient3d(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    diffs = [_two_sum(p[:, k], -d[:, k]) for p in (a, b, c) for k in range(3)]
    u, v, w = ([diffs[3 * i + k][0] for k in range(3)] for i in range(3))
    exact = np.all([e == 0 for _, e in diffs], axis=0)
    terms = []
    for (i, j, k), sign in (((0, 1, 2), 1), ((0, 2, 1), -1), ((1, 0, 2), -1), ((1, 2, 0), 1), ((2, 0, 1), 1),
                            ((2, 1, 0), -1)):
        p, e = _two_product(v[j], w[k])
        for part in (p, e):
            hi, lo = _two_product(u[i], part)
            terms += [sign * hi, sign * lo]
    result = _expansion_sign(terms)
    rows = np.nonzero(~exact)[0]
    if len(rows):  # a difference that float64 cannot hold: integers
        A, B, C, D = (_ints(p[rows]) for p in (a, b, c, d))
        U, V, W = A - D, B - D, C - D
        det = (U[:, 0] * (V[:, 1] * W[:, 2] - V[:, 2] * W[:, 1]) - U[:, 1] * (V[:, 0] * W[:, 2] - V[:, 2] * W[:, 0])
               + U[:, 2] * (V[:, 0] * W[:, 1] - V[:, 1] * W[:, 0]))
        result[rows] = _sign(det)
    return result


def orient3d(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The exact sign of det[a − d, b − d, c − d] for float32 points (rows), −1, 0 or 1 each."""
    a, b, c, d = (np.asarray(p, dtype=np.float64) for p in (a, b, c, d))
    u0, u1, u2 = np.ascontiguousarray((a - d).T)
    v0, v1, v2 = np.ascontiguousarray((b - d).T)
    w0, w1, w2 = np.ascontiguousarray((c - d).T)
    p1, p2, p3, p4, p5, p6 = v1 * w2, v2 * w1, v2 * w0, v0 * w2, v0 * w1, v1 * w0
    det = u0 * (p1 - p2) + u1 * (p3 - p4) + u2 * (p5 - p6)
    perm = (np.abs(u0) * (np.abs(p1) + np.abs(p2)) + np.abs(u1) * (np.abs(p3) + np.abs(p4))
            + np.abs(u2) * (np.abs(p5) + np.abs(p6)))
    sign = np.sign(det).astype(np.int64)
    unsure = np.nonzero(np.abs(det) <= _O3D_BOUND * perm)[0]
    if len(unsure):
        A, B, C, D = a[unsure], b[unsure], c[unsure], d[unsure]
        # Two points alike, or four with one coordinate alike (caps on a box face): zero, exactly.
        trivial = np.any((A == B) & (A == C) & (A == D), axis=1)
        for P, Q in ((A, B), (A, C), (A, D), (B, C), (B, D), (C, D)):
            trivial |= np.all(P == Q, axis=1)
        sign[unsure[trivial]] = 0
        rest = unsure[~trivial]
        if len(rest):
            sign[rest] = _exact_orient3d(a[rest], b[rest], c[rest], d[rest])
    return sign


def zero_area(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Per triangle, whether its float32 corners are exactly collinear (area zero)."""
    p = vertices.astype(np.float64)
    a, b, c = p[faces[:, 0]], p[faces[:, 1]], p[faces[:, 2]]
    u, v = b - a, c - a
    cross = np.cross(u, v)
    size = np.abs(u)[:, [1, 2, 0]] * np.abs(v)[:, [2, 0, 1]] + np.abs(u)[:, [2, 0, 1]] * np.abs(v)[:, [1, 2, 0]]
    zero = np.zeros(len(faces), dtype=bool)
    # Three points with two coordinates alike lie on one line: no arithmetic needed.
    zero |= np.sum((a == b) & (a == c), axis=1) >= 2
    rows = np.nonzero(np.all(np.abs(cross) <= 4.0 * _EPS * size, axis=1) & ~zero)[0]
    if len(rows):
        A, B, C = _ints(a[rows]), _ints(b[rows]), _ints(c[rows])
        u, v = B - A, C - A
        exact = np.stack([u[:, 1] * v[:, 2] - u[:, 2] * v[:, 1], u[:, 2] * v[:, 0] - u[:, 0] * v[:, 2],
                          u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]], axis=1)
        zero[rows] = np.all(_sign(exact.ravel()).reshape(-1, 3) == 0, axis=1)
    return zero


# -- self-intersections -----------------------------------------------------------------------------
def _segment_hits_triangle(p, q, a, b, c) -> np.ndarray:
    """Whether the closed segments pq meet the closed triangles abc, where the segment is not in
    the triangle's plane (those rows are left False and reported by the coplanar test)."""
    s1, s2 = orient3d(a, b, c, p), orient3d(a, b, c, q)
    straddle = (s1 * s2 <= 0) & ~((s1 == 0) & (s2 == 0))
    hit = np.zeros(len(p), dtype=bool)
    rows = np.nonzero(straddle)[0]
    if len(rows):
        P, Q, A, B, C = p[rows], q[rows], a[rows], b[rows], c[rows]
        t1, t2, t3 = orient3d(P, Q, A, B), orient3d(P, Q, B, C), orient3d(P, Q, C, A)
        t = np.stack([t1, t2, t3], axis=1)
        hit[rows] = ~((t.max(axis=1) > 0) & (t.min(axis=1) < 0))
    return hit


def _project2(points: np.ndarray, drop: np.ndarray) -> np.ndarray:
    keep = np.array([[1, 2], [0, 2], [0, 1]])[drop]
    return np.take_along_axis(points, keep, axis=1)


def _orient2d(a, b, c) -> np.ndarray:
    """The exact sign of (b − a) × (c − a) for float32 points in 2D (held in float64)."""
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    size = np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1])) + np.abs((b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    result = np.sign(det).astype(np.int64)
    unsure = np.nonzero(np.abs(det) <= (3.0 + 16.0 * _EPS) * _EPS * size)[0]  # Shewchuk's ccwerrboundA
    if len(unsure):
        result[unsure] = _exact_orient2d(a[unsure], b[unsure], c[unsure])
    return result


def _exact_orient2d(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    line = np.any((a == b) & (a == c), axis=1)  # three points on one grid line
    u0, e0 = _two_sum(b[:, 0], -a[:, 0])
    u1, e1 = _two_sum(b[:, 1], -a[:, 1])
    v0, f0 = _two_sum(c[:, 0], -a[:, 0])
    v1, f1 = _two_sum(c[:, 1], -a[:, 1])
    p, pe = _two_product(u0, v1)
    q, qe = _two_product(u1, v0)
    sign = _expansion_sign([p, pe, -q, -qe])
    sign[line] = 0
    rows = np.nonzero(((e0 != 0) | (e1 != 0) | (f0 != 0) | (f1 != 0)) & ~line)[0]
    if len(rows):  # a difference float64 cannot hold: every product of its two parts
        terms = []
        for x, y, sign_of in (((u0, e0), (v1, f1), 1.0), ((u1, e1), (v0, f0), -1.0)):
            for xp in x:
                for yp in y:
                    hi, lo = _two_product(xp[rows], yp[rows])
                    terms += [sign_of * hi, sign_of * lo]
        sign[rows] = _expansion_sign(terms)
    return sign


def _coplanar_overlap(tri_a: np.ndarray, tri_b: np.ndarray, touching: np.ndarray) -> np.ndarray:
    """For coplanar pairs of triangles (rows of (3, 3) corners), whether they overlap: by the
    separating axis theorem in the plane, no side of either has the other's corners all outside
    it. ``touching`` rows (pairs that share no corner) count contact as overlap (all strictly
    outside needed to separate); the others only overlapping interiors."""
    n = np.cross(tri_a[:, 1].astype(np.float64) - tri_a[:, 0], tri_a[:, 2].astype(np.float64) - tri_a[:, 0])
    drop = np.argmax(np.abs(n), axis=1)
    A = np.stack([_project2(tri_a[:, i].astype(np.float64), drop) for i in range(3)], axis=1)
    B = np.stack([_project2(tri_b[:, i].astype(np.float64), drop) for i in range(3)], axis=1)
    separated = np.zeros(len(A), dtype=bool)
    for X, Y in ((A, B), (B, A)):
        turn = _orient2d(X[:, 0], X[:, 1], X[:, 2])
        for i in range(3):
            out = np.stack([_orient2d(X[:, i], X[:, (i + 1) % 3], Y[:, j]) * turn for j in range(3)], axis=1)
            separated |= np.where(touching, np.all(out < 0, axis=1), np.all(out <= 0, axis=1))
    return ~separated


def _candidate_pairs(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Pairs (i < j) of triangles whose bounding boxes meet (closed boxes), by a uniform grid."""
    p = vertices.astype(np.float64)
    tri = p[faces]
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    size = float(np.median((hi - lo).max(axis=1))) * 2.0 or 1.0
    origin = lo.min(axis=0)
    clo = np.floor((lo - origin) / size).astype(np.int64)
    chi = np.floor((hi - origin) / size).astype(np.int64)
    span = chi - clo + 1
    dims = chi.max(axis=0) + 2
    cells_t, cells_c = [], []
    for dx in range(int(span[:, 0].max())):
        for dy in range(int(span[:, 1].max())):
            for dz in range(int(span[:, 2].max())):
                ok = (dx < span[:, 0]) & (dy < span[:, 1]) & (dz < span[:, 2])
                ids = np.nonzero(ok)[0]
                c = clo[ids] + [dx, dy, dz]
                cells_t.append(ids)
                cells_c.append((c[:, 0] * dims[1] + c[:, 1]) * dims[2] + c[:, 2])
    t = np.concatenate(cells_t)
    c = np.concatenate(cells_c)
    order = np.lexsort((t, c))
    t, c = t[order], c[order]
    starts = np.concatenate([[0], np.nonzero(c[1:] != c[:-1])[0] + 1, [len(c)]])
    counts = np.diff(starts)
    pairs = []
    cell_of = np.repeat(np.arange(len(counts)), counts)
    for k in range(1, int(counts.max()) if len(counts) else 1):
        first = np.nonzero(np.arange(len(c)) + k < starts[1:][cell_of])[0]  # entries with a k-th successor in the cell
        if len(first) == 0:
            continue
        pairs.append(np.stack([t[first], t[first + k]], axis=1))
    if not pairs:
        return np.zeros((0, 2), dtype=np.int64)
    both = np.sort(np.concatenate(pairs), axis=1)
    keys = _sorted_unique(both[:, 0] * len(faces) + both[:, 1])
    i, j = keys // len(faces), keys % len(faces)
    meet = np.all(lo[i] <= hi[j], axis=1) & np.all(lo[j] <= hi[i], axis=1) & (i != j)
    return np.stack([i[meet], j[meet]], axis=1)


def _sorted_unique(keys: np.ndarray) -> np.ndarray:
    keys = np.sort(keys)
    return keys[np.concatenate([[True], keys[1:] != keys[:-1]])] if len(keys) else keys


def self_intersections(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The pairs of triangles that intersect other than in the vertices and edge they share:
    exact in the float32 coordinates. A pair is apart when the corners of one that are not the
    other's lie strictly on one side of the other's plane; coplanar pairs overlap in the plane
    (a fold, for a shared edge); otherwise a side of one (not through a shared corner) meets the
    other. Triangles that share nothing intersect when they touch at all."""
    if len(faces) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    pairs = _candidate_pairs(vertices, faces)
    fa, fb = faces[pairs[:, 0]], faces[pairs[:, 1]]
    same = (fa[:, :, None] == fb[:, None, :])
    a_shared, b_shared = same.any(axis=2), same.any(axis=1)
    shared = a_shared.sum(axis=1)
    p = vertices.astype(np.float64)
    A = [p[fa[:, k]] for k in range(3)]
    B = [p[fb[:, k]] for k in range(3)]
    b_side = np.stack([orient3d(*A, B[k]) for k in range(3)], axis=1)
    a_side = np.stack([orient3d(*B, A[k]) for k in range(3)], axis=1)
    apart = np.zeros(len(pairs), dtype=bool)
    for side, mine in ((b_side, b_shared), (a_side, a_shared)):
        apart |= np.all(mine | (side > 0), axis=1) | np.all(mine | (side < 0), axis=1)
    apart &= shared < 3
    coplanar = np.all(b_shared | (b_side == 0), axis=1) & (shared < 3)
    bad = shared == 3  # a doubled triangle
    rows = np.nonzero(coplanar)[0]
    if len(rows):
        bad[rows] = _coplanar_overlap(p[fa[rows]], p[fb[rows]], shared[rows] == 0)
    rows = np.nonzero(~apart & ~coplanar & (shared == 1))[0]
    if len(rows):
        ia = np.argmax(a_shared[rows], axis=1)
        ib = np.argmax(b_shared[rows], axis=1)
        a1, a2 = fa[rows, (ia + 1) % 3], fa[rows, (ia + 2) % 3]
        b1, b2 = fb[rows, (ib + 1) % 3], fb[rows, (ib + 2) % 3]
        Ar = [q[rows] for q in A]
        Br = [q[rows] for q in B]
        bad[rows] = _segment_hits_triangle(p[a1], p[a2], *Br) | _segment_hits_triangle(p[b1], p[b2], *Ar)
    rows = np.nonzero(~apart & ~coplanar & (shared == 0))[0]
    if len(rows):
        Ar = [q[rows] for q in A]
        Br = [q[rows] for q in B]
        hit = np.zeros(len(rows), dtype=bool)
        for k in range(3):
            hit |= _segment_hits_triangle(Ar[k], Ar[(k + 1) % 3], *Br)
            hit |= _segment_hits_triangle(Br[k], Br[(k + 1) % 3], *Ar)
        bad[rows] = hit
    return pairs[bad]


# -- the report -------------------------------------------------------------------------------------
@dataclass
class Defects:
    """What is wrong with a mesh, counted after merging vertices by position."""

    triangles: int = 0
    vertices: int = 0
    duplicate_vertices: int = 0  # in an indexed file: vertices at the position of an earlier one
    collapsed: int = 0  # triangles with two corners at one position
    zero_area: int = 0  # triangles whose three corners are collinear (exactly, in float32)
    open_edges: int = 0  # edges used by one triangle
    non_manifold_edges: int = 0  # edges used by more than two
    misoriented_edges: int = 0  # edges used twice in the same direction
    non_manifold_vertices: int = 0  # vertices whose triangles do not make one fan
    self_intersecting: int = 0  # triangles meeting another elsewhere than shared corners and edges
    volume: float = 0.0
    notes: list[str] = field(default_factory=list)

    def problems(self) -> dict[str, int]:
        names = ("duplicate_vertices", "collapsed", "zero_area", "open_edges", "non_manifold_edges",
                 "misoriented_edges", "non_manifold_vertices", "self_intersecting")
        found = {name: getattr(self, name) for name in names if getattr(self, name)}
        if self.volume <= 0.0:
            found["not_outward"] = 1
        return found


def _non_manifold_vertices(faces: np.ndarray, vertex_count: int) -> int:
    """Vertices whose incident triangles do not form a single edge-connected fan."""
    corner_v = faces.ravel()
    corner_f = np.repeat(np.arange(len(faces)), 3)
    # Per (vertex, triangle) the two other corners: link edges (prev, next).
    nxt = faces[:, [1, 2, 0]].ravel()
    prv = faces[:, [2, 0, 1]].ravel()
    # Fans: triangles around v connected when they share an edge (v, w). Union-find over corners.
    parent = np.arange(len(corner_v))

    def find(x: np.ndarray) -> np.ndarray:
        while True:
            up = parent[x]
            if np.array_equal(up, x):
                return x
            parent[x] = parent[up]
            x = up

    # key (v, w) for both corner link endpoints
    keys = np.concatenate([corner_v * vertex_count + nxt, corner_v * vertex_count + prv])
    owners = np.concatenate([np.arange(len(corner_v))] * 2)
    order = np.argsort(keys, kind="stable")
    keys, owners = keys[order], owners[order]
    same = np.nonzero(keys[1:] == keys[:-1])[0]
    a, b = owners[same], owners[same + 1]
    for _ in range(64):
        ra, rb = find(a), find(b)
        differ = ra != rb
        if not differ.any():
            break
        lo, hi = np.minimum(ra, rb)[differ], np.maximum(ra, rb)[differ]
        parent[hi] = lo
    roots = find(np.arange(len(corner_v)))
    fans = np.unique(np.stack([corner_v, roots], axis=1), axis=0)
    per_vertex = np.bincount(fans[:, 0], minlength=vertex_count)
    del corner_f
    return int(np.sum(per_vertex > 1))


def check_soup(soup: np.ndarray, indexed: tuple[np.ndarray, np.ndarray] | None = None,
               intersections: bool = True) -> Defects:
    """The defects of triangles (F, 3, 3) float32, after merging vertices by position."""
    d = Defects(triangles=len(soup))
    if indexed is not None:
        positions = np.ascontiguousarray(indexed[0], dtype=np.float32) + np.float32(0.0)
        d.duplicate_vertices = len(positions) - len(np.unique(positions, axis=0))
    vertices, faces = merge(soup)
    d.vertices = len(vertices)
    collapsed = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 2] == faces[:, 0])
    d.collapsed = int(collapsed.sum())
    flat = zero_area(vertices, faces)
    d.zero_area = int(flat.sum())
    good = faces[~collapsed]
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    directed = directed[directed[:, 0] != directed[:, 1]]  # a collapsed triangle's other edges count
    n = len(vertices)
    undirected = np.sort(directed, axis=1)
    ukeys, ucount = np.unique(undirected[:, 0] * n + undirected[:, 1], return_counts=True)
    d.open_edges = int(np.sum(ucount == 1))
    d.non_manifold_edges = int(np.sum(ucount > 2))
    forward = np.bincount(np.searchsorted(ukeys, undirected[:, 0] * n + undirected[:, 1]),
                          weights=directed[:, 0] < directed[:, 1], minlength=len(ukeys))
    d.misoriented_edges = int(np.sum((ucount == 2) & (forward != 1)))
    d.non_manifold_vertices = _non_manifold_vertices(good, n)
    if intersections:
        kept = faces[~(collapsed | flat)]
        pairs = self_intersections(vertices, kept)
        d.self_intersecting = int(len(np.unique(pairs)))
    p = vertices.astype(np.float64)[good]
    d.volume = float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0)
    return d


def check_file(path: Path, intersections: bool = True) -> Defects:
    """The defects of a mesh file as a slicer reads it."""
    indexed = None if path.suffix.lower() == ".stl" else read_indexed(path)
    return check_soup(read_soup(path), indexed, intersections)


# -- outside judges ---------------------------------------------------------------------------------
def manifold3d_status(soup: np.ndarray) -> str | None:
    """manifold3d's status of the position-merged mesh: 'NoError' when it takes it as a
    manifold as it is (manifold3d drops degenerate triangles without an error, so a mesh it
    changes says what it dropped), None when manifold3d is not installed."""
    try:
        import manifold3d
    except ImportError:
        return None
    vertices, faces = merge(soup)
    mesh = manifold3d.Mesh(vert_properties=np.ascontiguousarray(vertices, dtype=np.float32),
                           tri_verts=np.ascontiguousarray(faces, dtype=np.uint32))
    solid = manifold3d.Manifold(mesh)
    status = solid.status()
    name = str(getattr(status, "name", status)).split(".")[-1]
    if name == "NoError" and (solid.num_tri() != len(faces) or solid.num_vert() != len(vertices)):
        return (f"NoError, but it kept {solid.num_tri()} of {len(faces)} triangles and {solid.num_vert()} of "
                f"{len(vertices)} vertices")
    return name


ADMESH_FIELDS = ("Degenerate facets", "Edges fixed", "Facets removed", "Facets added", "Facets reversed",
                 "Backwards edges")


def admesh_report(stl: Path) -> dict[str, int] | None:
    """What admesh finds to fix in a binary STL (its counts by name), None when it is not installed."""
    exe = shutil.which("admesh")
    if exe is None:
        return None
    out = subprocess.run([exe, str(stl)], capture_output=True, text=True, check=True).stdout
    counts = {}
    for name in ADMESH_FIELDS + ("Number of parts", "Normals fixed"):
        found = re.search(rf"{name}\s*:\s*(-?\d+)", out)
        assert found is not None, f"admesh did not report {name!r}:\n{out}"
        counts[name] = int(found.group(1))
    return counts


# -- walls measured on a written mesh -------------------------------------------------------------
def point_triangle_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The distance from points p (..., 3) to triangles (a, b, c) (..., 3), float64: the foot in
    the plane when it falls inside, else the nearest of the three sides."""
    ab, ac = b - a, c - a
    normal = np.cross(ab, ac)
    normal /= np.maximum(np.linalg.norm(normal, axis=-1, keepdims=True), 1e-300)
    height = np.einsum("...i,...i->...", p - a, normal)
    foot = p - height[..., None] * normal
    inside = np.ones(p.shape[:-1], dtype=bool)
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("...i,...i->...", np.cross(v - u, foot - u), normal) >= 0.0
    best = np.where(inside, np.abs(height), np.inf)
    for u, v in ((a, b), (b, c), (c, a)):
        e = v - u
        t = np.clip(np.einsum("...i,...i->...", p - u, e) / np.maximum(np.einsum("...i,...i->...", e, e), 1e-300),
                    0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(p - u - t[..., None] * e, axis=-1))
    return best


def distance_to_mesh(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray, neighbours: int = 12) -> np.ndarray:
    """The least distance from ``points`` to the triangles, searched among the triangles around
    the ``neighbours`` nearest vertices of the mesh (enough where the triangles are small against
    the distance, as on a fine mesh of a smooth surface)."""
    from scipy.spatial import cKDTree

    vertices = np.asarray(vertices, dtype=np.float64)
    corners = np.unique(faces.ravel())
    _, nearest = cKDTree(vertices[corners]).query(points, k=neighbours)
    order = np.argsort(faces.ravel(), kind="stable")
    owner = np.repeat(np.arange(len(faces)), 3)[order]
    starts = np.searchsorted(faces.ravel()[order], np.arange(len(vertices) + 1))
    best = np.full(len(points), np.inf)
    for k in range(neighbours):
        vertex = corners[nearest[:, k]]
        count = starts[vertex + 1] - starts[vertex]
        for j in range(int(count.max())):
            has = count > j
            t = faces[owner[starts[vertex[has]] + j]]
            d = point_triangle_distance(points[has], vertices[t[:, 0]], vertices[t[:, 1]], vertices[t[:, 2]])
            best[has] = np.minimum(best[has], d)
    return best


def face_to_face(vertices: np.ndarray, faces: np.ndarray, side: np.ndarray, query: np.ndarray,
                 neighbours: int = 12) -> np.ndarray:
    """For the ``query`` vertices, the least distance to the triangles whose three corners all have
    ``side`` False (the other face of a sheet), searched among the triangles around the
    ``neighbours`` nearest such vertices."""
    vertices = vertices.astype(np.float64)
    return distance_to_mesh(vertices[query], vertices, faces[np.all(~side[faces], axis=1)], neighbours)
