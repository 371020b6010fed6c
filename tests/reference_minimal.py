"""Independent exact points of the true Schwarz P, D and gyroid, for tests/test_minimal.py.

Nothing here comes from scripts/fit_minimal.py or raymarch.model.minimal; only the spec
(docs/math.md §6) is used:

- **Integration.** x, y, z = Re(e^{iθ}∫₀^τ (1 − t², i(1 + t²), 2t) R(t) dt) with
  R = (t⁸ − 14t⁴ + 1)^(−1/2) (principal branch), integrated by scipy's adaptive ``quad``
  along the straight segment 0 → τ, or near the flat corner from it with quad's algebraic
  end-point weight (the fit script uses fixed Gauss–Legendre on the two-leg path
  0 → τ_b → τ with substitutions, for every point). θ is the spec's 90° (P), 0 (D), 38.0147740° (G).
- **Sampling.** Random points of the spherical triangle of the Gauss map with corners ⟨111⟩,
  ⟨100⟩, ⟨110⟩ (normalised Dirichlet-weighted combinations of the corner normals; some near the
  corners and on the edges), stereographically projected; for the gyroid half of them in the
  mirror triangle τ ↦ τ̄ (its group acts on the normals through rotations only, so a fundamental
  piece is two triangles).
- **Placement.** Worked out by hand from the nodal forms' symmetry: the flat corner (normal
  ⟨111⟩, τ = τ_b) sits at a −3 centre and the ⟨100⟩ corner (τ = 0) at a −4 centre of the nodal
  form. Both operations swap the two sides, so their fixed points lie on every surface with that
  symmetry (f = −f there), nodal or true, with the normal along the axis:

  ======  ===========================  ============================
  surface flat site (−3)                ⟨100⟩ site (−4)
  ======  ===========================  ============================
  P       (π/2, π/2, π/2): p ↦ π − p    (0, π/2, π): mirrors x = 0 and
          flips cos x + cos y + cos z   z = π meet along the y line
  D       0: D's form is odd            (π/4, −π/4, −π/4)
  G       0: the gyroid form is odd     (−π/2, π/4, 0)
  ======  ===========================  ============================

  The orthogonal map Q is solved from three pairs (normal at τ = 0 → ±normal of the nodal form
  at the ⟨100⟩ site, normal at τ_b → ±normal at the flat site, direction of the displacement
  between the corners → direction between the sites): Q is fixed by the two normals (and a
  choice of handedness) and must then map the displacement onto the sites' direction, which it
  does to 1e-9 only for a consistent choice (:func:`placement` reports the mismatch); the scale
  is the ratio of the corner distances; the sign makes the normals follow the nodal form's
  gradient.
- **Area.** The triangle's area in the Weierstrass metric ds = |R|(1 + |τ|²)|dτ| by nested
  adaptive ``quad`` in polar coordinates about τ = 0 (the fit script uses Gauss–Legendre in a
  different parametrisation), times the number of triangles per 2π cell (the Gauss map covers
  the sphere 2, 8 and 4 times per cell for P, D (Fd-3m cell) and G), times the scale squared.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import integrate

TAU_B = math.sqrt(2.0 - math.sqrt(3.0))
N111 = np.array([math.sqrt(2.0 / 3.0), 0.0, -1.0 / math.sqrt(3.0)])
N100 = np.array([0.0, 0.0, -1.0])
N110 = np.array([0.5, 0.5, -1.0 / math.sqrt(2.0)])

THETA = {"minimal-p": math.pi / 2, "minimal-d": 0.0, "minimal-g": math.radians(38.0147740)}
Q4 = math.pi / 4
FLAT_SITE = {"minimal-p": (2 * Q4, 2 * Q4, 2 * Q4), "minimal-d": (0.0, 0.0, 0.0), "minimal-g": (0.0, 0.0, 0.0)}
AXIAL_SITE = {"minimal-p": (0.0, 2 * Q4, 4 * Q4), "minimal-d": (Q4, -Q4, -Q4), "minimal-g": (-2 * Q4, Q4, 0.0)}
TRIANGLES_PER_CELL = {"minimal-p": 96, "minimal-d": 384, "minimal-g": 192}
KNOWN_AREA = {"minimal-p": 2.345103, "minimal-d": 3.837785, "minimal-g": 3.091444}


# ----------------------------------------------------------------------------------------------
# The nodal forms, written out by hand with their gradients


def sham_value(name: str, p: np.ndarray) -> np.ndarray:
    """The nodal form of ``name`` (cos x + cos y + cos z, Schwarz D, gyroid)."""
    x, y, z = np.moveaxis(np.asarray(p, float), -1, 0)
    sx, sy, sz, cx, cy, cz = np.sin(x), np.sin(y), np.sin(z), np.cos(x), np.cos(y), np.cos(z)
    if name == "minimal-p":
        return cx + cy + cz
    if name == "minimal-d":
        return sx * sy * sz + sx * cy * cz + cx * sy * cz + cx * cy * sz
    return sx * cy + sy * cz + sz * cx


def sham_gradient(name: str, p: np.ndarray) -> np.ndarray:
    """∇ of :func:`sham_value`, by hand."""
    x, y, z = np.moveaxis(np.asarray(p, float), -1, 0)
    sx, sy, sz, cx, cy, cz = np.sin(x), np.sin(y), np.sin(z), np.cos(x), np.cos(y), np.cos(z)
    if name == "minimal-p":
        g = (-sx, -sy, -sz)
    elif name == "minimal-d":
        g = (
            cx * sy * sz + cx * cy * cz - sx * sy * cz - sx * cy * sz,
            sx * cy * sz - sx * sy * cz + cx * cy * cz - cx * sy * sz,
            sx * sy * cz - sx * cy * sz - cx * sy * sz + cx * cy * cz,
        )
    else:
        g = (cx * cy - sz * sx, -sx * sy + cy * cz, -sy * sz + cz * cx)
    return np.stack(g, -1)


# ----------------------------------------------------------------------------------------------
# Weierstrass–Enneper by adaptive quadrature on straight paths


W1 = 7.0 - 4.0 * math.sqrt(3.0)
W2 = 7.0 + 4.0 * math.sqrt(3.0)


def _r(t: complex) -> complex:
    """R = (t⁸ − 14t⁴ + 1)^(−1/2), principal branch (continuous on the triangle and its mirror)."""
    t = complex(t)
    return 1.0 / np.sqrt(t**8 - 14.0 * t**4 + 1.0)


def _r_root(t: complex, d: complex) -> complex:
    """R·√u on the segment t = τ_b + u·d (u > 0): 1/√(d·k(t)), principal branch.

    t⁸ − 14t⁴ + 1 = (t⁴ − w₁)(t⁴ − w₂) = (t − τ_b)·k(t), k = (t + τ_b)(t² + τ_b²)(t⁴ − w₂), and
    √(u·z) = √u·√z for u > 0, so this is the principal R times √u, smooth up to u = 0.
    """
    t = complex(t)
    return 1.0 / np.sqrt(d * (t + TAU_B) * (t * t + TAU_B * TAU_B) * (t**4 - W2))


def _components(t: complex, theta: float, r: complex, factor: complex) -> tuple[float, float, float]:
    rot = complex(math.cos(theta), math.sin(theta)) * factor
    return (
        (rot * (1 - t * t) * r).real,
        (rot * 1j * (1 + t * t) * r).real,
        (rot * 2 * t * r).real,
    )


def _flat_corner(theta: float) -> np.ndarray:
    """X(τ_b) on the real segment, where R ~ (τ_b − t)^(−1/2): quad's algebraic weight (QAWS)."""
    out = []
    for k in range(3):

        def g(t: float, k: int = k) -> float:
            # R·√(τ_b − t): smooth on [0, τ_b]
            return _components(complex(t), theta, _r_root(t, -1.0), 1.0)[k]  # t = τ_b − (τ_b − t)

        out.append(integrate.quad(g, 0.0, TAU_B, weight="alg", wvar=(0.0, -0.5), epsabs=1e-14, epsrel=1e-13)[0])
    return np.array(out)


