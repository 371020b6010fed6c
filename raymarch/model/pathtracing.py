"""Path-traced stills: how many paths a pixel takes, the seed of their random numbers, and the
light and material they are traced with (docs/math.md §8).

The picture is an estimate of the light that reaches the eye: diffuse and glossy
interreflection between the drawn surfaces, lit by the sky (the background's gradient, an
environment of that radiance) and a key light (a directional light of small angular radius,
sampled by next-event estimation). Each sample's random numbers are a hash of the seed, the
pixel, the sample's index and the dimension, so one seed always draws the same bits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from .errors import ParameterError
from .values import is_integer, is_real, shown, to_float

#: Paths per pixel: ``render --path-samples`` takes 1..MAX_PATH_SAMPLES.
MAX_PATH_SAMPLES = 4096
#: Seeds are unsigned 32-bit integers.
MAX_SEED = 2**32 - 1
#: The key light's irradiance at normal incidence: the raster's key term at normal incidence is
#: 0.85 times the base colour, which a Lambertian surface of that albedo returns under 0.85 pi.
KEY_LIGHT = 0.85 * math.pi
#: The key light's angular radius in radians: a penumbra of about the raster's width (its
#: shadows reach full light at 1/8 radian of clearance).
KEY_RADIUS = 0.06
#: The glossy layer: Fresnel reflectance at normal incidence of a dielectric (index 1.5), and the
#: GGX roughness alpha (about the raster's Blinn-Phong exponent 48).
SPECULAR = 0.04
ROUGHNESS = 0.2
#: Bounces after which a path ends (Russian roulette ends most long before, from the fourth).
MAX_BOUNCES = 16
MAX_BOUNCES_LIMIT = 64


def _whole(option: str, value: Any, low: int, high: int) -> int:
    if not is_integer(value):
        raise ParameterError(option, f"{shown(value)} is not a whole number in {low}..{high}")
    if not low <= value <= high:
        raise ParameterError(option, f"{shown(value)} is outside {low}..{high}")
    return int(value)


def _real(option: str, value: Any, low: float, high: float) -> float:
    if not is_real(value) or not math.isfinite(to_float(value)) or not low <= to_float(value) <= high:
        raise ParameterError(option, f"{shown(value)} is outside [{low:g}, {high:g}]")
    return to_float(value)


@dataclass(frozen=True)
class PathTracing:
    """How a path-traced still is sampled and lit.

    ``samples`` paths per pixel (1..MAX_PATH_SAMPLES), their random numbers from ``seed``
    (0..2^32-1). The rest fixes the light and material; only the first two have command-line
    options, the others are for experiments and tests (``key_light=0`` turns the key light
    off, ``specular=0`` leaves a purely Lambertian surface, the furnace test's).
    """

    samples: int = 16
    seed: int = 0
    key_light: float = KEY_LIGHT
    key_radius: float = KEY_RADIUS
    specular: float = SPECULAR
    roughness: float = ROUGHNESS
    max_bounces: int = MAX_BOUNCES

    def __post_init__(self) -> None:
        object.__setattr__(self, "samples", _whole("path-samples", self.samples, 1, MAX_PATH_SAMPLES))
        object.__setattr__(self, "seed", _whole("seed", self.seed, 0, MAX_SEED))
        object.__setattr__(self, "max_bounces", _whole("max_bounces", self.max_bounces, 1, MAX_BOUNCES_LIMIT))
        object.__setattr__(self, "key_light", _real("key_light", self.key_light, 0.0, 1e6))
        object.__setattr__(self, "key_radius", _real("key_radius", self.key_radius, 1e-4, 0.5))
        object.__setattr__(self, "specular", _real("specular", self.specular, 0.0, 1.0))
        object.__setattr__(self, "roughness", _real("roughness", self.roughness, 0.02, 1.0))

    def replace(self, **changes: Any) -> "PathTracing":
        """A copy with ``changes``, checked again."""
        return replace(self, **changes)

    @property
    def is_default_light(self) -> bool:
        """Whether only samples and seed differ from the defaults (all a stored command can say)."""
        return self.replace(samples=PathTracing.samples, seed=PathTracing.seed) == PathTracing()
