"""Plane curves as polylines in float64, for vector figures: the zero sets of the fields that
shaders/lib/curves.glsl and shaders/section.frag draw, traced by marching squares and put on the
curve exactly.

Every vertex is a root of the field F, found by bisection on the grid edge where F changes sign,
so it lies on the curve to float64 rounding (not to the grid's resolution); where the curve
turns a corner between two vertices (a square's corner, two lines crossing at a saddle) the
crossing of the two tangents is inserted when F vanishes there too. :func:`positive_regions`
closes the curves along the rectangle's border into the loops that bound the side F > 0, for
filled sections. :func:`isolated_points` gives the curves that are only points (the oblique
squircle at h = 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .curves import Curve
from .fields import drawn_field
from .planes import Plane
from .scene import Scene

__all__ = ["Field2D", "Polyline", "curve_field", "section_field", "contours", "positive_regions", "isolated_points"]

#: (F, dF/dx, dF/dy) at points (x, y) (arrays of one shape), F positive inside.
Field2D = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]
#: (x_min, x_max, y_min, y_max).
Bounds = tuple[float, float, float, float]


@dataclass(frozen=True)
class Polyline:
    """Points (n, 2) along a curve, the side F > 0 on their left; ``closed`` when the last point
    joins the first (otherwise both ends lie on the border of the traced rectangle)."""

    points: np.ndarray
    closed: bool


def _sinc(a: np.ndarray) -> np.ndarray:
    return np.sinc(a / math.pi)  # sin(a) / a, 1 at 0


def curve_field(curve: Curve) -> Field2D:
    """The float64 form of ``curve``'s field in shaders/lib/curves.glsl: the Lamé curve as
    r − ‖(x, y)‖ₚ, the oblique squircle as S(r)² − S(x)² − S(y)² + 2⌊s⌋h/k² with
    S(u) = sin(ku/2)/(k/2), k = sπ/r (docs/figures.md, "How curves are drawn")."""
    if curve.kind == "lame":
        p, r = curve.p, curve.r

        def lame(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            ax, ay = np.abs(x), np.abs(y)
            m = np.maximum(ax, ay)
            sx, sy = np.where(x >= 0, 1.0, -1.0), np.where(y >= 0, 1.0, -1.0)
            if math.isinf(p):
                along_x = ax >= ay
                return r - m, np.where(along_x, -sx, 0.0), np.where(along_x, 0.0, -sy)
            safe = np.where(m > 0, m, 1.0)
            ux, uy = np.where(m > 0, np.maximum(ax / safe, 1e-300), 1.0), np.where(m > 0, np.maximum(ay / safe, 1e-300), 1.0)
            norm = (ux**p + uy**p) ** (1.0 / p)  # >= 1: one of ux, uy is 1
            gx, gy = sx * (ux / norm) ** (p - 1.0), sy * (uy / norm) ** (p - 1.0)
            return np.where(m > 0, r - m * norm, r), np.where(m > 0, -gx, 0.0), np.where(m > 0, -gy, 0.0)

        return lame
    s, r, h = curve.s, curve.r, curve.h
    k = s * math.pi / r
    offset = (r * float(_sinc(np.asarray(0.5 * k * r)))) ** 2 + (2.0 * (1.0 if s >= 1.0 else 0.0) * h / k**2 if k > 0 else 0.0)

    def oblique(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        hx, hy = x * _sinc(0.5 * k * x), y * _sinc(0.5 * k * y)
        return offset - hx * hx - hy * hy, -2.0 * hx * np.cos(0.5 * k * x), -2.0 * hy * np.cos(0.5 * k * y)

    return oblique


def section_field(scene: Scene, plane: Plane) -> Field2D:
    """The scene's drawn field on ``plane`` in its in-plane coordinates, with its gradient projected
    onto the plane (what shaders/section.frag draws the section from), in float64."""
    field = drawn_field(scene)
    u, v = np.asarray(plane.u, dtype=np.float64), np.asarray(plane.v, dtype=np.float64)

    def on_plane(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        value, gradient = field.evaluate(plane.point(x, y))
        return value, gradient @ u, gradient @ v

    return on_plane


def _grid(bounds: Bounds, cells: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertex coordinates of a grid of about ``cells`` cells along the longer side of ``bounds``."""
    x0, x1, y0, y1 = bounds
    longer = max(x1 - x0, y1 - y0)
    nx = max(2, math.ceil(cells * (x1 - x0) / longer)) + 1
    ny = max(2, math.ceil(cells * (y1 - y0) / longer)) + 1
    return np.linspace(x0, x1, nx), np.linspace(y0, y1, ny)


