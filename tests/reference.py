"""Independent float64 numpy reference ray caster for the raymarch surfaces.

This module is deliberately self-contained: it does not import anything from the
``raymarch`` package or read the GLSL shaders, so it can serve as an independent
check of them.  It is written for accuracy first, but is vectorised over all pixels
so that small test images (~64x48) take a few tens of milliseconds per surface.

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
  inside the clip box [-B, B]^3 (if any) and within ``far``; +inf on a miss.
* ``normal`` grad f / |grad f| at the hit (not flipped toward the camera); NaN on a miss.
* ``side``   +1 / -1: sign of f on the eye's side of the hit; 0 on a miss.

Method
------
Safe marching plus bisection.  Along a ray write g(t) = f(o + t d), |d| = 1, and
v = sigma g > 0 with sigma the sign of g at the start of the march.  Each step is
the largest of several steps that provably keep the sign of g:

* cosine family (Hessian diagonal, |H_ii| <= M, |d H_ii / d x_i| <= C3):
  - Lipschitz: |g'| <= L sum |d_i| (L = 1 schwarz, 2/k scaled triple-cos);
  - second order: |g''| <= M (M = 1 schwarz, M = 2 scaled triple-cos, uniformly in
    s, s = 0 included), step = first positive root of v + v' u - M u^2 / 2;
  - third order: on [0, delta], v''(t+u) >= m = max(v''(t) - C3 sum|d_i|^3 delta, -M),
    so v >= v + v' u + m u^2 / 2 there; candidates 2^j times the step above are
    accepted while that quadratic provably stays positive on [0, delta].
* lame: g is convex along every ray.  Outside (g > 0) the tangent line is a lower
  bound, so the Newton step g / (-g') is safe and g' >= 0 proves a miss; inside, the
  Hoelder bound |g'| <= ||d||_p (the dual norm of grad ||x||_p is 1) is used.

Steps are floored at ``STEP_FLOOR * scale`` (scale = 1 for schwarz, r otherwise);
this floor is the tolerance: a pair of sign changes closer together than the floor
can be stepped over.  Once the sign of g changes the bracket is bisected to float64
resolution (adjacent doubles).  Rays floored many times in a row (grazing, or running
along the surface) sample growing chunks of floor-spaced points per iteration instead
of one point.  Rays still running after ``MAX_MARCH_ITER`` iterations (pathological:
running within ~1e-9 of a straight line lying in the surface) finish with dense
uniform sampling at spacing max(floor, remaining / 2e5); ``LAST_STATS`` reports how
many there were.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Reference",
    "SURFACES",
    "STEP_FLOOR",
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
MAX_MARCH_ITER = 5000
#: consecutive floored steps before a ray samples whole chunks of floor-spaced points
_RUN_LIMIT = 8
_CHUNK_MIN = 64
_CHUNK_DOUBLINGS = 6  # chunks of up to 64 * 2^6 = 4096 samples
#: third-order step candidates: base step times 2, 4, ..., 2^_STEP_DOUBLINGS
_STEP_DOUBLINGS = 8
#: dense fallback: at most this many samples per remaining ray, in chunks
_DENSE_MAX_SAMPLES = 200_000
_DENSE_CHUNK = 4096

#: diagnostics of the last trace_rays call
LAST_STATS: dict = {}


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
#
# Each surface provides
#   field(p), gradient(p)      exact f (triple-cos: scaled) and its gradient
#   normal_dir(p)              a positive multiple of gradient(p), overflow-free
#   value(p), value_grad(p)    the tracing form g (same sign as f), its gradient and
#                              its Hessian diagonal (None where not used)
#   lipschitz_dir(d)           bound on |d/dt g(o + t d)| for unit d (may be inf)


class _Schwarz:
    M = 1.0  # |g''| <= sum d_i^2 |cos p_i| <= 1
    C3 = 1.0  # |g'''| = |sum d_i^3 sin p_i| <= sum |d_i|^3
    convex = False

    def __init__(self, params):
        self.c = float(params["c"])
        self.scale = 1.0

    def field(self, p):
        return np.cos(p[..., 0]) + np.cos(p[..., 1]) + np.cos(p[..., 2]) - self.c

    def gradient(self, p):
        return -np.sin(p)

    normal_dir = gradient

    def value(self, p):
        return np.cos(p).sum(axis=-1) - self.c

    def value_grad(self, p):
        c = np.cos(p)
        return c.sum(axis=-1) - self.c, -np.sin(p), -c

    def lipschitz_dir(self, d):
        return np.abs(d).sum(axis=-1)


class _TripleCos:
    M = 2.0  # g'' = -2 sum d_i^2 cos(k p_i)
    convex = False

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
        self.C3 = 2.0 * self.k  # g''' = 2 k sum d_i^3 sin(k p_i)
        self.scale = r

    def field(self, p):
        k = self.k
        if k == 0.0:
            return self.const - (p * p).sum(axis=-1)
        sh = np.sin(0.5 * k * p)
        return self.const - (4.0 / (k * k)) * (sh * sh).sum(axis=-1)

    value = field

    def gradient(self, p):
        k = self.k
        if k == 0.0:
            return -2.0 * np.asarray(p, dtype=np.float64)
        return (-2.0 / k) * np.sin(k * p)

    normal_dir = gradient

    def value_grad(self, p):
        k = self.k
        if k == 0.0:
            return self.const - (p * p).sum(axis=-1), -2.0 * p, np.full(p.shape, -2.0)
        sh = np.sin(0.5 * k * p)
        ch = np.cos(0.5 * k * p)
        sh2 = sh * sh
        val = self.const - (4.0 / (k * k)) * sh2.sum(axis=-1)
        return val, (-4.0 / k) * sh * ch, -2.0 * (1.0 - 2.0 * sh2)

    def lipschitz_dir(self, d):
        if self.k == 0.0:
            return np.full(d.shape[:-1], np.inf)
        return (2.0 / self.k) * np.abs(d).sum(axis=-1)


class _Lame:
    convex = True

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

    @staticmethod
    def _inf_axis(x):
        j = np.abs(x).argmax(axis=-1)[..., None]
        g = np.zeros_like(x)
        np.put_along_axis(g, j, np.sign(np.take_along_axis(x, j, axis=-1)), axis=-1)
        return g

    def normal_dir(self, x):
        x = np.asarray(x, dtype=np.float64)
        if self.inf:
            return self._inf_axis(x)
        a = np.abs(x)
        m = a.max(axis=-1, keepdims=True)
        m = np.where(m > 0.0, m, 1.0)
        return np.sign(x) * (a / m) ** (self.p - 1.0)

    # tracing form: ||x||_p - r and its gradient (whose dual norm is 1)
    def value(self, x):
        a = np.abs(x)
        m = a.max(axis=-1)
        if self.inf:
            return m - self.r
        safe_m = np.where(m > 0.0, m, 1.0)
        return m * ((a / safe_m[..., None]) ** self.p).sum(axis=-1) ** (1.0 / self.p) - self.r

    def value_grad(self, x):
        a = np.abs(x)
        m = a.max(axis=-1)
        if self.inf:
            return m - self.r, self._inf_axis(x), None
        p = self.p
        safe_m = np.where(m > 0.0, m, 1.0)
        u = a / safe_m[..., None]
        ratio = (u**p).sum(axis=-1) ** (1.0 / p)  # ||x||_p / m, in [1, 3^(1/p)] (0 at 0)
        g = np.sign(x) * (u / np.where(ratio > 0.0, ratio, 1.0)[..., None]) ** (p - 1.0)
        return m * ratio - self.r, g, None

    def lipschitz_dir(self, d):
        a = np.abs(d)
        m = a.max(axis=-1)
        if self.inf:
            return m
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

    schwarz and lame: exactly lhs - rhs (lame p = inf: max |x_i| - r).  triple-cos:
    lhs - rhs divided by k^2/2 (cancellation-free; r^2 - |x|^2 at s = 0).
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
    """Slab test against [-B, B]^3: (t_enter, t_exit) per ray (t_enter >= t_exit = miss)."""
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


def _safe_step(S, v, vp, vpp, lip, l3, sigma):
    """Largest provably sign-keeping step (v > 0); also a mask of rays proven to miss."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if S.convex:
            never = (sigma > 0) & (vp >= 0.0)
            newton = np.where((sigma > 0) & (vp < 0.0), v / -vp, 0.0)
            return np.maximum(v / lip, newton), never
        M = S.M
        disc = np.sqrt(vp * vp + 2.0 * M * v)
        quad = np.where(vp > 0.0, (vp + disc) / M, 2.0 * v / (disc - vp))
        step = np.maximum(quad, v / lip)
        base = step
        for j in range(1, _STEP_DOUBLINGS + 1):
            cand = base * float(2**j)
            m = np.maximum(vpp - l3 * cand, -M)  # lower bound of v'' on [0, cand]
            qend = v + cand * (vp + 0.5 * m * cand)
            interior = (m > 0.0) & (vp < 0.0) & (-vp < m * cand)
            qmin = np.where(interior, v - vp * vp / (2.0 * np.where(m > 0.0, m, 1.0)), qend)
            ok = qmin > 0.0
            if not ok.any():
                break
            step = np.where(ok, cand, step)
    return step, np.zeros(v.shape, dtype=bool)


