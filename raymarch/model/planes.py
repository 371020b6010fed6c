"""Cross sections of the 3D surfaces by a plane, and the plane curve of the paper that matches one.

The paper's closing claim (docs/math.md §1): the plane z = z0 cuts the sham Schwarz surface in
cos x + cos y = -cos z0, which is the oblique squircle with k = 1 (r = s pi):

* for -cos z0 in [0, 1]: s = arccos(-cos z0 - 1) / pi, r = s pi, no overshoot;
  z0 = +-pi gives the orifice, s = 1/2, r = pi/2;
* for -cos z0 < 0: s = 1, r = pi and overshoot h = cos z0.

:func:`matching_curve` generalises this to every axis-aligned section of the cosine family
(the level c of the sham Schwarz surface, and the triple cos surface with its k), and gives
the Lamé curve that a Lamé surface's axis-aligned section is.

:class:`raymarch.gl.sections.SectionRenderer` draws the section face on, or the surface cut by
the plane in 3D.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from .curves import Curve
from .errors import ParameterError
from .scene import Scene
from .values import parse_number

AXES = {"x": 0, "y": 1, "z": 2}
_PLANE_AXIS = re.compile(r"^\s*([xyzXYZ])\s*=\s*(.+)$")


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


@dataclass(frozen=True)
class Plane:
    """The plane through ``origin`` spanned by the orthonormal ``u`` and ``v`` (normal u x v).

    In-plane coordinates (x, y) name the point origin + x u + y v. An axis-aligned plane keeps
    the other two world coordinates as (x, y), in cyclic order: z = z0 uses (x, y), x = x0 uses
    (y, z) and y = y0 uses (z, x).
    """

    origin: tuple[float, float, float]
    u: tuple[float, float, float]
    v: tuple[float, float, float]
    axis: str | None = None   # 'x', 'y' or 'z' for an axis-aligned plane

    @classmethod
    def axis_aligned(cls, axis: str, value: float, flip: bool = False) -> "Plane":
        """The plane ``axis`` = ``value``, normal along +axis (-axis with ``flip``, which swaps
        the in-plane coordinates)."""
        axis = axis.lower()
        if axis not in AXES:
            raise ParameterError("plane", f"unknown axis {axis!r}; use x, y or z")
        value = float(value)
        if not math.isfinite(value):
            raise ParameterError("plane", f"{axis} = {value} is not a finite position")
        i = AXES[axis]
        basis = np.eye(3)
        origin = basis[i] * value
        u, v = basis[(i + 1) % 3], basis[(i + 2) % 3]
        if flip:
            u, v = v, u
        return cls(tuple(origin), tuple(u), tuple(v), axis)  # type: ignore[arg-type]

    @classmethod
    def through(cls, point, normal) -> "Plane":
        """The plane through ``point`` with ``normal`` (any length); u, v chosen orthonormal."""
        n = np.asarray(normal, dtype=np.float64)
        p = np.asarray(point, dtype=np.float64)
        if n.shape == (3,) and np.all(np.isfinite(n)) and np.any(n):
            n = n / np.max(np.abs(n))  # any length: scaled first, so its norm cannot overflow
        if n.shape != (3,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) == 0.0:
            raise ParameterError("plane", f"normal {tuple(n)} must be three finite numbers, not all zero")
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ParameterError("plane", f"point {tuple(p)} must be three finite numbers")
        n = _unit(n)
        for i, name in enumerate("xyz"):
            if abs(abs(n[i]) - 1.0) < 1e-12:
                return cls.axis_aligned(name, p[i], flip=n[i] < 0)
        helper = np.eye(3)[int(np.argmin(np.abs(n)))]
        u = _unit(np.cross(helper, n))
        v = np.cross(n, u)
        # Keep the point closest to the world origin as the plane's origin: it centres views.
        origin = n * float(np.dot(n, p))
        return cls(tuple(origin), tuple(u), tuple(v))  # type: ignore[arg-type]

    @classmethod
    def parse(cls, text: str) -> "Plane":
        """'z=1.5' (also x=, y=; the value may use pi, e.g. 'z=pi/2') or 'NX,NY,NZ@D' for the plane
        n . p = D with normal n (any length, D measured along the unit normal)."""
        match = _PLANE_AXIS.match(text)
        if match:
            return cls.axis_aligned(match.group(1), parse_angle(match.group(2), "plane"))
        if "@" in text:
            normal_text, _, offset_text = text.partition("@")
            try:
                normal = [float(x) for x in normal_text.split(",")]
            except ValueError:
                normal = []
            if len(normal) != 3:
                raise ParameterError("plane", f"{text!r}: the normal must be NX,NY,NZ")
            n = np.asarray(normal, dtype=np.float64)
            if not np.all(np.isfinite(n)) or not np.any(n):
                raise ParameterError("plane", f"{text!r}: the normal must be finite and not zero")
            n = n / np.max(np.abs(n))  # any length: scaled first, so its norm cannot overflow
            d = parse_angle(offset_text, "plane")
            return cls.through(_unit(n) * d, n)
        raise ParameterError("plane", f"{text!r} is not AXIS=VALUE (e.g. z=pi/2) or NX,NY,NZ@D (e.g. 1,1,1@0.5)")

    @property
    def normal(self) -> tuple[float, float, float]:
        """The unit normal u x v."""
        return tuple(np.cross(self.u, self.v))  # type: ignore[return-value]

    @property
    def offset(self) -> float:
        """d of the plane n . p = d."""
        return float(np.dot(self.normal, self.origin))

    def point(self, x, y) -> np.ndarray:
        """World points of in-plane coordinates (arrays broadcast), shape (..., 3)."""
        x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        return (np.asarray(self.origin) + x[..., None] * np.asarray(self.u) + y[..., None] * np.asarray(self.v))

    def describe(self) -> str:
        """The plane for captions: ``z = pi/2``, or its normal and offset."""
        if self.axis is not None:
            value = self.origin[AXES[self.axis]]
            return f"{self.axis} = {format_angle(value)}"
        n = self.normal
        return f"n = ({n[0]:.3g}, {n[1]:.3g}, {n[2]:.3g}), n·p = {self.offset:.3g}"

    def spec(self) -> str:
        """The plane written as ``--section`` reads it back (:meth:`parse`): ``z=1.5`` for an
        axis-aligned plane with its normal along +axis, else ``NX,NY,NZ@D``."""
        n = self.normal
        if self.axis is not None and n[AXES[self.axis]] > 0:
            return f"{self.axis}={float(self.origin[AXES[self.axis]])!r}"
        return ",".join(repr(float(x)) for x in n) + f"@{self.offset!r}"

    def moved(self, offset: float) -> "Plane":
        """The parallel plane n . p = ``offset`` (the same normal)."""
        n = np.asarray(self.normal, dtype=np.float64)
        return Plane.through(n * float(offset), n)

    def uniforms(self) -> dict[str, Any]:
        """The plane's uniforms for shaders/section.frag."""
        return {"u_plane_origin": tuple(map(float, self.origin)), "u_plane_u": tuple(map(float, self.u)),
                "u_plane_v": tuple(map(float, self.v)), "u_plane_normal": tuple(map(float, self.normal))}


