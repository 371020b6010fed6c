"""Figures as vector files: the laid-out figure (:class:`~.layout.Sheet`) written as SVG, with
its analytic 2D panels as paths and its text as text.

A panel whose ``info["vector"]`` says what it shows is drawn from its equations: a
:class:`CurveArt` (the Lamé curves and oblique squircles of figures 5 to 7) or a
:class:`SectionArt` (figure 10's sections face on: the two sides' fills, the section and the
matching squircle). Their curves are traced in float64 by :mod:`raymarch.model.contours` and
written in the panel's own coordinates (world units, y up) under one transform to the page, so
each path point is a point of the curve to about 1e-12, not a pixel position. The other panels
(everything sphere-traced) are embedded as the PNG pictures they are. Titles, labels, legends and
the caption are SVG text in DejaVu Sans, placed where the PNG draws them; the page is as large in
points as the PNG at its dots per inch.
"""

from __future__ import annotations

import base64
import html
import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..io.png import encode_png
from ..model.contours import (
    Field2D,
    Polyline,
    contours,
    curve_field,
    isolated_points,
    positive_regions,
    section_field,
    simplify,
)
from ..model.curves import Curve, Style, View2D
from ..model.planes import Plane, SectionStyle
from ..model.scene import Scene
from .layout import Placement, Sheet, Stroke, Text

#: What SVG text asks for: the font the PNG is drawn with first.
FONT_FAMILY = "'DejaVu Sans', Verdana, Arial, sans-serif"
#: The namespace of the figure's metadata element.
NAMESPACE = "urn:raymarch:figure"


@dataclass(frozen=True)
class CurveArt:
    """A panel of plane curves: ``curves`` in ``view`` over ``style``'s background, grid and axes."""

    view: View2D
    curves: tuple[Curve, ...]
    style: Style


@dataclass(frozen=True)
class SectionArt:
    """A section face on: ``scene``'s field on ``plane`` in ``view``, its sides filled, the section
    and the ``match`` curve (if any) drawn as ``style`` says."""

    scene: Scene
    plane: Plane
    view: View2D
    match: Curve | None
    style: SectionStyle


def number(value: float) -> str:
    """A coordinate for SVG: 12 significant digits, no exponent for ordinary sizes."""
    text = f"{float(value):.12g}"
    return "0" if text == "-0" else text


def color(rgb: Sequence[float] | Sequence[int]) -> str:
    """``#rrggbb`` of an sRGB colour in [0, 1] (floats) or 0..255 (ints)."""
    values = [int(round(255 * min(max(float(c), 0.0), 1.0))) if isinstance(c, float) else int(c) for c in rgb[:3]]
    return "#" + "".join(f"{v:02x}" for v in values)


# -- the drawing: what the SVG and the PDF both draw -------------------------------------------------
Lines = list[tuple[np.ndarray, bool]]


@dataclass
class Shape:
    """Polylines ((n, 2) points, closed or not) in their group's units, stroked ``width`` wide
    and/or filled (nonzero rule); ``kind`` names what they are (curve, section, match, grid,
    axes, fill-positive, fill-negative, background), ``label`` which curve."""

    lines: Lines
    kind: str
    stroke: tuple[float, float, float] | None = None
    width: float = 0.0
    fill: tuple[float, float, float] | None = None
    opacity: float = 1.0
    round: bool = False
    label: str = ""


@dataclass
class Dots:
    """Filled discs of ``radius`` at ``points`` (n, 2): the curves that are only points."""

    points: np.ndarray
    radius: float
    fill: tuple[float, float, float]
    kind: str


@dataclass
class Group:
    """``children`` drawn through the transform (x, y) -> (a x + e, d y + f) and clipped to the
    rectangle ``clip`` (x, y, width, height, in the children's units)."""

    matrix: tuple[float, float, float, float]
    clip: tuple[float, float, float, float]
    children: list["Shape | Dots | Group"]


Element = Text | Stroke | Placement | Group


def _rect(x0: float, y0: float, x1: float, y1: float) -> Lines:
    return [(np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], dtype=np.float64), True)]


