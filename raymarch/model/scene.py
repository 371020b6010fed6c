"""What is drawn: a surface, its parameters, how it is clipped, and its colours."""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass
from typing import Any, Union

from ..model.surfaces import PARAMETERS, ParameterError, Surface, get_surface
from .camera import in_range_of_squares
from .color import COLORMAPS
from .nodal import NODAL_SHADER_ID, check_nodal, check_tiling, common_period
from .polys import scene_poly, true_poly
from .trigpoly import TrigPoly
from .values import is_integer, is_real, parse_number, shown, to_float

Color = tuple[float, float, float]

#: Surfaces whose symmetry carries the {4,6} tiling, and so can wear a pattern.
TEXTURED_SURFACES = ("schwarz", "triple-cos", "mucube")
TEXTURE_KINDS = ("tile", "disk")
TEXTURE_MODES = ("kaleidoscope", "chiral")

#: Longest texture path a scene takes.
MAX_TEXTURE_PATH = 4096

#: ``bounds`` may be this word (one period cell), a half-size B (the box [-B, B]^3) or None.
CELL = "cell"
#: Widest --outline, in pixels.
MAX_OUTLINE = 32
#: Largest half-size of the clip box: far beyond any ray's reach (rays end at --far).
MAX_BOUNDS = 1e9
Bounds = Union[float, str, None]


def _numbers(value: Any) -> tuple[float, ...] | None:
    """The numbers of a list, tuple or array of real numbers, or None for anything else
    (strings and booleans included)."""
    if not isinstance(value, (list, tuple)) and not (hasattr(value, "shape") and hasattr(value, "tolist")):
        return None
    try:
        items = list(value)
    except TypeError:  # a 0-d array
        return None
    if len(items) > 16 or not all(is_real(x) for x in items):
        return None
    return tuple(to_float(x) for x in items)


