"""The paper's figures, made by this program: ``raymarch figure N`` and ``raymarch gallery FOLDER``.

Each figure is a function that draws its panels (3D panels through :class:`raymarch.Renderer`,
plane curves through :class:`raymarch.curves.CurveRenderer`, sections through
:class:`raymarch.sections.SectionRenderer`, all on one GL context) and lays them out with
:mod:`raymarch.layout`. MATH.md section 4 lists the paper's figures:

====  =========================================================================================
1, 4  Escher-like patterns on several cells of the sham Schwarz surface (raymarch's own
      {4,6} patterns, see docs/textures.md; ``--texture`` picks another or ``none``)
2, 3  the mucube's extended cell beside the sham Schwarz cell; several cells of both
5     Lamé curves: the upper (p in [2, inf)) and lower (p in [1, 2]) families
6     the oblique squircle at varying squareness s
7     the oblique squircle with overshoot h: it recedes, and is doubly periodic
8     3D counterparts: Lamé sphere -> octahedron, triple cos sphere -> sham octahedron
9     the triple cos surface with overshoot, one unit cell; h = 1 is the sham Schwarz surface
10    perpendicular cross sections of the sham Schwarz surface are oblique squircles
====  =========================================================================================
"""

from __future__ import annotations

import argparse
import html
import math
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ..figures.layout import Label, Panel, Placement, compose
from ..gl.context import BACKENDS, create_context
from ..gl.curves import CurveRenderer
from ..gl.renderer import MAX_SSAA, Renderer
from ..gl.sections import SectionRenderer
from ..model.camera import Camera
from ..model.curves import MAX_CURVES, OVERSHOOT_2D, Curve, Style, View2D, family_color, format_value
from ..model.errors import ParameterError
from ..model.planes import Plane, SectionStyle, describe_curve, format_angle, matching_curve, parse_angle
from ..model.scene import Scene
from ..model.surfaces import PARAMETERS
from ..model.tracing import Tracing

PI = math.pi
TAU = 2.0 * math.pi

# -- options and results ------------------------------------------------------------------------
@dataclass(frozen=True)
class FigureOptions:
    """What may change about a figure. ``None`` keeps the figure's own choice."""

    panel_size: int | None = None
    ssaa: int = 2
    extent: float | None = None
    p: tuple[float, ...] | None = None
    s: tuple[float, ...] | None = None
    h: tuple[float, ...] | None = None
    r: float | None = None
    z: tuple[float, ...] | None = None
    planes: tuple[Plane, ...] = ()
    squircle: bool = True
    #: Figures 1 and 4: the pattern on the surface (a built-in name or an image path; "none" for
    #: the plain two-coloured sides), its kind and mode. None keeps the figure's own.
    texture: str | None = None
    texture_kind: str | None = None
    texture_mode: str | None = None

    def given(self) -> set[str]:
        """Names of the figure-specific options that differ from their defaults."""
        names = {name for name in ("p", "s", "h", "r", "z", "extent", "texture", "texture_kind", "texture_mode")
                 if getattr(self, name) is not None}
        if self.planes:
            names.add("plane")
        if not self.squircle:
            names.add("squircle")
        return names

    def command_arguments(self) -> list[str]:
        """The command-line arguments that give these options (for the command stored in PNGs)."""
        args: list[str] = []
        listed = lambda values: ",".join(format_number(v) for v in values)  # noqa: E731
        for name in ("p", "s", "h"):
            if getattr(self, name) is not None:
                args += [f"--{name}", listed(getattr(self, name))]
        if self.r is not None:
            args += ["--r", format_number(self.r)]
        if self.z is not None:
            args += ["--z", listed(self.z)]
        for plane in self.planes:
            args += ["--plane", plane_argument(plane)]
        if self.extent is not None:
            args += ["--extent", format_number(self.extent)]
        for name in ("texture", "texture_kind", "texture_mode"):
            if getattr(self, name) is not None:
                args += ["--" + name.replace("_", "-"), str(getattr(self, name))]
        if not self.squircle:
            args.append("--no-squircle")
        if self.panel_size is not None:
            args += ["--panel-size", str(self.panel_size)]
        if self.ssaa != 2:
            args += ["--ssaa", str(self.ssaa)]
        return args


def format_number(value: float) -> str:
    if math.isinf(value):
        return "inf"
    return repr(float(value)) if value != int(value) else str(int(value))


def plane_argument(plane: Plane) -> str:
    if plane.axis is not None and plane.normal["xyz".index(plane.axis)] > 0:
        return f"{plane.axis}={format_number(plane.origin['xyz'.index(plane.axis)])}"
    n = plane.normal
    return f"{n[0]:.6g},{n[1]:.6g},{n[2]:.6g}@{plane.offset:.6g}"


@dataclass
class FigureResult:
    number: int
    title: str
    caption: str
    image: np.ndarray
    placements: list[Placement]
    command: str
    seconds: float = 0.0


