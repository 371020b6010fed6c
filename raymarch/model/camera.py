"""Where the picture is taken from: a pinhole camera and the rays through its pixels."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..model.errors import ParameterError

Vector = tuple[float, float, float]


def _check_vector(option: str, value: Sequence[float]) -> Vector:
    try:
        vector = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        raise ParameterError(option, f"{value!r} is not three numbers X,Y,Z") from None
    if len(vector) != 3:
        raise ParameterError(option, f"{value!r} must have exactly three components X,Y,Z")
    if not all(math.isfinite(x) for x in vector):
        raise ParameterError(option, f"{value!r} must be finite numbers")
    return vector  # type: ignore[return-value]


@dataclass(frozen=True)
class Camera:
    """A pinhole at ``eye`` looking at ``target``; ``fov`` is the vertical field of view in degrees.

    Rays end at ``far``: hits further away than that count as misses.
    """

    eye: Vector = (8.2, 6.4, 5.4)
    target: Vector = (0.0, 0.0, 0.0)
    up: Vector = (0.0, 0.0, 1.0)
    fov: float = 45.0
    far: float = 100.0

    def __post_init__(self) -> None:
        for name in ("eye", "target", "up"):
            object.__setattr__(self, name, _check_vector(name, getattr(self, name)))
        fov = float(self.fov)
        if not (math.isfinite(fov) and 0.0 < fov < 180.0):
            raise ParameterError("fov", f"{self.fov} is outside (0, 180) degrees")
        far = float(self.far)
        if not (math.isfinite(far) and far > 0.0):
            raise ParameterError("far", f"{self.far} is outside (0, inf)")
        object.__setattr__(self, "fov", fov)
        object.__setattr__(self, "far", far)
        forward = np.subtract(self.target, self.eye)
        if np.linalg.norm(forward) == 0.0:
            raise ParameterError("eye", "eye equals target; the camera needs a direction to look in")
        if np.linalg.norm(np.cross(forward, self.up)) <= 1e-9 * np.linalg.norm(forward) * np.linalg.norm(self.up):
            raise ParameterError("up", f"{self.up} is zero or parallel to the viewing direction")

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit forward, right and up vectors (float64), right-handed: right = forward x up."""
        forward = np.subtract(self.target, self.eye, dtype=np.float64)
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, np.asarray(self.up, dtype=np.float64))
        right /= np.linalg.norm(right)
        return forward, right, np.cross(right, forward)

    def tan_half_fov(self) -> float:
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
        return float(np.linalg.norm(np.subtract(self.target, self.eye)))

    def replace(self, **changes: Any) -> "Camera":
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Camera":
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ParameterError("camera", f"unknown field(s) {', '.join(unknown)}")
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in data.items()})
