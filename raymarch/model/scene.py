"""What is drawn: a surface, its parameters, how it is clipped, and its colours."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Union

from ..model.surfaces import PARAMETERS, ParameterError, Surface, get_surface

Color = tuple[float, float, float]

#: Surfaces whose symmetry carries the {4,6} tiling, and so can wear a pattern.
TEXTURED_SURFACES = ("schwarz", "triple-cos", "mucube")
TEXTURE_KINDS = ("tile", "disk")
TEXTURE_MODES = ("kaleidoscope", "chiral")

#: ``bounds`` may be this word (one period cell), a half-size B (the box [-B, B]^3) or None.
CELL = "cell"
Bounds = Union[float, str, None]


def _check_color(option: str, value: Any) -> Color:
    try:
        rgb = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        raise ParameterError(option, f"{value!r} is not an R,G,B colour") from None
    if len(rgb) != 3 or not all(0.0 <= x <= 1.0 for x in rgb):
        raise ParameterError(option, f"{value!r} must be three numbers in [0, 1]")
    return rgb  # type: ignore[return-value]


@dataclass(frozen=True)
class Scene:
    """A surface of the paper's family and how to show it.

    Parameters a surface does not read are kept (so switching surfaces keeps them) but ignored.
    Colours are sRGB in [0, 1].
    """

    surface: str = "schwarz"
    c: float = 0.0
    s: float = 1.0
    r: float = math.pi
    h: float = 1.0
    p: float = 4.0
    bounds: Bounds = CELL
    color_positive: Color = (0.93, 0.55, 0.22)
    color_negative: Color = (0.20, 0.52, 0.80)
    sky_top: Color = (0.16, 0.19, 0.26)
    sky_bottom: Color = (0.62, 0.64, 0.68)
    fog: float = 0.0
    shadows: bool = True
    texture: str | None = None          # a built-in pattern's name or an image path
    texture_kind: str = "tile"          # tile: Klein picture of one square; disk: Poincare disk
    texture_mode: str = "chiral"        # chiral keeps handedness; kaleidoscope mirrors
    colors: int = 0                     # colour classes for the squares (0: none)
    light: tuple[float, float, float] | None = None  # towards the key light, world space; None: tied to the camera
    transparent: bool = False           # no background: alpha 0 where nothing is hit

    def __post_init__(self) -> None:
        get_surface(self.surface)
        for name, parameter in PARAMETERS.items():
            object.__setattr__(self, name, parameter.check(getattr(self, name)))
        object.__setattr__(self, "bounds", _check_bounds(self.bounds))
        for name in ("color_positive", "color_negative", "sky_top", "sky_bottom"):
            object.__setattr__(self, name, _check_color(name.replace("_", "-"), getattr(self, name)))
        fog = float(self.fog)
        if not math.isfinite(fog) or fog < 0.0:
            raise ParameterError("fog", f"{self.fog} is outside [0, inf)")
        object.__setattr__(self, "fog", fog)
        if self.texture_kind not in TEXTURE_KINDS:
            raise ParameterError("texture-kind", f"{self.texture_kind!r} is not one of {', '.join(TEXTURE_KINDS)}")
        if self.texture_mode not in TEXTURE_MODES:
            raise ParameterError("texture-mode", f"{self.texture_mode!r} is not one of {', '.join(TEXTURE_MODES)}")
        if isinstance(self.colors, bool) or not isinstance(self.colors, int) or not 0 <= self.colors <= 64:
            raise ParameterError("colors", f"{self.colors!r} is outside 0..64")
        if self.light is not None:
            object.__setattr__(self, "light", _check_light(self.light))
        if not isinstance(self.shadows, bool) or not isinstance(self.transparent, bool):
            raise ParameterError("shadows", f"shadows and transparent are true or false, not {self.shadows!r}, {self.transparent!r}")
        if self.texture is not None and self.surface not in TEXTURED_SURFACES:
            raise ParameterError("texture", f"patterns follow the {{4,6}} tiling of {', '.join(TEXTURED_SURFACES)}, not {self.surface}")

    @property
    def family(self) -> Surface:
        return get_surface(self.surface)

    @property
    def parameters(self) -> dict[str, float]:
        """The parameters this scene's surface reads, by name."""
        return {name: getattr(self, name) for name in self.family.parameters}

    def period(self) -> float | None:
        return self.family.period({name: getattr(self, name) for name in PARAMETERS})

    def clip_half_size(self) -> float | None:
        """Half-size B of the clip box [-B, B]^3, or None when the surface is traced unbounded."""
        if self.bounds == CELL:
            period = self.period()
            return None if period is None else period / 2.0
        return self.bounds  # type: ignore[return-value]

    def replace(self, **changes: Any) -> "Scene":
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        if data["light"] is not None:
            data["light"] = list(data["light"])
        if math.isinf(data["p"]):
            data["p"] = "inf"
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Scene":
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ParameterError("scene", f"unknown field(s) {', '.join(unknown)}")
        return cls(**data)


def _check_light(value: Any) -> tuple[float, float, float]:
    try:
        xyz = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        raise ParameterError("light", f"{value!r} is not a direction X,Y,Z") from None
    if len(xyz) != 3 or not all(math.isfinite(x) for x in xyz) or not any(xyz):
        raise ParameterError("light", f"{value!r} must be three finite numbers, not all zero")
    norm = math.sqrt(sum(x * x for x in xyz))
    if not norm > 0.0 or not math.isfinite(norm):
        raise ParameterError("light", f"{value!r} has no direction")
    return (xyz[0] / norm, xyz[1] / norm, xyz[2] / norm)


def _check_bounds(value: Bounds) -> Bounds:
    if value is None or value == CELL:
        return value
    if isinstance(value, str):
        text = value.strip().lower()
        if text in ("none", "unbounded"):
            return None
        if text == CELL:
            return CELL
        try:
            value = float(text)
        except ValueError:
            raise ParameterError("bounds", f"{value!r} is not a number, 'cell' or 'none'") from None
    try:
        half = float(value)
    except (TypeError, ValueError):
        raise ParameterError("bounds", f"{value!r} is not a number, 'cell' or 'none'") from None
    if not math.isfinite(half) or half <= 0.0:
        raise ParameterError("bounds", f"{value} is outside (0, inf); use 'none' for the unbounded lattice")
    return half
