"""Fit the true Schwarz P, D and gyroid (G) as nodal surfaces of Fourier series (Mackay's method).

Writes ``raymarch/model/data/minimal_{p,d,g}.json``; see docs/minimal.md.
Run from the repository root::

    .venv/bin/python scripts/fit_minimal.py            # fit, validate, write the three files
    .venv/bin/python scripts/fit_minimal.py --check    # fit and validate only

Steps, for each surface (about a minute for all three on one core):

1. **Exact points.** The Weierstrass–Enneper integrals with R(τ) = (τ⁸ − 14τ⁴ + 1)^(−1/2) and
   Bonnet angle θ (0 for D, 90° for P, θ_G = 38.0147739891° for G, from closure) over the fundamental spherical triangle
   of the Gauss map: the corners are τ = 0 (normal ⟨100⟩), τ_b = √(2 − √3) (normal ⟨111⟩, the
   flat point, a square-root branch point of R) and τ_c = (√2 − 1)e^{iπ/4} (normal ⟨110⟩). Each
   point is integrated along 0 → τ_b → τ with the substitutions t = τ_b(1 − s²) and
   t = τ_b + (τ − τ_b)s², which turn the singularity (t − τ_b)^(−1/2) into a smooth integrand
   (64-point Gauss–Legendre in s). The gyroid's symmetry group acts on the normals only through
   the rotations 432, so its fundamental piece is two triangles: the one above and its mirror
   image τ ↦ τ̄.
2. **Placement.** The Weierstrass frame has the cube axes along (1, 1, 0)/√2, (1, −1, 0)/√2 and z.
   For each of the 48 signed permutations of those axes and both orientations, the flat corner is
   put on a flat site of the nodal form (a ⟨111⟩-normal zero at a multiple of π/4) and the scale
   minimising the RMS distance to the nodal surface is found; the best candidate (ties are
   symmetric copies) is then snapped exactly: its ⟨100⟩ corner goes to the nearest ⟨100⟩ site
   of the nodal form (a −4 centre), which fixes the scale. Both corners are fixed points of
   side-swapping operations (−3 and −4), so they lie on every surface with that symmetry, nodal or
   true. Checks: the snapped displacement agrees in direction to 1e-15 (for G this closure is what
   fixes θ: tan θ = a/b with a, b the first two integrals to the flat point), the patch edges close
   up under the nodal form's symmetry group, and the area per cubic cell matches
   P 2.345103, D 3.837785 (the 2π Fd-3m cell of ``schwarz-d``), G 3.091444.
3. **Fit.** Basis: the symmetry-adapted sums (projections onto the character of the space group
   that is +1 on side-preserving and −1 on side-swapping operations, read off the nodal form) of
   cos(h·p) and sin(h·p), orbit by orbit of integer h in order of |h|. Weighted least squares
   (:func:`fit_field`) with f = 0, ∇f·n = 1 (so |∇f| ≈ 1 on the surface) and f(p ± δn) = ±δ at
   area-uniform points; orbits are added until other points lie within a mean of 1e-5 and a
   maximum of 1e-4 of the period (the requirement is 2e-5 and 2e-4) from the fitted surface
   (distances by Newton steps along ∇f), the fitted surface's largest |H|·2π is at most 5e-3,
   and the field has the nodal form's sign away from the surface (no spurious sheets).
4. **Write** ``{"name", "sham", "theta_degrees", "trigpoly", "fit", "area_per_cell",
   "surface_points", "boundary_points", "placement", "source"}``: ``surface_points`` are 400
   exact points spread uniformly in area over the fundamental piece (not the fit's points),
   ``boundary_points`` exact points on its edges and at its corners; fit distances are in units
   of the period, the cell is [0, 2π]³.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from raymarch.model.measures import level_set_area  # noqa: E402
from raymarch.model.nodal import BUILTINS  # noqa: E402
from raymarch.model.trigpoly import Term, TrigPoly  # noqa: E402
from raymarch.model.weierstrass import I_FLAT, SQRT3, TB, integral, quartic_part  # noqa: E402

TAU = 2.0 * math.pi
TC = (math.sqrt(2.0) - 1.0) * complex(math.cos(math.pi / 4), math.sin(math.pi / 4))  # the ⟨110⟩ corner
#: Bonnet angle of the gyroid as usually quoted (docs/minimal.md §2); the fit uses THETA_G_CLOSURE (equal to 1e-8°).
THETA_G_DEGREES = 38.0147740
#: Unit normals of the triangle's corners in the Weierstrass frame: ⟨111⟩, ⟨100⟩, ⟨110⟩.
N111 = np.array([math.sqrt(2.0 / 3.0), 0.0, -1.0 / SQRT3])
N100 = np.array([0.0, 0.0, -1.0])
N110 = np.array([0.5, 0.5, -1.0 / math.sqrt(2.0)])
#: Weierstrass frame → cube frame (rows are the cube axes written in the Weierstrass frame).
R45 = np.array([[1.0, 1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 0.0, math.sqrt(2.0)]]) / math.sqrt(2.0)

KNOWN_AREA = {"minimal-p": 2.345103, "minimal-d": 3.837785, "minimal-g": 3.091444}
#: Spherical triangles (patches over one triangle of the Gauss map) per 2π cell: the Gauss map
#: covers the sphere 2 (P), 8 (D, Fd-3m cell) and 4 (G) times and each cover is 48 triangles.
PATCHES_PER_CELL = {"minimal-p": 96, "minimal-d": 384, "minimal-g": 192}

MEAN_TARGET = 1e-5  # period units; the requirement is 2e-5
MAX_TARGET = 1e-4  # period units; the requirement is 2e-4
CURVATURE_TARGET = 5e-3  # max |H| in period units (cell edge 1); the nodal forms reach 0.2 to 1.3
GRADIENT_WEIGHT = 0.03  # weight of the rows ∇f·n = 1
OFFSET = 0.25  # δ of the rows f(p ± δn) = ±δ, in the units of the 2π cell
OFFSET_WEIGHT = 0.01
MAX_FREQUENCY = 16
MAX_TERMS = 512


@dataclass(frozen=True)
class Spec:
    """One surface: its data name, the nodal approximation it replaces, and its Bonnet angle."""

    name: str
    sham: str
    theta_degrees: float
    file: str


# ----------------------------------------------------------------------------------------------
# 1. Weierstrass–Enneper

# The integration itself is raymarch.model.weierstrass's (the same 64-point rules).
#: The gyroid's Bonnet angle from closure: the displacement from the ⟨100⟩ corner to the flat
#: corner, Re(e^{iθ}(a, ib, c)) with a, b, c the integrals to τ_b, must point from a −4 site to a
#: −3 site of the gyroid's group, which in the cube frame needs a cos θ = b sin θ.
THETA_G_CLOSURE = math.degrees(math.atan2(I_FLAT[0].real, I_FLAT[1].imag))

SPECS = (
    Spec("minimal-p", "schwarz", 90.0, "minimal_p.json"),
    Spec("minimal-d", "schwarz-d", 0.0, "minimal_d.json"),
    Spec("minimal-g", "gyroid", THETA_G_CLOSURE, "minimal_g.json"),
)


def we_points(tau, theta: float) -> np.ndarray:
    """x, y, z = Re(e^{iθ}∫₀^τ ...) in the Weierstrass frame (the ⟨100⟩ corner at the origin)."""
    return np.real(np.exp(1j * theta) * integral(tau))


def we_normals(tau) -> np.ndarray:
    """The Gauss map: N = (2 Re τ, 2 Im τ, |τ|² − 1)/(|τ|² + 1) (= X_u × X_v direction, τ = u + iv)."""
    tau = np.asarray(tau, dtype=complex)
    m = np.abs(tau) ** 2
    return np.stack([2 * tau.real, 2 * tau.imag, m - 1], -1) / (1 + m)[..., None]


def metric(tau) -> np.ndarray:
    """λ² with ds² = λ²|dτ|²: |R|²(1 + |τ|²)²."""
    tau = np.asarray(tau, dtype=complex)
    return (1 + np.abs(tau) ** 2) ** 2 / np.abs((tau - TB) * quartic_part(tau))


# ----------------------------------------------------------------------------------------------
# The patch: (w, v) ∈ [0, 1]² → a normal in the spherical triangle → τ


def _tau_parts(w, v):
    """Re τ and Im τ of N = normalise((1 − u)N111 + u((1 − v)N100 + v N110)), u = w² (works on complex w, v)."""
    u = w * w
    m = (1 - u)[..., None] * N111 + u[..., None] * ((1 - v)[..., None] * N100 + v[..., None] * N110)
    n = m / np.sqrt((m * m).sum(-1))[..., None]
    return n[..., 0] / (1 - n[..., 2]), n[..., 1] / (1 - n[..., 2])


def patch_tau(w, v) -> np.ndarray:
    """τ of the patch point (w, v): w = 0 is the flat corner, (1, 0) the ⟨100⟩ and (1, 1) the ⟨110⟩ corner."""
    a, b = _tau_parts(np.asarray(w, float), np.asarray(v, float))
    return a + 1j * b


def area_density(w, v):
    """Surface area per dw dv and τ: λ²·|∂(Re τ, Im τ)/∂(w, v)| (bounded: u = w² absorbs the branch point)."""
    w = np.asarray(w, float)
    v = np.asarray(v, float)
    hc = 1e-30  # complex-step derivatives
    a, b = _tau_parts(w + 1j * hc, v + 0j)
    dw = (a.imag + 1j * b.imag) / hc
    a, b = _tau_parts(w + 0j, v + 1j * hc)
    dv = (a.imag + 1j * b.imag) / hc
    tau = a.real + 1j * b.real
    with np.errstate(divide="ignore", invalid="ignore"):
        dens = metric(tau) * np.abs((np.conj(dw) * dv).imag)
    return np.nan_to_num(dens), tau


def patch_area(n: int = 96) -> float:
    """The area of one triangle patch in Weierstrass units (tensor Gauss–Legendre in (w, v))."""
    x, wt = np.polynomial.legendre.leggauss(n)
    x, wt = 0.5 * (x + 1), 0.5 * wt
    w, v = np.meshgrid(x, x, indexing="ij")
    dens, _ = area_density(w, v)
    return float((dens * np.outer(wt, wt)).sum())


def sample_patch(n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` τ values uniformly distributed in surface area over the triangle patch (rejection sampling)."""
    g = np.linspace(0.001, 1.0, 200)
    top = 1.25 * float(np.max(area_density(*np.meshgrid(g, g))[0]))
    out: list[np.ndarray] = []
    while sum(len(o) for o in out) < n:
        w, v = rng.uniform(0, 1, 4 * n), rng.uniform(0, 1, 4 * n)
        dens, tau = area_density(w, v)
        if np.max(dens) > top:
            raise RuntimeError("rejection bound too low")
        out.append(tau[rng.uniform(0, top, 4 * n) < dens])
    return np.concatenate(out)[:n]