class FigureContext:
    """One GL context and the renderers that draw on it, made on first use."""

    def __init__(self, backend: str = "auto", tracing: Tracing | None = None):
        self.ctx = create_context(backend)
        self.tracing = tracing or Tracing()
        self._renderer: Renderer | None = None
        self._curves: CurveRenderer | None = None
        self._sections: SectionRenderer | None = None

    @property
    def renderer(self) -> Renderer:
        if self._renderer is None:
            self._renderer = Renderer(ctx=self.ctx, tracing=self.tracing)
        return self._renderer

    @property
    def curves(self) -> CurveRenderer:
        if self._curves is None:
            self._curves = CurveRenderer(self.ctx)
        return self._curves

    @property
    def sections(self) -> SectionRenderer:
        if self._sections is None:
            self._sections = SectionRenderer(self.ctx)
        return self._sections

    @property
    def renderer_name(self) -> str:
        with self.ctx:
            return str(self.ctx.info["GL_RENDERER"])

    def release(self) -> None:
        for part in (self._renderer, self._curves, self._sections):
            if part is not None:
                part.release()
        self._renderer = self._curves = self._sections = None
        if self.ctx is not None:
            self.ctx.release()
            self.ctx = None  # type: ignore[assignment]

    def __enter__(self) -> "FigureContext":
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


@dataclass(frozen=True)
class Figure:
    number: int
    title: str
    caption: str
    build: Callable[[FigureContext, FigureOptions], tuple[list[Panel], int, str]]
    takes: frozenset[str] = frozenset()
    panel_size: int = 320
    #: Least width of the figure, in panel widths (a single column still gets room for words).
    min_width: float = 0.0


FIGURES: dict[int, Figure] = {}


def figure(number: int, title: str, caption: str, takes: Sequence[str] = (), panel_size: int = 320,
           min_width: float = 0.0):
    def register(build):
        FIGURES[number] = Figure(number, title, caption, build, frozenset(takes), panel_size, min_width)
        return build
    return register


# -- panel helpers ------------------------------------------------------------------------------
def panel_size(options: FigureOptions, default: int) -> int:
    return options.panel_size or default


def surface_panel(fc: FigureContext, scene: Scene, camera: Camera, size: int, options: FigureOptions,
                  title: str = "", subtitle: str = "") -> Panel:
    """A shaded 3D picture of ``scene``."""
    image = fc.renderer.render(scene, camera, (size, size), "color", options.ssaa)
    return Panel(image, title, subtitle, info={"scene": scene, "camera": camera})


def multiple_label(value: float, unit: float, symbol: str) -> str:
    m = value / unit
    for d in (1, 2, 4):
        n = m * d
        if abs(n - round(n)) < 1e-9:
            n = int(round(n))
            sign = "−" if n < 0 else ""
            n = abs(n)
            head = symbol if n == 1 else f"{n}{symbol}"
            return f"{sign}{head}" if d == 1 else f"{sign}{head}/{d}"
    return f"{value:.3g}".replace("-", "−")


def tick_labels(view: View2D, size: tuple[int, int], step: float, name: Callable[[float], str]) -> list[Label]:
    """Labels for the ticks every ``step`` along both axes (on the axes where they show)."""
    width, height = size
    x_min, x_max, y_min, y_max = view.bounds(size)
    pixels = step / view.pixel_size(size)
    stride = max(1, math.ceil(0.16 * width / max(pixels, 1e-9)))
    column0, row0 = (float(v) for v in view.to_pixel(0.0, 0.0, size))
    row_axis = min(max(row0, 2.0), height - 16.0)
    column_axis = min(max(column0, 18.0), width - 2.0)
    labels: list[Label] = []
    margin = 0.06 * width
    for m in range(math.ceil(x_min / step), math.floor(x_max / step) + 1):
        if m == 0 or m % stride:
            continue
        column = float(view.to_pixel(m * step, 0.0, size)[0])
        if margin <= column <= width - margin:  # below the axis and outwards of the tick, where
            # the curves (which cross the axes at the ticks) leave room
            labels.append(Label(name(m * step), column + 3, row_axis + 3, "lt") if m > 0 else
                          Label(name(m * step), column - 3, row_axis + 3, "rt"))
    for m in range(math.ceil(y_min / step), math.floor(y_max / step) + 1):
        if m == 0 or m % stride:
            continue
        row = float(view.to_pixel(0.0, m * step, size)[1])
        if margin <= row <= height - margin:  # left of the axis, outwards of the tick
            labels.append(Label(name(m * step), column_axis - 4, row - 3, "rb") if m > 0 else
                          Label(name(m * step), column_axis - 4, row + 3, "rt"))
    if 0 <= column0 < width and 0 <= row0 < height:
        labels.append(Label("0", column0 - 4, row0 + 3, "rt"))
    return labels


def grid_step(view: View2D, size: tuple[int, int], unit: float, least: float = 14.0) -> float:
    """Grid spacing: half the tick unit, or a larger multiple of it where that is too dense."""
    pixel = view.pixel_size(size)
    for factor in (0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0):
        if factor * unit / pixel >= least:
            return factor * unit
    return 0.0


