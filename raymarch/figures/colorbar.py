"""A colour bar for pictures coloured by a scalar (``render --color-by``): a strip appended to the
right of the picture or below it, as publication figures have it, with the colormap, ticks at the
range's two ends and a few round values between, and the quantity's name.

The bar's pixels are the colormap of :mod:`raymarch.model.color` sampled at their centres (the
shader's colormap, encoded to 8-bit sRGB as the picture is), so the bar reads the picture exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageDraw

from ..model.color import colormap
from ..model.errors import UsageError
from .layout import get_font

#: Where ``--colorbar`` puts the bar; ``auto`` is ``right`` with ``--color-by``, else ``none``.
COLORBAR_CHOICES = ("auto", "none", "right", "bottom")
PLACES = ("right", "bottom")

#: The quantity each ``--color-by`` names, as the bar's label says it.
QUANTITIES = {
    "x": "x",
    "y": "y",
    "z": "z",
    "mean-curvature": "mean curvature",
    "gaussian-curvature": "Gaussian curvature",
    "true-distance": "distance to the true surface",
}

PAPER = (255, 255, 255)
INK = (34, 34, 38)


def colorbar_place(option: str | None, color_by: str) -> str | None:
    """Where the bar goes ("right" or "bottom"), or None for no bar. ``option`` is ``--colorbar``
    (None: auto); a bar without ``--color-by`` is refused, as an option that would be ignored."""
    option = "auto" if option is None else option
    if option not in COLORBAR_CHOICES:
        raise UsageError(f"--colorbar: {option!r} is not one of {', '.join(COLORBAR_CHOICES)}")
    if option == "auto":
        return None if color_by == "side" else "right"
    if option == "none":
        return None
    if color_by == "side":
        raise UsageError(f"--colorbar {option}: the picture is coloured by side, not by a scalar; "
                         "give --color-by (x, y, z, mean-curvature, ...) or --colorbar none")
    return option


def nice_step(span: float, count: int = 4) -> float:
    """A round step (1, 2, 2.5 or 5 times a power of ten) near ``span / count``."""
    raw = span / max(count, 1)
    if not raw > 0.0 or not math.isfinite(raw):
        return 1.0
    power = 10.0 ** math.floor(math.log10(raw))
    return min((m * power for m in (1.0, 2.0, 2.5, 5.0, 10.0)), key=lambda s: abs(math.log(s / raw)))


def tick_label(value: float, step: float) -> str:
    """``value`` to three significant digits (a multiple of a round step needs no more), minus as −."""
    if abs(value) < 1e-9 * step:
        return "0"
    text = f"{value:.0f}" if 1e3 <= abs(value) < 1e5 else f"{value:.3g}"
    return text.replace("e-0", "e-").replace("e+0", "e").replace("e+", "e").replace("-", "−")


def ticks(low: float, high: float) -> list[tuple[float, str]]:
    """The range's ends and the round values between them that are not crowded by the ends."""
    step = nice_step(high - low)
    inner: list[float] = []
    k = math.ceil(low / step)
    while k * step < high and len(inner) < 20:
        value = k * step
        if min(value - low, high - value) > 0.5 * step:
            inner.append(value)
        k += 1
    return [(low, tick_label(low, step)), *[(v, tick_label(v, step)) for v in inner], (high, tick_label(high, step))]


@dataclass(frozen=True)
class Geometry:
    """Where the parts of the strip lie in the composed picture (pixel boxes x0, y0, x1, y1,
    exclusive ends): the bar, and the picture itself."""

    bar: tuple[int, int, int, int]
    picture: tuple[int, int, int, int]
    size: tuple[int, int]  # the composed picture's (width, height)
    place: str


def _font_pixels(width: int, height: int) -> int:
    return int(min(max(round(min(width, height) * 0.035), 9), 28))