def we_points(tau: np.ndarray, theta: float) -> np.ndarray:
    """Re(e^{iθ}∫₀^τ (1 − t², i(1 + t²), 2t) R dt), shape (n, 3), by adaptive quad on straight paths.

    Far from the flat corner: the segment 0 → τ. Within 0.15 of it: X(τ_b) (:func:`_flat_corner`)
    plus the segment τ_b → τ, whose (u)^(−1/2) singularity at the start goes into quad's
    algebraic weight.
    """
    tau = np.asarray(tau, complex).ravel()
    xb = _flat_corner(theta)
    out = np.empty((len(tau), 3))
    for i, t_end in enumerate(tau):
        near = abs(t_end - TAU_B) < 0.15
        for k in range(3):
            if near:
                d = t_end - TAU_B

                def g(u: float, k: int = k, d: complex = d) -> float:
                    t = TAU_B + u * d
                    return _components(t, theta, _r_root(t, d), d)[k]

                out[i, k] = xb[k] + integrate.quad(g, 0.0, 1.0, weight="alg", wvar=(-0.5, 0.0), epsabs=1e-14, epsrel=1e-13)[0]
            else:

                def g(u: float, k: int = k, t_end: complex = t_end) -> float:
                    t = u * t_end
                    return _components(t, theta, _r(t), t_end)[k]

                out[i, k] = integrate.quad(g, 0.0, 1.0, epsabs=1e-14, epsrel=1e-13, limit=200)[0]
    return out