def _roots(field: Field2D, a: np.ndarray, b: np.ndarray, fa: np.ndarray) -> np.ndarray:
    """Points where F = 0 on the segments a -> b ((n, 2) each, F changing sign), by bisection to
    float64 resolution."""
    low, high = a.copy(), b.copy()
    low_positive = fa >= 0
    for _ in range(60):
        mid = 0.5 * (low + high)
        positive = field(mid[:, 0], mid[:, 1])[0] >= 0
        same = positive == low_positive
        low = np.where(same[:, None], mid, low)
        high = np.where(same[:, None], high, mid)
    return 0.5 * (low + high)


# Edges of a cell (j, i), counter-clockwise: its corners are a = (j, i), b = (j, i + 1),
# c = (j + 1, i + 1), d = (j + 1, i) (y grows with j). A segment joins two crossed edges; the
# table gives, for each pair, the corner on one side of it and the direction (from edge, to edge)
# that keeps that corner on the left, for when the corner is on the side F > 0 (reversed else).
_BOTTOM, _RIGHT, _TOP, _LEFT = range(4)
_DIRECTION = {(_BOTTOM, _LEFT): (0, (_BOTTOM, _LEFT)), (_BOTTOM, _RIGHT): (1, (_RIGHT, _BOTTOM)),
              (_RIGHT, _TOP): (2, (_TOP, _RIGHT)), (_TOP, _LEFT): (3, (_LEFT, _TOP)),
              (_BOTTOM, _TOP): (0, (_BOTTOM, _TOP)), (_RIGHT, _LEFT): (0, (_RIGHT, _LEFT))}


def contours(field: Field2D, bounds: Bounds, cells: int = 512) -> list[Polyline]:
    """The zero set of ``field`` in ``bounds`` as polylines, traced on a grid of about ``cells``
    cells along the longer side (a feature smaller than a cell may be missed; every vertex is on
    the curve)."""
    xs, ys = _grid(bounds, cells)
    nx, ny = len(xs), len(ys)
    X, Y = np.meshgrid(xs, ys)
    F = field(X, Y)[0]
    positive = F >= 0
    # Edge ids: horizontal (j, i) -> (j, i + 1) first, then vertical (j, i) -> (j + 1, i).
    n_h = ny * (nx - 1)
    h_cross = positive[:, :-1] != positive[:, 1:]
    v_cross = positive[:-1, :] != positive[1:, :]
    jh, ih = np.nonzero(h_cross)
    jv, iv = np.nonzero(v_cross)
    starts = np.concatenate([np.stack([xs[ih], ys[jh]], -1), np.stack([xs[iv], ys[jv]], -1)])
    ends = np.concatenate([np.stack([xs[ih + 1], ys[jh]], -1), np.stack([xs[iv], ys[jv + 1]], -1)])
    values = np.concatenate([F[jh, ih], F[jv, iv]])
    ids = np.concatenate([jh * (nx - 1) + ih, n_h + jv * nx + iv])
    point_of: dict[int, np.ndarray] = {}
    if len(ids):
        roots = _roots(field, starts, ends, values)
        point_of = {int(e): roots[n] for n, e in enumerate(ids)}
    corners = positive[:-1, :-1].astype(int) + 2 * positive[:-1, 1:] + 4 * positive[1:, 1:] + 8 * positive[1:, :-1]
    segments: dict[int, int] = {}  # start edge -> end edge, positive side on the left
    for j, i in zip(*np.nonzero((corners != 0) & (corners != 15))):
        edge = (j * (nx - 1) + i, n_h + j * nx + i + 1, (j + 1) * (nx - 1) + i, n_h + j * nx + i)
        signs = (positive[j, i], positive[j, i + 1], positive[j + 1, i + 1], positive[j + 1, i])
        crossed = [e for e, (s0, s1) in enumerate(zip(signs, signs[1:] + signs[:1])) if s0 != s1]
        if len(crossed) == 2:
            pairs = [(crossed[0], crossed[1])]
        else:  # a saddle: the centre's sign says which corners are joined
            centre = (F[j, i] + F[j, i + 1] + F[j + 1, i + 1] + F[j + 1, i]) >= 0
            pairs = [(_BOTTOM, _RIGHT), (_TOP, _LEFT)] if centre == positive[j, i] else [(_BOTTOM, _LEFT), (_RIGHT, _TOP)]
        for e1, e2 in pairs:
            corner, (start, end) = _DIRECTION[(min(e1, e2), max(e1, e2))]
            if not signs[corner]:
                start, end = end, start
            segments[edge[start]] = edge[end]
    lines: list[Polyline] = []
    ended = set(segments.values())
    for first in [e for e in segments if e not in ended] + list(segments):
        if first not in segments:
            continue
        chain = [first]
        while chain[-1] in segments:
            chain.append(segments.pop(chain[-1]))
        closed = chain[-1] == chain[0]
        points = np.array([point_of[e] for e in (chain[:-1] if closed else chain)])
        lines.append(Polyline(_corners(field, points, closed, xs[1] - xs[0]), closed))
    return lines


