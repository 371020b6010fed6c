"""What is drawn: a surface, its parameters, how it is clipped, and its colours."""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass
from typing import Any, Union

import numpy as np

from ..model.surfaces import (
    PARAMETERS,
    SOLID_SURFACES,
    SURFACES,
    TEXTURED_SURFACES,
    TRUE_DISTANCE_SURFACES,
    ParameterError,
    Surface,
    get_surface,
)
from .camera import in_range_of_squares
from .color import COLORMAPS
from .declare import check_declared, declare, holds
from .nodal import COLOR_BY, CURVATURE_COLORS, NODAL_SHADER_ID, check_nodal, check_tiling, common_period
from .polys import scene_poly, true_poly
from .specs import CELL, MAX_TEXT, Boolean, Choice, Integer, Number, Optional, Text, Vector, color_spec
from .specs import Bounds as BoundsSpec
from .trigpoly import MAX_FORMULA_LENGTH, TrigPoly
from .values import is_real, parse_number, shown, to_float

Color = tuple[float, float, float]

TEXTURE_KINDS = ("tile", "disk")
TEXTURE_MODES = ("kaleidoscope", "chiral")

#: Longest texture path a scene takes.
MAX_TEXTURE_PATH = 4096

#: Widest --outline, in pixels.
MAX_OUTLINE = 32
#: Largest half-size of the clip box: far beyond any ray's reach (rays end at --far).
MAX_BOUNDS = 1e9
Bounds = Union[float, str, None]
Box = tuple[float, float, float, float, float, float]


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


def _parameter(name: str, **param: Any) -> Any:
    """The declaration of a surface parameter: its range is the surface's (``PARAMETERS``), and
    the stored command spells it when the scene's surface reads it."""
    parameter = PARAMETERS[name]
    return dict(help=f"{parameter.meaning}, in {parameter.describe_range()}", part="shape", metavar=name.upper(),
                spec=Number(-1e9, 1e9) if name == "c" else Number.of(parameter), sweep=True, store="own",
                owner_checks=True, spell=lambda scene: [f"--{name} {getattr(scene, name)!r}"]
                if name in scene.family.parameters else [], **param)


def _spell_bounds(scene: "Scene") -> list[str]:
    if scene.box is not None:
        return []  # the box replaces the cube (--box), which needs the default bounds
    return [f"--bounds {'none' if scene.bounds is None else scene.bounds}"]


def _spell_background(scene: "Scene") -> list[str]:
    """The sky's two colours and transparency, as the one ``--background`` that sets them."""
    vec = lambda v: ",".join(repr(float(x)) for x in v)  # noqa: E731
    if scene.transparent:
        return ["--background transparent"]
    if scene.sky_top == scene.sky_bottom and scene.sky_top != SKY_TOP:
        return [f"--background={vec(scene.sky_top)}"]
    if (scene.sky_top, scene.sky_bottom) != (SKY_TOP, SKY_BOTTOM):
        return [f"--background={vec(scene.sky_top)},{vec(scene.sky_bottom)}"]
    return []


SKY_TOP: Color = (0.16, 0.19, 0.26)
SKY_BOTTOM: Color = (0.62, 0.64, 0.68)
#: A scalar colouring is read (the colormap and its range) only where hits are coloured by a scalar.
_SCALAR_COLORED = (("color_by", "!=", "side"),)
_COLOR_BY = "a scalar colouring: --color-by NAME (or a --from-png picture drawn with one)"
_TEXTURED = (("texture", "!=", None),)
_TEXTURE = "a pattern: --texture NAME|PATH (or a --from-png picture drawn with one)"
_CAPPED = (("thickness", ">", 0.0), ("solid", "!=", None))
_COLOR_HELP = "#rrggbb or R,G,B in 0..1"


@dataclass(frozen=True)
class Region:
    """What of the level sets of f a scene draws: the surface f = c (``surface``), the sheet
    |f − c| < ``half_width`` (``sheet``), or the solid ``sign`` (f − c) > 0 (``solid``: +1 for
    f > c, −1 for f < c). The meshes, fields and colour ranges read it instead of the fields
    that choose it."""

    kind: str
    level: float
    half_width: float = 0.0
    sign: float = 1.0

    @property
    def levels(self) -> tuple[float, ...]:
        """The level sets that bound it."""
        if self.kind == "sheet":
            return (self.level - self.half_width, self.level + self.half_width)
        return (self.level,)

    def inside(self, offset: np.ndarray) -> np.ndarray:
        """A function positive inside, zero on the boundary, from ``offset`` = f − c: w − |f − c|
        for a sheet, sign (f − c) for a solid, f − c for the surface."""
        if self.kind == "sheet":
            return self.half_width - np.abs(offset)
        return self.sign * offset if self.kind == "solid" else offset