def geometry(size: tuple[int, int], place: str, label: str, low: float, high: float) -> Geometry:
    """The layout of the picture of ``size`` with its bar at ``place``."""
    width, height = size
    font = get_font(_font_pixels(width, height))
    texts = [font.width(text) for _, text in ticks(low, high)]
    bar_width = max(6, round(font.size * 1.1))
    gap = max(4, font.size // 2)
    tick_len = max(3, font.size // 3)
    if place == "right":  # the label runs up beside the tick labels, as in plotting packages
        top = gap + font.size // 2
        bottom = height - gap - font.size // 2
        length = max(bottom - top, 1)
        strip = gap + bar_width + tick_len + 3 + math.ceil(max(texts)) + gap + font.line_height + gap
        x0 = width + gap
        return Geometry((x0, top, x0 + bar_width, top + length), (0, 0, width, height), (width + strip, height), place)
    length = max(round(width * 0.7), 1)
    x0 = (width - length) // 2
    y0 = height + gap + font.size // 2
    strip = gap + font.size // 2 + bar_width + tick_len + 2 + font.line_height + font.line_height + gap
    return Geometry((x0, y0, x0 + length, y0 + bar_width), (0, 0, width, height), (width, height + strip), place)


def bar_colors(name: str, count: int) -> np.ndarray:
    """(count, 3) uint8 sRGB: the colormap at the centres of ``count`` cells from t = 0 to t = 1."""
    t = (np.arange(count, dtype=np.float64) + 0.5) / count
    return np.round(colormap(name, t) * 255.0).astype(np.uint8)


def with_colorbar(picture: np.ndarray, place: str, name: str, low: float, high: float, label: str) -> np.ndarray:
    """``picture`` (H, W, 3 or 4 uint8) with the bar of colormap ``name`` from ``low`` to ``high``
    appended at ``place`` ("right" or "bottom"), labelled ``label``. An RGBA picture gets a
    transparent strip (the bar and its text opaque); an RGB one a white strip."""
    if place not in PLACES:
        raise ValueError(f"place {place!r} is not one of {', '.join(PLACES)}")
    height, width, channels = picture.shape
    g = geometry((width, height), place, label, low, high)
    font = get_font(_font_pixels(width, height))
    mode = "RGBA" if channels == 4 else "RGB"
    paper = (*PAPER, 0) if channels == 4 else PAPER
    ink = (*INK, 255) if channels == 4 else INK
    canvas = Image.new(mode, g.size, paper)
    canvas.paste(Image.fromarray(np.ascontiguousarray(picture), mode), (0, 0))
    x0, y0, x1, y1 = g.bar
    if place == "right":  # high at the top
        colors = bar_colors(name, y1 - y0)[::-1]
        strip = np.repeat(colors[:, None, :], x1 - x0, axis=1)
    else:
        colors = bar_colors(name, x1 - x0)
        strip = np.repeat(colors[None, :, :], y1 - y0, axis=0)
    if channels == 4:
        strip = np.concatenate([strip, np.full(strip.shape[:2] + (1,), 255, np.uint8)], axis=-1)
    canvas.paste(Image.fromarray(np.ascontiguousarray(strip), mode), (x0, y0))
    draw = ImageDraw.Draw(canvas)
    draw.rectangle((x0 - 1, y0 - 1, x1, y1), outline=ink)
    tick_len = max(3, font.size // 3)
    span = high - low
    marks = ticks(low, high)
    placed: list[tuple[float, float]] = []  # the extents along the bar of the labels drawn
    for index in [0, len(marks) - 1, *range(1, len(marks) - 1)]:  # the ends first: they always show
        value, text = marks[index]
        f = (value - low) / span if span else 0.0
        at = y0 + (1.0 - f) * (y1 - y0 - 1) if place == "right" else x0 + f * (x1 - x0 - 1)
        half = (font.size * 0.6 if place == "right" else font.width(text) / 2) + font.size * 0.3
        if any(at + half > a and at - half < b for a, b in placed):
            continue  # it would run into a label already there
        placed.append((at - half, at + half))
        if place == "right":
            draw.line((x1, at, x1 + tick_len, at), fill=ink)
            draw.text((x1 + tick_len + 3, at), font.text(text), font=font.font, fill=ink, anchor="lm")
        else:
            draw.line((at, y1, at, y1 + tick_len), fill=ink)
            draw.text((at, y1 + tick_len + 2), font.text(text), font=font.font, fill=ink, anchor="ma")
    if place == "right":
        text = font.text(label)
        box = Image.new(mode, (math.ceil(font.width(text)) + 2, font.line_height), paper)
        ImageDraw.Draw(box).text((1, font.line_height / 2), text, font=font.font, fill=ink, anchor="lm")
        box = box.rotate(90, expand=True)  # reads from the bottom up
        left = g.size[0] - (font.line_height + max(4, font.size // 2))
        canvas.paste(box, (left, round((y0 + y1) / 2 - box.height / 2)), box if channels == 4 else None)
    else:
        draw.text((width / 2, y1 + tick_len + 2 + font.line_height), font.text(label), font=font.font, fill=ink,
                  anchor="ma")
    return np.asarray(canvas)