def edge_taus(k: int = 41) -> np.ndarray:
    """Points on the three edges (normalised linear interpolation of the corner normals, symmetric in λ)."""
    lam = 0.5 - 0.5 * np.cos(np.linspace(0, math.pi, k))  # symmetric about 1/2
    out = []
    for a, b in ((N111, N100), (N111, N110), (N100, N110)):
        m = (1 - lam)[:, None] * a + lam[:, None] * b
        nrm = m / np.linalg.norm(m, axis=1, keepdims=True)
        out.append((nrm[:, 0] + 1j * nrm[:, 1]) / (1 - nrm[:, 2]))
    return np.concatenate(out)


# ----------------------------------------------------------------------------------------------
# 2. Symmetry of the nodal form, and placement


def signed_permutations() -> list[np.ndarray]:
    """The 48 signed permutation matrices (the cube's orthogonal group)."""
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            a = np.zeros((3, 3), int)
            for i in range(3):
                a[i, perm[i]] = signs[i]
            out.append(a)
    return out


@dataclass(frozen=True)
class Op:
    """p ↦ A p + k·π/4 with f(A p + t) = χ f(p); χ = −1 swaps the sides."""

    a: np.ndarray
    k: tuple[int, int, int]
    chi: int

    def apply(self, p: np.ndarray) -> np.ndarray:
        """The image of points (..., 3)."""
        return p @ self.a.T + np.array(self.k) * (math.pi / 4)