def _corners(field: Field2D, points: np.ndarray, closed: bool, cell: float) -> np.ndarray:
    """``points`` with the corners the curve turns between two of them inserted: where the
    tangents at consecutive points turn by more than 30° and cross near them at a point where F
    vanishes (to 1e-12 of F's scale there)."""
    if len(points) < 2:
        return points
    f, gx, gy = field(points[:, 0], points[:, 1])
    a = np.arange(len(points) - (0 if closed else 1))
    b = (a + 1) % len(points)
    ga, gb = np.stack([gx[a], gy[a]], -1), np.stack([gx[b], gy[b]], -1)
    na, nb = np.linalg.norm(ga, axis=-1), np.linalg.norm(gb, axis=-1)
    ok = (na > 0) & (nb > 0)
    cos_turn = np.where(ok, np.sum(ga * gb, -1) / np.where(ok, na * nb, 1.0), 1.0)
    candidates = np.nonzero(cos_turn < math.cos(math.radians(30.0)))[0]
    inserted: dict[int, np.ndarray] = {}
    for n in candidates:
        p, q = points[a[n]], points[b[n]]
        m = np.array([ga[n], gb[n]])
        det = np.linalg.det(m)
        if abs(det) < 1e-300:
            continue
        c = np.linalg.solve(m, np.array([ga[n] @ p, gb[n] @ q]))  # on both tangent lines
        if np.linalg.norm(c - 0.5 * (p + q)) > 2.0 * cell:
            continue
        fc, cx, cy = field(c[None, 0], c[None, 1])
        scale = max(float(na[n]), float(nb[n])) * cell
        if abs(float(fc[0])) <= 1e-12 * max(scale, 1e-300):
            inserted[int(a[n])] = c
    if not inserted:
        return points
    out: list[np.ndarray] = []
    for index in range(len(points)):
        out.append(points[index])
        if index in inserted:
            out.append(inserted[index])
    return np.array(out)