def _grid_and_axes(view: View2D, size: tuple[int, int], spacing: float, grid: Sequence[float], axis: Sequence[float],
                   axes: bool) -> list[Shape | Dots | Group]:
    """Grid lines every ``spacing`` (1 pixel wide) and the axes (1.2 pixels), in world units."""
    x0, x1, y0, y1 = view.bounds(size)
    pixel = view.pixel_size(size)
    out: list[Shape | Dots | Group] = []
    if spacing > 0 and (x1 - x0) / spacing < 4000:
        lines = [(np.array([(m * spacing, y0), (m * spacing, y1)]), False)
                 for m in range(math.ceil(x0 / spacing), math.floor(x1 / spacing) + 1)]
        lines += [(np.array([(x0, m * spacing), (x1, m * spacing)]), False)
                  for m in range(math.ceil(y0 / spacing), math.floor(y1 / spacing) + 1)]
        out.append(Shape(lines, "grid", tuple(grid), pixel))  # type: ignore[arg-type]
    if axes:
        lines = [(np.array([(x0, 0.0), (x1, 0.0)]), False), (np.array([(0.0, y0), (0.0, y1)]), False)]
        out.append(Shape(lines, "axes", tuple(axis), 1.2 * pixel))  # type: ignore[arg-type]
    return out


def _cells(size: tuple[int, int]) -> int:
    """Grid cells along a panel's side for tracing its curves: half a pixel each, 256 to 2048."""
    return int(min(max(2 * max(size), 256), 2048))


def _traced_bounds(view: View2D, size: tuple[int, int], margin: float) -> tuple[float, float, float, float]:
    x0, x1, y0, y1 = view.bounds(size)
    return (x0 - margin, x1 + margin, y0 - margin, y1 + margin)


#: How far a path may stray from the traced polyline between the points it keeps, in pixels of the
#: figure: a two-hundredth of a pixel, nothing at any zoom a figure is printed at.
TOLERANCE = 0.005


def _kept(lines: Sequence[Polyline], pixel: float) -> Lines:
    """The polylines with the points that a straight path between the others does not need left out."""
    return [(simplify(line.points, TOLERANCE * pixel, line.closed), line.closed) for line in lines]


def _traced(field: Field2D, bounds: tuple[float, float, float, float], size: tuple[int, int], pixel: float) -> Lines:
    return _kept(contours(field, bounds, _cells(size)), pixel)


def _curve_art(art: CurveArt, size: tuple[int, int]) -> list[Shape | Dots | Group]:
    """Background, grid, axes and curves of a curve panel, in world units."""
    view, style = art.view, art.style
    pixel = view.pixel_size(size)
    x0, x1, y0, y1 = view.bounds(size)
    bounds = _traced_bounds(view, size, (style.line_width + 2.0) * pixel)
    out: list[Shape | Dots | Group] = [Shape(_rect(x0, y0, x1, y1), "background", fill=style.background)]
    out += _grid_and_axes(view, size, style.grid_spacing, style.grid_color, style.axis_color, style.axes)
    for curve in art.curves:
        width = style.line_width * pixel
        lines = _traced(curve_field(curve), bounds, size, pixel)
        if curve.clip > 0.0:  # faint outside the clip square, full inside it
            c = curve.clip
            out.append(Shape(lines, "curve", curve.color, width, opacity=style.outside_alpha, round=True, label=curve.label))
            out.append(Group((1.0, 1.0, 0.0, 0.0), (-c, -c, 2 * c, 2 * c),
                             [Shape(lines, "curve", curve.color, width, round=True, label=curve.label)]))
        else:
            out.append(Shape(lines, "curve", curve.color, width, round=True, label=curve.label))
        dots = isolated_points(curve, bounds)
        if len(dots):
            out.append(Dots(dots, 0.5 * width, curve.color, "curve"))
    return out