def symmetry_group(poly: TrigPoly) -> list[Op]:
    """Every operation (signed permutation, translation by multiples of π/4 mod 2π) that maps f to ±f."""
    rng = np.random.default_rng(1)
    p = rng.uniform(0, TAU, (16, 3))
    f0 = poly.value(p)
    ks = np.array(list(itertools.product(range(8), repeat=3)))
    ops = []
    for a in signed_permutations():
        v = poly.value((p @ a.T)[None, :, :] + ks[:, None, :] * (math.pi / 4))
        for k, row in zip(ks, v):
            for chi in (1, -1):
                if np.max(np.abs(row - chi * f0)) < 1e-9:
                    ops.append(Op(a, tuple(int(c) for c in k), chi))
    return ops


def special_sites(poly: TrigPoly) -> tuple[np.ndarray, np.ndarray]:
    """Zeros of f at multiples of π/4 with ∇f along ⟨111⟩ (flat sites) and along ⟨100⟩."""
    pts = np.array(list(itertools.product(range(8), repeat=3))) * (math.pi / 4)
    f, g = poly.value(pts), poly.gradient(pts)
    gn = np.linalg.norm(g, axis=1)
    u = g / np.maximum(gn, 1e-300)[:, None]
    on = (np.abs(f) < 1e-12) & (gn > 1e-9)
    flat = on & (np.abs(np.abs(u) - 1 / SQRT3).max(1) < 1e-9)
    axial = on & (np.abs(np.abs(u).max(1) - 1) < 1e-9)
    return pts[flat], pts[axial]


