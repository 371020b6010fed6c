"""What ``export-mesh``'s design options ask for, checked and resolved before any work:
``--wall MM``, ``--wall-grade AXIS:A,B``, ``--thickness-grade AXIS:A,B`` and ``--density F``.

:func:`resolve` turns them into the scene to mesh (a level solved by ``--density`` with
``--solid``, a thickness solved with ``--density-sheet thickness``) and, for wall sheets and
graded sheets, the :class:`~raymarch.model.walls.Design` whose float64 field is meshed instead of
the scene's drawn field (:func:`raymarch.model.walls.design_field`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model.errors import ParameterError, UsageError
from ..model.polys import scene_poly
from ..model.scene import Scene
from ..model.trigpoly import TrigPoly
from ..model.values import is_real, parse_number, to_float
from ..model.walls import AXES, Design, solve_density

__all__ = ["DesignOptions", "Resolved", "parse_grade", "resolve"]

#: What ``--density-sheet`` solves for a sheet.
DENSITY_SHEETS = ("wall", "thickness")


@dataclass(frozen=True)
class DesignOptions:
    """The design options as given (None: not given); lengths in mm, thicknesses in f's units."""

    wall: float | None = None
    wall_grade: str | None = None
    thickness_grade: str | None = None
    density: float | None = None
    density_sheet: str = "wall"
    thickness_given: bool = False
    solid_given: bool = False

    @property
    def any(self) -> bool:
        """Whether any design option is given."""
        return any(v is not None for v in (self.wall, self.wall_grade, self.thickness_grade, self.density))


@dataclass(frozen=True)
class Resolved:
    """The scene to mesh, the design sheet (None: the scene's own drawn field), and what
    ``--density`` solved: (what, value in world units or f's, fraction reached), or None."""

    scene: Scene
    design: Design | None
    solved: tuple[str, float, float] | None = None
    target: float | None = None

    def summary(self, scale: float, unit: str) -> list[str]:
        """Lines for the summary."""
        lines = []
        if self.design is not None:
            what = ("perpendicular wall (|d| < w/2, d the distance to f = c to third order along the normal)"
                    if self.design.kind == "wall" else "level offset (|f - c| < T)")
            lines.append(f"design: {self.design.describe(scale, ' ' + unit if unit == 'mm' else ' units')}, "
                         f"a {what}")
        if self.solved is not None and self.target is not None:
            what, value, reached = self.solved
            shown = (f"wall {value * scale:.6g} {unit if unit == 'mm' else 'units'}" if what == "wall"
                     else f"thickness T = {value:.6g}" if what == "thickness" else f"level c = {value:.6g}")
            lines.append(f"--density {self.target:g}: solved {shown} (volume fraction {reached:.6f} of the box by "
                         f"a float64 quadrature, bisection)")
        return lines

    def json(self, scale: float, unit: str) -> dict[str, Any]:
        """The report's entries."""
        data: dict[str, Any] = {}
        length = "mm" if unit == "mm" else "units"
        if self.design is not None:
            k = scale if self.design.kind == "wall" else 1.0
            data["design"] = {"kind": self.design.kind, "low": self.design.low * k, "high": self.design.high * k,
                              "axis": None if self.design.axis is None else AXES[self.design.axis],
                              "unit": length if self.design.kind == "wall" else "level units"}
        if self.solved is not None:
            what, value, reached = self.solved
            data["density_target"] = {"target": self.target, "solved": what,
                                      "value": value * scale if what == "wall" else value,
                                      "unit": length if what == "wall" else "level units",
                                      "fraction": reached}
        return data


def parse_grade(option: str, text: str) -> tuple[int, float, float]:
    """``AXIS:A,B`` as (axis 0..2, A, B); a UsageError naming ``option``."""
    head, sep, tail = text.partition(":")
    parts = tail.split(",")
    if not sep or head.strip().lower() not in AXES or len(parts) != 2:
        raise UsageError(f"{option}: {text!r} is not AXIS:A,B (AXIS x, y or z; A at the box's low face, B at its high)")
    try:
        a, b = (parse_number(p) for p in parts)  # the numbers the other options read (pi, 2pi/3, ...)
    except ValueError:
        raise UsageError(f"{option}: {text!r}: A and B must be numbers") from None
    return AXES.index(head.strip().lower()), a, b


def _poly(scene: Scene, option: str) -> TrigPoly:
    poly = scene_poly(scene.surface, scene.formula, True, scene.blend)
    if poly is None:
        raise UsageError(f"{option}: sheets are made of trigonometric polynomials, not {scene.surface}")
    return poly


def _mm_range(option: str, value: float, scale: float, period: float) -> float:
    """A wall in mm in (0, half a period) as world units."""
    most = 0.5 * period * scale
    if not is_real(value) or not math.isfinite(to_float(value)) or not 0.0 < to_float(value) < most:
        raise UsageError(f"{option}: {value!r} is outside (0, {most:.6g}) mm (a wall thinner than half a period of "
                         f"{period * scale:.6g} mm)")
    return to_float(value) / scale