def _section_art(art: SectionArt, size: tuple[int, int]) -> list[Shape | Dots | Group]:
    """Fills, grid, axes, section and matching curve of a section panel, in world units."""
    view, style = art.view, art.style
    pixel = view.pixel_size(size)
    bounds = _traced_bounds(view, size, (max(style.section_width, style.match_width) + 2.0) * pixel)
    field = section_field(art.scene, art.plane)
    traced = contours(field, bounds, _cells(size))
    lines = _kept(traced, pixel)
    out: list[Shape | Dots | Group] = [Shape(_rect(bounds[0], bounds[2], bounds[1], bounds[3]), "fill-negative",
                                             fill=style.fill_negative)]
    positive = [(simplify(loop, TOLERANCE * pixel, True), True) for loop in positive_regions(traced, field, bounds)]
    if positive:
        out.append(Shape(positive, "fill-positive", fill=style.fill_positive))
    out += _grid_and_axes(view, size, style.grid_spacing, style.grid_color, style.axis_color, style.axes)
    out.append(Shape(lines, "section", style.section_color, style.section_width * pixel, round=True))
    if art.match is not None:
        width = style.match_width * pixel
        out.append(Shape(_traced(curve_field(art.match), bounds, size, pixel), "match", style.match_color, width, round=True,
                         label=art.match.label))
        dots = isolated_points(art.match, bounds)
        if len(dots):
            out.append(Dots(dots, 0.5 * width, style.match_color, "match"))
    return out


def _art(placement: Placement, art: CurveArt | SectionArt) -> Group:
    """An analytic panel: a group in its world coordinates (y up), clipped to the panel."""
    size = (placement.width, placement.height)
    view = art.view
    a = 1.0 / view.pixel_size(size)
    e = placement.x + size[0] / 2.0 - a * view.center[0]
    f = placement.y + size[1] / 2.0 + a * view.center[1]
    x0, x1, y0, y1 = view.bounds(size)
    children = _curve_art(art, size) if isinstance(art, CurveArt) else _section_art(art, size)
    return Group((a, -a, e, f), (x0, y0, x1 - x0, y1 - y0), children)


def drawing(sheet: Sheet) -> list[Element]:
    """What a vector figure draws, in order, in the sheet's pixels: its text and legend swatches as
    laid out, each analytic panel (``info["vector"]``) as a :class:`Group` of shapes, every other
    panel as its picture (a :class:`~.layout.Placement`)."""
    out: list[Element] = []
    for item in sheet.items:
        art: Any = item.panel.info.get("vector") if isinstance(item, Placement) else None
        out.append(_art(item, art) if isinstance(item, Placement) and isinstance(art, (CurveArt, SectionArt)) else item)
    return out


def baseline(item: Text) -> float:
    """The y of ``item``'s baseline: where Pillow's anchor puts it."""
    font = item.font
    if item.anchor[1] == "s":
        return item.y
    text = font.text(item.text)
    try:
        return item.y + font.font.getbbox(text, anchor=item.anchor)[1] - font.font.getbbox(text, anchor=item.anchor[0] + "s")[1]
    except (ValueError, TypeError, AttributeError):  # a bitmap font knows no anchors: it draws from the top left
        return item.y + 0.8 * font.size


# -- SVG --------------------------------------------------------------------------------------------------
def path_data(lines: Lines) -> str:
    """SVG path data of polylines ((n, 2) points, closed or not)."""
    parts = []
    for points, closed in lines:
        if len(points) == 0:
            continue
        xy = [f"{number(x)} {number(y)}" for x, y in points]
        parts.append("M" + xy[0] + ("L" + "L".join(xy[1:]) if len(xy) > 1 else "") + ("Z" if closed else ""))
    return "".join(parts)


