"""The paper's ten figures, made by this program: ``raymarch figure N`` and ``raymarch gallery FOLDER``.

Each figure is a function that draws its panels (3D panels through :class:`raymarch.Renderer`,
plane curves through :class:`raymarch.gl.curves.CurveRenderer`, sections through
:class:`raymarch.gl.sections.SectionRenderer`, all on one GL context, see :mod:`.base`) which
:mod:`.layout` lays out. docs/math.md §4 lists the paper's figures:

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

import math
from dataclasses import replace
from typing import Any

import numpy as np

from ..model.camera import Camera
from ..model.color import colormap
from ..model.curves import MAX_CURVES, OVERSHOOT_2D, Curve, View2D, family_color, format_value
from ..model.errors import ParameterError
from ..model.minimal import sham_table
from ..model.planes import Plane, SectionStyle, describe_curve, format_angle, matching_curve
from ..model.polys import default_color_range
from ..model.scene import Scene
from ..model.surfaces import PARAMETERS
from .base import (
    SIDES,
    Figure,
    FigureContext,
    FigureOptions,
    FigureResult,
    FigureSet,
    check_values,
    curve_panel,
    draw,
    extent_option,
    grid_step,
    panel_size,
    r_option,
    surface_panel,
    tick_labels,
)
from .layout import Label, Panel
from .vector import SectionArt

PI = math.pi
TAU = 2.0 * math.pi

#: The ten figures, by number.
FIGURES = FigureSet()


def get_figure(number: int | str) -> Figure:
    """Figure ``number`` of the paper; a UsageError names the known ones."""
    return FIGURES.get_figure(number)


def build(fc: FigureContext, number: int | str, options: FigureOptions | None = None) -> FigureResult:
    """Draw figure ``number``: its picture, caption, and where its panels are."""
    return draw(fc, get_figure(number), options)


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
    """The panel subtitle that says what the surface wears."""
    if scene.texture is None:
        return "plain two-colour sides"
    return f"pattern {scene.texture} ({scene.texture_mode}" + (f", {scene.colors} colours)" if scene.colors else ")")


PATTERN_NOTE = ("The paper maps Escher's patterns onto 48 Bézier patches; raymarch finds each hit point's "
                "place in its square of the {4,6} tiling from the surface's symmetry (docs/textures.md) and "
                "uses patterns of its own, not Escher's art. --texture picks another pattern or an image, "
                "--texture none draws the plain sides.")


@FIGURES.figure(1, "Figure 1: an Escher-like pattern on the sham Schwarz surface",
        "cos x + cos y + cos z = 0 on 2 × 2 × 2 period cells, [−2π, 2π]³, wearing the chiral pinwheel pattern: "
        "four creatures chase round the centre of every square, in three colour classes by the square's plane. "
        + PATTERN_NOTE, takes=("texture", "texture_kind", "texture_mode"), panel_size=560, min_width=1.2)
def figure_1(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    """The panels of figure 1."""
    size = panel_size(options, 560)
    scene = patterned(Scene(bounds=TAU), options, "pinwheel", texture_mode="chiral", colors=3)
    panel = surface_panel(fc, scene, Camera(eye=(15.0, 11.0, 9.0), fov=50.0), size, options,
                          "2 × 2 × 2 cells of the sham Schwarz surface", pattern_words(scene))
    return [panel], 1, ""


#: The extended cell: the hub cube around the origin and its six arm cubes, up to |x_i| = 1.3 pi.
#: The arms end at 1.5 pi, but the sham Schwarz squares of the next cells reach in to 4 pi / 3,
#: and a clip box just inside faces of the next cells lets them shadow it.
EXTENDED = 1.3 * PI


@FIGURES.figure(2, "Figure 2: the extended mucube cell and the sham Schwarz surface",
        "The mucube {4,6|4} is the set of squares between two congruent jungle gyms of cubes of side π; "
        "it is traced from its exact signed distance. Left and centre: its extended cell (the hub around the "
        "origin with its six arms, which end at 1.5π, clipped at |xᵢ| = 1.3π) from two sides. Right: the sham Schwarz surface in "
        "the same box. Both share the lattice: the squares' corners (π/2, π/2, π/2) and centres (π, π/2, 0) "
        f"lie on cos x + cos y + cos z = 0. As in every figure the side f > 0 is {SIDES.positive_name} and f < 0 "
        f"{SIDES.negative_name}: the {SIDES.positive_name} side of each is the side of the origin, inside the hub, "
        f"so from outside the hub shows its {SIDES.negative_name} side.")
def figure_2(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    """The panels of figure 2."""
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


@FIGURES.figure(3, "Figure 3: extended mucube cells beside the sham Schwarz surface",
        "Several cells of each, [−2π, 2π]³, from the same eye: the mucube (left) and the sham Schwarz surface "
        "(right) have the same topology (genus 3 per cell) and the same two sides, coloured as in Figure 2: "
        f"{SIDES.positive_name} f > 0, the side of the origin, {SIDES.negative_name} f < 0. The box ends at ±2π "
        "inside the cubes of the f > 0 side around (±2π, 0, 0), (±2π, π, 0), ..., so from outside it is the "
        f"{SIDES.positive_name} side that shows, where Figure 2's box, ending at 1.3π, shows the hub from outside.")
def figure_3(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    """The panels of figure 3."""
    size = panel_size(options, 360)
    camera = Camera(eye=(16.0, 12.0, 10.0), fov=45.0)
    panels = [
        surface_panel(fc, Scene(surface="mucube", bounds=TAU), camera, size, options,
                      "mucube {4,6|4}", "2 × 2 × 2 cells"),
        surface_panel(fc, Scene(bounds=TAU), camera, size, options,
                      "sham Schwarz surface", "2 × 2 × 2 cells"),
    ]
    return panels, 2, ""


@FIGURES.figure(4, "Figure 4: patterns on the triply periodic sham Schwarz surface",
        "Left: the {4,6} tiling (each square's edges and mirrors as geodesics) on 2 × 2 × 2 cells, seen from "
        "another side. Right: the (2,4,6) triangles inside the unbounded lattice, from a hub looking into its "
        "arms (fog marks the distance). " + PATTERN_NOTE,
        takes=("texture", "texture_kind", "texture_mode"), panel_size=400)
def figure_4(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    """The panels of figure 4."""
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
@FIGURES.figure(5, "Figure 5: two squircular families within the Lamé curve |x|^p + |y|^p = r^p",
        "Top: the Lamé upper squircle, p in [2, ∞), from the circle of radius r (p = 2) to the square of side 2r "
        "(p → ∞). Bottom: the lower squircle, p in [1, 2], from the tilted square of side r√2 (p = 1) to the "
        "circle. Lines have a constant width of a few pixels: each pixel's distance to the curve is estimated "
        "as f/|∇f|.", takes=("p", "r", "extent"), panel_size=360, min_width=2.0)
def figure_5(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    """The panels of figure 5."""
    size = panel_size(options, 360)
    r = r_option(options)
    view = View2D.square(extent_option(options, 1.25) * r)
    upper: tuple[float, ...]
    lower: tuple[float, ...]
    if options.p is None:
        upper, lower = (2.0, 2.5, 3.0, 4.0, 6.0, 10.0, math.inf), (1.0, 1.25, 1.5, 1.75, 2.0)
    else:
        values = check_values("p", options.p, PARAMETERS["p"])
        upper = tuple(v for v in values if v >= 2.0)
        lower = tuple(v for v in values if v <= 2.0)
    panels = []
    if upper:
        curves = [Curve.lame(p, r, color=family_color(i)) for i, p in enumerate(upper)]
        panels.append(curve_panel(fc, curves, view, size, options, "Lamé upper squircle", "p ∈ [2, ∞)", unit=r))
    if lower:
        curves = [Curve.lame(p, r, color=family_color(i)) for i, p in enumerate(lower)]
        panels.append(curve_panel(fc, curves, view, size, options, "Lamé lower squircle", "p ∈ [1, 2]", unit=r))
    return panels, 1, f"r = {format_value(r)}"


@FIGURES.figure(6, "Figure 6: the oblique squircle cos(sπx/r) + cos(sπy/r) = 1 + cos(sπ) at varying squareness",
        "As s → 0 the curve tends to the circle of radius r (s = 0 draws that limit); at s = 1 it is the tilted "
        "square of side r√2. As in the paper the curve is drawn in −r ≤ x, y ≤ r; outside that square its "
        "doubly periodic continuation is drawn faintly (widen the view with --extent).",
        takes=("s", "r", "extent"), panel_size=300)
def figure_6(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    """The panels of figure 6."""
    size = panel_size(options, 300)
    r = r_option(options)
    values = check_values("s", options.s, PARAMETERS["s"]) if options.s is not None else (0.0, 0.25, 0.5, 0.75, 1.0)
    view = View2D.square(extent_option(options, 1.2) * r)
    curves = [Curve.oblique(s, r, clip=r, color=family_color(i), label=s_label(s)) for i, s in enumerate(values)]
    panels = [curve_panel(fc, curves, view, size, options, "all together", f"r = {format_value(r)}", unit=r)]
    for curve in curves:
        panels.append(curve_panel(fc, [curve], view, size, options, curve.label, describe_s(curve.s), legend=False, unit=r))
    return panels, 3, ""


def s_label(s: float) -> str:
    """The legend label of squareness ``s``."""
    return "s = 0 (limit)" if s == 0.0 else f"s = {format_value(s)}"


def describe_s(s: float) -> str:
    """What the oblique squircle of squareness ``s`` is."""
    if s == 0.0:
        return "the circle of radius r"
    if s == 1.0:
        return "the tilted square"
    return "between circle and square"


@FIGURES.figure(7, "Figure 7: the oblique squircle with overshoot, cos(πx/r) + cos(πy/r) = −h (s = 1)",
        "Overshoot shifts the phase of the doubly periodic curve: from the tilted squares of h = 0 it recedes "
        "into loops around the points (r, r) + 2rℤ², which shrink to those points at h = 2 and vanish. "
        "The period is 2r; --extent sets the panels' half-width in units of r.",
        takes=("h", "r", "extent"), panel_size=300)
def figure_7(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    """The panels of figure 7."""
    size = panel_size(options, 300)
    r = r_option(options)
    values = check_values("h", options.h, OVERSHOOT_2D) if options.h is not None else (0.0, 0.5, 1.0, 1.5, 2.0)
    extent = extent_option(options, 2.0)
    view = View2D.square(extent * r)
    curves = [Curve.oblique(1.0, r, h, color=family_color(i), label=f"h = {format_value(h)}") for i, h in enumerate(values)]
    panels = [curve_panel(fc, curves, view, size, options, "all together", f"s = 1, r = {format_value(r)}", unit=r)]
    for curve in curves:
        panels.append(curve_panel(fc, [curve], view, size, options, curve.label, describe_h(curve.h), legend=False, unit=r))
    return panels, 3, f"panels span ±{format_value(extent)}r: {format_value(extent)} periods each way"


def describe_h(h: float) -> str:
    """What the oblique squircle with overshoot ``h`` is."""
    if h == 0.0:
        return "tilted squares |x| + |y| = r"
    if h == 2.0:
        return "only the points (r, r) + 2rℤ² are left"
    return "loops around (r, r) + 2rℤ²" if h > 1.0 else "receding"


# -- figures 8 and 9: 3D counterparts -------------------------------------------------------------
@FIGURES.figure(8, "Figure 8: 3D counterparts of the squircles",
        "Top: the Lamé surface |x|^p + |y|^p + |z|^p = r^p from the sphere (p = 2) to the octahedron (p = 1). "
        "Bottom: the triple cos surface cos(sπx/r) + cos(sπy/r) + cos(sπz/r) = 2 + cos(sπ) from the sphere "
        "(s → 0) to the sham octahedron (s = 1), whose faces are not flat; its vertices sit on the axes at "
        "distance r like the octahedron's.", takes=("p", "s", "r"), panel_size=240)
def figure_8(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    """The panels of figure 8."""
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


@FIGURES.figure(9, "Figure 9: the triple cos surface with overshoot, cos x + cos y + cos z = 1 − h (s = 1, r = π)",
        "One unit cell [−π, π]³ at increasing overshoot h. At h = 0 the surface is a sham octahedron around each "
        "lattice point; h = 1 is the sham Schwarz surface cos x + cos y + cos z = 0, whose two sides are "
        "congruent; towards h = 4 the surface shrinks to small blobs around the cell's corners and vanishes. "
        "Animated: raymarch figure 9 --animate, the frames of raymarch animate with no options, which is "
        "raymarch animate --surface triple-cos --param h --from 0 --to 3 (76 frames, h = 1 at frame 25; at h = 4 "
        "nothing is left to draw).",
        takes=("h",), panel_size=240)
def figure_9(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    """The panels of figure 9."""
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
    """The subtitle of a section panel: the squircle that matches the section, if any."""
    if plane.axis is None:
        return "oblique plane: no squircle in §1"
    if curve is None:
        return "empty section"
    return describe_curve(curve)


@FIGURES.figure(10, "Figure 10: perpendicular cross sections of the sham Schwarz surface are oblique squircles",
        "The plane z = z₀ cuts cos x + cos y + cos z = 0 in cos x + cos y = −cos z₀. Top: the cell cut by the "
        "plane, the section drawn on it. Bottom: the section seen face on (black), with the oblique squircle of "
        "the paper drawn over it (gold): for −cos z₀ in [0, 1], s = arccos(−cos z₀ − 1)/π and r = sπ (at "
        "z₀ = π the orifice, s = 1/2, r = π/2); for −cos z₀ < 0, s = 1, r = π and overshoot h = cos z₀. "
        f"The plane's two sides are tinted like the surface's ({SIDES.positive_name} f > 0, {SIDES.negative_name} f < 0).",
        takes=("z", "plane", "extent", "squircle"), panel_size=260, min_width=2.5)
def figure_10(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    """The panels of figure 10."""
    size = panel_size(options, 260)
    heights = options.z if options.z is not None else (() if options.planes else DEFAULT_HEIGHTS)
    if len(heights) + len(options.planes) > MAX_CURVES:
        raise ParameterError("z", f"{len(heights) + len(options.planes)} sections; at most {MAX_CURVES}")
    planes = [Plane.axis_aligned("z", z) for z in heights] + list(options.planes)
    if not planes:
        raise ParameterError("z", "needs at least one value")
    scene = SIDES.scene(Scene(ao_radius=options.ao_radius))
    camera = Camera(eye=(7.5, 5.5, 9.0), fov=45.0)
    style = SectionStyle(section_width=max(2.0 * options.scale, size / 75.0),
                         match_width=max(1.0 * options.scale, size / 200.0),
                         fill_positive=SIDES.fill_positive, fill_negative=SIDES.fill_negative)
    extent = extent_option(options, 1.05) * PI
    least = 10.0 * options.scale
    style = replace(style, grid_spacing=grid_step(View2D.square(extent), (size, size), PI / 2.0, least) or PI / 2.0)
    top, bottom = [], []
    for plane in planes:
        match = matching_curve(scene, plane) if options.squircle else None
        view = View2D.square(extent)
        title = plane.describe() + (" (the orifice)" if plane.axis == "z" and abs(abs(plane.origin[2]) - PI) < 1e-12 else "")
        subtitle = section_subtitle(matching_curve(scene, plane), plane)
        cut = fc.sections.cut(scene, camera, plane, (size, size), match, style, options.ssaa, fc.tracing)
        top.append(Panel(cut, "cut at " + title, "", info={"scene": scene, "camera": camera, "plane": plane}))
        face = fc.sections.plane(scene, plane, view, (size, size), match, style, options.ssaa)
        labels = tick_labels(view, (size, size), PI / 2.0, format_angle, options.scale)
        legend = [(style.section_color, "section")] + ([(style.match_color, "squircle")] if match is not None else [])
        bottom.append(Panel(face, "section " + plane.describe(), subtitle, legend, labels,
                            info={"view": view, "plane": plane, "match": match, "size": (size, size),
                                  "scene": scene, "vector": SectionArt(scene, plane, view, match, style)}))
    return top + bottom, len(planes), ""


def colour_bar(size: int, low: float, high: float, what: str, name: str = "viridis") -> Panel:
    """A vertical bar of colormap ``name`` from ``low`` (bottom) to ``high`` (top), labelled at both ends and 0."""
    image = np.full((size, size, 3), 255, np.uint8)
    top, bottom, left, right = size // 10, size - size // 10, size // 3, size // 3 + size // 8
    t = np.linspace(1.0, 0.0, bottom - top)
    image[top:bottom, left:right] = np.round(colormap(name, t)[:, None, :] * 255.0).astype(np.uint8)
    row = lambda value: top + (high - value) / (high - low) * (bottom - top)  # noqa: E731
    labels = [Label(f"{value:+.2g}", right + 6, row(value), "lm") for value in (high, 0.0, low) if low <= value <= high]
    return Panel(image, what, labels=labels)


@FIGURES.figure(11, "Figure sham: the sham Schwarz surface beside the true Schwarz P surface",
        "Left: cos x + cos y + cos z = 0. Centre: the true Schwarz P minimal surface, a Fourier nodal form fitted "
        "to its Weierstrass–Enneper points. Right: the sham coloured by its signed distance to the true surface "
        "(docs/minimal.md), with the colour bar; `raymarch sham p` prints the table.", panel_size=240)
def figure_sham(fc: FigureContext, options: FigureOptions) -> tuple[list[Panel], int, str]:
    """The panels of the sham figure: sham, true, the distance colouring and its colour bar."""
    size = panel_size(options, 240)
    camera = Camera()
    coloured = Scene(color_by="true-distance")
    low, high = default_color_range(coloured)
    panels = [
        surface_panel(fc, Scene(), camera, size, options, "sham", "cos x + cos y + cos z = 0"),
        surface_panel(fc, Scene(surface="minimal-p"), camera, size, options, "true", "Schwarz P"),
        surface_panel(fc, coloured.replace(color_range=(low, high)), camera, size, options, "distance", "sham to true"),
        colour_bar(size, low, high, "signed distance"),
    ]
    table = sham_table("minimal-p")
    words = "; ".join(f"{quantity}: sham {sham}, true {true}" for quantity, sham, true in table.rows())
    return panels, 4, words