def curve_panel(fc: FigureContext, curves: Sequence[Curve], view: View2D, size: int, options: FigureOptions,
                title: str = "", subtitle: str = "", unit: float = 1.0, symbol: str = "r",
                legend: bool = True, style: Style | None = None) -> Panel:
    shape = (size, size)
    style = style or Style(grid_spacing=grid_step(view, shape, unit), line_width=max(1.5, size / 150.0))
    image = fc.curves.render(curves, view, shape, style, options.ssaa)
    labels = tick_labels(view, shape, unit, lambda v: multiple_label(v, unit, symbol))
    entries = [(c.color, c.label) for c in curves] if legend else []
    return Panel(image, title, subtitle, entries, labels, info={"view": view, "curves": list(curves), "size": shape})


def check_values(name: str, values: Sequence[float], parameter) -> tuple[float, ...]:
    if not values:
        raise ParameterError(name, "needs at least one value")
    if len(values) > MAX_CURVES:
        raise ParameterError(name, f"{len(values)} values; at most {MAX_CURVES}")
    return tuple(parameter.check(v) for v in values)


def r_option(options: FigureOptions, default: float = 1.0) -> float:
    return PARAMETERS["r"].check(options.r) if options.r is not None else default


def extent_option(options: FigureOptions, default: float) -> float:
    if options.extent is None:
        return default
    extent = float(options.extent)
    if not (math.isfinite(extent) and 0.05 <= extent <= 50.0):
        raise ParameterError("extent", f"{options.extent:g} is outside [0.05, 50]")
    return extent


# -- figures 1 to 4: the sham Schwarz surface and the mucube ------------------------------------
def patterned(scene: Scene, options: FigureOptions, texture: str, **defaults: Any) -> Scene:
    """``scene`` wearing the figure's pattern, or the one the options ask for ('none': plain)."""
    name = options.texture if options.texture is not None else texture
    if name.lower() == "none":
        return scene.replace(texture=None)
    changes: dict[str, Any] = {"texture": name, **defaults}
    if options.texture is not None:  # someone else's pattern: not the figure's own colouring
        changes = {"texture": name}
    if options.texture_kind is not None:
        changes["texture_kind"] = options.texture_kind
    if options.texture_mode is not None:
        changes["texture_mode"] = options.texture_mode
    return scene.replace(**changes)


def pattern_words(scene: Scene) -> str:
    if scene.texture is None:
        return "plain two-colour sides"
    return f"pattern {scene.texture} ({scene.texture_mode}" + (f", {scene.colors} colours)" if scene.colors else ")")


PATTERN_NOTE = ("The paper maps Escher's patterns onto 48 Bézier patches; raymarch finds each hit point's "
                "place in its square of the {4,6} tiling from the surface's symmetry (docs/textures.md) and "
                "uses patterns of its own, not Escher's art. --texture picks another pattern or an image, "
                "--texture none draws the plain sides.")


@figure(1, "Figure 1: an Escher-like pattern on the sham Schwarz surface",
        "cos x + cos y + cos z = 0 on 2 × 2 × 2 period cells, [−2π, 2π]³, wearing the chiral pinwheel pattern: "
        "four creatures chase round the centre of every square, in three colour classes by the square's plane. "
        + PATTERN_NOTE, takes=("texture", "texture_kind", "texture_mode"), panel_size=560, min_width=1.2)
