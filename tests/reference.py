"""Independent float64 numpy reference ray caster for the raymarch surfaces.

This module is deliberately self-contained: it does not import anything from the
``raymarch`` package or read the GLSL shaders, so it can serve as an independent
check of them.  It is written for accuracy, not speed, but is vectorised over all
pixels so that small test images (~64x48) take well under a second per surface.

Conventions (shared with the shader)
------------------------------------
Surfaces, ``f = lhs - rhs`` of the implicit equation:

* ``"schwarz"``    f = cos x + cos y + cos z - c                       params {"c"}
* ``"triple-cos"`` f = cos kx + cos ky + cos kz - (2 + cos(s pi) - floor(s) h),
                   k = s pi / r                                        params {"s", "r", "h"}
  :func:`field` returns this divided by k^2/2, computed without cancellation as
  ``(4 sin^2(s pi/2) + 2 floor(s) h)/k^2 - sum 4 sin^2(k x_i/2)/k^2``, which tends to
  ``r^2 - |x|^2`` as s -> 0 and *is* that sphere at s = 0.  Positive at the origin.
* ``"lame"``       f = |x|^p + |y|^p + |z|^p - r^p,  p in [1, inf]    params {"p", "r"}
  (p = inf: f = max |x_i| - r).  Negative inside.  For tracing, the same-signed
  ``||x||_p - r`` is used (computed overflow-free as m ||x/m||_p, m = max |x_i|).

Outputs of :func:`trace` (per pixel, row 0 = top of the image):

* ``depth``  distance from the eye to the first sign change of f along the unit ray
  inside the clip box and within ``far``; +inf on a miss.
* ``normal`` grad f / |grad f| at the hit (not flipped toward the camera); NaN on a miss.
* ``side``   +1 / -1: sign of f on the eye's side of the hit; 0 on a miss.

Method
------
Safe marching plus bisection.  From the current point the march takes the largest
of several steps that provably keep the sign of g(t) = f(o + t d):

* cosine family: the directional Lipschitz bound |g'| <= L sum |d_i| and the
  second-order bound |g''| <= M (M = 1 for schwarz, M = 2 for the scaled
  triple-cos form, uniformly in s, including s = 0), which gives the step
  delta = first positive root of  v + v' delta - M delta^2 / 2  (v = sign * g > 0);
* lame: g is convex along every ray.  Outside (g > 0) the tangent line is a lower
  bound, so the Newton step g / (-g') is safe and g' >= 0 proves a miss; inside, the
  Hoelder bound |g'| <= ||d||_p (the dual norm of grad ||x||_p is 1) is used.

Steps are floored at ``STEP_FLOOR * scale`` (scale = 1 for schwarz, r otherwise);
this floor is the only tolerance: a pair of sign changes closer together than the
floor can be stepped over.  Once the sign of g changes the bracket is bisected to
(near) float64 resolution.  Rays that are still running after ``MAX_MARCH_ITER``
iterations (rays hugging the surface for a long way) fall back to dense uniform
sampling at the floor spacing, which is vectorised in large chunks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Reference",
    "SURFACES",
    "rays",
    "field",
    "gradient",
    "trace",
    "trace_rays",
]

SURFACES = ("schwarz", "triple-cos", "lame")

#: step floor, in units of the surface's scale (1 for schwarz, r otherwise)
STEP_FLOOR = 1e-5
#: marching iterations before the remaining rays switch to dense sampling
MAX_MARCH_ITER = 1500
#: samples per ray per chunk in the dense fallback
_DENSE_CHUNK = 4096


@dataclass
class Reference:
    depth: np.ndarray  # (H, W) float64, +inf on a miss
    normal: np.ndarray  # (H, W, 3) float64, NaN on a miss
    side: np.ndarray  # (H, W) int8, 0 on a miss


# --------------------------------------------------------------------------- camera


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / n


def rays(eye, target, up, fov_deg, width, height):
    """Pinhole camera rays.

    Returns ``(origin, dirs)``: origin (3,) = eye, dirs (H, W, 3) unit vectors, with
    row 0 at the top of the image and column 0 at the left.
    """
    eye = np.asarray(eye, dtype=np.float64).reshape(3)
    target = np.asarray(target, dtype=np.float64).reshape(3)
    up = np.asarray(up, dtype=np.float64).reshape(3)
    width = int(width)
    height = int(height)
    if width <= 0 or height <= 0:
        raise ValueError("width and height must be positive")
    forward = _unit(target - eye)
    right = _unit(np.cross(forward, up))
    up_true = np.cross(right, forward)
    tan_half = math.tan(math.radians(float(fov_deg)) / 2.0)
    i = np.arange(width, dtype=np.float64) + 0.5
    j = np.arange(height, dtype=np.float64) + 0.5
    x = (2.0 * i / width - 1.0) * tan_half * width / height  # (W,)
    y = (1.0 - 2.0 * j / height) * tan_half  # (H,)
    d = (
        forward[None, None, :]
        + x[None, :, None] * right[None, None, :]
        + y[:, None, None] * up_true[None, None, :]
    )
    return eye.copy(), _unit(d)


# --------------------------------------------------------------------------- surfaces


class _Schwarz:
    M = 1.0  # |g''| <= sum d_i^2 |cos| <= 1

    def __init__(self, params):
        self.c = float(params["c"])
        self.scale = 1.0
        self.convex = False

    def field(self, p):
        return np.cos(p[..., 0]) + np.cos(p[..., 1]) + np.cos(p[..., 2]) - self.c

    def gradient(self, p):
        return -np.sin(p)

    # tracing form (identical here)
    def value_grad(self, p):
        return np.cos(p).sum(axis=-1) - self.c, -np.sin(p)

    def lipschitz_dir(self, d):
        return np.abs(d).sum(axis=-1)

    normal_dir = gradient


class _TripleCos:
    M = 2.0  # g'' = -2 sum d_i^2 cos(k p_i)

    def __init__(self, params):
        s = float(params["s"])
        r = float(params["r"])
        h = float(params["h"])
        if not (0.0 <= s <= 1.0):
            raise ValueError(f"triple-cos needs s in [0, 1], got {s}")
        if not r > 0.0:
            raise ValueError(f"triple-cos needs r > 0, got {r}")
        self.s, self.r, self.h = s, r, h
        self.k = s * math.pi / r
        fl = math.floor(s)  # 1 only at s == 1
        if self.k > 0.0:
            self.const = (4.0 * math.sin(s * math.pi / 2.0) ** 2 + 2.0 * fl * h) / self.k**2
        else:
            self.const = r * r
        self.scale = r
        self.convex = False

    def field(self, p):
        k = self.k
        if k == 0.0:
            return self.const - (p * p).sum(axis=-1)
        sh = np.sin(0.5 * k * p)
        return self.const - (4.0 / (k * k)) * (sh * sh).sum(axis=-1)

    def gradient(self, p):
        k = self.k
        if k == 0.0:
            return -2.0 * np.asarray(p, dtype=np.float64)
        return (-2.0 / k) * np.sin(k * p)

    def value_grad(self, p):
        k = self.k
        if k == 0.0:
            return self.const - (p * p).sum(axis=-1), -2.0 * p
        a = 0.5 * k * p
        sh = np.sin(a)
        ch = np.cos(a)
        return self.const - (4.0 / (k * k)) * (sh * sh).sum(axis=-1), (-4.0 / k) * sh * ch

    def lipschitz_dir(self, d):
        if self.k == 0.0:
            return np.full(d.shape[:-1], np.inf)
        return (2.0 / self.k) * np.abs(d).sum(axis=-1)

    normal_dir = gradient


class _Lame:
    def __init__(self, params):
        p = float(params["p"])
        r = float(params["r"])
        if not p >= 1.0:
            raise ValueError(f"lame needs p >= 1, got {p}")
        if not r > 0.0:
            raise ValueError(f"lame needs r > 0, got {r}")
        self.p, self.r = p, r
        self.inf = math.isinf(p)
        self.scale = r
        self.convex = True

    # exact lhs - rhs
    def field(self, x):
        a = np.abs(x)
        if self.inf:
            return a.max(axis=-1) - self.r
        return (a**self.p).sum(axis=-1) - self.r**self.p

    def gradient(self, x):
        x = np.asarray(x, dtype=np.float64)
        if self.inf:
            return self._inf_axis(x)
        p = self.p
        return p * np.abs(x) ** (p - 1.0) * np.sign(x)

    def _inf_axis(self, x):
        a = np.abs(x)
        j = a.argmax(axis=-1)
        g = np.zeros_like(x)
        sel = np.take_along_axis(x, j[..., None], axis=-1)
        np.put_along_axis(g, j[..., None], np.sign(sel), axis=-1)
        return g

    def normal_dir(self, x):
        """Direction of grad f without overflow at large p."""
        x = np.asarray(x, dtype=np.float64)
        if self.inf:
            return self._inf_axis(x)
        a = np.abs(x)
        m = a.max(axis=-1, keepdims=True)
        m = np.where(m > 0.0, m, 1.0)
        return np.sign(x) * (a / m) ** (self.p - 1.0)

    # tracing form: ||x||_p - r and its gradient (unit dual norm)
    def value_grad(self, x):
        a = np.abs(x)
        m = a.max(axis=-1)
        if self.inf:
            return m - self.r, self._inf_axis(x)
        p = self.p
        safe_m = np.where(m > 0.0, m, 1.0)
        u = a / safe_m[..., None]
        ssum = (u**p).sum(axis=-1)
        ratio = ssum ** (1.0 / p)  # ||x||_p / m, in [1, 3^(1/p)]
        n = m * ratio
        g = np.sign(x) * (u / ratio[..., None]) ** (p - 1.0)
        return n - self.r, g

    def lipschitz_dir(self, d):
        a = np.abs(d)
        if self.inf:
            return a.max(axis=-1)
        m = a.max(axis=-1)
        return m * ((a / m[..., None]) ** self.p).sum(axis=-1) ** (1.0 / self.p)


def _surface(surface: str, params: dict):
    if surface == "schwarz":
        return _Schwarz(params)
    if surface == "triple-cos":
        return _TripleCos(params)
    if surface == "lame":
        return _Lame(params)
    raise ValueError(f"unknown surface {surface!r}; expected one of {SURFACES}")


def field(surface: str, params: dict, points) -> np.ndarray:
    """f at points (..., 3), float64.

    schwarz and lame: exactly lhs - rhs.  triple-cos: lhs - rhs divided by k^2/2
    (cancellation-free; the s = 0 limit r^2 - |x|^2 at s = 0).
    """
    p = np.asarray(points, dtype=np.float64)
    return _surface(surface, params).field(p)


def gradient(surface: str, params: dict, points) -> np.ndarray:
    """Analytic grad f at points (..., 3) for the f returned by :func:`field`.

    For lame with p = inf it is the unit vector along the axis of the largest |x_i|
    (sign of that coordinate), the gradient of max |x_i| - r.
    """
    p = np.asarray(points, dtype=np.float64)
    return _surface(surface, params).gradient(p)


# --------------------------------------------------------------------------- tracing


def _box_interval(o, d, bound):
    """Slab test against [-B, B]^3: (t_enter, t_exit) per ray (t_enter > t_exit = miss)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        ta = (-bound - o) * inv
        tb = (bound - o) * inv
    lo = np.minimum(ta, tb)
    hi = np.maximum(ta, tb)
    # axis-parallel rays: inside the slab -> (-inf, inf), outside -> empty
    par = d == 0.0
    inside = np.abs(o) <= bound
    lo = np.where(par, np.where(inside, -np.inf, np.inf), lo)
    hi = np.where(par, np.where(inside, np.inf, -np.inf), hi)
    return lo.max(axis=-1), hi.min(axis=-1)