@dataclass(frozen=True)
class Scene:
    """A surface of the paper's family and how to show it.

    Every field is declared once here (:func:`raymarch.model.declare.declare`): its range, option,
    uniform and how it is stored come from the declaration. Parameters a surface does not read
    are kept (so switching surfaces keeps them) but ignored. Colours are sRGB in [0, 1].
    """

    surface: str = declare("schwarz", help="surface family (default schwarz; formula with --formula)",
                           spec=Choice(SURFACES), part="shape", store="always", owner_checks=True)
    formula: str | None = declare(None, help="draw f(x, y, z) = c for a formula of your own: numbers, pi, x, y, z, "
                                  "+ - *, / by a constant, ^ a whole power, sin, cos, parentheses (at most {max_terms} "
                                  "terms once expanded); implies --surface formula", metavar="EXPR",
                                  spec=Optional(Text(MAX_FORMULA_LENGTH)), part="shape", owner_checks=True)
    c: float = declare(0.0, **_parameter("c", uniform="u_level"))
    s: float = declare(1.0, **_parameter("s", uniform="u_squareness"))
    r: float = declare(math.pi, **_parameter("r", uniform="u_radius"))
    h: float = declare(1.0, **_parameter("h", uniform="u_overshoot"))
    p: float = declare(4.0, **_parameter("p"))
    #: minimal-*: 0 the sham, 1 the true minimal surface
    blend: float = declare(1.0, **_parameter("blend"))
    bounds: Bounds = declare(CELL, help="clip to [-B, B]^3; 'cell' (default) is one period cell, 'none' the unbounded "
                             "lattice", metavar="B|cell|none", kind="bounds", spec=BoundsSpec(), part="shape",
                             store="own", spell=_spell_bounds, check=lambda option, value: _check_bounds(value))
    #: any axis-aligned clip box (x0, y0, z0, x1, y1, z1) instead of the cube of ``bounds``
    box: Box | None = declare(None, help="clip to the axis-aligned box X0,Y0,Z0,X1,Y1,Z1 (x0 < x1, y0 < y1, z0 < z1, "
                              f"each within +-{MAX_BOUNDS:g}) instead of the cube of --bounds", metavar="X0,Y0,Z0,X1,Y1,Z1",
                              kind="box", spec=Optional(Vector(6, Number(-MAX_BOUNDS, MAX_BOUNDS), "six numbers "
                                                                "[x0, y0, z0, x1, y1, z1]")),
                              part="shape", check=lambda option, value: None if value is None else _check_box(value))
    #: sheet |f - c| < thickness (0: the bare surface)
    thickness: float = declare(0.0, help="a sheet: the solid between f = c - T and f = c + T, capped on the clip box",
                               metavar="T", spec=Number(0.0, 1e6), part="shape", uniform="u_thickness", sweep=True)
    #: "positive" (f > c) or "negative" (f < c): a solid with caps
    solid: str | None = declare(None, help="the solid f > c (positive) or f < c (negative), capped on the clip box",
                                spec=Optional(Choice(("positive", "negative"))), part="shape")
    fog: float = declare(0.0, help="fog density per unit distance (default 0)", spec=Number(0.0, math.inf), part="look",
                         uniform="u_fog", sweep=True, control=("slider", "light", 0.0, 0.5, 0.001, "fog density"))
    shadows: bool = declare(True, help="soft shadows from the key light (default on)", spec=Boolean(), part="look",
                            uniform="u_shadows", transform="bool")
    #: reach of ambient occlusion (None: a quarter period, or r)
    ao_radius: float | None = declare(None, help="ambient occlusion: geometry within R of a point darkens its fill "
                                      "light (default a quarter of the period, or r)", metavar="R",
                                      spec=Optional(Number(0.0, MAX_BOUNDS, low_open=True)), part="look")
    ground: bool = declare(False, help="a plane under the clip box that catches the key light's shadow, darkened where "
                           "the geometry comes close (bounded scenes only)", spec=Boolean(), part="look",
                           uniform="u_ground", transform="bool")
    outline: int = declare(0, help="dark silhouette and crease lines PX pixels wide (default 0: none)", metavar="PX",
                           spec=Integer(0, MAX_OUTLINE), part="look")
    #: towards the key light, world space; None: tied to the camera
    light: tuple[float, float, float] | None = declare(
        None, help="world-space direction towards the key light (default: tied to the camera, from above, behind and "
        "to the right of the eye)", metavar="X,Y,Z", kind="vector",
        spec=Optional(Vector(3, Number(), "three numbers [x, y, z], not all zero", nonzero=True)), part="look",
        check=lambda option, value: None if value is None else _check_light(value))
    color_positive: Color = declare((0.93, 0.55, 0.22), help="colour of the side where f > c (a sheet's face towards "
                                    f"f > c + T): {_COLOR_HELP}", metavar="COLOR", spec=color_spec(), part="look",
                                    uniform="u_color_positive", transform="linear", check=_check_color)
    color_negative: Color = declare((0.20, 0.52, 0.80), help="colour of the side where f < c (a sheet's face towards "
                                    f"f < c - T): {_COLOR_HELP}", metavar="COLOR", spec=color_spec(), part="look",
                                    uniform="u_color_negative", transform="linear", check=_check_color)
    #: the caps of solids and sheets on the clip box
    cap_color: Color = declare((0.86, 0.84, 0.78), help="colour of the caps where a sheet or solid meets the clip box: "
                               f"{_COLOR_HELP}", metavar="COLOR", spec=color_spec(), part="look", uniform="u_cap_color",
                               transform="linear", check=_check_color, read_when=_CAPPED,
                               does="colours the caps of a sheet or solid on the clip box",
                               needs="a sheet or solid: --thickness T or --solid positive|negative (or a --from-png "
                                     "picture drawn with one)")
    sky_top: Color = declare(SKY_TOP, help="a flat background colour; the sky's top and bottom colours (#rrggbb,#rrggbb "
                             "or R,G,B,R,G,B); or 'transparent' (a PNG with alpha where nothing is hit)",
                             flag="--background", metavar="COLOR|TOP,BOTTOM|transparent", kind="background",
                             spec=color_spec(), part="look", uniform="u_sky_top", transform="linear", check=_check_color,
                             store="own", spell=_spell_background)
    sky_bottom: Color = declare(SKY_BOTTOM, help="the sky's bottom colour (set with --background TOP,BOTTOM)",
                                spec=color_spec(), uniform="u_sky_bottom", transform="linear", check=_check_color)
    #: no background: alpha 0 where nothing is hit (set with --background transparent)
    transparent: bool = declare(False, help="alpha 0 where nothing is hit (set with --background transparent)",
                                spec=Boolean())
    #: side, mean-curvature, gaussian-curvature, x, y or z
    color_by: str = declare("side", help="colour hits by a scalar through the viridis colormap instead of by their side",
                            spec=Choice(COLOR_BY), part="look", uniform="u_color_by", transform="index")
    #: the scalar at the colormap's ends (None: found)
    color_range: tuple[float, float] | None = declare(
        None, help="the scalar's values at the colormap's ends (default: found from the picture)", metavar="LOW,HIGH",
        kind="pair", spec=Optional(Vector(2, Number(), "two numbers [low, high]")), part="look", owner_checks=True,
        read_when=_SCALAR_COLORED, does="is the scalar range of a colouring", needs=_COLOR_BY)
    colormap: str = declare("viridis", help="the colormap of --color-by: viridis (default) or magma, both perceptually "
                            "uniform, or gray", spec=Choice(COLORMAPS), part="look", uniform="u_colormap",
                            transform="index", read_when=_SCALAR_COLORED, does="is the colormap of a scalar colouring",
                            needs=_COLOR_BY)
    #: a built-in pattern's name or an image path
    texture: str | None = declare(None, help="a built-in pattern ({builtin_patterns}) or an image file (PNG, JPEG, ...; "
                                  "at most {max_image_side} px per side and {max_image_megapixels} megapixels); 'none' "
                                  "for plain sides", metavar="NAME|PATH", kind="texture",
                                  spec=Optional(Text(MAX_TEXT, path=True)), part="pattern",
                                  check=lambda option, value: _check_texture(value))
    #: tile: Klein picture of one square; disk: Poincare disk
    texture_kind: str = declare("tile", help="tile: the Klein picture of one square (default); disk: a Poincare-disk "
                                "picture", spec=Choice(TEXTURE_KINDS), part="pattern", uniform="u_texture_kind",
                                transform="index", store="always", read_when=_TEXTURED,
                                does="says how a pattern image is read", needs=_TEXTURE)
    #: chiral keeps handedness; kaleidoscope mirrors
    texture_mode: str = declare("chiral", help="chiral keeps the pattern's handedness (default); kaleidoscope mirrors it",
                                spec=Choice(TEXTURE_MODES), part="pattern", uniform="u_texture_mode", transform="index",
                                store="always", read_when=_TEXTURED, does="mirrors or keeps a pattern's handedness",
                                needs=_TEXTURE)
    #: colour classes for the squares (0: none)
    colors: int = declare(0, help="recolour the squares in N classes (3 follows each square's plane); 0 for none",
                          metavar="N", spec=Integer(0, 64), part="pattern", uniform="u_colors", transform="int",
                          read_when=_TEXTURED, does="recolours the squares of a pattern", needs=_TEXTURE)

    def __post_init__(self) -> None:
        get_surface(self.surface)
        for name, parameter in PARAMETERS.items():
            checked = self.family.level(self.formula) if name == "c" else parameter
            object.__setattr__(self, name, checked.check(getattr(self, name)))
        check_declared(self)
        check_nodal(self)
        if self.color_by == "true-distance" and not self.family.can("true-distance"):
            raise ParameterError("color-by", f"true-distance needs a sham with a known true surface "
                                             f"({', '.join(TRUE_DISTANCE_SURFACES)}), not {self.surface}")
        if self.color_by in CURVATURE_COLORS and not self.family.can("sheets"):
            raise ParameterError("color-by", f"curvatures are exact for {', '.join(SOLID_SURFACES)}, not {self.surface}")
        if self.capped and not self.family.can("sheets"):
            raise ParameterError("thickness" if self.thickness > 0.0 else "solid",
                                 f"sheets and solids are drawn for {', '.join(SOLID_SURFACES)}, not {self.surface}")
        if self.thickness > 0.0 and self.solid is not None:
            raise ParameterError("solid", "a sheet (--thickness) is already a solid; give one of --thickness and --solid")
        if self.surface == "formula" and self.bounds == CELL and self.box is None:
            _check_cell(self.period())
        if self.box is not None and self.bounds != CELL:
            raise ParameterError("box", "give one of --box and --bounds: the box replaces the cube")
        if self.ground and self.bounds is None:
            raise ParameterError("ground", "the ground lies under the clip box, and --bounds none has none")
        if self.texture is not None and not self.family.can("patterns"):
            raise ParameterError("texture", f"patterns follow the {{4,6}} tiling of {', '.join(TEXTURED_SURFACES)}, "
                                            f"not {self.surface}")
        if self.texture is not None:
            check_tiling(self)

    @property
    def capped(self) -> bool:
        """Whether a sheet or solid is drawn (and capped on the clip box), not the bare surface."""
        return holds(_CAPPED, self)

    @property
    def region(self) -> Region:
        """What of the level sets is drawn."""
        if self.thickness > 0.0:
            return Region("sheet", self.c, self.thickness)
        if self.solid is not None:
            return Region("solid", self.c, sign=-1.0 if self.solid == "negative" else 1.0)
        return Region("surface", self.c)

    def poly(self) -> TrigPoly | None:
        """The trigonometric polynomial f that this scene draws through the nodal engine, or None
        for the surfaces with fields of their own (the sham Schwarz surface goes through the
        engine when it is drawn as a sheet or a solid)."""
        return scene_poly(self.surface, self.formula, self._through_engine, self.blend)

    @property
    def _through_engine(self) -> bool:
        """Whether the sham Schwarz surface must go through the engine (its own field has no
        sheets, solids or distance to the true surface)."""
        return self.capped or self.color_by == "true-distance"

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

    def clip_box(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The clip box's low and high corners (float64): the ``box``, or the cube [-B, B]^3 of
        ``bounds``; None when the surface is traced unbounded."""
        if self.box is not None:
            return np.array(self.box[:3], dtype=np.float64), np.array(self.box[3:], dtype=np.float64)
        half = self.clip_half_size()
        return None if half is None else (np.full(3, -half), np.full(3, half))

    def clip_half_size(self) -> float | None:
        """Half-size B of the clip cube [-B, B]^3, or None when the surface is traced unbounded.
        A scene with a ``box`` has no half-size: everything that clips asks :meth:`clip_box`."""
        if self.box is not None:
            raise ValueError("a scene clipped to a --box has no half-size; use Scene.clip_box()")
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


def _check_texture(value: Any) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or not value or "\0" in value or len(value) > MAX_TEXTURE_PATH:
        raise ParameterError("texture", f"{shown(value)} is not a pattern name or an image path "
                                        f"(a non-empty string of at most {MAX_TEXTURE_PATH} characters)")
    return value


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


def _check_box(value: Any) -> Box:
    corners = _numbers(value)
    if corners is None or len(corners) != 6 or not all(math.isfinite(x) for x in corners):
        raise ParameterError("box", f"{shown(value)} is not six finite numbers X0,Y0,Z0,X1,Y1,Z1")
    if not all(abs(x) <= MAX_BOUNDS for x in corners):
        raise ParameterError("box", f"{shown(value)}: each corner coordinate must be within +-{MAX_BOUNDS:g}")
    if not all(corners[i] < corners[i + 3] for i in range(3)):
        raise ParameterError("box", f"{shown(value)} is empty: each low corner coordinate must be below its high one "
                                    "(x0 < x1, y0 < y1, z0 < z1)")
    return corners  # type: ignore[return-value]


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
