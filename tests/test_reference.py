"""Checks of the float64 reference ray caster (tests/reference.py) against closed forms.

These tests trust nothing but numpy and elementary geometry: ray-sphere and
ray-plane intersections, roots of cos along axes and diagonals, and brute-force
dense sampling of f along rays.
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import reference as ref  # noqa: E402

PI = math.pi
INF = float("inf")


# --------------------------------------------------------------------------- helpers


def unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def sphere_roots(o, d, r):
    """Both roots t_a <= t_b of |o + t d| = r for unit d (NaN where none) and disc."""
    b = (o * d).sum(-1)
    c = (o * o).sum(-1) - r * r
    disc = b * b - c
    sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
    # cancellation-free pair of roots
    q = -b - np.copysign(sq, b)
    ta = np.where(q != 0, q, 0.0)
    tb = np.where(q != 0, c / np.where(q != 0, q, 1.0), 0.0)
    return np.minimum(ta, tb), np.maximum(ta, tb), disc


def box_interval(o, d, B):
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = (-B - o) / d
        tb = (B - o) / d
    return np.minimum(ta, tb).max(-1), np.maximum(ta, tb).min(-1)


def polytope_entry(o, d, normals, offset):
    """Ray entry into {x : n.x <= offset for all n} from outside.

    Returns (t_enter, index of entering plane, gap to the runner-up plane, hit mask).
    """
    nd = d @ normals.T  # (N, P)
    no = o @ normals.T
    with np.errstate(divide="ignore", invalid="ignore"):
        tp = (offset - no) / nd
    enter = np.where(nd < 0, tp, -np.inf)
    exit_ = np.where(nd > 0, tp, np.inf)
    srt = np.sort(enter, axis=1)
    t_in = srt[:, -1]
    gap = srt[:, -1] - srt[:, -2]
    t_out = exit_.min(axis=1)
    hit = (t_in <= t_out) & (t_in >= 0)
    return t_in, enter.argmax(axis=1), gap, hit, t_out


OCTA_N = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
CUBE_N = np.vstack([np.eye(3), -np.eye(3)])


def rel(a, b):
    return np.abs(a - b) / np.maximum(np.abs(b), 1e-300)


def camera(eye, target, up=(0, 1, 0), fov=45.0, w=64, h=48):
    return dict(eye=eye, target=target, up=up, fov_deg=fov, width=w, height=h)


# --------------------------------------------------------------------------- camera


def test_rays_conventions():
    o, d = ref.rays((0, 0, 5), (0, 0, 0), (0, 1, 0), 60.0, 8, 6)
    assert o.shape == (3,) and d.shape == (6, 8, 3)
    np.testing.assert_allclose(o, [0, 0, 5])
    np.testing.assert_allclose(np.linalg.norm(d, axis=-1), 1.0, rtol=0, atol=1e-15)
    # forward is -z, right is +x, up is +y
    assert (d[..., 2] < 0).all()
    assert (d[0] [..., 1] > 0).all() and (d[-1][..., 1] < 0).all()  # row 0 = top
    assert (d[:, 0, 0] < 0).all() and (d[:, -1, 0] > 0).all()  # column 0 = left
    # pixel centres: the corner pixel (i=0, j=0) of a W x H image
    t = math.tan(math.radians(30.0))
    x = (2 * 0.5 / 8 - 1) * t * 8 / 6
    y = (1 - 2 * 0.5 / 6) * t
    np.testing.assert_allclose(d[0, 0], unit([x, y, -1.0]), atol=1e-15)
    # symmetric image: mirrored pixels mirror the direction
    np.testing.assert_allclose(d[:, ::-1, 0], -d[..., 0], atol=1e-15)
    np.testing.assert_allclose(d[::-1, :, 1], -d[..., 1], atol=1e-15)


def test_row_zero_is_top_in_trace():
    # sphere above the view axis -> it shows in the top rows only
    r = ref.trace("lame", {"p": 2.0, "r": 1.0}, None, **camera((0, 0, 6), (0, -1.6, 0), w=32, h=24))
    hit = np.isfinite(r.depth)
    assert hit[:12].sum() > 50 and hit[12:].sum() == 0
    # sphere to the right of the view axis -> right columns only
    r = ref.trace("lame", {"p": 2.0, "r": 1.0}, None, **camera((0, 0, 6), (-1.6, 0, 0), w=32, h=24))
    hit = np.isfinite(r.depth)
    assert hit[:, 16:].sum() > 50 and hit[:, :16].sum() == 0


# --------------------------------------------------------------------------- field and gradient


@pytest.mark.parametrize(
    "surface,params",
    [
        ("schwarz", {"c": 0.3}),
        ("triple-cos", {"s": 0.5, "r": 1.3, "h": 0.0}),
        ("triple-cos", {"s": 1.0, "r": 0.7, "h": 0.6}),
        ("triple-cos", {"s": 0.0, "r": 1.0, "h": 0.0}),
        ("triple-cos", {"s": 1e-3, "r": 2.0, "h": 0.0}),
        ("lame", {"p": 2.0, "r": 1.0}),
        ("lame", {"p": 3.7, "r": 1.2}),
        ("lame", {"p": 1.0, "r": 1.0}),
    ],
)
def test_gradient_matches_finite_differences(surface, params):
    rng = np.random.default_rng(1)
    p = rng.uniform(-2.0, 2.0, size=(200, 3))
    p = p[np.abs(p).min(axis=1) > 0.05]  # keep |x|^p smooth (p = 1)
    g = ref.gradient(surface, params, p)
    h = 1e-6
    fd = np.stack(
        [
            (ref.field(surface, params, p + h * e) - ref.field(surface, params, p - h * e)) / (2 * h)
            for e in np.eye(3)
        ],
        axis=-1,
    )
    np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-6)


def test_lame_field_and_gradient_exact_form():
    p = np.array([[0.3, -0.4, 0.5], [1.0, 0.0, 0.0]])
    np.testing.assert_allclose(
        ref.field("lame", {"p": 3.0, "r": 1.5}, p), [0.027 + 0.064 + 0.125 - 3.375, 1 - 3.375]
    )
    np.testing.assert_allclose(ref.field("lame", {"p": INF, "r": 0.4}, p), [0.1, 0.6])
    np.testing.assert_allclose(ref.gradient("lame", {"p": INF, "r": 0.4}, p), [[0, 0, 1], [1, 0, 0]])
    np.testing.assert_allclose(
        ref.gradient("lame", {"p": 3.0, "r": 1.5}, p[:1]), [[3 * 0.09, -3 * 0.16, 3 * 0.25]]
    )


def test_triple_cos_field_is_scaled_plain_formula():
    rng = np.random.default_rng(2)
    p = rng.uniform(-3, 3, size=(500, 3))
    for s, r, h in [(0.5, 1.3, 0.0), (0.8, 2.0, 3.0), (1.0, 0.7, 0.6), (1.0, 1.0, 2.5)]:
        k = s * PI / r
        plain = np.cos(k * p).sum(-1) - (2 + math.cos(s * PI) - math.floor(s) * h)
        f = ref.field("triple-cos", {"s": s, "r": r, "h": h}, p)
        np.testing.assert_allclose(f, plain / (k * k / 2), rtol=1e-10, atol=1e-10)
        assert f.dtype == np.float64
    # sign convention: positive at the origin (inside)
    for s in (0.0, 1e-6, 0.3, 1.0):
        assert ref.field("triple-cos", {"s": s, "r": 1.0, "h": 0.0}, np.zeros(3)) > 0


def test_triple_cos_small_s_is_sphere_field():
    rng = np.random.default_rng(3)
    p = rng.uniform(-2, 2, size=(500, 3))
    sphere = 1.7**2 - (p * p).sum(-1)
    np.testing.assert_allclose(ref.field("triple-cos", {"s": 0.0, "r": 1.7, "h": 0.0}, p), sphere, rtol=0, atol=1e-14)
    np.testing.assert_allclose(ref.gradient("triple-cos", {"s": 0.0, "r": 1.7, "h": 0.0}, p), -2 * p, atol=1e-14)
    # continuity at s -> 0 (an error O(s^2 |x|^4)), no cancellation
    f = ref.field("triple-cos", {"s": 1e-7, "r": 1.7, "h": 0.0}, p)
    np.testing.assert_allclose(f, sphere, rtol=0, atol=1e-11)


def test_triple_cos_s1_r_pi_h1_is_schwarz_c0():
    rng = np.random.default_rng(4)
    p = rng.uniform(-10, 10, size=(1000, 3))
    a = ref.field("triple-cos", {"s": 1.0, "r": PI, "h": 1.0}, p)
    b = ref.field("schwarz", {"c": 0.0}, p)
    big = np.abs(b) > 1e-3
    ratio = a[big] / b[big]
    assert ratio.min() > 0
    np.testing.assert_allclose(ratio, ratio.mean(), rtol=1e-12)
    np.testing.assert_allclose(a, ratio.mean() * b, atol=1e-12)


# --------------------------------------------------------------------------- Lamé: closed forms


def test_lame_p2_is_analytic_sphere():
    R = 1.3
    cam = camera((2.5, 1.7, 3.1), (0.1, -0.2, 0.0), fov=40.0)
    r = ref.trace("lame", {"p": 2.0, "r": R}, None, **cam)
    o, d = ref.rays(**cam)
    ta, tb, disc = sphere_roots(o, d, R)
    clear_hit = (disc > 1e-6) & (ta > 0)
    clear_miss = disc < -1e-6
    assert clear_hit.sum() > 500 and clear_miss.sum() > 500
    assert rel(r.depth[clear_hit], ta[clear_hit]).max() < 1e-12
    assert np.isinf(r.depth[clear_miss]).all()
    hitp = o + r.depth[..., None] * d
    np.testing.assert_allclose(r.normal[clear_hit], hitp[clear_hit] / R, atol=1e-10)
    assert (r.side[clear_hit] == 1).all() and (r.side[clear_miss] == 0).all()


def test_lame_p2_from_inside():
    R = 2.0
    cam = camera((0.3, -0.2, 0.5), (1, 2, 3), fov=90.0, w=24, h=18)
    r = ref.trace("lame", {"p": 2.0, "r": R}, None, **cam)
    o, d = ref.rays(**cam)
    _, tb, _ = sphere_roots(o, d, R)
    assert rel(r.depth, tb).max() < 1e-12
    assert (r.side == -1).all()  # f < 0 inside
    np.testing.assert_allclose(r.normal, (o + tb[..., None] * d) / R, atol=1e-10)


@pytest.mark.parametrize(
    "p,normals,offset_of",
    [
        (1.0, OCTA_N, lambda R: R),
        (INF, CUBE_N, lambda R: R),
    ],
)
def test_lame_polytopes_are_analytic(p, normals, offset_of):
    R = 1.1
    cam = camera((2.9, 2.1, 3.7), (0.05, -0.1, 0.02), fov=35.0)
    r = ref.trace("lame", {"p": p, "r": R}, None, **cam)
    o, d = ref.rays(**cam)
    O = np.broadcast_to(o, d.shape).reshape(-1, 3)
    t_in, k, gap, hit, t_out = polytope_entry(O, d.reshape(-1, 3), normals, offset_of(R))
    depth = r.depth.reshape(-1)
    normal = r.normal.reshape(-1, 3)
    clear_hit = hit & (t_out - t_in > 1e-6)
    clear_miss = ~hit & (t_in - t_out > 1e-6)
    assert clear_hit.sum() > 300 and clear_miss.sum() > 500
    assert rel(depth[clear_hit], t_in[clear_hit]).max() < 1e-10
    assert np.isinf(depth[clear_miss]).all()
    face = clear_hit & (gap > 1e-6)  # away from edges
    np.testing.assert_allclose(normal[face], unit(normals[k[face]]), atol=1e-12)
    assert (r.side.reshape(-1)[clear_hit] == 1).all()


def test_lame_large_p_approaches_cube():
    R = 1.0
    cam = camera((2.9, 2.1, 3.7), (0.0, 0.0, 0.0), fov=30.0, w=32, h=24)
    cube = ref.trace("lame", {"p": INF, "r": R}, None, **cam)
    big = ref.trace("lame", {"p": 400.0, "r": R}, None, **cam)
    both = np.isfinite(cube.depth) & np.isfinite(big.depth)
    assert both.sum() > 200
    # ||x||_400 <= ||x||_inf * 3^(1/400): depths differ by a tiny amount
    assert np.abs(big.depth[both] - cube.depth[both]).max() < 0.02
    assert np.isfinite(big.normal[both]).all()


# --------------------------------------------------------------------------- triple cos


def test_triple_cos_s0_is_sphere():
    R = 1.25
    cam = camera((3.0, -2.0, 2.5), (0, 0, 0), up=(0, 0, 1), fov=45.0)
    r = ref.trace("triple-cos", {"s": 0.0, "r": R, "h": 0.0}, None, **cam)
    o, d = ref.rays(**cam)
    ta, _, disc = sphere_roots(o, d, R)
    clear_hit = disc > 1e-6
    assert clear_hit.sum() > 300
    assert rel(r.depth[clear_hit], ta[clear_hit]).max() < 1e-12
    assert np.isinf(r.depth[disc < -1e-6]).all()
    hitp = o + r.depth[..., None] * d
    # gradient of r^2 - |x|^2 points inward (toward increasing f); outside f < 0
    np.testing.assert_allclose(r.normal[clear_hit], -hitp[clear_hit] / R, atol=1e-10)
    assert (r.side[clear_hit] == -1).all()


def test_triple_cos_tiny_s_close_to_sphere():
    R = 1.25
    cam = camera((3.0, -2.0, 2.5), (0, 0, 0), up=(0, 0, 1), fov=45.0)
    r = ref.trace("triple-cos", {"s": 1e-4, "r": R, "h": 0.0}, None, **cam)
    o, d = ref.rays(**cam)
    ta, _, disc = sphere_roots(o, d, R)
    clear_hit = disc > 1e-4
    assert clear_hit.sum() > 300
    hit = np.isfinite(r.depth)
    assert hit[clear_hit].all() and not hit[disc < -1e-4].any()
    radius = np.linalg.norm(o + r.depth[..., None] * d, axis=-1)[hit]
    assert np.abs(radius / R - 1).max() < 5e-3
    assert np.abs(radius / R - 1).max() < 1e-6  # actually O(s^2)
    assert rel(r.depth[clear_hit], ta[clear_hit]).max() < 1e-6


@pytest.mark.parametrize("s", [0.25, 0.5, 0.9])
def test_triple_cos_axis_and_diagonal_closed_forms(s):
    R = 1.4
    params = {"s": s, "r": R, "h": 0.0}
    k = s * PI / R
    dirs = np.array([[1, 0, 0], [0, -1, 0], [0, 0, 1], [1, 1, 1], [-1, 1, -1]], float)
    depth, normal, side = ref.trace_rays("triple-cos", params, None, np.zeros(3), dirs)
    diag = math.sqrt(3) * math.acos((2 + math.cos(s * PI)) / 3) / k
    expect = np.array([R, R, R, diag, diag])
    assert rel(depth, expect).max() < 1e-12
    assert (side == 1).all()  # f > 0 at the origin
    # grad f = -(2/k) sin(k x): points back toward the origin
    np.testing.assert_allclose(normal, -unit(dirs), atol=1e-10)


@pytest.mark.parametrize("h", [0.0, 0.5, 1.0, 1.7])
def test_triple_cos_overshoot_diagonal(h):
    R = 0.9
    params = {"s": 1.0, "r": R, "h": h}
    k = PI / R
    d = unit([1, -1, 1])
    depth, normal, side = ref.trace_rays("triple-cos", params, None, np.zeros(3), d[None])
    expect = math.sqrt(3) * math.acos((1 - h) / 3) / k
    assert rel(depth, expect).max() < 1e-12 and side[0] == 1
    np.testing.assert_allclose(normal[0], -d, atol=1e-10)


# --------------------------------------------------------------------------- schwarz


def test_schwarz_closed_forms():
    # diagonal: 3 cos(t/sqrt3) = c ; axis: cos x + 2 = c
    for c in (-0.8, 0.0, 0.6, 1.5, 2.4):
        dirs = np.array([[1, 1, 1], [-1, 1, 1], [1, 0, 0], [0, 0, -1]], float)
        depth, normal, side = ref.trace_rays("schwarz", {"c": c}, None, np.zeros(3), dirs)
        diag = math.sqrt(3) * math.acos(c / 3)
        assert rel(depth[:2], diag).max() < 1e-12
        if c > 1:
            assert rel(depth[2:], math.acos(c - 2)).max() < 1e-12
            np.testing.assert_allclose(normal[2:], -unit(dirs[2:]), atol=1e-10)
        else:  # cos x + 2 > c along the axes: the tunnels, to the far limit
            assert np.isinf(depth[2:]).all() and (side[2:] == 0).all()
            assert np.isnan(normal[2:]).all()
        np.testing.assert_allclose(normal[:2], -unit(dirs[:2]), atol=1e-10)
        assert (side[:2] == 1).all()


def test_schwarz_hits_lie_on_surface_and_normals_are_gradients():
    params = {"c": 0.2}
    cam = camera((0.4, -0.3, 0.2), (5.0, 3.0, 2.0), up=(0, 0, 1), fov=70.0)
    r = ref.trace("schwarz", params, None, **cam)
    o, d = ref.rays(**cam)
    hit = np.isfinite(r.depth)
    assert hit.mean() > 0.9
    p = o + r.depth[..., None] * d
    assert np.abs(ref.field("schwarz", params, p[hit])).max() < 1e-9
    g = ref.gradient("schwarz", params, p[hit])
    np.testing.assert_allclose(r.normal[hit], unit(g), atol=1e-9)
    np.testing.assert_allclose(r.normal[hit], unit(-np.sin(p[hit])), atol=1e-9)
    assert (r.side[hit] == 1).all()  # f(eye) = cos .4 + cos .3 + cos .2 - .2 > 0
    # the sign really changes across the hit
    before = ref.field("schwarz", params, o + (r.depth[hit] - 1e-6)[:, None] * d[hit])
    after = ref.field("schwarz", params, o + (r.depth[hit] + 1e-6)[:, None] * d[hit])
    assert (before > 0).all() and (after < 0).all()


def test_schwarz_side_flips_under_pi_shift():
    params = {"c": 0.0}
    e = np.array([0.3, -0.5, 0.7])
    tgt = np.array([4.0, 1.0, -2.0])
    s3 = np.full(3, PI)
    a = ref.trace("schwarz", params, None, **camera(e, tgt, up=(0, 0, 1), fov=60.0))
    b = ref.trace("schwarz", params, None, **camera(e + s3, tgt + s3, up=(0, 0, 1), fov=60.0))
    hit = np.isfinite(a.depth)
    assert hit.mean() > 0.9
    assert (np.isfinite(b.depth) == hit).all()
    assert rel(b.depth[hit], a.depth[hit]).max() < 1e-9
    assert (a.side[hit] == 1).all() and (b.side[hit] == -1).all()
    assert (a.side[~hit] == 0).all() and (b.side[~hit] == 0).all()
    np.testing.assert_allclose(b.normal[hit], -a.normal[hit], atol=1e-8)


def _dense_first_crossing(surface, params, o, d, far, h):
    """Brute force: first sign change of f at spacing h, refined by bisection."""
    t = np.arange(0.0, far + h, h)
    f = ref.field(surface, params, o[None, None, :] + t[None, :, None] * d[:, None, :])
    s0 = np.sign(f[:, :1])
    ch = (np.sign(f) != s0) & (t[None, :] <= far)
    any_ = ch.any(1)
    j = ch.argmax(1)
    depth = np.full(len(d), np.inf)
    for i in np.nonzero(any_)[0]:
        a, b = t[j[i] - 1], t[j[i]]
        for _ in range(60):
            m = 0.5 * (a + b)
            if np.sign(ref.field(surface, params, o + m * d[i])) == s0[i, 0]:
                a = m
            else:
                b = m
        depth[i] = 0.5 * (a + b)
    return depth


@pytest.mark.parametrize(
    "surface,params,eye",
    [
        ("schwarz", {"c": 0.0}, (0.3, 0.2, -0.1)),
        ("schwarz", {"c": -0.9}, (3.0, 3.1, 2.9)),
        ("triple-cos", {"s": 0.5, "r": 1.0, "h": 0.0}, (0.1, 0.2, 0.3)),
        ("triple-cos", {"s": 1.0, "r": 1.0, "h": 0.4}, (0.1, 0.2, 0.3)),
        ("triple-cos", {"s": 0.05, "r": 1.0, "h": 0.0}, (2.0, 1.0, 0.5)),
        ("lame", {"p": 1.5, "r": 1.0}, (2.0, 1.0, 0.5)),
    ],
)
def test_agrees_with_dense_sampling(surface, params, eye):
    rng = np.random.default_rng(5)
    eye = np.asarray(eye, float)
    d = unit(rng.normal(size=(80, 3)))
    if surface == "lame" or params.get("s") == 0.05:  # aim near the object
        d = unit(-eye + 0.8 * rng.normal(size=(80, 3)))
    far = 15.0
    depth, normal, side = ref.trace_rays(surface, params, None, eye, d, far=far)
    dense = _dense_first_crossing(surface, params, eye, d, far, 2e-3)
    # the reference may only find extra (thin) crossings earlier than the coarse scan
    assert (depth <= dense * (1 + 1e-12)).all()
    fin = np.isfinite(dense)
    same = np.zeros(len(d), bool)
    same[fin] = np.abs(depth[fin] - dense[fin]) < 1e-9 * np.maximum(dense[fin], 1)
    assert same.sum() >= 0.95 * np.isfinite(dense).sum()
    assert (np.isinf(depth) == np.isinf(dense)).mean() >= 0.95
    hit = np.isfinite(depth)
    p = eye + depth[hit, None] * d[hit]
    f = ref.field(surface, params, p)
    assert np.abs(f).max() < 1e-9


# --------------------------------------------------------------------------- bounds, far, misses


def test_bounds_sphere_clipped_by_box():
    """Clipping, not capping: the hit is the first sign change inside the box."""
    R, B = 1.0, 0.8
    cam = camera((3.0, 2.5, 2.0), (0.0, 0.0, 0.0), fov=40.0)
    r = ref.trace("lame", {"p": 2.0, "r": R}, B, **cam)
    o, d = ref.rays(**cam)
    t0, t1 = box_interval(o, d, B)
    t0 = np.maximum(t0, 0)
    ta, tb, disc = sphere_roots(o, d, R)
    in_box = t1 > t0
    # first sphere root strictly inside [t0, t1]
    first = np.where((ta > t0) & (ta < t1), ta, np.where((tb > t0) & (tb < t1), tb, np.inf))
    first = np.where(in_box & (disc > 0), first, np.inf)
    # keep away from the tolerance band at box faces and tangency
    margin = np.minimum.reduce(
        [np.abs(np.nan_to_num(x, nan=1.0, posinf=1.0)) for x in (ta - t0, ta - t1, tb - t0, tb - t1)]
    )
    clear = (margin > 1e-6) & ((disc > 1e-6) | (disc < -1e-6))
    hit = np.isfinite(first) & clear
    miss = ~np.isfinite(first) & clear
    assert hit.sum() > 100 and miss.sum() > 300
    # there are rays that pass the box and the sphere but see no face: clipping
    assert (miss & in_box & (disc > 1e-6)).sum() > 50
    assert rel(r.depth[hit], first[hit]).max() < 1e-12
    assert np.isinf(r.depth[miss]).all()
    entry = o + t0[..., None] * d
    f_entry = (entry**2).sum(-1) - R * R
    np.testing.assert_array_equal(r.side[hit], np.sign(f_entry[hit]).astype(np.int8))
    assert set(np.unique(r.side[hit])) == {-1, 1}  # entry and exit crossings both occur
    p = o + r.depth[..., None] * d
    assert (np.abs(p[hit]).max(-1) <= B + 1e-12).all()
    # a box inside the sphere shows nothing at all
    r2 = ref.trace("lame", {"p": 2.0, "r": R}, 0.5, **cam)
    assert np.isinf(r2.depth).all() and (r2.side == 0).all() and np.isnan(r2.normal).all()


def test_bounds_schwarz_diagonal_corner():
    params = {"c": 0.0}
    e = np.array([10.0, 10.0, 10.0])
    d = unit(-e)[None]
    # f = 3 cos u along the diagonal (u = coordinate); roots at u = pi/2 + n pi
    depth, _, side = ref.trace_rays("schwarz", params, 2.0, e, d)  # enters at u = 2: f < 0
    assert rel(depth[0], (10 - PI / 2) * math.sqrt(3)) < 1e-12 and side[0] == -1
    depth, _, side = ref.trace_rays("schwarz", params, 1.0, e, d)  # f > 0 in all of u in [-1, 1]
    assert np.isinf(depth[0]) and side[0] == 0
    depth, _, side = ref.trace_rays("schwarz", params, None, e, d)  # unbounded: f(10) < 0, u = 5 pi/2
    assert rel(depth[0], (10 - 2.5 * PI) * math.sqrt(3)) < 1e-12 and side[0] == -1
    # a ray that misses the box misses, even though the lattice is everywhere
    d2 = unit([1.0, 0.0, 0.0])[None]
    depth, normal, side = ref.trace_rays("schwarz", params, 2.0, np.array([5.0, 0.3, 3.0]), d2)
    assert np.isinf(depth[0]) and side[0] == 0 and np.isnan(normal[0]).all()


def test_bounds_eye_inside_box():
    params = {"c": 0.0}
    e = np.zeros(3)
    d = unit([1.0, 1.0, 1.0])[None]
    depth, _, side = ref.trace_rays("schwarz", params, 3.0, e, d)
    assert rel(depth[0], math.sqrt(3) * PI / 2) < 1e-12 and side[0] == 1
    depth, _, _ = ref.trace_rays("schwarz", params, 1.5, e, d)  # root at u = pi/2 > 1.5
    assert np.isinf(depth[0])


def test_far_limit():
    d = unit([1.0, 1.0, 1.0])[None]
    t = math.sqrt(3) * PI / 2  # schwarz c = 0 along the diagonal from the origin
    assert np.isinf(ref.trace_rays("schwarz", {"c": 0.0}, None, np.zeros(3), d, far=t - 1e-3)[0][0])
    assert rel(ref.trace_rays("schwarz", {"c": 0.0}, None, np.zeros(3), d, far=t + 1e-3)[0][0], t) < 1e-12
    # sphere at distance 9 from the eye
    e = np.array([0.0, 0.0, 10.0])
    dz = np.array([[0.0, 0.0, -1.0]])
    assert np.isinf(ref.trace_rays("lame", {"p": 2.0, "r": 1.0}, None, e, dz, far=8.5)[0][0])
    assert rel(ref.trace_rays("lame", {"p": 2.0, "r": 1.0}, None, e, dz, far=9.5)[0][0], 9.0) < 1e-12
    # default far = 100
    e = np.array([0.0, 0.0, 101.0 + 1e-3])
    assert np.isinf(ref.trace_rays("lame", {"p": 2.0, "r": 1.0}, None, e, dz)[0][0])
    e = np.array([0.0, 0.0, 101.0 - 1e-3])
    assert np.isfinite(ref.trace_rays("lame", {"p": 2.0, "r": 1.0}, None, e, dz)[0][0])
    # images: a short far only removes the distant hits
    cam = camera((0.3, 0.2, 0.1), (5, 3, 2), up=(0, 0, 1), fov=60.0, w=32, h=24)
    full = ref.trace("schwarz", {"c": 0.0}, None, **cam)
    short = ref.trace("schwarz", {"c": 0.0}, None, far=5.0, **cam)
    near = full.depth <= 5.0
    assert near.sum() > 50 and (~near & np.isfinite(full.depth)).sum() > 50
    np.testing.assert_array_equal(short.depth[near], full.depth[near])
    assert np.isinf(short.depth[~near]).all() and (short.side[~near] == 0).all()


def test_miss_outputs():
    r = ref.trace("lame", {"p": 2.0, "r": 1.0}, None, **camera((0, 0, 5), (0, 0, 10), w=16, h=12))
    assert r.depth.shape == (12, 16) and r.normal.shape == (12, 16, 3) and r.side.shape == (12, 16)
    assert r.depth.dtype == np.float64 and r.normal.dtype == np.float64 and r.side.dtype == np.int8
    assert np.isposinf(r.depth).all() and np.isnan(r.normal).all() and (r.side == 0).all()


def test_unknown_surface_rejected():
    with pytest.raises(ValueError):
        ref.field("gyroid", {}, np.zeros(3))


# --------------------------------------------------------------------------- typical scenes


@pytest.mark.parametrize(
    "surface,params,bounds,eye,target",
    [
        ("schwarz", {"c": 0.0}, None, (0.3, 0.2, 0.1), (5.0, 3.0, 2.0)),  # tunnel view, far 100
        ("schwarz", {"c": 0.0}, 3 * PI, (14.0, 11.0, 9.0), (0.0, 0.0, 0.0)),
        ("triple-cos", {"s": 0.5, "r": 1.0, "h": 0.0}, None, (0.1, 0.2, 0.3), (5.0, 3.0, 1.0)),
        ("triple-cos", {"s": 1.0, "r": PI, "h": 1.5}, None, (0.1, 0.2, 0.3), (5.0, 3.0, 1.0)),
        ("triple-cos", {"s": 0.0, "r": 1.0, "h": 0.0}, None, (3.0, 2.0, 4.0), (0.0, 0.0, 0.0)),
        ("lame", {"p": 2.0, "r": 1.0}, None, (3.0, 2.0, 4.0), (0.0, 0.0, 0.0)),
        ("lame", {"p": 1.0, "r": 1.0}, None, (3.0, 2.0, 4.0), (0.0, 0.0, 0.0)),
        ("lame", {"p": INF, "r": 1.0}, 1.5, (3.0, 2.0, 4.0), (0.0, 0.0, 0.0)),
    ],
)
def test_typical_scenes_hit_on_the_surface(surface, params, bounds, eye, target):
    # Speed belongs to benchmarks; here the typical test scenes must simply trace correctly.
    r = ref.trace(surface, params, bounds, eye, target, (0, 0, 1), 60.0, 64, 48)
    hit = np.isfinite(r.depth)
    assert hit.any()
    o, d = ref.rays(eye, target, (0, 0, 1), 60.0, 64, 48)
    points = o + r.depth[hit][:, None] * d[hit]
    scale = 1.0 if surface == "schwarz" else params["r"]
    value = ref.field(surface, params, points)
    grad = np.linalg.norm(ref.gradient(surface, params, points), axis=-1)
    assert np.all(np.abs(value) <= 1e-7 * scale * np.maximum(grad, 1.0))


# --------------------------------------------------------------------------- fallback paths


def test_chunked_sampling_path(monkeypatch):
    """Rays floored again and again sample chunks; results stay exact (sphere, schwarz)."""
    monkeypatch.setattr(ref, "STEP_FLOOR", 2e-2)
    monkeypatch.setattr(ref, "_RUN_LIMIT", 1)
    R = 1.3
    cam = camera((2.5, 1.7, 3.1), (0.1, -0.2, 0.0), fov=40.0, w=32, h=24)
    o, d = ref.rays(**cam)
    for params in ({"p": 2.0, "r": R}, ):
        r = ref.trace("lame", params, None, **cam)
        ta, _, disc = sphere_roots(o, d, R)
        clear = disc > 1e-3
        assert rel(r.depth[clear], ta[clear]).max() < 1e-12
    r = ref.trace("triple-cos", {"s": 0.0, "r": R, "h": 0.0}, None, **cam)
    assert ref.LAST_STATS["chunked"] > 0
    ta, _, disc = sphere_roots(o, d, R)
    clear = disc > 1e-3
    assert rel(r.depth[clear], ta[clear]).max() < 1e-12
    # schwarz from inside the lattice: same hits as with the normal floor
    cam = camera((0.3, 0.2, 0.1), (5, 3, 2), up=(0, 0, 1), fov=60.0, w=16, h=12)
    a = ref.trace("schwarz", {"c": 0.0}, None, far=20.0, **cam)
    assert ref.LAST_STATS["chunked"] > 0
    monkeypatch.setattr(ref, "STEP_FLOOR", 1e-5)
    monkeypatch.setattr(ref, "_RUN_LIMIT", 8)
    b = ref.trace("schwarz", {"c": 0.0}, None, far=20.0, **cam)
    assert (np.isfinite(a.depth) == np.isfinite(b.depth)).all()
    hit = np.isfinite(b.depth)
    assert rel(a.depth[hit], b.depth[hit]).max() < 1e-12


def test_straggler_dense_fallback(monkeypatch):
    cam = camera((0.3, 0.2, 0.1), (5, 3, 2), up=(0, 0, 1), fov=60.0, w=8, h=6)
    b = ref.trace("schwarz", {"c": 0.0}, None, far=3.0, **cam)
    monkeypatch.setattr(ref, "MAX_MARCH_ITER", 1)
    a = ref.trace("schwarz", {"c": 0.0}, None, far=3.0, **cam)
    assert ref.LAST_STATS["stragglers"] > 0
    assert (np.isfinite(a.depth) == np.isfinite(b.depth)).all()
    hit = np.isfinite(b.depth)
    assert hit.sum() > 10
    assert rel(a.depth[hit], b.depth[hit]).max() < 1e-12
    np.testing.assert_array_equal(a.side, b.side)
