"""How rays are marched: the step rule, the cap on steps and the hit tolerance."""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

from .camera import Camera
from .errors import ParameterError
from .values import is_integer, is_real, shown, to_float

#: Ids of the step rules in shaders/lib/trace.glsl.
TRACERS: Mapping[str, int] = MappingProxyType({"hart": 0, "directional": 1, "taylor": 2, "cubic": 3, "quartic": 4})
#: The benchmark's floor: one evaluation of f per pixel, then shading (not a tracer).
FLOOR_TRACER = 9

@dataclass(frozen=True)
class Tracing:
    """How rays are marched.

    ``tolerance`` is the hit tolerance relative to the distance from the eye: the tracer never
    steps less than that, so it may only miss crossings narrower. ``None`` takes a quarter of a
    pixel's footprint (the pixel's cone), which lets grazing rays stop instead of crawling.
    """

    tracer: str = "quartic"
    max_steps: int = 256
    refine_steps: int = 0
    tolerance: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.tracer, str) or (self.tracer not in TRACERS and self.tracer != "floor"):
            raise ParameterError("tracer", f"unknown tracer {shown(self.tracer)}; choose one of {', '.join(TRACERS)}")
        for option, name, low, high in (("max-steps", "max_steps", 1, 1_000_000), ("refine-steps", "refine_steps", 0, 40)):
            value = getattr(self, name)
            if not is_integer(value):
                raise ParameterError(option, f"{shown(value)} is not a whole number in [{low}, {high}]")
            if not low <= value <= high:
                raise ParameterError(option, f"{shown(value)} is outside [{low}, {high}]")
            object.__setattr__(self, name, int(value))
        if self.tolerance is not None:
            if not is_real(self.tolerance):
                raise ParameterError("tolerance", f"{shown(self.tolerance)} is not a number in [1e-07, 0.1]")
            if not (math.isfinite(to_float(self.tolerance)) and 1e-7 <= self.tolerance <= 0.1):
                raise ParameterError("tolerance", f"{shown(self.tolerance)} is outside [1e-07, 0.1]")
            object.__setattr__(self, "tolerance", to_float(self.tolerance))

    @property
    def shader_id(self) -> int:
        """The step rule's id in shaders/lib/trace.glsl."""
        return FLOOR_TRACER if self.tracer == "floor" else TRACERS[self.tracer]

    def tolerance_for(self, camera: Camera, size: tuple[int, int]) -> float:
        """The hit tolerance for ``camera`` drawing a picture of ``size``."""
        if self.tolerance is not None:
            return float(self.tolerance)
        return min(max(0.25 * camera.pixel_angle(size[1]), 1e-6), 1e-2)
