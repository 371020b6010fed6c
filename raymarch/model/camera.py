"""Where the picture is taken from: a pinhole camera and the rays through its pixels."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..model.errors import ParameterError
from .declare import declare
from .specs import Number, point_spec
from .values import is_real, shown, to_float

Vector = tuple[float, float, float]


#: Largest coordinate of an eye, target or up vector: far beyond any scene, and small enough that
#: float64 products of two of them cannot overflow.
MAX_COORDINATE = 1e9


def _check_vector(option: str, value: Sequence[float]) -> Vector:
    is_sequence = isinstance(value, (list, tuple)) or (hasattr(value, "shape") and getattr(value, "ndim", 0) == 1)
    items = list(value) if is_sequence else []
    if not is_sequence or not all(is_real(x) for x in items):
        raise ParameterError(option, f"{shown(value)} is not three numbers X,Y,Z")
    if len(items) != 3:
        raise ParameterError(option, f"{shown(value)} must have exactly three components X,Y,Z")
    vector = tuple(to_float(x) for x in items)
    if not all(math.isfinite(x) for x in vector):
        raise ParameterError(option, f"{shown(value)} must be finite numbers")
    if not all(abs(x) <= MAX_COORDINATE for x in vector):
        raise ParameterError(option, f"{shown(value)}: each component must be within ±{MAX_COORDINATE:g}")
    return vector  # type: ignore[return-value]


def in_range_of_squares(vector: Sequence[float] | np.ndarray) -> np.ndarray:
    """``vector`` as float64, scaled by its largest component where squares of its components
    would underflow or overflow (1e-200 is as good an up direction as 1); others as they are, so
    that everyday cameras keep their bits. The page's ``inRangeOfSquares`` does the same."""
    v = np.asarray(vector, dtype=np.float64)
    largest = float(np.max(np.abs(v)))
    return v / largest if largest > 0.0 and not 1e-150 < largest < 1e150 else v


def _check_real(option: str, value: Any, allowed: str) -> float:
    if not is_real(value):
        raise ParameterError(option, f"{shown(value)} is not a number; allowed {allowed}")
    return to_float(value)


@dataclass(frozen=True)
class Camera:
    """A pinhole at ``eye`` looking at ``target``; ``fov`` is the vertical field of view in degrees.

    Rays end at ``far``: hits further away than that count as misses.
    """

    eye: Vector = declare((8.2, 6.4, 5.4), help="camera position", metavar="X,Y,Z", spec=point_spec(), part="camera",
                          kind="vector", store="always", owner_checks=True)
    target: Vector = declare((0.0, 0.0, 0.0), help="point looked at", metavar="X,Y,Z", spec=point_spec(),
                             part="camera", kind="vector", store="always", owner_checks=True)
    up: Vector = declare((0.0, 0.0, 1.0), help="vertical direction (default 0,0,1)", metavar="X,Y,Z", spec=point_spec(),
                         part="camera", kind="vector", store="always", owner_checks=True)
    fov: float = declare(45.0, help="vertical field of view (default 45)", metavar="DEG",
                         spec=Number(0.0, 180.0, low_open=True, high_open=True), part="camera", store="always",
                         sweep=True, owner_checks=True)
    far: float = declare(100.0, help="distance where rays end (default 100)", spec=Number(0.0, math.inf, low_open=True),
                         part="camera", store="always", sweep=True, owner_checks=True, uniform="u_far")

    def __post_init__(self) -> None:
        for name in ("eye", "target", "up"):
            object.__setattr__(self, name, _check_vector(name, getattr(self, name)))
        fov = _check_real("fov", self.fov, "(0, 180) degrees")
        if not (math.isfinite(fov) and 0.0 < fov < 180.0):
            raise ParameterError("fov", f"{fov} is outside (0, 180) degrees")
        far = _check_real("far", self.far, "(0, inf)")
        if not (math.isfinite(far) and far > 0.0):
            raise ParameterError("far", f"{far} is outside (0, inf)")
        object.__setattr__(self, "fov", fov)
        object.__setattr__(self, "far", far)
        forward = np.subtract(self.target, self.eye)
        if np.linalg.norm(forward) == 0.0:
            raise ParameterError("eye", "eye equals target; the camera needs a direction to look in")
        up = in_range_of_squares(self.up)
        if np.linalg.norm(np.cross(forward, up)) <= 1e-9 * np.linalg.norm(forward) * np.linalg.norm(up):
            raise ParameterError("up", f"{self.up} is zero or parallel to the viewing direction")

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit forward, right and up vectors (float64), right-handed: right = forward x up."""
        forward = np.subtract(self.target, self.eye, dtype=np.float64)
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, in_range_of_squares(self.up))
        right /= np.linalg.norm(right)
        return forward, right, np.cross(right, forward)

    def tan_half_fov(self) -> float:
        """tan(fov / 2)."""
        return math.tan(math.radians(self.fov) / 2.0)

    def pixel_angle(self, height: int) -> float:
        """A pixel's height per unit of distance along the view, for an image ``height`` rows tall."""
        return 2.0 * self.tan_half_fov() / max(height, 1)

    def ray_directions(self, size: tuple[int, int]) -> np.ndarray:
        """Unit rays through the pixel centres of a ``size`` = (W, H) image, (H, W, 3), row 0 at
        the top: the same rays the shader casts, in float64."""
        forward, right, up = self.basis()
        width, height = size
        tan = self.tan_half_fov()
        x = (2.0 * (np.arange(width) + 0.5) / width - 1.0) * tan * width / height
        y = (1.0 - 2.0 * (np.arange(height) + 0.5) / height) * tan
        dirs = forward + x[None, :, None] * right + y[:, None, None] * up
        return dirs / np.linalg.norm(dirs, axis=-1, keepdims=True)

    def distance(self) -> float:
        """Distance from the eye to the target."""
        return float(np.linalg.norm(np.subtract(self.target, self.eye)))

    def replace(self, **changes: Any) -> "Camera":
        """A copy with ``changes``; an unknown field is a ParameterError."""
        _check_names(changes)
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The fields as plain values (what PNG metadata stores)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Camera":
        """The camera :meth:`to_dict` wrote."""
        _check_names(data)
        values: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
        return cls(**values)


def _check_names(data: Any) -> None:
    if not isinstance(data, dict):
        raise ParameterError("camera", f"{type(data).__name__} is not a table of fields")
    known = {f.name for f in dataclasses.fields(Camera)}
    unknown = sorted(str(k)[:40] for k in data if k not in known)
    if unknown:
        raise ParameterError("camera", f"unknown field(s) {', '.join(unknown)}; allowed: {', '.join(sorted(known))}")