def sham_distance(poly: TrigPoly, p: np.ndarray, steps: int = 4) -> np.ndarray:
    """Signed distance of points to the zero set of ``poly`` by Newton steps along ∇f (sign of f)."""
    q = p.copy()
    for _ in range(steps):
        g = poly.gradient(q)
        q = q - (poly.value(q) / np.sum(g * g, -1))[..., None] * g
    return np.sign(poly.value(p)) * np.linalg.norm(q - p, axis=-1)


@dataclass
class Placement:
    """cell point = scale·Q·(X − X_flat) + flat_site; cell normal = orientation·Q·N."""

    q: np.ndarray
    orientation: int
    scale: float
    flat_site: np.ndarray
    axial_site: np.ndarray
    x_flat: np.ndarray
    theta: float
    closure_residual: float
    coarse_rms: float
    runner_up_rms: float
    runner_up_closure: float

    def points(self, tau) -> np.ndarray:
        """Cell coordinates of patch points."""
        return self.scale * (we_points(tau, self.theta) - self.x_flat) @ self.q.T + self.flat_site

    def normals(self, tau) -> np.ndarray:
        """Cell normals, oriented along the nodal form's gradient."""
        return self.orientation * we_normals(tau) @ self.q.T


def place(spec: Spec, sham: TrigPoly, ops: list[Op]) -> Placement:
    """Coarse placement by RMS distance to the nodal surface, then exact snapping onto the −4 site."""
    from scipy.optimize import minimize_scalar

    theta = math.radians(spec.theta_degrees)
    flats, axials = special_sites(sham)
    s3 = flats[0]
    x_flat = we_points(TB + 0j, theta)
    x0 = we_points(0j, theta)
    tau = sample_patch(400, np.random.default_rng(0))
    xp = we_points(tau, theta) - x_flat
    cands = []
    for perm in signed_permutations():
        q = perm @ R45
        for sig in (1, -1):

            def cost(s, q=q):
                return float(np.sqrt(np.mean(sham_distance(sham, s * xp @ q.T + s3, 2) ** 2)))

            grid = np.geomspace(0.3, 30, 240)
            c = [cost(s) for s in grid]
            i = int(np.argmin(c))
            r = minimize_scalar(cost, bounds=(grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]), method="bounded")
            cands.append((float(r.fun), float(r.x), sig, q))
    cands.sort(key=lambda c: c[0])
    rms, s_coarse, sig, q = cands[0]
    distinct = [c for c in cands if c[0] > rms * (1 + 1e-6)]

    def snap(s_coarse, sig, q):
        y0 = s_coarse * (x0 - x_flat) @ q.T + s3
        d = (axials - y0 + math.pi) % TAU - math.pi
        s4 = y0 + d[int(np.argmin(np.linalg.norm(d, axis=1)))]
        s4 = np.round(s4 / (math.pi / 4)) * (math.pi / 4)
        disp = q @ (x0 - x_flat)
        scale = float((s4 - s3) @ disp / (disp @ disp))
        resid = float(np.linalg.norm(scale * disp - (s4 - s3)) / np.linalg.norm(s4 - s3))
        n4 = sham.gradient(s4)
        n4 = n4 / np.linalg.norm(n4)
        resid = max(resid, float(np.linalg.norm(sig * q @ we_normals(0j) - n4)))
        return s4, scale, resid

    s4, scale, resid = snap(s_coarse, sig, q)
    ru_rms, ru_closure = (math.nan, math.nan)
    if distinct:
        ru = distinct[0]
        ru_rms, ru_closure = ru[0], snap(ru[1], ru[2], ru[3])[2]
    return Placement(q, sig, scale, s3, s4, x_flat, theta, resid, rms, ru_rms, ru_closure)