def _level_range(option: str, value: float, poly: TrigPoly) -> float:
    most = poly.lipschitz() * math.pi  # far past any level f reaches
    if not is_real(value) or not math.isfinite(to_float(value)) or not 0.0 < to_float(value) < most:
        raise UsageError(f"{option}: {value!r} is outside (0, {most:.6g}) (a level offset T of the sheet |f - c| < T)")
    return to_float(value)


def _exclusive(options: DesignOptions) -> None:
    given = [name for name, v in (("--wall", options.wall), ("--wall-grade", options.wall_grade),
                                  ("--thickness-grade", options.thickness_grade), ("--density", options.density))
             if v is not None]
    if len(given) > 1:
        raise UsageError(f"{given[1]}: it sets the sheet as {given[0]} does; give one of --wall, --wall-grade, "
                         "--thickness-grade, --density")
    if not given:
        return
    option = given[0]
    if options.thickness_given:
        raise UsageError(f"{option}: it sets the sheet itself; drop --thickness")
    if options.solid_given and option != "--density":
        raise UsageError(f"{option}: a wall or graded sheet is a sheet, not a solid; drop --solid")


def resolve(scene: Scene, options: DesignOptions, half: float | tuple[np.ndarray, np.ndarray],
            scale: float | None) -> Resolved:
    """The design the options ask for on ``scene`` in the box [−half, half]³, or ``half`` = (low,
    high) any box (``scale``: world units to mm, None without --cell-size); a grade runs from the
    box's low face to its high face along its axis. UsageErrors name the option and its range."""
    if not options.any:
        if options.density_sheet != "wall":
            raise UsageError("--density-sheet: it says what --density solves; give --density F too")
        return Resolved(scene, None)
    _exclusive(options)
    if isinstance(half, tuple):
        lo, hi = np.asarray(half[0], dtype=np.float64), np.asarray(half[1], dtype=np.float64)
    else:
        lo, hi = np.full(3, -half), np.full(3, half)

    def faces(axis: int | None) -> tuple[float, float]:
        """The low and high faces along ``axis`` (the x faces when uniform)."""
        k = 0 if axis is None else axis
        return float(lo[k]), float(hi[k])

    period = scene.period() or float(np.max(hi - lo))
    if options.wall is not None or options.wall_grade is not None:
        option = "--wall" if options.wall is not None else "--wall-grade"
        if scale is None:
            raise UsageError(f"{option}: the wall is in millimetres; give --cell-size MM too")
        poly = _poly(scene, option)
        if options.wall is not None:
            w = _mm_range("--wall", options.wall, scale, period)
            return Resolved(scene, Design("wall", w, w, None, *faces(None)))
        assert options.wall_grade is not None
        axis, a, b = parse_grade("--wall-grade", options.wall_grade)
        low, high = (_mm_range("--wall-grade", v, scale, period) for v in (a, b))
        del poly
        return Resolved(scene, Design("wall", low, high, axis, *faces(axis)))
    if options.thickness_grade is not None:
        poly = _poly(scene, "--thickness-grade")
        axis, a, b = parse_grade("--thickness-grade", options.thickness_grade)
        low, high = (_level_range("--thickness-grade", v, poly) for v in (a, b))
        return Resolved(scene, Design("thickness", low, high, axis, *faces(axis)))
    assert options.density is not None
    target = options.density
    if not is_real(target) or not math.isfinite(to_float(target)) or not 0.0 < to_float(target) < 1.0:
        raise UsageError(f"--density: {target!r} is outside (0, 1) (the fraction of the box's volume)")
    target = to_float(target)
    if options.density_sheet not in DENSITY_SHEETS:
        raise UsageError(f"--density-sheet: {options.density_sheet!r} is not one of {', '.join(DENSITY_SHEETS)}")
    poly = _poly(scene, "--density")
    if options.solid_given:
        if options.density_sheet != "wall":
            raise UsageError("--density-sheet: a solid's density is solved for its level; drop --density-sheet")
        c, reached = solve_density(poly, 0.0, target, "level", lo, hi, scene.solid)
        try:
            solved = scene.replace(c=c)
        except (ParameterError, ValueError) as error:
            raise UsageError(f"--density: the level c = {c:.6g} it needs is not one the scene takes ({error})") from None
        return Resolved(solved, None, ("level", c, reached), target)
    what = options.density_sheet
    value, reached = solve_density(poly, scene.c, target, what, lo, hi)
    if what == "thickness":
        try:
            solved = scene.replace(thickness=value)
        except (ParameterError, ValueError) as error:
            raise UsageError(f"--density: the thickness T = {value:.6g} it needs is not one the scene takes "
                             f"({error})") from None
        return Resolved(solved, None, ("thickness", value, reached), target)
    if not value < 0.5 * period:
        raise UsageError(f"--density: {target:g} needs a wall of {value:.4g} world units, past half a period; "
                         "give a smaller --density")
    return Resolved(scene, Design("wall", value, value, None, *faces(None)), ("wall", value, reached), target)