def we_normals(tau: np.ndarray) -> np.ndarray:
    """The Gauss map (2 Re τ, 2 Im τ, |τ|² − 1)/(|τ|² + 1)."""
    tau = np.asarray(tau, complex)
    m = np.abs(tau) ** 2
    return np.stack([2 * tau.real, 2 * tau.imag, m - 1], -1) / (1 + m)[..., None]


def stereographic(n: np.ndarray) -> np.ndarray:
    """τ of unit normals: (n_x + i n_y)/(1 − n_z)."""
    return (n[..., 0] + 1j * n[..., 1]) / (1 - n[..., 2])


def sample_taus(name: str, count: int, seed: int = 7) -> np.ndarray:
    """Random τ in the fundamental triangle (and, for the gyroid, half in its mirror image).

    A quarter of the points are pulled towards a corner and a tenth lie on the edges, so corners
    and edges are tested as well as the interior.
    """
    rng = np.random.default_rng(seed)
    corners = np.stack([N111, N100, N110])
    w = rng.dirichlet((1.0, 1.0, 1.0), count)
    k = count // 4
    w[:k] = w[:k] ** 3  # towards the corners
    e = count // 10
    w[np.arange(k, k + e), rng.integers(0, 3, e)] = 0.0  # onto the edges
    w = w / w.sum(1, keepdims=True)
    w = np.maximum(w, 0.0)
    n = w @ corners
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    tau = stereographic(n)
    tau = tau[np.abs(tau - TAU_B) > 1e-4]  # the flat corner itself is a branch point
    if name == "minimal-g":
        tau[::2] = np.conj(tau[::2])
    return tau


# ----------------------------------------------------------------------------------------------
# Placement from the symmetry sites


@dataclass(frozen=True)
class Placement:
    """cell point = scale·Q·X + axial site (X(0) = 0); cell normal = sign·Q·N.

    ``mismatch`` is |Q·d̂ − Δ̂| for the displacement d between the corners and Δ between the
    sites: zero only when the sites are consistent with the patch (the closure check).
    """

    q: np.ndarray
    scale: float
    sign: int
    origin: np.ndarray
    mismatch: float