def closure(pl: Placement, ops: list[Op], gyroid: bool) -> float:
    """How far the fundamental piece's edges are from being mapped onto edges by the group.

    For each edge point, the smallest distance (mod the 2π lattice) from its images under every
    operation but the identity to the edge points; the largest over the edge points. Zero (to
    roundoff) when the piece and its images close up into one surface.
    """
    k = 41
    e = edge_taus(k)
    if gyroid:  # the real segment is the seam inside the two-triangle piece, not an edge
        e = np.concatenate([e[k:], np.conj(e[k:])])
    pts = pl.points(e)
    worst = np.full(len(pts), np.inf)
    for op in ops:
        if np.array_equal(op.a, np.eye(3, dtype=int)) and op.k == (0, 0, 0):
            continue
        img = op.apply(pts)
        d = (img[:, None, :] - pts[None, :, :] + math.pi) % TAU - math.pi
        worst = np.minimum(worst, np.linalg.norm(d, axis=2).min(1))
    return float(worst.max())


def we_mean_curvature(pl: Placement, tau: np.ndarray, h: float = 4e-3) -> np.ndarray:
    """Mean curvature (cell units) from finite differences of the integrals: ΔX·N/(2λ²).

    ΔX is the average of the five-point Laplacians on the + and × stencils of step h in τ
    (their h² errors cancel, leaving O(h⁶)); each stencil point is integrated on its own path.
    """
    x0 = we_points(tau, pl.theta)
    plus = sum(we_points(tau + h * c, pl.theta) for c in (1, -1, 1j, -1j)) - 4 * x0
    cross = sum(we_points(tau + h * c, pl.theta) for c in np.exp(1j * np.pi * np.array([0.25, 0.75, 1.25, 1.75]))) - 4 * x0
    lap = 0.5 * (plus + cross) / (h * h)
    return np.sum(lap * we_normals(tau), -1) / (2 * metric(tau)) / pl.scale


# ----------------------------------------------------------------------------------------------
# 3. Symmetry-adapted Fourier basis and the fit


def _canonical(w: tuple[int, ...]) -> int:
    for c in w:
        if c:
            return 1 if c > 0 else -1
    return 1


def orbit_representatives(ops: list[Op], hmax: int = MAX_FREQUENCY) -> list[tuple[int, int, int]]:
    """One integer frequency per orbit of the point group (h and −h together), by increasing |h|."""
    mats = {a.tobytes(): a for a in (op.a for op in ops)}.values()
    r = range(-hmax, hmax + 1)
    hs = [h for h in itertools.product(r, r, r) if any(h)]
    hs.sort(key=lambda h: (sum(c * c for c in h), sorted(map(abs, h), reverse=True), [-c for c in h]))
    seen: set[tuple[int, ...]] = set()
    reps = []
    for h in hs:
        if h in seen:
            continue
        for a in mats:
            g = tuple(int(c) for c in a.T @ np.array(h))
            seen.add(g)
            seen.add(tuple(-c for c in g))
        reps.append(h)
    return reps


def project(ops: list[Op], h: tuple[int, int, int]) -> list[dict[tuple[int, ...], complex]]:
    """The symmetric functions made from cos(h·p) and sin(h·p): P f(p) = (1/|G|) Σ χ(g) f(g p).

    Each is a dict {canonical frequency ω: C} meaning Σ Re(C e^{iω·p}); linearly dependent or
    vanishing projections are dropped (0, 1 or 2 functions per orbit).
    """
    res = []
    for c0 in (1.0 + 0j, -1j):  # cos = Re e^{ih·p}, sin = Re(−i e^{ih·p})
        d: dict[tuple[int, ...], complex] = {}
        for op in ops:
            w = tuple(int(c) for c in op.a.T @ np.array(h))
            c = op.chi * c0 * np.exp(1j * (math.pi / 4) * float(np.dot(h, op.k))) / len(ops)
            if _canonical(w) < 0:
                w, c = tuple(-x for x in w), np.conj(c)
            d[w] = d.get(w, 0) + c
        res.append(d)
    keys = sorted(set(res[0]) | set(res[1]))
    m = np.array([[d.get(k, 0) for k in keys] for d in res])
    u, sv, vt = np.linalg.svd(np.concatenate([m.real, m.imag], 1), full_matrices=False)
    out = []
    for i in range(2):
        if sv[i] > 1e-9 * max(1.0, sv[0]):
            c = vt[i][: len(keys)] + 1j * vt[i][len(keys) :]
            c = c / np.abs(c).max()
            c = np.where(np.abs(c.real) < 1e-13, 0, c.real) + 1j * np.where(np.abs(c.imag) < 1e-13, 0, c.imag)
            out.append({k: complex(v) for k, v in zip(keys, c) if abs(v) > 1e-12})
    return out


