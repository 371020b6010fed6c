"""What every figure shares: its options, the GL context it draws on, the registry of figures by
number, the panel helpers (3D pictures, plane curves with tick labels), and drawing and writing one.

The figures themselves are in :mod:`.paper`; :mod:`.layout` lays the panels out.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ..gl.context import create_context
from ..gl.curves import CurveRenderer
from ..gl.glpass import GLResource
from ..gl.renderer import MAX_SSAA, Renderer
from ..gl.sections import SectionRenderer
from ..io.png import write_png
from ..model.camera import Camera
from ..model.curves import MAX_CURVES, Curve, Style, View2D
from ..model.errors import ParameterError, UsageError
from ..model.planes import Plane, SectionStyle
from ..model.scene import Scene
from ..model.surfaces import PARAMETERS
from ..model.tracing import Tracing
from ..version import __version__
from .layout import Label, Panel, Placement, Sheet, layout, rasterize
from .vector import CurveArt


# -- options and results ------------------------------------------------------------------------
@dataclass(frozen=True)
class FigureOptions:
    """What may change about a figure. ``None`` keeps the figure's own choice."""

    panel_size: int | None = None
    ssaa: int = 2
    #: The reach of the 3D panels' ambient occlusion (None: the scene's own, a quarter period).
    ao_radius: float | None = None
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
    #: Print options, which every figure takes: the figure's title and caption rows (the caption
    #: stays in the PNG's text either way), the body text in points (None: sized from the panels)
    #: and the resolution in dots per inch (None: the layout's own 96, one pixel per 1/96 inch).
    title: bool = True
    caption: bool = True
    font_size: float | None = None
    dpi: float | None = None

    @property
    def resolution(self) -> float:
        """Dots per inch: ``dpi``, else :data:`BASE_DPI`."""
        return float(self.dpi) if self.dpi is not None else BASE_DPI

    @property
    def scale(self) -> float:
        """Pixels per layout pixel (1/96 inch): ``dpi`` / 96."""
        return self.resolution / BASE_DPI

    @property
    def text_px(self) -> float | None:
        """The body text's height in pixels: ``font_size`` points at ``dpi`` (PT * D / 72), or None."""
        return None if self.font_size is None else float(self.font_size) * self.resolution / 72.0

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
        if self.ao_radius is not None:
            args += ["--ao-radius", format_number(self.ao_radius)]
        args += [] if self.title else ["--no-title"]
        args += [] if self.caption else ["--no-caption"]
        if self.font_size is not None:
            args += ["--font-size", format_number(self.font_size)]
        if self.dpi is not None:
            args += ["--dpi", format_number(self.dpi)]
        return args


#: The resolution of a figure's layout: its pixels (panel sizes, gaps, widths) are 1/96 inch,
#: as on a screen; ``--dpi D`` draws the same figure, the same size on paper, with D/96 times as
#: many pixels a side.
BASE_DPI = 96.0
#: The ranges of the print options, and the most pixels a panel may have a side at any dpi.
FONT_SIZES = (4.0, 72.0)
DPIS = (24.0, 1200.0)
MAX_PANEL_PIXELS = 4096


@dataclass(frozen=True)
class Sides:
    """The colours of a surface's two sides in every figure: ``positive`` on the side f > c,
    ``negative`` on f < c (sRGB), their light tints for the fills of sections, and their names for
    the captions."""

    positive: tuple[float, float, float]
    negative: tuple[float, float, float]
    fill_positive: tuple[float, float, float]
    fill_negative: tuple[float, float, float]
    positive_name: str
    negative_name: str

    def scene(self, scene: Scene) -> Scene:
        """``scene`` with these side colours."""
        return scene.replace(color_positive=self.positive, color_negative=self.negative)

    def words(self) -> str:
        """The convention as the captions say it: ``orange where f > c, blue where f < c``."""
        return f"{self.positive_name} where f > c, {self.negative_name} where f < c"


#: The one colour convention of the figures: the side f > c is orange and f < c blue in every 3D
#: panel and every section (raymarch's own defaults, :class:`~raymarch.model.scene.Scene` and
#: :class:`~raymarch.model.planes.SectionStyle`).
SIDES = Sides(Scene().color_positive, Scene().color_negative, SectionStyle().fill_positive,
              SectionStyle().fill_negative, "orange", "blue")


def format_number(value: float) -> str:
    """``value`` as the command line writes it: ``inf``, ``2``, ``0.5``."""
    if math.isinf(value):
        return "inf"
    return repr(float(value)) if value != int(value) else str(int(value))