def placement(name: str) -> Placement:
    """Solve the similarity from the two corner sites (see the module docstring).

    Q maps the normals at τ = 0 and τ_b (and their cross product, or minus it for an improper
    map) onto ±the nodal form's unit normals at the ⟨100⟩ and flat sites; of the four choices the
    one that also maps the corner-to-corner displacement onto the site-to-site direction wins.
    (For D the displacement lies in the plane of the two normals, a mirror plane, and a proper
    and an improper choice both fit: they place the triangle and its mirror image.)
    """
    theta = THETA[name]
    s3, s4 = np.array(FLAT_SITE[name]), np.array(AXIAL_SITE[name])
    n3 = sham_gradient(name, s3)
    n4 = sham_gradient(name, s4)
    n3, n4 = n3 / np.linalg.norm(n3), n4 / np.linalg.norm(n4)
    xb = _flat_corner(theta)  # X(0) = 0
    a, b = we_normals(0j), we_normals(TAU_B + 0j)
    if abs(a @ b - n4 @ n3) > 1e-12 and abs(a @ b + n4 @ n3) > 1e-12:
        raise AssertionError("the corner normals' angle does not match the sites'")
    src = np.stack([a, b, np.cross(a, b)], 1)
    delta = s3 - s4
    best = None
    for sign in (1, -1):
        for hand in (1, -1):
            dst = np.stack([sign * n4, sign * n3, hand * np.cross(n4, n3)], 1)
            q = dst @ np.linalg.inv(src)
            err = float(np.linalg.norm(q @ xb / np.linalg.norm(xb) - delta / np.linalg.norm(delta)))
            if best is None or err < best.mismatch - 1e-12:
                best = Placement(q, float(np.linalg.norm(delta) / np.linalg.norm(xb)), sign, s4, err)
    assert best is not None
    return best


def exact_points(name: str, count: int = 60, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """Exact points of the true surface in the 2π cell and their unit normals (oriented like ∇sham)."""
    pl = placement(name)
    tau = sample_taus(name, count, seed)
    x = we_points(tau, THETA[name])
    return pl.scale * x @ pl.q.T + pl.origin, pl.sign * we_normals(tau) @ pl.q.T


# ----------------------------------------------------------------------------------------------
# Area


def triangle_area() -> float:
    """Area of one triangle patch in Weierstrass units: ∫∫ (1 + r²)²/|q(τ)| r dr dφ over the triangle.

    The triangle in polar coordinates about τ = 0 is 0 ≤ φ ≤ π/4, 0 ≤ r ≤ r_max(φ), where r_max is
    where the ray meets the great circle through the ⟨111⟩ and ⟨110⟩ normals.
    """
    m = np.cross(N111, N110)

    def r_max(phi: float) -> float:
        a, b = m[2], 2.0 * (m[0] * math.cos(phi) + m[1] * math.sin(phi))
        roots = np.roots([a, b, -a])
        return float(min(r.real for r in roots if abs(r.imag) < 1e-12 and r.real > 0))

    def inner(phi: float) -> float:
        def f(r: float) -> float:
            t = r * complex(math.cos(phi), math.sin(phi))
            return (1 + r * r) ** 2 / abs(t**8 - 14 * t**4 + 1) * r

        return integrate.quad(f, 0.0, r_max(phi), epsabs=1e-13, epsrel=1e-11, limit=400)[0]

    return integrate.quad(inner, 0.0, math.pi / 4, epsabs=1e-12, epsrel=1e-10, limit=400)[0]


def area_per_cell(name: str, a_triangle: float | None = None) -> float:
    """Area per cubic cell of edge 1: triangles per 2π cell × scale² × triangle area / (2π)²."""
    a = triangle_area() if a_triangle is None else a_triangle
    return TRIANGLES_PER_CELL[name] * placement(name).scale ** 2 * a / (2 * math.pi) ** 2