def figure_1(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    size = panel_size(options, 560)
    scene = patterned(Scene(bounds=TAU), options, "pinwheel", texture_mode="chiral", colors=3)
    panel = surface_panel(fc, scene, Camera(eye=(15.0, 11.0, 9.0), fov=50.0), size, options,
                          "2 × 2 × 2 cells of the sham Schwarz surface", pattern_words(scene))
    return [panel], 1, ""


#: The extended cell: the hub cube around the origin and its six arm cubes, up to |x_i| = 1.3 pi.
#: The arms end at 1.5 pi, but the sham Schwarz squares of the next cells reach in to 4 pi / 3,
#: and a clip box just inside faces of the next cells lets them shadow it.
EXTENDED = 1.3 * PI


@figure(2, "Figure 2: the extended mucube cell and the sham Schwarz surface",
        "The mucube {4,6|4} is the set of squares between two congruent jungle gyms of cubes of side π; "
        "it is traced from its exact signed distance. Left and centre: its extended cell (the hub around the "
        "origin with its six arms, which end at 1.5π, clipped at |xᵢ| = 1.3π) from two sides. Right: the sham Schwarz surface in "
        "the same box. Both share the lattice: the squares' corners (π/2, π/2, π/2) and centres (π, π/2, 0) "
        "lie on cos x + cos y + cos z = 0, and the orange side of each is the side of the origin.")
def figure_2(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    size = panel_size(options, 320)
    near = Camera(eye=(11.0, 8.5, 7.0), fov=42.0)
    other = Camera(eye=(12.5, -3.0, -6.5), fov=42.0)
    panels = [
        surface_panel(fc, Scene(surface="mucube", bounds=EXTENDED), near, size, options,
                      "mucube, extended cell", "24 squares, 6 at each vertex"),
        surface_panel(fc, Scene(surface="mucube", bounds=EXTENDED), other, size, options,
                      "mucube, another side", "the arms' open ends"),
        surface_panel(fc, Scene(bounds=EXTENDED), near, size, options,
                      "sham Schwarz surface", "the same box"),
    ]
    return panels, 3, ""


@figure(3, "Figure 3: extended mucube cells beside the sham Schwarz surface",
        "Several cells of each, [−2π, 2π]³, from the same eye: the mucube (left) and the sham Schwarz surface "
        "(right) have the same topology (genus 3 per cell) and the same two sides.")
def figure_3(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    size = panel_size(options, 360)
    camera = Camera(eye=(16.0, 12.0, 10.0), fov=45.0)
    panels = [
        surface_panel(fc, Scene(surface="mucube", bounds=TAU), camera, size, options,
                      "mucube {4,6|4}", "2 × 2 × 2 cells"),
        surface_panel(fc, Scene(bounds=TAU), camera, size, options,
                      "sham Schwarz surface", "2 × 2 × 2 cells"),
    ]
    return panels, 2, ""


@figure(4, "Figure 4: patterns on the triply periodic sham Schwarz surface",
        "Left: the {4,6} tiling (each square's edges and mirrors as geodesics) on 2 × 2 × 2 cells, seen from "
        "another side. Right: the (2,4,6) triangles inside the unbounded lattice, from a hub looking into its "
        "arms (fog marks the distance). " + PATTERN_NOTE,
        takes=("texture", "texture_kind", "texture_mode"), panel_size=400)
def figure_4(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    size = panel_size(options, 400)
    outside = patterned(Scene(bounds=TAU), options, "tiling46", texture_mode="kaleidoscope")
    inside = patterned(Scene(bounds=None, fog=0.025), options, "triangles246", texture_mode="chiral")
    panels = [
        surface_panel(fc, outside, Camera(eye=(13.0, -14.0, 11.0), fov=48.0), size, options,
                      "outside: 2 × 2 × 2 cells", pattern_words(outside)),
        surface_panel(fc, inside, Camera(eye=(1.2, 0.4, -0.3), target=(-8.0, 5.0, 3.0), fov=80.0),
                      size, options, "inside the unbounded lattice", pattern_words(inside)),
    ]
    return panels, 2, ""


# -- figures 5 to 7: plane curves ---------------------------------------------------------------
@figure(5, "Figure 5: two squircular families within the Lamé curve |x|^p + |y|^p = r^p",
        "Top: the Lamé upper squircle, p in [2, ∞), from the circle of radius r (p = 2) to the square of side 2r "
        "(p → ∞). Bottom: the lower squircle, p in [1, 2], from the tilted square of side r√2 (p = 1) to the "
        "circle. Lines have a constant width of a few pixels: each pixel's distance to the curve is estimated "
        "as f/|∇f|.", takes=("p", "r", "extent"), panel_size=360, min_width=2.0)
def figure_5(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    size = panel_size(options, 360)
    r = r_option(options)
    view = View2D.square(extent_option(options, 1.25) * r)
    if options.p is None:
        upper, lower = (2.0, 2.5, 3.0, 4.0, 6.0, 10.0, math.inf), (1.0, 1.25, 1.5, 1.75, 2.0)
    else:
        values = check_values("p", options.p, PARAMETERS["p"])
        upper = tuple(v for v in values if v >= 2.0)
        lower = tuple(v for v in values if v <= 2.0)
    panels = []
    if upper:
        curves = [Curve.lame(p, r, color=family_color(i)) for i, p in enumerate(upper)]
        panels.append(curve_panel(fc, curves, view, size, options, "Lamé upper squircle", "p ∈ [2, ∞)"))
    if lower:
        curves = [Curve.lame(p, r, color=family_color(i)) for i, p in enumerate(lower)]
        panels.append(curve_panel(fc, curves, view, size, options, "Lamé lower squircle", "p ∈ [1, 2]"))
    return panels, 1, f"r = {format_value(r)}"


@figure(6, "Figure 6: the oblique squircle cos(sπx/r) + cos(sπy/r) = 1 + cos(sπ) at varying squareness",
        "As s → 0 the curve tends to the circle of radius r (s = 0 draws that limit); at s = 1 it is the tilted "
        "square of side r√2. As in the paper the curve is drawn in −r ≤ x, y ≤ r; outside that square its "
        "doubly periodic continuation is drawn faintly (widen the view with --extent).",
        takes=("s", "r", "extent"), panel_size=300)
def figure_6(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    size = panel_size(options, 300)
    r = r_option(options)
    values = check_values("s", options.s, PARAMETERS["s"]) if options.s is not None else (0.0, 0.25, 0.5, 0.75, 1.0)
    view = View2D.square(extent_option(options, 1.2) * r)
    curves = [Curve.oblique(s, r, clip=r, color=family_color(i), label=s_label(s)) for i, s in enumerate(values)]
    panels = [curve_panel(fc, curves, view, size, options, "all together", f"r = {format_value(r)}")]
    for curve in curves:
        panels.append(curve_panel(fc, [curve], view, size, options, curve.label, describe_s(curve.s), legend=False))
    return panels, 3, ""


def s_label(s: float) -> str:
    return "s = 0 (limit)" if s == 0.0 else f"s = {format_value(s)}"


def describe_s(s: float) -> str:
    if s == 0.0:
        return "the circle of radius r"
    if s == 1.0:
        return "the tilted square"
    return "between circle and square"


@figure(7, "Figure 7: the oblique squircle with overshoot, cos(πx/r) + cos(πy/r) = −h (s = 1)",
        "Overshoot shifts the phase of the doubly periodic curve: from the tilted squares of h = 0 it recedes "
        "into loops around the points (r, r) + 2rℤ², which shrink to those points at h = 2 and vanish. "
        "The period is 2r; --extent sets the panels' half-width in units of r.",
        takes=("h", "r", "extent"), panel_size=300)
def figure_7(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    size = panel_size(options, 300)
    r = r_option(options)
    values = check_values("h", options.h, OVERSHOOT_2D) if options.h is not None else (0.0, 0.5, 1.0, 1.5, 2.0)
    extent = extent_option(options, 2.0)
    view = View2D.square(extent * r)
    curves = [Curve.oblique(1.0, r, h, color=family_color(i), label=f"h = {format_value(h)}") for i, h in enumerate(values)]
    panels = [curve_panel(fc, curves, view, size, options, "all together", f"s = 1, r = {format_value(r)}")]
    for curve in curves:
        panels.append(curve_panel(fc, [curve], view, size, options, curve.label, describe_h(curve.h), legend=False))
    return panels, 3, f"panels span ±{format_value(extent)}r: {format_value(extent)} periods each way"


def describe_h(h: float) -> str:
    if h == 0.0:
        return "tilted squares |x| + |y| = r"
    if h == 2.0:
        return "only the points (r, r) + 2rℤ² are left"
    return "loops around (r, r) + 2rℤ²" if h > 1.0 else "receding"


# -- figures 8 and 9: 3D counterparts -------------------------------------------------------------
@figure(8, "Figure 8: 3D counterparts of the squircles",
        "Top: the Lamé surface |x|^p + |y|^p + |z|^p = r^p from the sphere (p = 2) to the octahedron (p = 1). "
        "Bottom: the triple cos surface cos(sπx/r) + cos(sπy/r) + cos(sπz/r) = 2 + cos(sπ) from the sphere "
        "(s → 0) to the sham octahedron (s = 1), whose faces are not flat; its vertices sit on the axes at "
        "distance r like the octahedron's.", takes=("p", "s", "r"), panel_size=240)
def figure_8(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    size = panel_size(options, 240)
    r = r_option(options)
    powers = check_values("p", options.p, PARAMETERS["p"]) if options.p is not None else (2.0, 1.6, 1.3, 1.0)
    squareness = check_values("s", options.s, PARAMETERS["s"]) if options.s is not None else (0.0, 0.4, 0.7, 1.0)
    camera = Camera(eye=(2.6 * r, 2.0 * r, 1.6 * r), fov=40.0)
    box = 1.0005 * r  # just the shape around the origin, not its periodic neighbours
    # No soft shadows: the clipped neighbours of the triple cos shapes would still cast them.
    top = [surface_panel(fc, Scene(surface="lame", p=p, r=r, bounds=box, shadows=False), camera, size, options,
                         f"Lamé p = {format_value(p)}", {2.0: "sphere", 1.0: "octahedron"}.get(p, ""))
           for p in powers]
    bottom = [surface_panel(fc, Scene(surface="triple-cos", s=s, r=r, h=0.0, bounds=box, shadows=False), camera, size, options,
                            f"triple cos s = {format_value(s)}", {0.0: "sphere (the limit)", 1.0: "sham octahedron"}.get(s, ""))
              for s in squareness]
    columns = max(len(top), len(bottom))
    blank = lambda: Panel(np.full((size, size, 3), 255, np.uint8))  # noqa: E731
    top += [blank() for _ in range(columns - len(top))]
    bottom += [blank() for _ in range(columns - len(bottom))]
    return top + bottom, columns, f"r = {format_value(r)}"


@figure(9, "Figure 9: the triple cos surface with overshoot, cos x + cos y + cos z = 1 − h (s = 1, r = π)",
        "One unit cell [−π, π]³ at increasing overshoot h. At h = 0 the surface is a sham octahedron around each "
        "lattice point; h = 1 is the sham Schwarz surface cos x + cos y + cos z = 0, whose two sides are "
        "congruent; towards h = 4 the surface shrinks to small blobs around the cell's corners and vanishes. "
        "Animated, with the animator: raymarch animate --surface triple-cos --param h --from 0 --to 3.5.",
        takes=("h",), panel_size=240)
def figure_9(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    size = panel_size(options, 240)
    values = check_values("h", options.h, PARAMETERS["h"]) if options.h is not None else (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5)
    camera = Camera(eye=(8.2, 6.4, 5.4), fov=45.0)
    notes = {0.0: "sham octahedra", 1.0: "the sham Schwarz surface", 4.0: "nothing left"}
    panels = [surface_panel(fc, Scene(surface="triple-cos", s=1.0, r=PI, h=h), camera, size, options,
                            f"h = {format_value(h)}", notes.get(h, ""))
              for h in values]
    return panels, min(4, len(panels)), ""


# -- figure 10: cross sections ------------------------------------------------------------------
DEFAULT_HEIGHTS = (PI, 2.0 * PI / 3.0, PI / 2.0, PI / 3.0, 0.0)


def section_subtitle(curve: Curve | None, plane: Plane) -> str:
    if plane.axis is None:
        return "oblique plane: no squircle in §1"
    if curve is None:
        return "empty section"
    return describe_curve(curve)


@figure(10, "Figure 10: perpendicular cross sections of the sham Schwarz surface are oblique squircles",
        "The plane z = z₀ cuts cos x + cos y + cos z = 0 in cos x + cos y = −cos z₀. Top: the cell cut by the "
        "plane, the section drawn on it. Bottom: the section seen face on (black), with the oblique squircle of "
        "the paper drawn over it (gold): for −cos z₀ in [0, 1], s = arccos(−cos z₀ − 1)/π and r = sπ (at "
        "z₀ = π the orifice, s = 1/2, r = π/2); for −cos z₀ < 0, s = 1, r = π and overshoot h = cos z₀. "
        "The plane's two sides are tinted like the surface's (orange f > 0, blue f < 0).",
        takes=("z", "plane", "extent", "squircle"), panel_size=260, min_width=2.5)
def figure_10(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    size = panel_size(options, 260)
    heights = options.z if options.z is not None else (() if options.planes else DEFAULT_HEIGHTS)
    if len(heights) + len(options.planes) > MAX_CURVES:
        raise ParameterError("z", f"{len(heights) + len(options.planes)} sections; at most {MAX_CURVES}")
    planes = [Plane.axis_aligned("z", z) for z in heights] + list(options.planes)
    if not planes:
        raise ParameterError("z", "needs at least one value")
    scene = Scene()
    camera = Camera(eye=(7.5, 5.5, 9.0), fov=45.0)
    style = SectionStyle(section_width=max(2.0, size / 75.0), match_width=max(1.0, size / 200.0))
    extent = extent_option(options, 1.05) * PI
    style = replace(style, grid_spacing=grid_step(View2D.square(extent), (size, size), PI / 2.0, 10.0) or PI / 2.0)
    top, bottom = [], []
    for plane in planes:
        match = matching_curve(scene, plane) if options.squircle else None
        view = View2D.square(extent)
        title = plane.describe() + (" (the orifice)" if plane.axis == "z" and abs(abs(plane.origin[2]) - PI) < 1e-12 else "")
        subtitle = section_subtitle(matching_curve(scene, plane), plane)
        cut = fc.sections.cut(scene, camera, plane, (size, size), match, style, options.ssaa, fc.tracing)
        top.append(Panel(cut, "cut at " + title, "", info={"scene": scene, "camera": camera, "plane": plane}))
        face = fc.sections.plane(scene, plane, view, (size, size), match, style, options.ssaa)
        labels = tick_labels(view, (size, size), PI / 2.0, format_angle)
        legend = [(style.section_color, "section")] + ([(style.match_color, "squircle")] if match is not None else [])
        bottom.append(Panel(face, "section " + plane.describe(), subtitle, legend, labels,
                            info={"view": view, "plane": plane, "match": match, "size": (size, size)}))
    return top + bottom, len(planes), ""


# -- building and writing -----------------------------------------------------------------------
def known() -> str:
    return ", ".join(str(n) for n in sorted(FIGURES))


def get_figure(number: int | str) -> Figure:
    from ..cli import options as cli

    try:
        n = int(str(number).strip())
    except ValueError:
        n = None  # type: ignore[assignment]
    if n not in FIGURES:
        raise cli.UsageError(f"unknown figure {number!s}; known figures: {known()}")
    return FIGURES[n]


def check_options(spec: Figure, options: FigureOptions) -> None:
    from ..cli import options as cli

    extra = sorted(options.given() - spec.takes)
    if extra:
        flag = lambda name: "--no-squircle" if name == "squircle" else "--" + name.replace("_", "-")  # noqa: E731
        takes = ", ".join(flag(name) for name in sorted(spec.takes)) or "no figure options"
        bad = ", ".join(flag(name) for name in extra)
        raise cli.UsageError(f"figure {spec.number} does not take {bad} (it takes {takes})")
    if options.panel_size is not None and not (16 <= int(options.panel_size) <= 2048):
        raise ParameterError("panel-size", f"{options.panel_size} is outside 16..2048 pixels")
    if not (isinstance(options.ssaa, int) and 1 <= options.ssaa <= MAX_SSAA):
        raise ParameterError("ssaa", f"{options.ssaa!r} is outside 1..{MAX_SSAA}")


def build(fc: FigureContext, number: int | str, options: FigureOptions | None = None) -> FigureResult:
    """Draw figure ``number``: its picture, caption, and where its panels are."""
    spec = get_figure(number)
    options = options or FigureOptions()
    check_options(spec, options)
    started = time.perf_counter()
    panels, columns, note = spec.build(fc, options)
    caption = spec.caption + (f" ({note})" if note else "")
    width = max(p.image.shape[1] for p in panels)
    image, placements = compose(panels, columns, spec.title, caption, min_width=int(spec.min_width * width))
    command = " ".join(["raymarch", "figure", str(spec.number), *options.command_arguments()])
    return FigureResult(spec.number, spec.title, caption, image, placements, command, time.perf_counter() - started)


def write(result: FigureResult, path: Path, renderer_name: str = "") -> Path:
    from ..io.output import write_png
    from ..version import __version__

    text = {
        "raymarch:figure": str(result.number),
        "raymarch:command": result.command,
        "raymarch:caption": result.caption,
        "raymarch:version": __version__,
        "raymarch:render": f'{{"renderer": "{renderer_name}", "seconds": {result.seconds:.3f}}}',
        "Title": result.title,
        "Software": f"raymarch {__version__}",
    }
    return write_png(path, result.image, text)


# -- the command line ---------------------------------------------------------------------------
def _list(kind: str) -> Callable[[str], tuple[float, ...]]:
    def parse(text: str) -> tuple[float, ...]:
        parts = [t for t in text.split(",") if t.strip()]
        if not parts:
            raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers")
        try:
            if kind == "angle":
                return tuple(parse_angle(t, "z") for t in parts)
            return tuple(float(t) for t in parts)
        except (ValueError, ParameterError):
            raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers") from None
    return parse


def _plane(text: str) -> Plane:
    try:
        return Plane.parse(text)
    except ParameterError as error:
        raise argparse.ArgumentTypeError(error.detail) from None


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--panel-size", type=int, metavar="PX", help="pixels per panel side (default: the figure's own)")
    parser.add_argument("--ssaa", type=int, default=2, metavar="N", help=f"N x N samples per pixel, 1..{MAX_SSAA} (default 2)")
    parser.add_argument("--backend", choices=list(BACKENDS), default="auto", help="headless GL: egl, osmesa, or auto")
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")


def register_command(subparsers: argparse._SubParsersAction) -> None:
    numbers = known()
    parser = subparsers.add_parser("figure", help="make one of the paper's figures",
                                   description=f"Make figure N of the paper ({numbers}) as a PNG laid out like it.")
    parser.add_argument("number", metavar="N", help=f"figure number: {numbers}")
    parser.add_argument("-o", "--output", metavar="PNG", help="output file (default figure_N.png)")
    group = parser.add_argument_group("figure options (each figure takes some)")
    group.add_argument("--p", type=_list("number"), metavar="LIST", help="Lamé powers, e.g. 1,1.5,2,inf (figures 5, 8)")
    group.add_argument("--s", type=_list("number"), metavar="LIST", help="squarenesses in [0, 1] (figures 6, 8)")
    group.add_argument("--h", type=_list("number"), metavar="LIST", help="overshoots: [0, 2] in figure 7, [0, 4] in figure 9")
    group.add_argument("--r", type=float, metavar="R", help="size r > 0 (figures 5 to 8, default 1)")
    group.add_argument("--z", type=_list("angle"), metavar="LIST", help="section heights z0, pi allowed: pi,2pi/3,0 (figure 10)")
    group.add_argument("--plane", type=_plane, action="append", default=[], metavar="SPEC",
                       help="extra section plane, AXIS=VALUE or NX,NY,NZ@D; repeatable (figure 10)")
    group.add_argument("--extent", type=float, metavar="E",
                       help="half-width of the 2D panels: E r in figures 5 to 7, E pi in figure 10")
    group.add_argument("--no-squircle", dest="squircle", action="store_false",
                       help="figure 10: do not draw the matching oblique squircle")
    parser.add_argument("--animate", action="store_true",
                        help="figure 9 only: its animated form, the overshoot sweep h = 0..4 through the animator "
                             "(-o takes .gif, .webp, .png, .mp4 or a folder; default figure_9.gif)")
    group.add_argument("--texture", metavar="NAME|PATH",
                       help="figures 1, 4: a built-in pattern (tiling46, triangles246, pinwheel), an image, or 'none'")
    group.add_argument("--texture-kind", choices=["tile", "disk"], help="figures 1, 4: how the image is read")
    group.add_argument("--texture-mode", choices=["kaleidoscope", "chiral"], help="figures 1, 4: mirrored or chiral")
    _common(parser)
    parser.set_defaults(run=cmd_figure)

    gallery = subparsers.add_parser("gallery", help="write every figure and an index.html",
                                    description="Write figure_N.png for every figure and an index.html that shows "
                                                "them with their captions and the commands that make them.")
    gallery.add_argument("folder", metavar="FOLDER", help="where to write (made if missing)")
    gallery.add_argument("--figures", type=_list("number"), metavar="LIST", help=f"only these figures (default all: {numbers})")
    _common(gallery)
    gallery.set_defaults(run=cmd_gallery)


def options_from(args: argparse.Namespace) -> FigureOptions:
    return FigureOptions(panel_size=getattr(args, "panel_size", None), ssaa=args.ssaa,
                         extent=getattr(args, "extent", None), p=getattr(args, "p", None), s=getattr(args, "s", None),
                         h=getattr(args, "h", None), r=getattr(args, "r", None), z=getattr(args, "z", None),
                         planes=tuple(getattr(args, "plane", []) or ()), squircle=getattr(args, "squircle", True),
                         texture=getattr(args, "texture", None), texture_kind=getattr(args, "texture_kind", None),
                         texture_mode=getattr(args, "texture_mode", None))


def cmd_figure(args: argparse.Namespace) -> int:
    from ..cli import options as cli
    from ..io.output import OutputError, check_writable

    spec = get_figure(args.number)
    if args.animate:
        if spec.number != 9:
            raise cli.UsageError(f"--animate: only figure 9 has an animated form (figure {spec.number} has none)")
        # The animator's default is exactly Figure 9's sweep: triple cos, s = 1, r = pi, h from 0 to 4.
        forwarded = ["animate", "-o", args.output or "figure_9.gif", "--backend", args.backend, "--ssaa", str(args.ssaa)]
        if args.panel_size:
            forwarded += ["--size", f"{args.panel_size}x{args.panel_size}"]
        from ..cli.main import main as run_cli
        return run_cli(forwarded + (["--quiet"] if args.quiet else []))
    options = options_from(args)
    check_options(spec, options)
    out = Path(args.output) if args.output else Path(f"figure_{spec.number}.png")
    if out.suffix.lower() != ".png":
        raise OutputError("-o", f"{out}: a figure is written as a .png file")
    check_writable(out)
    started = time.perf_counter()
    with FigureContext(args.backend) as fc:
        result = build(fc, spec.number, options)
        name = fc.renderer_name
    write(result, out, name)
    if not args.quiet:
        height, width = result.image.shape[:2]
        print(f"wrote {out.resolve()} (figure {spec.number}, {width}x{height}, "
              f"{time.perf_counter() - started:.2f} s on {name})")
    return 0


def cmd_gallery(args: argparse.Namespace) -> int:
    from ..io.output import OutputError, atomic_path

    numbers = [get_figure(format_number(n)).number for n in args.figures] if args.figures else sorted(FIGURES)
    folder = Path(args.folder)
    if folder.exists() and not folder.is_dir():
        raise OutputError("FOLDER", f"{folder} is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError("FOLDER", f"cannot make {folder} ({error.strerror or error})") from None
    options = options_from(args)
    for number in numbers:  # refuse bad options before drawing anything
        check_options(FIGURES[number], options)
    entries = []
    with FigureContext(args.backend) as fc:
        name = fc.renderer_name
        for number in numbers:
            result = build(fc, number, options)
            path = folder / f"figure_{number}.png"
            write(result, path, name)
            entries.append((result, path.name))
            if not args.quiet:
                print(f"wrote {path.resolve()} ({result.seconds:.2f} s)")
    index = folder / "index.html"
    with atomic_path(index) as temporary:
        temporary.write_text(gallery_html(entries, name), encoding="utf-8")
    if not args.quiet:
        print(f"wrote {index.resolve()} ({len(entries)} figures on {name})")
    return 0


def gallery_html(entries: Sequence[tuple[FigureResult, str]], renderer_name: str = "") -> str:
    from ..version import __version__

    items = []
    for result, filename in entries:
        height, width = result.image.shape[:2]
        items.append(
            f'<figure id="figure-{result.number}">\n'
            f'  <img src="{html.escape(filename)}" width="{width}" height="{height}" alt="{html.escape(result.title)}">\n'
            f'  <figcaption><strong>{html.escape(result.title)}</strong> {html.escape(result.caption)}\n'
            f'  <pre><code>{html.escape(result.command)}</code></pre>'
            f'<small>{result.seconds:.2f} s</small></figcaption>\n</figure>')
    contents = "\n".join(f'<li><a href="#figure-{r.number}">{html.escape(r.title)}</a></li>' for r, _ in entries)
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>raymarch: the figures of "A Sham Schwarz Surface Based on a Squircle"</title>
<style>
body {{ font-family: sans-serif; max-width: 1400px; margin: 2em auto; padding: 0 1em; color: #222; }}
figure {{ margin: 2.5em 0; }}
img {{ max-width: 100%; height: auto; border: 1px solid #ddd; }}
figcaption {{ max-width: 60em; line-height: 1.4; }}
pre {{ background: #f4f4f6; padding: 0.5em 0.8em; overflow-x: auto; }}
small {{ color: #777; }}
</style>
</head>
<body>
<h1>The figures of “A Sham Schwarz Surface Based on a Squircle”</h1>
<p>Made by raymarch {html.escape(__version__)} on {html.escape(renderer_name or "OpenGL")}: every surface is
sphere-traced from its implicit equation and every curve drawn from its equation in a fragment shader.
Each figure says the command that makes it again.</p>
<ul>
{contents}
</ul>
{chr(10).join(items)}
</body>
</html>
"""