def plane_argument(plane: Plane) -> str:
    """The ``--plane`` argument that gives ``plane``: ``z=1.5`` or ``NX,NY,NZ@D``."""
    if plane.axis is not None and plane.normal["xyz".index(plane.axis)] > 0:
        return f"{plane.axis}={format_number(plane.origin['xyz'.index(plane.axis)])}"
    n = plane.normal
    return f"{n[0]:.6g},{n[1]:.6g},{n[2]:.6g}@{plane.offset:.6g}"


@dataclass
class FigureResult:
    """A drawn figure: its picture, caption, where its panels are, and the command that makes it."""

    number: int
    title: str
    caption: str
    image: np.ndarray
    placements: list[Placement]
    command: str
    seconds: float = 0.0
    #: The laid-out figure (what the PNG, SVG and PDF draw) and its resolution in dots per inch.
    sheet: Sheet | None = None
    dpi: float = 96.0


class FigureContext(GLResource):
    """One GL context and the renderers that draw on it, made on first use."""

    def __init__(self, backend: str = "auto", tracing: Tracing | None = None):
        self.ctx = create_context(backend)
        self.tracing = tracing or Tracing()
        self._renderer: Renderer | None = None
        self._curves: CurveRenderer | None = None
        self._sections: SectionRenderer | None = None

    @property
    def renderer(self) -> Renderer:
        """The 3D renderer (made on first use)."""
        self.check_alive()
        if self._renderer is None:
            self._renderer = Renderer(ctx=self.ctx, tracing=self.tracing)
        return self._renderer

    @property
    def curves(self) -> CurveRenderer:
        """The plane-curve renderer (made on first use)."""
        self.check_alive()
        if self._curves is None:
            self._curves = CurveRenderer(self.ctx)
        return self._curves

    @property
    def sections(self) -> SectionRenderer:
        """The cross-section renderer (made on first use)."""
        self.check_alive()
        if self._sections is None:
            self._sections = SectionRenderer(self.ctx)
        return self._sections

    @property
    def renderer_name(self) -> str:
        """The GL renderer's name, as the driver gives it."""
        self.check_alive()
        with self.ctx:
            return str(self.ctx.info["GL_RENDERER"])

    def _release(self) -> None:
        for part in (self._renderer, self._curves, self._sections):
            if part is not None:
                part.release()
        self._renderer = self._curves = self._sections = None
        self.ctx.release()

    def __enter__(self) -> "FigureContext":
        return self


#: What draws a figure's panels: (panels, columns, a note for the caption).
Build = Callable[[FigureContext, FigureOptions], tuple[list[Panel], int, str]]


@dataclass(frozen=True)
class Figure:
    """One figure of the paper: how to draw its panels, and which figure options it takes."""

    number: int
    title: str
    caption: str
    build: Build
    takes: frozenset[str] = frozenset()
    panel_size: int = 320
    #: Least width of the figure, in panel widths (a single column still gets room for words).
    min_width: float = 0.0


FIGURES: dict[int, Figure] = {}


#: Figures beyond the paper's ten go by a name, not a number.
NAMED_FIGURES = {11: "sham"}


def figure_name(number: int) -> str:
    """How the command line names figure ``number``: its number, or its name."""
    return NAMED_FIGURES.get(number, str(number))


class FigureSet(dict[int, Figure]):
    """Figures by number; :meth:`figure` is the decorator that adds one."""

    def figure(self, number: int, title: str, caption: str, takes: Sequence[str] = (), panel_size: int = 320,
               min_width: float = 0.0) -> Callable[[Build], Build]:
        """Register the decorated function as the panels of figure ``number``."""
        def register(build: Build) -> Build:
            self[number] = Figure(number, title, caption, build, frozenset(takes), panel_size, min_width)
            return build
        return register

    def known(self) -> str:
        """The numbers (then names) of the figures, as a list for messages: ``1, 2, 3, sham``."""
        numbered = [str(n) for n in sorted(self) if n not in NAMED_FIGURES]
        return ", ".join(numbered + [NAMED_FIGURES[n] for n in sorted(self) if n in NAMED_FIGURES])

    def get_figure(self, number: int | str) -> Figure:
        """Figure ``number`` (an int, or text such as ``"9"``); a UsageError names the known ones."""
        by_name = {name: n for n, name in NAMED_FIGURES.items()}
        text = str(number).strip().lower()
        try:
            n = by_name[text] if text in by_name else int(text)
        except ValueError:
            raise UsageError(f"unknown figure {number!s}; known figures: {self.known()}") from None
        # A named figure is reached by its name on the command line (its number is internal).
        if n not in self or (isinstance(number, str) and text not in by_name and n in NAMED_FIGURES):
            raise UsageError(f"unknown figure {number!s}; known figures: {self.known()}")
        return self[n]