def parse_angle(text: str, option: str) -> float:
    """A number that may be written with pi: '1.5', 'pi', '-pi/2', '2pi/3', '3*pi/4', '0.5pi'
    (the syntax of every numeric option, :func:`raymarch.model.values.parse_number`)."""
    try:
        return parse_number(text)
    except ValueError as error:
        raise ParameterError(option, str(error)) from None


def format_angle(value: float) -> str:
    """A position as a multiple of pi when it is a simple one (π/2, 2π/3, −π), else decimals."""
    if value == 0.0:
        return "0"
    for denominator in (1, 2, 3, 4, 6, 8, 12):
        numerator = value / math.pi * denominator
        if abs(numerator - round(numerator)) < 1e-9 and round(numerator) != 0:
            n = int(round(numerator))
            g = math.gcd(abs(n), denominator)
            n, d = n // g, denominator // g
            sign = "−" if n < 0 else ""
            n = abs(n)
            head = "π" if n == 1 else f"{n}π"
            return f"{sign}{head}" if d == 1 else f"{sign}{head}/{d}"
    return f"{value:.4g}".replace("-", "−")


def squircle_for_rhs(rhs: float, k: float) -> Curve | None:
    """The oblique squircle cos(kx) + cos(ky) = rhs, or None when rhs is outside [-2, 2]."""
    if not (-2.0 - 1e-12 <= rhs <= 2.0 + 1e-12):
        return None
    rhs = min(max(rhs, -2.0), 2.0)
    if abs(rhs) < 1e-12:  # cos(pi/2) is 6e-17 in floating point: that is the tilted square, h = 0
        rhs = 0.0
    if rhs >= 0.0:
        s = math.acos(min(max(rhs - 1.0, -1.0), 1.0)) / math.pi
        if s == 0.0:  # rhs = 2: the section shrinks to the points cos kx = cos ky = 1
            return None
        return Curve.oblique(s=s, r=s * math.pi / k, h=0.0)
    return Curve.oblique(s=1.0, r=math.pi / k, h=-rhs)