class _Svg:
    """Collects the SVG's elements and the clip paths they refer to."""

    def __init__(self) -> None:
        self.body: list[str] = []
        self.defs: list[str] = []

    def clip_rect(self, x: float, y: float, width: float, height: float) -> str:
        """The id of a new clip path, the rectangle (x, y, width, height) in its user's space."""
        name = f"clip{len(self.defs) + 1}"
        self.defs.append(f'<clipPath id="{name}"><rect x="{number(x)}" y="{number(y)}" width="{number(width)}" '
                         f'height="{number(height)}"/></clipPath>')
        return name

    def add(self, element: Element | Shape | Dots) -> None:
        """Append ``element``'s SVG."""
        if isinstance(element, Text):
            self.body.append(_svg_text(element))
        elif isinstance(element, Stroke):
            (x1, y1), (x2, y2) = element.start, element.end
            self.body.append(f'<line x1="{number(x1)}" y1="{number(y1)}" x2="{number(x2)}" y2="{number(y2)}" '
                             f'stroke="{color(element.fill)}" stroke-width="{element.width}"/>')
        elif isinstance(element, Placement):
            data = base64.b64encode(encode_png(np.ascontiguousarray(element.panel.image[..., :3]), {})).decode("ascii")
            self.body.append(f'<image x="{element.x}" y="{element.y}" width="{element.width}" height="{element.height}" '
                             f'preserveAspectRatio="none" xlink:href="data:image/png;base64,{data}"/>')
        elif isinstance(element, Group):
            a, d, e, f = element.matrix
            clip = self.clip_rect(*element.clip)
            transform = "" if element.matrix == (1.0, 1.0, 0.0, 0.0) else \
                f' transform="matrix({number(a)} 0 0 {number(d)} {number(e)} {number(f)})"'
            self.body.append(f'<g{transform} clip-path="url(#{clip})">')
            for child in element.children:
                self.add(child)
            self.body.append("</g>")
        elif isinstance(element, Dots):
            self.body += [f'<circle class="{element.kind}" cx="{number(x)}" cy="{number(y)}" r="{number(element.radius)}" '
                          f'fill="{color(element.fill)}"/>' for x, y in element.points]
        else:
            self.body.append(_svg_shape(element))


def _svg_shape(shape: Shape) -> str:
    paint = f' fill="{color(shape.fill)}" fill-rule="nonzero"' if shape.fill is not None else ' fill="none"'
    if shape.stroke is not None:
        paint += f' stroke="{color(shape.stroke)}" stroke-width="{number(shape.width)}"'
        paint += ' stroke-linejoin="round" stroke-linecap="round"' if shape.round else ""
        paint += f' stroke-opacity="{number(shape.opacity)}"' if shape.opacity < 1.0 else ""
    label = f' data-label="{html.escape(shape.label)}"' if shape.label else ""
    return f'<path class="{shape.kind}"{label} d="{path_data(shape.lines)}"{paint}/>'


def _svg_text(item: Text) -> str:
    anchor = {"l": "start", "m": "middle", "r": "end"}.get(item.anchor[0], "start")
    bold = ' font-weight="bold"' if item.font.bold else ""
    halo = ""
    if item.stroke_width and item.stroke_fill is not None:
        halo = (f' stroke="{color(item.stroke_fill)}" stroke-width="{number(2 * item.stroke_width)}" '
                'stroke-linejoin="round" paint-order="stroke"')
    return (f'<text x="{number(item.x)}" y="{number(baseline(item))}" font-size="{item.font.size}"{bold} '
            f'text-anchor="{anchor}" fill="{color(item.fill)}"{halo}>{html.escape(item.text, quote=False)}</text>')


def figure_svg(sheet: Sheet, dpi: float, title: str = "", caption: str = "", metadata: dict[str, str] | None = None) -> str:
    """The SVG of a laid-out figure drawn at ``dpi`` (which sets its size on paper), with its
    ``title`` and ``caption`` as the SVG's title and description and ``metadata`` as attributes of
    a ``raymarch:figure`` element."""
    svg = _Svg()
    svg.body.append(f'<rect width="{sheet.width}" height="{sheet.height}" fill="{color(sheet.background)}"/>')
    for element in drawing(sheet):
        svg.add(element)
    points = lambda pixels: number(round(pixels * 72.0 / dpi, 3))  # noqa: E731
    attributes = " ".join(f'{key}="{html.escape(value)}"' for key, value in (metadata or {}).items())
    return "\n".join([
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" version="1.1" '
        f'width="{points(sheet.width)}pt" height="{points(sheet.height)}pt" viewBox="0 0 {sheet.width} {sheet.height}" '
        f'font-family="{FONT_FAMILY}">',
        f'<metadata><raymarch:figure xmlns:raymarch="{NAMESPACE}" {attributes}/></metadata>',
        f"<title>{html.escape(title, quote=False)}</title>",
        f"<desc>{html.escape(caption, quote=False)}</desc>",
        "<defs>", *svg.defs, "</defs>",
        *svg.body,
        "</svg>",
        "",
    ])