class Field:
    """Σ Re(C_k e^{iω_k·p}) with numpy arrays (the fit's working form)."""

    def __init__(self, w: np.ndarray, c: np.ndarray):
        self.w, self.c = w, c

    def value(self, p):
        """f."""
        th = p @ self.w.T
        return np.cos(th) @ self.c.real - np.sin(th) @ self.c.imag

    def gradient(self, p):
        """∇f."""
        th = p @ self.w.T
        return -(np.sin(th) * self.c.real + np.cos(th) * self.c.imag) @ self.w

    def trigpoly(self) -> TrigPoly:
        """The same field as a :class:`TrigPoly` (amplitude |C|, phase arg C)."""
        terms = [Term(abs(c), tuple(int(x) for x in w), math.atan2(c.imag, c.real)) for w, c in zip(self.w, self.c)]
        return TrigPoly(tuple(terms), 0.0)


def fit_field(basis: list[dict], p: np.ndarray, n: np.ndarray) -> Field:
    """Weighted least squares over the span of ``basis``.

    Rows: f(p_i) = 0 (weight 1, the zero set); ∇f(p_i)·n_i = 1 (weight :data:`GRADIENT_WEIGHT`,
    pins the scale so that |∇f| ≈ 1 on the surface); f(p_i ± δn_i) = ±δ with δ = :data:`OFFSET`
    (weight :data:`OFFSET_WEIGHT`, keeps the field away from zero off the surface: without it
    combinations such as (nodal form)·(invariant) that nearly vanish on the surface get large
    coefficients and add spurious sheets in the labyrinths).
    """
    w = np.array([k for b in basis for k in b], float)
    c = np.array([v for b in basis for v in b.values()])
    own = np.array([j for j, b in enumerate(basis) for _ in b])

    def rows(q, direction=None):
        th = q @ w.T
        cs, sn = np.cos(th), np.sin(th)
        v = cs * c.real - sn * c.imag if direction is None else -(sn * c.real + cs * c.imag) * (direction @ w.T)
        a = np.zeros((len(q), len(basis)))
        np.add.at(a.T, own, v.T)
        return a

    ones = np.ones(len(p))
    blocks = [
        (rows(p), 0 * ones),
        (GRADIENT_WEIGHT * rows(p, n), GRADIENT_WEIGHT * ones),
        (OFFSET_WEIGHT * rows(p + OFFSET * n), OFFSET_WEIGHT * OFFSET * ones),
        (OFFSET_WEIGHT * rows(p - OFFSET * n), -OFFSET_WEIGHT * OFFSET * ones),
    ]
    a = np.vstack([b[0] for b in blocks])
    rhs = np.concatenate([b[1] for b in blocks])
    coef, *_ = np.linalg.lstsq(a, rhs, rcond=None)
    return Field(w, c * coef[own])


def mean_curvature(field: TrigPoly, p: np.ndarray) -> np.ndarray:
    """H = (|∇f|² tr H_f − ∇fᵀ H_f ∇f)/(2|∇f|³) of a TrigPoly's level set at ``p``."""
    g = field.gradient(p)
    hs = field.hessian(p)
    g2 = np.sum(g * g, -1)
    return (g2 * np.trace(hs, axis1=-2, axis2=-1) - np.einsum("...i,...ij,...j->...", g, hs, g)) / (2 * g2**1.5)


@dataclass
class Result:
    """What one surface's fit produced, for the JSON and the report."""

    spec: Spec
    placement: Placement
    poly: TrigPoly
    shells: int
    functions: int
    mean: float
    max: float
    fit_points: int
    validation_points: int
    area: float
    area_grid: float
    closure: float
    we_curvature: float
    field_curvature: float
    sham_mean: float
    sham_max: float
    spurious: int
    grad_range: tuple[float, float]
    sample: np.ndarray
    boundary: np.ndarray
    history: list[tuple[int, int, float, float, int, float]]


def newton_distance(field, p: np.ndarray, steps: int = 4) -> np.ndarray:
    """Distance from points to the zero set of ``field`` (Newton along ∇f, starting at |f|/|∇f|)."""
    return np.abs(sham_distance(field, p, steps))