def _safe_step(S, v, vp, lip, sigma):
    """Largest provably sign-keeping step; also a mask of rays proven to miss."""
    if S.convex:
        never = (sigma > 0) & (vp >= 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = v / lip
            newton = np.where((sigma > 0) & (vp < 0.0), v / -vp, 0.0)
        return np.maximum(step, newton), never
    M = S.M
    disc = np.sqrt(vp * vp + 2.0 * M * v)
    with np.errstate(divide="ignore", invalid="ignore"):
        quad = np.where(vp > 0.0, (vp + disc) / M, 2.0 * v / (disc - vp))
        lips = v / lip
    return np.maximum(quad, lips), np.zeros(v.shape, dtype=bool)


def _bisect(S, o, d, a, b, sigma):
    """Bisect brackets with sigma*g(a) > 0 >= sigma*g(b) to float64 resolution."""
    for _ in range(80):
        m = 0.5 * (a + b)
        todo = (m > a) & (m < b)
        if not todo.any():
            break
        gm = S.value_grad(o + m[:, None] * d)[0]
        left = sigma * gm <= 0.0  # sign change in [a, m]
        b = np.where(todo & left, m, b)
        a = np.where(todo & ~left, m, a)
    return 0.5 * (a + b)


def _dense_scan(S, o, d, t, end, sigma, floor):
    """Uniform sampling at spacing `floor` from t to end; returns (found, a, b)."""
    n = t.shape[0]
    found = np.zeros(n, dtype=bool)
    a_out = np.zeros(n)
    b_out = np.zeros(n)
    act = np.arange(n)
    steps = np.arange(1, _DENSE_CHUNK + 1, dtype=np.float64) * floor
    chunk_rays = max(1, 200_000 // _DENSE_CHUNK)
    while act.size:
        sel = act[:chunk_rays]
        ts = np.minimum(t[sel, None] + steps[None, :], end[sel, None])  # (m, K)
        pts = o[sel, None, :] + ts[..., None] * d[sel, None, :]
        g = S.value_grad(pts)[0] * sigma[sel, None]
        crossed = g <= 0.0
        anyc = crossed.any(axis=1)
        first = crossed.argmax(axis=1)
        prev = np.where(first > 0, ts[np.arange(sel.size), first - 1], t[sel])
        hit = sel[anyc]
        found[hit] = True
        a_out[hit] = prev[anyc]
        b_out[hit] = ts[np.arange(sel.size), first][anyc]
        ended = ~anyc & (ts[:, -1] >= end[sel])
        cont = ~anyc & ~ended
        t[sel[cont]] = ts[cont, -1]
        act = np.concatenate([sel[cont], act[chunk_rays:]])
    return found, a_out, b_out


def trace_rays(surface: str, params: dict, bounds, origin, dirs, far: float = 100.0):
    """Trace arbitrary rays; origin (3,) or broadcastable to dirs (..., 3).

    Returns ``(depth, normal, side)`` shaped like ``dirs[..., 0]``, ``dirs`` and
    ``dirs[..., 0]``.  Directions are normalised; depth is along the unit ray.
    """
    S = _surface(surface, params)
    dirs = np.asarray(dirs, dtype=np.float64)
    shape = dirs.shape[:-1]
    D = _unit(dirs.reshape(-1, 3))
    n = D.shape[0]
    O = np.ascontiguousarray(
        np.broadcast_to(np.asarray(origin, dtype=np.float64), dirs.shape).reshape(-1, 3)
    )
    far = float(far)
    floor = STEP_FLOOR * S.scale

    t0 = np.zeros(n)
    t1 = np.full(n, far)
    if bounds is not None:
        B = float(bounds)
        lo, hi = _box_interval(O, D, B)
        t0 = np.maximum(lo, 0.0)
        t1 = np.minimum(hi, far)
    valid = t0 < t1  # also rejects NaN

    depth = np.full(n, np.inf)
    side = np.zeros(n, dtype=np.int8)

    idx = np.nonzero(valid)[0]
    o = O[idx]
    d = D[idx]
    t = t0[idx]
    end = t1[idx]
    g, gr = S.value_grad(o + t[:, None] * d)
    # start exactly on the surface: take the sign just ahead
    zero = g == 0.0
    if zero.any():
        ga = S.value_grad(o[zero] + (t[zero] + floor)[:, None] * d[zero])[0]
        g = g.copy()
        g[zero] = np.where(ga == 0.0, 1.0, ga)
    sigma = np.where(g > 0.0, 1.0, -1.0)
    lip = S.lipschitz_dir(d)

    hit_idx, hit_a, hit_b, hit_sig = [], [], [], []
    it = 0
    while idx.size and it < MAX_MARCH_ITER:
        it += 1
        v = sigma * g
        vp = sigma * (gr * d).sum(axis=-1)
        step, never = _safe_step(S, v, vp, lip, sigma)
        step = np.maximum(step, floor)
        tn = np.minimum(t + step, end)
        gn, grn = S.value_grad(o + tn[:, None] * d)
        crossed = (sigma * gn <= 0.0) & ~never
        if crossed.any():
            hit_idx.append(idx[crossed])
            hit_a.append(t[crossed])
            hit_b.append(tn[crossed])
            hit_sig.append(sigma[crossed])
        keep = ~crossed & ~never & (tn < end)
        idx, o, d, t, end, sigma, lip = (
            idx[keep], o[keep], d[keep], tn[keep], end[keep], sigma[keep], lip[keep]
        )
        g, gr = gn[keep], grn[keep]

    if idx.size:  # stragglers hugging the surface: dense sampling at the floor spacing
        found, a, b = _dense_scan(S, o, d, t.copy(), end, sigma, floor)
        hit_idx.append(idx[found])
        hit_a.append(a[found])
        hit_b.append(b[found])
        hit_sig.append(sigma[found])

    normal = np.full((n, 3), np.nan)
    if hit_idx:
        hi_ = np.concatenate(hit_idx)
        a = np.concatenate(hit_a)
        b = np.concatenate(hit_b)
        sg = np.concatenate(hit_sig)
        if hi_.size:
            oo, dd = O[hi_], D[hi_]
            tt = _bisect(S, oo, dd, a, b, sg)
            depth[hi_] = tt
            side[hi_] = sg.astype(np.int8)
            nd = S.normal_dir(oo + tt[:, None] * dd)
            normal[hi_] = _unit(nd)

    return depth.reshape(shape), normal.reshape(shape + (3,)), side.reshape(shape)


def trace(
    surface: str,
    params: dict,
    bounds,
    eye,
    target,
    up,
    fov_deg: float,
    width: int,
    height: int,
    far: float = 100.0,
) -> Reference:
    """Render depth, normal and side images (row 0 = top) of one surface."""
    origin, dirs = rays(eye, target, up, fov_deg, width, height)
    depth, normal, side = trace_rays(surface, params, bounds, origin, dirs, far)
    return Reference(depth=depth, normal=normal, side=side)