# -- panel helpers ------------------------------------------------------------------------------
def panel_size(options: FigureOptions, default: int) -> int:
    """The panel side in pixels: the one the options ask for (else the figure's ``default``), in
    1/96-inch layout pixels, times the options' :attr:`~FigureOptions.scale`."""
    return max(1, round((options.panel_size or default) * options.scale))


def surface_panel(fc: FigureContext, scene: Scene, camera: Camera, size: int, options: FigureOptions,
                  title: str = "", subtitle: str = "") -> Panel:
    """A shaded 3D picture of ``scene``."""
    scene = SIDES.scene(scene)
    if options.ao_radius is not None:
        scene = scene.replace(ao_radius=options.ao_radius)
    image = fc.renderer.render(scene, camera, (size, size), "color", options.ssaa)
    return Panel(image, title, subtitle, info={"scene": scene, "camera": camera})


def multiple_label(value: float, unit: float, symbol: str) -> str:
    """``value`` as a multiple of ``unit`` named ``symbol``: ``2π``, ``−π/2``; else three digits."""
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


def _multiples(stride: int, low: float, high: float) -> range:
    """The multiples of ``stride`` in [low, high]: a few labels' worth, however wide the view
    (a loop over every tick in between would not end for a curve of size 1e300)."""
    return range(math.ceil(low / stride) * stride, math.floor(high / stride) * stride + 1, stride)


def tick_labels(view: View2D, size: tuple[int, int], step: float, name: Callable[[float], str],
                scale: float = 1.0) -> list[Label]:
    """Labels for the ticks every ``step`` along both axes (on the axes where they show), their
    offsets from the axes in layout pixels times ``scale``."""
    width, height = size
    a, b, c, d = (v * scale for v in (2.0, 3.0, 4.0, 16.0))
    x_min, x_max, y_min, y_max = view.bounds(size)
    # Ticks at least 0.16 of the width apart, counted in steps: a huge view has a huge stride.
    stride = max(1, math.ceil(0.16 * width * view.pixel_size(size) / step))
    column0, row0 = (float(v) for v in view.to_pixel(0.0, 0.0, size))
    row_axis = min(max(row0, a), height - d)
    column_axis = min(max(column0, d + a), width - a)
    labels: list[Label] = []
    margin = 0.06 * width
    for m in _multiples(stride, x_min / step, x_max / step):
        if m == 0:
            continue
        column = float(view.to_pixel(m * step, 0.0, size)[0])
        if margin <= column <= width - margin:  # below the axis and outwards of the tick, where
            # the curves (which cross the axes at the ticks) leave room
            labels.append(Label(name(m * step), column + b, row_axis + b, "lt") if m > 0 else
                          Label(name(m * step), column - b, row_axis + b, "rt"))
    for m in _multiples(stride, y_min / step, y_max / step):
        if m == 0:
            continue
        row = float(view.to_pixel(0.0, m * step, size)[1])
        if margin <= row <= height - margin:  # left of the axis, outwards of the tick
            labels.append(Label(name(m * step), column_axis - c, row - b, "rb") if m > 0 else
                          Label(name(m * step), column_axis - c, row + b, "rt"))
    if 0 <= column0 < width and 0 <= row0 < height:
        labels.append(Label("0", column0 - c, row0 + b, "rt"))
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
    """Plane ``curves`` in ``view``, with the axes' tick labels and (with ``legend``) their legend."""
    shape = (size, size)
    style = style or Style(grid_spacing=grid_step(view, shape, unit, 14.0 * options.scale),
                           line_width=max(1.5 * options.scale, size / 150.0))
    image = fc.curves.render(curves, view, shape, style, options.ssaa)
    labels = tick_labels(view, shape, unit, lambda v: multiple_label(v, unit, symbol), options.scale)
    entries = [(c.color, c.label) for c in curves] if legend else []
    return Panel(image, title, subtitle, entries, labels, info={"view": view, "curves": list(curves), "size": shape,
                                                               "vector": CurveArt(view, tuple(curves), style)})


def check_values(name: str, values: Sequence[float], parameter: Any) -> tuple[float, ...]:
    """``values`` of option ``name``, each checked by ``parameter``; at least one, at most MAX_CURVES."""
    if not values:
        raise ParameterError(name, "needs at least one value")
    if len(values) > MAX_CURVES:
        raise ParameterError(name, f"{len(values)} values; at most {MAX_CURVES}")
    return tuple(parameter.check(v) for v in values)