def process(spec: Spec, npts: int = 3000, nval: int = 4000) -> Result:
    """Points, placement, validation and fit for one surface."""
    t0 = time.time()
    sham = BUILTINS[spec.sham].poly()
    ops = symmetry_group(sham)
    gyroid = spec.name == "minimal-g"
    pl = place(spec, sham, ops)
    if pl.closure_residual > 1e-9:
        raise RuntimeError(f"{spec.name}: the ⟨100⟩ corner does not snap onto a −4 site ({pl.closure_residual:.2e})")
    cl = closure(pl, ops, gyroid)
    a_patch = patch_area()
    area = PATCHES_PER_CELL[spec.name] * pl.scale**2 * a_patch / TAU**2

    rng = np.random.default_rng(2)

    def taus(k):
        t = sample_patch(k, rng)
        return np.concatenate([t, np.conj(sample_patch(k, rng))]) if gyroid else t

    tf = taus(npts)
    p, nrm = pl.points(tf), pl.normals(tf)
    if np.min(np.sum(sham.gradient(p) * nrm, -1)) <= 0:
        raise RuntimeError("orientation does not follow the nodal form's gradient")
    tv = taus(nval)
    e = edge_taus(101)
    corners = np.array([0j, TB + 0j, TC])
    tv = np.concatenate([tv, e, np.conj(e), corners]) if gyroid else np.concatenate([tv, e, corners])
    pv = pl.points(tv)
    hwe = we_mean_curvature(pl, tf[np.abs(tf - TB) > 0.02][:300])

    # No spurious sheets: away from a band around the nodal surface the two fields agree in sign.
    n = 40
    g = (np.arange(n) + 0.37) * TAU / n
    grid = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    fs = sham.value(grid)
    band = np.abs(fs) / np.maximum(np.linalg.norm(sham.gradient(grid), axis=1), 1e-12)
    ds = np.abs(sham_distance(sham, pv)) / TAU
    far = band > 3 * ds.max() * TAU + 0.05

    basis: list[dict] = []
    history = []
    shells = 0
    field = None
    spurious = -1
    for h in orbit_representatives(ops):
        b = project(ops, h)
        if not b:
            continue
        if sum(len(x) for x in basis + b) > MAX_TERMS:
            raise RuntimeError("term limit reached before the target")
        basis += b
        shells += 1
        field = fit_field(basis, p, nrm)
        d = newton_distance(field, pv) / TAU
        spurious = int(np.sum(np.sign(field.value(grid[far])) != np.sign(fs[far])))
        hmax = float(np.abs(mean_curvature(field.trigpoly(), pv)).max() * TAU)
        history.append((shells, len(field.w), float(d.mean()), float(d.max()), spurious, hmax))
        if d.mean() <= MEAN_TARGET and d.max() <= MAX_TARGET and spurious == 0 and hmax <= CURVATURE_TARGET:
            break
    assert field is not None
    poly = field.trigpoly()
    d = newton_distance(poly, pv) / TAU
    hf = mean_curvature(poly, pv) * TAU
    grad = np.linalg.norm(poly.gradient(pv), axis=1)

    area_grid = level_set_area(poly, float(grad.mean()))
    sample = pl.points(taus(200) if gyroid else taus(400))
    eb = edge_taus(21)
    boundary = pl.points(np.concatenate([eb, np.conj(eb), corners]) if gyroid else np.concatenate([eb, corners]))
    print(f"{spec.name}: {time.time() - t0:.1f} s", file=sys.stderr)
    return Result(
        spec,
        pl,
        poly,
        shells,
        len(basis),
        float(d.mean()),
        float(d.max()),
        len(p),
        len(pv),
        area,
        area_grid,
        cl,
        float(np.abs(hwe).max() * TAU),
        float(np.abs(hf).max()),
        float(ds.mean()),
        float(ds.max()),
        spurious,
        (float(grad.min()), float(grad.max())),
        sample,
        boundary,
        history,
    )


def write(res: Result, folder: Path) -> None:
    """The JSON file of one surface."""
    pl = res.placement
    data = {
        "name": res.spec.name,
        "sham": res.spec.sham,
        "theta_degrees": res.spec.theta_degrees,
        "trigpoly": res.poly.to_dict(),
        "fit": {
            "mean_distance": res.mean,
            "max_distance": res.max,
            "unit": "period (2π)",
            "points": res.fit_points,
            "validation_points": res.validation_points,
            "terms": len(res.poly),
            "basis_functions": res.functions,
            "shells": res.shells,
            "max_mean_curvature": res.field_curvature,
        },
        "area_per_cell": res.area,
        "surface_points": [[round(float(c), 12) for c in q] for q in res.sample],
        "boundary_points": [[round(float(c), 12) for c in q] for q in res.boundary],
        "placement": {
            "scale": pl.scale,
            "rotation": pl.q.tolist(),
            "orientation": pl.orientation,
            "flat_site": [round(float(c / (math.pi / 4))) for c in pl.flat_site],
            "axial_site": [round(float(c / (math.pi / 4))) for c in pl.axial_site],
            "site_unit": "π/4",
        },
        "source": "scripts/fit_minimal.py",
    }
    (folder / res.spec.file).write_text(dump(data), encoding="utf-8")