def positive_regions(lines: list[Polyline], field: Field2D, bounds: Bounds) -> list[np.ndarray]:
    """Closed loops (each (n, 2)) bounding the side F > 0 in the rectangle ``bounds``, to be filled
    with the nonzero rule: the closed curves as they are, the open ones joined along the border
    (counter-clockwise, which keeps F > 0 on the left), and the whole border where F > 0 on all of
    it and no curve meets it."""
    x0, x1, y0, y1 = bounds
    perimeter = 2.0 * ((x1 - x0) + (y1 - y0))

    def place(p: np.ndarray) -> float:  # distance along the border, counter-clockwise from (x0, y0)
        x, y = float(p[0]), float(p[1])
        distances = (abs(y - y0), abs(x - x1), abs(y - y1), abs(x - x0))
        side = int(np.argmin(distances))
        return ((x - x0), (x1 - x0) + (y - y0), (x1 - x0) + (y1 - y0) + (x1 - x), perimeter - (y - y0))[side]

    corners = [(0.0, (x0, y0)), (x1 - x0, (x1, y0)), ((x1 - x0) + (y1 - y0), (x1, y1)),
               (2 * (x1 - x0) + (y1 - y0), (x0, y1))]
    loops = [line.points for line in lines if line.closed]
    open_lines = [line.points for line in lines if not line.closed and len(line.points) >= 2]
    if not open_lines:
        if field(np.array([x0]), np.array([y0]))[0][0] >= 0:
            loops.append(np.array([c for _, c in corners]))
        return loops
    starts = sorted((place(line[0]), n) for n, line in enumerate(open_lines))
    used: set[int] = set()
    for _, first in starts:
        if first in used:
            continue
        loop: list[np.ndarray] = []
        n = first
        while n not in used:
            used.add(n)
            line = open_lines[n]
            loop.extend(line)
            t_end = place(line[-1])
            later = [(t - t_end) % perimeter for t, _ in starts]
            nxt = starts[int(np.argmin(later))][1]
            t_next = place(open_lines[nxt][0])
            span = (t_next - t_end) % perimeter
            for t, c in sorted(corners, key=lambda tc: (tc[0] - t_end) % perimeter):
                if 0 < (t - t_end) % perimeter < span:
                    loop.append(np.array(c))
            n = nxt
        loops.append(np.array(loop))
    return loops


def isolated_points(curve: Curve, bounds: Bounds) -> np.ndarray:
    """The points (n, 2) in ``bounds`` that make up a curve with no length: the oblique squircle at
    s = 1, h = 2, cos(πx/r) + cos(πy/r) = −2, is only (r, r) + 2rℤ²; none for other curves."""
    if not (curve.kind == "oblique" and curve.s >= 1.0 and curve.h >= 2.0):
        return np.zeros((0, 2))
    x0, x1, y0, y1 = bounds
    r = curve.r
    xs = [r * (2 * m + 1) for m in range(math.floor((x0 / r - 1) / 2), math.ceil((x1 / r - 1) / 2) + 1)]
    ys = [r * (2 * m + 1) for m in range(math.floor((y0 / r - 1) / 2), math.ceil((y1 / r - 1) / 2) + 1)]
    points = [(x, y) for x in xs for y in ys if x0 <= x <= x1 and y0 <= y <= y1]
    return np.array(points, dtype=np.float64).reshape(-1, 2)


def simplify(points: np.ndarray, tolerance: float, closed: bool = False) -> np.ndarray:
    """A subset of ``points`` (n, 2) whose polyline stays within ``tolerance`` of every point left
    out (Douglas–Peucker): the points kept are the curve's own, so they stay on the curve."""
    n = len(points)
    if n < 3 or tolerance <= 0.0:
        return points
    if closed:  # split a loop at its farthest point from the first, and simplify both halves
        far = int(np.argmax(np.sum((points - points[0]) ** 2, axis=1)))
        if far == 0:
            return points[:1]
        ring = np.concatenate([points, points[:1]])
        first, second = simplify(ring[: far + 1], tolerance), simplify(ring[far:], tolerance)
        return np.concatenate([first, second[1:-1]])
    keep = np.zeros(n, dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = points[i], points[j]
        ab = b - a
        length = math.hypot(float(ab[0]), float(ab[1]))
        rest = points[i + 1 : j] - a
        if length > 0.0:
            distance = np.abs(rest[:, 0] * ab[1] - rest[:, 1] * ab[0]) / length
        else:
            distance = np.hypot(rest[:, 0], rest[:, 1])
        k = int(np.argmax(distance))
        if distance[k] > tolerance:
            keep[i + 1 + k] = True
            stack += [(i, i + 1 + k), (i + 1 + k, j)]
    return points[keep]
