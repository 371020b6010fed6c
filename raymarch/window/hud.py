"""The window's overlay text: what the scene, camera and section plane are, how frames are
traced, the last message and the keys. Plain strings; :class:`~raymarch.gl.overlay.Overlay`
draws them."""

from __future__ import annotations

import math
from typing import Sequence

from ..gl.overlay import DIM_COLOR, MESSAGE_COLOR, TEXT_COLOR, FontAtlas
from ..model.camera import Camera
from ..model.curves import Curve
from ..model.planes import Plane, describe_curve, format_angle
from ..model.scene import Scene
from ..model.surfaces import PARAMETERS
from ..model.text import ascii_text, fit, wrap
from .scheduler import FrameStats
from .settings import describe_bounds, describe_plane, section_step

Color = tuple[float, ...]
#: Longest formula the window's title names.
TITLE_FORMULA = 60


def parameter_text(scene: Scene) -> str:
    """The surface's parameters as ``c = 0.3`` pairs (an infinite value as ``inf``)."""
    values = []
    for name in scene.family.parameters:
        value = getattr(scene, name)
        values.append(f"{name} = {value:.4g}" if math.isfinite(value) else f"{name} = inf")
    return ", ".join(values)


def window_title(scene: Scene) -> str:
    """The window's title: the surface and its parameters (``raymarch: triple-cos s = 1, r = 3.142,
    h = 2.5``), in ASCII; a formula is named (cut to TITLE_FORMULA characters)."""
    title = f"raymarch: {scene.surface}"
    if scene.formula is not None:
        title += f" {fit(ascii_text(scene.formula), TITLE_FORMULA)} = c"
    parameters = parameter_text(scene)
    return ascii_text(f"{title} {parameters}" if parameters else title)


def hint_lines(hint: str, alpha: float, message: str) -> list[tuple[str, Color]]:
    """What shows while the overlay is hidden: the start-up ``hint`` at opacity ``alpha`` (none at
    0) and the last ``message``."""
    lines: list[tuple[str, Color]] = []
    if hint and alpha > 0.0:
        lines.append((hint, (*DIM_COLOR[:3], DIM_COLOR[3] * alpha)))
    if message:
        lines.append((ascii_text(message), MESSAGE_COLOR))
    return lines


def status_lines(scene: Scene, camera: Camera, parameter: str | None, fly_mode: bool) -> list[str]:
    """Lines about ``scene`` (the current ``parameter`` in brackets), the bounds, the mode and the camera."""
    lines = [f"{scene.surface}: {scene.family.title}"]
    values = []
    for name in scene.family.parameters:
        value = getattr(scene, name)
        text = f"{name} = {value:.4g}" if math.isfinite(value) else f"{name} = inf"
        values.append(f"[{text}]" if name == parameter else f" {text} ")
    if parameter is None:
        lines.append("no parameters")
    else:
        lines.append("  ".join(values) + f"   in {PARAMETERS[parameter].describe_range()}")
    lines.append(f"bounds: {describe_bounds(scene)}   mode: {'fly' if fly_mode else 'orbit'}")
    eye = ", ".join(f"{x:.2f}" for x in camera.eye)
    lines.append(f"eye ({eye})  distance {camera.distance():.3g}  fov {camera.fov:g}")
    return lines


def section_lines(scene: Scene, plane: Plane | None, match: Curve | None) -> list[str]:
    """Lines about the section ``plane`` and the paper's curve ``match`` it shows (none while it is off)."""
    if plane is None:
        return []
    step = section_step(scene)
    lines = [f"section: {describe_plane(plane)}   (step {format_angle(step)})"]
    if match is not None:
        lines.append(f"section curve (black) = {describe_curve(match)} (gold)")
    elif plane.axis is None:
        lines.append("no matching squircle: the plane is oblique")
    elif scene.surface in ("schwarz", "triple-cos", "lame"):
        lines.append("no matching curve: the section is empty or a point here")
    else:
        lines.append(f"no matching curve for {scene.surface}")
    return lines


def frame_line(stats: FrameStats, refined: int | None = None) -> str:
    """How the frame on the screen was traced, and the frame rate; ``refined`` is the percentage
    of the full-resolution frame traced so far while it is being refined."""
    fps = 1e3 / stats.frame_ms if stats.frame_ms > 0 else 0.0
    shown = f"{stats.kind} {stats.size[0]}x{stats.size[1]}" if stats.kind else "-"
    if refined is not None:
        shown += f", refining {refined}%"
    return f"trace {stats.trace_ms:.1f} ms ({shown})  frame {stats.frame_ms:.1f} ms ({fps:.0f} fps)"


def text_columns(width: int, atlas: FontAtlas, pixels: int) -> int:
    """How many characters of ``atlas`` fit across a window ``width`` pixels wide (at least 8)."""
    return max(int((width - 3 * pixels) / max(atlas.advance["M"], 1.0)), 8)


def overlay_lines(status: Sequence[str], stats: FrameStats, message: str, help_rows: Sequence[tuple[str, str]],
                  columns: int, refined: int | None = None) -> list[tuple[str, Color]]:
    """The overlay's (text, colour) lines: ``status``, the frame line, ``message`` if any, each
    cut to ``columns``; then the key help ``help_rows`` wrapped to ``columns``."""
    lines: list[tuple[str, Color]] = [(text, TEXT_COLOR) for text in status]
    lines.append((frame_line(stats, refined), TEXT_COLOR))
    if message:
        lines.append((message, MESSAGE_COLOR))
    lines = [(fit(ascii_text(text), columns), color) for text, color in lines]
    lines += [(text, DIM_COLOR) for text in wrap([f"{keys} {text}" for keys, text in help_rows], columns)]
    return lines