def dump(data: dict) -> str:
    """JSON with one line per top-level entry, per term and per point (diff-friendly, compact)."""

    def one(v) -> str:
        return json.dumps(v, ensure_ascii=False)

    lines = []
    for key, value in data.items():
        if key == "trigpoly":
            terms = ",\n   ".join(one(t) for t in value["terms"])
            text = f'{{"constant": {one(value["constant"])}, "terms": [\n   {terms}]}}'
        elif isinstance(value, list) and value and isinstance(value[0], list):
            text = "[\n   " + ",\n   ".join(one(v) for v in value) + "]"
        else:
            text = one(value)
        lines.append(f" {one(key)}: {text}")
    return "{\n" + ",\n".join(lines) + "\n}\n"


def report(res: Result) -> str:
    """A few lines for the terminal."""
    pl = res.placement
    lines = [
        f"{res.spec.name} (θ = {res.spec.theta_degrees}°, sham {res.spec.sham})",
        f"  placement: scale {pl.scale:.12f}, det Q {np.linalg.det(pl.q):+.0f}, orientation {pl.orientation:+d}, "
        f"flat site {np.round(pl.flat_site / (math.pi / 4)).astype(int).tolist()}·π/4, "
        f"⟨100⟩ site {np.round(pl.axial_site / (math.pi / 4)).astype(int).tolist()}·π/4",
        f"  coarse RMS distance to the nodal surface {pl.coarse_rms:.3e} (next distinct candidate {pl.runner_up_rms:.3e}, "
        f"its snap residual {pl.runner_up_closure:.2e}); snap residual {pl.closure_residual:.1e}; edge closure {res.closure:.1e}",
        f"  area per cell {res.area:.7f} (known {KNOWN_AREA[res.spec.name]}; grid estimate of the fit {res.area_grid:.7f})",
        f"  Weierstrass mean curvature (finite differences) max |H|·2π = {res.we_curvature:.1e}",
    ]
    for s, t, m, x, sp, hm in res.history:
        lines.append(f"    shells {s:2d}  terms {t:4d}  mean {m:.2e}  max {x:.2e}  max |H|·2π {hm:.1e}  spurious {sp}")
    lines += [
        f"  fit: {len(res.poly)} terms, {res.functions} basis functions, {res.shells} shells; "
        f"distance mean {res.mean:.2e}, max {res.max:.2e} (period units, {res.validation_points} points)",
        f"  |∇f| on the surface in [{res.grad_range[0]:.4f}, {res.grad_range[1]:.4f}]; "
        f"fitted max |H|·2π {res.field_curvature:.1e}; spurious sign changes {res.spurious}",
        f"  sham distance mean {res.sham_mean:.2e}, max {res.sham_max:.2e} (period units)",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Fit all three; write the JSON files unless --check."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="fit and validate, write nothing")
    args = ap.parse_args(argv)
    a, b = I_FLAT[0].real, I_FLAT[1].imag
    print(f"closure angle of the gyroid: atan(a/b) = {math.degrees(math.atan2(a, b)):.10f}° (docs: {THETA_G_DEGREES}°)")
    print(f"a/c = {a / I_FLAT[2].real:.15f} (√2 = {math.sqrt(2):.15f}); patch area {patch_area():.15f} (Weierstrass units)")
    folder = ROOT / "raymarch" / "model" / "data"
    ok = True
    for spec in SPECS:
        res = process(spec)
        print(report(res))
        good = (
            abs(res.area - KNOWN_AREA[spec.name]) < 2e-6
            and res.closure < 1e-9
            and res.spurious == 0
            and res.mean <= 2e-5
            and res.max <= 2e-4
            and len(res.poly) <= MAX_TERMS
        )
        ok &= good
        if not good:
            print(f"  {spec.name}: a check failed; not written")
        elif not args.check:
            folder.mkdir(parents=True, exist_ok=True)
            write(res, folder)
            print(f"  wrote {folder / spec.file}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
