"""How rays are marched: the step rule, the cap on steps and the hit tolerance."""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

from .camera import Camera
from .errors import ParameterError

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
        if self.tracer not in TRACERS and self.tracer != "floor":
            raise ParameterError("tracer", f"unknown tracer {self.tracer!r}; choose one of {', '.join(TRACERS)}")
        if not 1 <= int(self.max_steps) <= 1_000_000:
            raise ParameterError("max-steps", f"{self.max_steps} is outside [1, 1000000]")
        if not 0 <= int(self.refine_steps) <= 40:
            raise ParameterError("refine-steps", f"{self.refine_steps} is outside [0, 40]")
        if self.tolerance is not None and not (math.isfinite(self.tolerance) and 1e-7 <= self.tolerance <= 0.1):
            raise ParameterError("tolerance", f"{self.tolerance} is outside [1e-07, 0.1]")

    @property
    def shader_id(self) -> int:
        """The step rule's id in shaders/lib/trace.glsl."""
        return FLOOR_TRACER if self.tracer == "floor" else TRACERS[self.tracer]

    def tolerance_for(self, camera: Camera, size: tuple[int, int]) -> float:
        if self.tolerance is not None:
            return float(self.tolerance)
        return min(max(0.25 * camera.pixel_angle(size[1]), 1e-6), 1e-2)