def _bisect(S, o, d, a, b, sigma):
    """Bisect brackets with sigma*g(a) > 0 >= sigma*g(b) down to adjacent doubles."""
    for _ in range(200):
        m = 0.5 * (a + b)
        todo = (m > a) & (m < b)
        if not todo.any():
            break
        left = sigma * S.value(o + m[:, None] * d) <= 0.0  # sign change in [a, m]
        b = np.where(todo & left, m, b)
        a = np.where(todo & ~left, m, a)
    return 0.5 * (a + b)


def _dense_scan(S, o, d, t, end, sigma, floor):
    """Uniform sampling from t to end; returns (found, a, b) brackets of the first change."""
    n = t.shape[0]
    found = np.zeros(n, dtype=bool)
    a_out = np.zeros(n)
    b_out = np.zeros(n)
    t = t.copy()
    h = np.maximum(floor, (end - t) / _DENSE_MAX_SAMPLES)
    steps = np.arange(1, _DENSE_CHUNK + 1, dtype=np.float64)
    act = np.arange(n)
    per = max(1, 100_000 // _DENSE_CHUNK)  # rays per batch
    while act.size:
        sel = act[:per]
        ts = np.minimum(t[sel, None] + h[sel, None] * steps[None, :], end[sel, None])
        g = S.value(o[sel, None, :] + ts[..., None] * d[sel, None, :]) * sigma[sel, None]
        crossed = g <= 0.0
        anyc = crossed.any(axis=1)
        first = crossed.argmax(axis=1)
        rows = np.arange(sel.size)
        prev = np.where(first > 0, ts[rows, np.maximum(first - 1, 0)], t[sel])
        got = sel[anyc]
        found[got] = True
        a_out[got] = prev[anyc]
        b_out[got] = ts[rows, first][anyc]
        cont = ~anyc & (ts[:, -1] < end[sel])
        t[sel[cont]] = ts[cont, -1]
        act = np.concatenate([sel[cont], act[per:]])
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
        lo, hi = _box_interval(O, D, float(bounds))
        t0 = np.maximum(lo, 0.0)
        t1 = np.minimum(hi, far)
    valid = t0 < t1  # also rejects NaN

    depth = np.full(n, np.inf)
    side = np.zeros(n, dtype=np.int8)
    normal = np.full((n, 3), np.nan)

    idx = np.nonzero(valid)[0]
    o = O[idx]
    d = D[idx]
    t = t0[idx]
    end = t1[idx]
    g, gr, hd = S.value_grad(o + t[:, None] * d)
    # starting exactly on the surface: take the sign just ahead
    zero = g == 0.0
    if zero.any():
        ga = S.value(o[zero] + (t[zero] + floor)[:, None] * d[zero])
        g = g.copy()
        g[zero] = np.where(ga == 0.0, 1.0, ga)
    sigma = np.where(g > 0.0, 1.0, -1.0)
    lip = S.lipschitz_dir(d)
    d2 = d * d
    l3 = S.C3 * np.abs(d2 * d).sum(axis=-1) if not S.convex else None

    hit_idx, hit_a, hit_b, hit_sig = [], [], [], []
    run = np.zeros(idx.size, dtype=np.int64)  # consecutive floored steps per ray
    it = 0
    chunked = 0
    while idx.size and it < MAX_MARCH_ITER:
        it += 1
        v = sigma * g
        vp = sigma * (gr * d).sum(axis=-1)
        vpp = sigma * (hd * d2).sum(axis=-1) if hd is not None else None
        step, never = _safe_step(S, v, vp, vpp, lip, l3, sigma)
        floored = ~(step >= floor)
        run = np.where(floored, run + 1, 0)
        step = np.where(floored, floor, step)
        a = t
        tn = np.minimum(t + step, end)
        gn, grn, hdn = S.value_grad(o + tn[:, None] * d)
        crossed = (sigma * gn <= 0.0) & ~never
        # Rays hugging the surface (floored again and again) sample a whole chunk of
        # further floor-spaced points at once; the chunk grows while the run lasts.
        chunk = (run >= _RUN_LIMIT) & ~crossed & ~never & (tn < end)
        if chunk.any():
            a = a.copy()
            ci = np.nonzero(chunk)[0]
            chunked += ci.size
            k = _CHUNK_MIN << int(min(run[ci].min() - _RUN_LIMIT, _CHUNK_DOUBLINGS))
            ts = np.minimum(
                tn[ci, None] + floor * np.arange(1, k + 1, dtype=np.float64)[None, :],
                end[ci, None],
            )
            gv = S.value(o[ci, None, :] + ts[..., None] * d[ci, None, :])
            cr = sigma[ci, None] * gv <= 0.0
            anyc = cr.any(axis=1)
            first = cr.argmax(axis=1)
            rows = np.arange(ci.size)
            prev = np.where(first > 0, ts[rows, np.maximum(first - 1, 0)], tn[ci])
            got = ci[anyc]
            crossed[got] = True
            a[got] = prev[anyc]
            tn[got] = ts[rows, first][anyc]
            adv = ci[~anyc]
            if adv.size:
                tn[adv] = ts[~anyc, -1]
                ga, gra, hda = S.value_grad(o[adv] + tn[adv, None] * d[adv])
                gn[adv], grn[adv] = ga, gra
                if hdn is not None:
                    hdn[adv] = hda
        if crossed.any():
            hit_idx.append(idx[crossed])
            hit_a.append(a[crossed])
            hit_b.append(tn[crossed])
            hit_sig.append(sigma[crossed])
        keep = ~crossed & ~never & (tn < end)
        idx, o, d, d2, t, end, sigma, lip, run = (
            idx[keep], o[keep], d[keep], d2[keep], tn[keep], end[keep], sigma[keep],
            lip[keep], run[keep],
        )  # fmt: skip
        if l3 is not None:
            l3 = l3[keep]
        g, gr = gn[keep], grn[keep]
        hd = hdn[keep] if hdn is not None else None

    LAST_STATS.clear()
    LAST_STATS.update(iterations=it, chunked=chunked, stragglers=int(idx.size))
    if idx.size:
        found, a, b = _dense_scan(S, o, d, t, end, sigma, floor)
        hit_idx.append(idx[found])
        hit_a.append(a[found])
        hit_b.append(b[found])
        hit_sig.append(sigma[found])

    if hit_idx:
        hi_ = np.concatenate(hit_idx)
        if hi_.size:
            a = np.concatenate(hit_a)
            b = np.concatenate(hit_b)
            sg = np.concatenate(hit_sig)
            oo, dd = O[hi_], D[hi_]
            tt = _bisect(S, oo, dd, a, b, sg)
            depth[hi_] = tt
            side[hi_] = sg.astype(np.int8)
            normal[hi_] = _unit(S.normal_dir(oo + tt[:, None] * dd))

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