#: The sizes r a figure draws: its curves are |x|^p + |y|^p = r^p in float64, and p goes up to
#: 10 (and infinity), so r^p must neither overflow nor underflow.
FIGURE_R_RANGE = (1e-20, 1e20)


def r_option(options: FigureOptions, default: float = 1.0) -> float:
    """The size r the options give (checked, within :data:`FIGURE_R_RANGE`), else ``default``."""
    if options.r is None:
        return default
    r = PARAMETERS["r"].check(options.r)
    low, high = FIGURE_R_RANGE
    if not low <= r <= high:
        raise ParameterError("r", f"{r:g} is outside [{low:g}, {high:g}], the sizes a figure's curves are drawn at")
    return r


def extent_option(options: FigureOptions, default: float) -> float:
    """The ``--extent`` the options give (checked to lie in [0.05, 50]), else ``default``."""
    if options.extent is None:
        return default
    extent = float(options.extent)
    if not (math.isfinite(extent) and 0.05 <= extent <= 50.0):
        raise ParameterError("extent", f"{options.extent:g} is outside [0.05, 50]")
    return extent


# -- building and writing -----------------------------------------------------------------------
def check_options(spec: Figure, options: FigureOptions) -> None:
    """Refuse figure options that ``spec`` does not take, and sizes out of range."""
    extra = sorted(options.given() - spec.takes)
    if extra:
        flag = lambda name: "--no-squircle" if name == "squircle" else "--" + name.replace("_", "-")  # noqa: E731
        takes = ", ".join(flag(name) for name in sorted(spec.takes)) or "no figure options"
        bad = ", ".join(flag(name) for name in extra)
        raise UsageError(f"figure {spec.number} does not take {bad} (it takes {takes})")
    if options.panel_size is not None and not (16 <= int(options.panel_size) <= 2048):
        raise ParameterError("panel-size", f"{options.panel_size} is outside 16..2048 pixels")
    if not (isinstance(options.ssaa, int) and 1 <= options.ssaa <= MAX_SSAA):
        raise ParameterError("ssaa", f"{options.ssaa!r} is outside 1..{MAX_SSAA}")
    for name, value, (low, high), unit in (("font-size", options.font_size, FONT_SIZES, " points"),
                                           ("dpi", options.dpi, DPIS, " dots per inch")):
        if value is not None and not (math.isfinite(value) and low <= value <= high):
            raise ParameterError(name, f"{format_number(value)} is outside [{low:g}, {high:g}]{unit}")
    pixels = panel_size(options, spec.panel_size)
    if pixels > MAX_PANEL_PIXELS:
        raise ParameterError("dpi", f"panels of {options.panel_size or spec.panel_size} layout pixels at "
                                    f"{format_number(options.resolution)} dpi are {pixels} pixels a side; at most "
                                    f"{MAX_PANEL_PIXELS}")


def draw(fc: FigureContext, spec: Figure, options: FigureOptions | None = None) -> FigureResult:
    """Draw ``spec``: its picture, caption, and where its panels are."""
    options = options or FigureOptions()
    check_options(spec, options)
    started = time.perf_counter()
    panels, columns, note = spec.build(fc, options)
    caption = spec.caption + (f" ({note})" if note else "")
    width = max(p.image.shape[1] for p in panels)
    sheet = layout(panels, columns, spec.title if options.title else "", caption if options.caption else "",
                   min_width=int(spec.min_width * width), scale=options.scale, text_px=options.text_px)
    command = " ".join(["raymarch", "figure", figure_name(spec.number), *options.command_arguments()])
    return FigureResult(spec.number, spec.title, caption, rasterize(sheet), sheet.placements, command,
                        time.perf_counter() - started, sheet, options.resolution)


def write(result: FigureResult, path: Path, renderer_name: str = "", extra: dict[str, str] | None = None) -> Path:
    """Write a drawn figure as a PNG whose text says what it is and how to make it again (and
    the ``extra`` text chunks, such as the gallery's mark)."""
    text = {
        "raymarch:figure": str(result.number),
        "raymarch:command": result.command,
        "raymarch:caption": result.caption,
        "raymarch:version": __version__,
        "raymarch:render": json.dumps({"renderer": renderer_name, "seconds": round(result.seconds, 3)}),
        "Title": result.title,
        "Software": f"raymarch {__version__}",
        **(extra or {}),
    }
    return write_png(path, result.image, text, dpi=result.dpi)