def matching_curve(scene: Scene, plane: Plane) -> Curve | None:
    """The paper's plane curve that the section of ``scene`` by an axis-aligned ``plane`` is, in
    the plane's coordinates; None where there is none (oblique planes, the mucube, empty sections).

    * sham Schwarz, level c: cos x + cos y = c - cos z0, an oblique squircle with k = 1;
    * triple cos: cos kx + cos ky = 2 + cos(s pi) - floor(s) h - cos(k z0), the same with its k;
    * Lamé: |x|^p + |y|^p = r^p - |z0|^p, the Lamé curve of radius (r^p - |z0|^p)^(1/p).
    """
    if plane.axis is None:
        return None
    z0 = float(plane.origin[AXES[plane.axis]])
    if scene.surface == "schwarz":
        return squircle_for_rhs(scene.c - math.cos(z0), 1.0)
    if scene.surface == "triple-cos":
        if scene.s == 0.0:
            radius2 = scene.r ** 2 - z0 ** 2
            return Curve.oblique(s=0.0, r=math.sqrt(radius2)) if radius2 > 0 else None
        k = scene.s * math.pi / scene.r
        gate = 1.0 if scene.s >= 1.0 else 0.0
        return squircle_for_rhs(2.0 + math.cos(scene.s * math.pi) - gate * scene.h - math.cos(k * z0), k)
    if scene.surface == "lame":
        if math.isinf(scene.p):
            return Curve.lame(p=math.inf, r=scene.r) if abs(z0) < scene.r else None
        rest = scene.r ** scene.p - abs(z0) ** scene.p
        return Curve.lame(p=scene.p, r=rest ** (1.0 / scene.p)) if rest > 0 else None
    return None


def describe_curve(curve: Curve) -> str:
    """A plane curve for captions and the overlay: its kind and parameters."""
    if curve.kind == "lame":
        return f"Lamé p = {'∞' if math.isinf(curve.p) else f'{curve.p:.4g}'}, r = {curve.r:.4g}"
    text = f"oblique squircle s = {format_fraction(curve.s)}, r = {format_angle(curve.r)}"
    return text + (f", h = {curve.h:.4g}" if curve.s >= 1.0 and curve.h else "")


def format_fraction(value: float) -> str:
    """``value`` as a small fraction (``1/2``) where it is one, else a short decimal."""
    for d in (1, 2, 3, 4, 6, 8):
        n = value * d
        if abs(n - round(n)) < 1e-9:
            n = int(round(n))
            return f"{n}" if d == 1 else f"{n}/{d}"
    return f"{value:.4g}"


#: The bound on the second derivative of each field along lines (docs/math.md §2); the plane
#: view's distance estimate takes it into account only when asked (first order by default).
CURVATURE = {"schwarz": 1.0, "triple-cos": 2.0, "lame": 0.0, "mucube": 0.0}


@dataclass(frozen=True)
class SectionStyle:
    """Colours and line widths of sections: the curve, the matching curve, the fills and the grid."""

    section_color: tuple[float, float, float] = (0.08, 0.08, 0.10)
    section_width: float = 3.5
    match_color: tuple[float, float, float] = (1.0, 0.80, 0.10)
    match_width: float = 1.3
    fill_positive: tuple[float, float, float] = (0.99, 0.90, 0.80)
    fill_negative: tuple[float, float, float] = (0.83, 0.90, 0.97)
    sheet_alpha: float = 0.35
    grid_color: tuple[float, float, float] = (0.80, 0.80, 0.82)
    axis_color: tuple[float, float, float] = (0.40, 0.40, 0.44)
    grid_spacing: float = math.pi / 2
    axes: bool = True