def _check_color(option: str, value: Any) -> Color:
    rgb = _numbers(value)
    if rgb is None:
        raise ParameterError(option, f"{shown(value)} is not an R,G,B colour")
    if len(rgb) != 3 or not all(0.0 <= x <= 1.0 for x in rgb):
        raise ParameterError(option, f"{shown(value)} must be three numbers in [0, 1]")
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
    blend: float = 1.0                  # minimal-*: 0 the sham, 1 the true minimal surface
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
    formula: str | None = None          # surface "formula": f of f = c, in the grammar of model.formula
    thickness: float = 0.0              # sheet |f - c| < thickness (0: the bare surface)
    solid: str | None = None            # "positive" (f > c) or "negative" (f < c): a solid with caps
    color_by: str = "side"              # side, mean-curvature, gaussian-curvature, x, y or z
    color_range: tuple[float, float] | None = None  # the scalar at the colormap's ends (None: found)
    colormap: str = "viridis"           # viridis, magma (perceptually uniform) or gray
    cap_color: Color = (0.86, 0.84, 0.78)  # the caps of solids and sheets on the clip box
    ao_radius: float | None = None      # reach of ambient occlusion (None: a quarter period, or r)
    ground: bool = False                # a shadow-catching plane under the clip box (bounded scenes only)
    outline: int = 0                    # silhouette and crease lines this many pixels wide (0: none)

    def __post_init__(self) -> None:
        get_surface(self.surface)
        for name, parameter in PARAMETERS.items():
            checked = self.family.level(self.formula) if name == "c" else parameter
            object.__setattr__(self, name, checked.check(getattr(self, name)))
        check_nodal(self)
        if not isinstance(self.colormap, str) or self.colormap not in COLORMAPS:
            raise ParameterError("colormap", f"{shown(self.colormap)} is not one of {', '.join(COLORMAPS)}")
        object.__setattr__(self, "bounds", _check_bounds(self.bounds))
        if self.surface == "formula" and self.bounds == CELL:
            _check_cell(self.period())
        for name in ("color_positive", "color_negative", "sky_top", "sky_bottom", "cap_color"):
            object.__setattr__(self, name, _check_color(name.replace("_", "-"), getattr(self, name)))
        if not is_real(self.fog):
            raise ParameterError("fog", f"{shown(self.fog)} is not a number; allowed [0, inf)")
        fog = to_float(self.fog)
        if not math.isfinite(fog) or fog < 0.0:
            raise ParameterError("fog", f"{fog} is outside [0, inf)")
        object.__setattr__(self, "fog", fog)
        if self.ao_radius is not None:
            object.__setattr__(self, "ao_radius", _check_ao_radius(self.ao_radius))
        _check_texture(self.texture)
        if not isinstance(self.texture_kind, str) or self.texture_kind not in TEXTURE_KINDS:
            raise ParameterError("texture-kind", f"{shown(self.texture_kind)} is not one of {', '.join(TEXTURE_KINDS)}")
        if not isinstance(self.texture_mode, str) or self.texture_mode not in TEXTURE_MODES:
            raise ParameterError("texture-mode", f"{shown(self.texture_mode)} is not one of {', '.join(TEXTURE_MODES)}")
        if not is_integer(self.colors) or not 0 <= self.colors <= 64:
            raise ParameterError("colors", f"{shown(self.colors)} is outside 0..64")
        object.__setattr__(self, "colors", int(self.colors))
        if self.light is not None:
            object.__setattr__(self, "light", _check_light(self.light))
        for name in ("shadows", "transparent", "ground"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(name, f"{shown(getattr(self, name))} is not true or false")
        if self.ground and self.bounds is None:
            raise ParameterError("ground", "the ground lies under the clip box, and --bounds none has none")
        if not is_integer(self.outline) or isinstance(self.outline, bool) or not 0 <= self.outline <= MAX_OUTLINE:
            raise ParameterError("outline", f"{shown(self.outline)} is outside 0..{MAX_OUTLINE} pixels")
        object.__setattr__(self, "outline", int(self.outline))
        if self.texture is not None and self.surface not in TEXTURED_SURFACES:
            raise ParameterError("texture", f"patterns follow the {{4,6}} tiling of {', '.join(TEXTURED_SURFACES)}, "
                                            f"not {self.surface}")
        if self.texture is not None:
            check_tiling(self)

    def poly(self) -> TrigPoly | None:
        """The trigonometric polynomial f that this scene draws through the nodal engine, or None
        for the surfaces with fields of their own (the sham Schwarz surface goes through the
        engine when it is drawn as a sheet or a solid)."""
        return scene_poly(self.surface, self.formula, self._through_engine, self.blend)

    @property
    def _through_engine(self) -> bool:
        """Whether the sham Schwarz surface must go through the engine (its own field has no
        sheets, solids or distance to the true surface)."""
        return self.thickness > 0.0 or self.solid is not None or self.color_by == "true-distance"

    @property
    def drawn_by_engine(self) -> bool:
        """Whether :meth:`poly` is not None, without building the polynomial (a blend of a sham
        with its true surface costs a normal form of some hundred terms): what the shader's
        surface id needs on every frame."""
        return self.family.shader_id == NODAL_SHADER_ID or (self.surface == "schwarz" and self._through_engine)

    def true_poly(self) -> TrigPoly | None:
        """The true minimal surface this scene's surface stands for (for colouring by the distance
        to it), or None."""
        return true_poly(self.surface, self.blend)

    @property
    def family(self) -> Surface:
        """The surface family drawn."""
        return get_surface(self.surface)

    @property
    def parameters(self) -> dict[str, float]:
        """The parameters this scene's surface reads, by name."""
        return {name: getattr(self, name) for name in self.family.parameters}

    def period(self) -> float | None:
        """The surface's period along each axis, or None."""
        if self.surface == "formula":
            poly = self.poly()
            return None if poly is None else common_period(poly)
        return self.family.period({name: getattr(self, name) for name in PARAMETERS})

    def clip_half_size(self) -> float | None:
        """Half-size B of the clip box [-B, B]^3, or None when the surface is traced unbounded."""
        if self.bounds == CELL:
            period = self.period()
            return None if period is None else period / 2.0
        return self.bounds  # type: ignore[return-value]

    def replace(self, **changes: Any) -> "Scene":
        """A copy with ``changes``; an unknown field is a ParameterError."""
        _check_names("scene", changes, type(self))
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The fields as plain JSON values (an infinite p as ``"inf"``)."""
        data = dataclasses.asdict(self)
        if data["light"] is not None:
            data["light"] = list(data["light"])
        if math.isinf(data["p"]):
            data["p"] = "inf"
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Scene":
        """The scene :meth:`to_dict` wrote (lists for tuples, ``"inf"`` for an infinite p)."""
        _check_names("scene", data, cls)
        values: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
        if isinstance(values.get("p"), str) and values["p"].strip().lower() in ("inf", "infinity"):
            values["p"] = math.inf
        return cls(**values)


def _check_names(option: str, data: Any, cls: type) -> None:
    """Refuse anything but a mapping of ``cls``'s field names."""
    if not isinstance(data, dict):
        raise ParameterError(option, f"{show_type(data)} is not a table of fields")
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(str(k)[:40] for k in data if k not in known)
    if unknown:
        raise ParameterError(option, f"unknown field(s) {', '.join(unknown)}; allowed: {', '.join(sorted(known))}")


def show_type(value: Any) -> str:
    """A short name for what ``value`` is, for messages about values of the wrong kind."""
    return type(value).__name__


def _check_ao_radius(value: Any) -> float:
    if not is_real(value):
        raise ParameterError("ao-radius", f"{shown(value)} is not a number; allowed (0, {MAX_BOUNDS:g}]")
    radius = to_float(value)
    if not (math.isfinite(radius) and 0.0 < radius <= MAX_BOUNDS):
        raise ParameterError("ao-radius", f"{radius:g} is outside (0, {MAX_BOUNDS:g}]")
    return radius


def _check_texture(value: Any) -> None:
    if value is None:
        return
    if not isinstance(value, str) or not value or "\0" in value or len(value) > MAX_TEXTURE_PATH:
        raise ParameterError("texture", f"{shown(value)} is not a pattern name or an image path "
                                        f"(a non-empty string of at most {MAX_TEXTURE_PATH} characters)")


#: How far from 1 the length of a direction may be for it to count as a unit vector already.
UNIT_SLACK = 4.0 * sys.float_info.epsilon


def _check_light(value: Any) -> tuple[float, float, float]:
    xyz = _numbers(value)
    if xyz is None:
        raise ParameterError("light", f"{shown(value)} is not a direction X,Y,Z")
    if len(xyz) != 3 or not all(math.isfinite(x) for x in xyz) or not any(xyz):
        raise ParameterError("light", f"{shown(value)} must be three finite numbers, not all zero")
    # 1e-200,0,0 is a direction too; a unit vector stays itself. The page's checkLight does the same sums.
    scaled = [float(x) for x in in_range_of_squares(xyz)]
    norm = math.sqrt(sum(x * x for x in scaled))
    if not norm > 0.0 or not math.isfinite(norm):
        raise ParameterError("light", f"{shown(value)} has no direction")
    if abs(norm - 1.0) <= UNIT_SLACK:
        return (scaled[0], scaled[1], scaled[2])  # a unit vector (a stored one) stays itself, bit for bit
    return (scaled[0] / norm, scaled[1] / norm, scaled[2] / norm)


def _check_cell(period: float | None) -> None:
    """Refuse a formula's period cell as the clip box where it is larger than any box may be
    (half-size :data:`MAX_BOUNDS`): the cell, and a mesh sampled over it, would show nothing."""
    if period is not None and not period / 2.0 <= MAX_BOUNDS:
        raise ParameterError("formula", f"its period cell is {period:.6g} on a side, past the largest clip box "
                                        f"(half-size at most {MAX_BOUNDS:g}), so --bounds cell cannot draw it; "
                                        f"give --bounds B with B in (0, {MAX_BOUNDS:g}], or --bounds none")


def _check_bounds(value: Bounds) -> Bounds:
    if value is None or (isinstance(value, str) and value == CELL):
        return value
    if not isinstance(value, str) and not is_real(value):
        raise ParameterError("bounds", f"{shown(value)} is not a number, 'cell' or 'none'")
    if isinstance(value, str):
        text = value.strip().lower()
        if text in ("none", "unbounded"):
            return None
        if text == CELL:
            return CELL
        try:
            value = parse_number(text)
        except ValueError:
            raise ParameterError("bounds", f"{shown(value)} is not a number (2pi, 6.2832), 'cell' or 'none'") from None
    half = to_float(value)
    if not math.isfinite(half) or not 0.0 < half <= MAX_BOUNDS:
        raise ParameterError("bounds", f"{half:g} is outside (0, {MAX_BOUNDS:g}]; use 'none' for the unbounded lattice")
    return half
