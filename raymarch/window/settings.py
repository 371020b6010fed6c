"""What the window's keys do to a scene, without a window: parameter steps, the bounds and
surface cycles, and the section plane's orientations and steps.

Every function here is pure: a value (or scene) in, the next one out, kept within range.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..model.errors import ParameterError
from ..model.navigation import unit
from ..model.planes import AXES, Plane, format_angle
from ..model.scene import CELL, Scene
from ..model.surfaces import PARAMETERS, SURFACES, Parameter

# -- parameters ----------------------------------------------------------------------------------
#: Additive steps (coarse) for the bounded parameters; r is stepped by a factor.
STEPS = {"c": 0.1, "s": 0.05, "h": 0.1, "p": 0.25, "blend": 0.05}
R_FACTOR = 1.1
P_LADDER = (8.0, 16.0, 32.0, 64.0, math.inf)  # above 8 the Lame power doubles, then is the cube
FINE = 0.1  # shift steps a tenth as far
#: The parameter that is current when a surface is chosen.
FIRST_PARAMETER = {"schwarz": "c", "triple-cos": "h", "lame": "p"}


def _grid_step(value: float, step: float, direction: int) -> float:
    k = math.floor(value / step + 1e-9) + 1 if direction > 0 else math.ceil(value / step - 1e-9) - 1
    return round(k * step, 10)


def step_parameter(name: str, value: float, direction: int, fine: bool = False,
                   parameter: Parameter | None = None) -> float:
    """The next value of parameter ``name`` up (``direction`` > 0) or down from ``value``,
    kept inside the parameter's range (``parameter``'s, for a surface with a range of its own,
    such as the level c of a nodal surface)."""
    parameter = parameter or PARAMETERS[name]
    direction = 1 if direction > 0 else -1
    if name == "r":
        factor = R_FACTOR ** (FINE if fine else 1.0)
        new = value * factor ** direction
        return parameter.check(min(max(new, 1e-3), 1e6))
    if name == "p":
        low_end = P_LADDER[0]
        if value > low_end or (value == low_end and direction > 0):
            if direction > 0:
                new = next((x for x in P_LADDER if x > value), math.inf)
            else:
                new = next((x for x in reversed(P_LADDER) if x < value), low_end)
            return parameter.check(new)
    step = STEPS[name] * (FINE if fine else 1.0)
    new = _grid_step(value, step, direction)
    high = parameter.high if math.isfinite(parameter.high) else P_LADDER[0]
    return parameter.check(min(max(new, parameter.low), high))


def first_parameter(scene: Scene) -> str | None:
    """The parameter that is current when ``scene``'s surface is chosen (None if it has none)."""
    names = scene.family.parameters
    name = FIRST_PARAMETER.get(scene.surface)
    return name if name in names else (names[0] if names else None)


# -- bounds and surfaces -------------------------------------------------------------------------
def bounds_options(scene: Scene) -> list[tuple[Any, str]]:
    """The bounds that the bounds key cycles through, with their labels."""
    period = scene.period()
    if period is None:
        return [(CELL, "whole surface"), (None, "unbounded")]
    return [(CELL, "one cell"), (period, "2x2x2 cells"), (1.5 * period, "3x3x3 cells"), (None, "unbounded")]


def describe_bounds(scene: Scene) -> str:
    """``scene``'s bounds for the overlay: the label of the cycle's entry, or the box's size."""
    if scene.box is not None:
        return "box " + ",".join(f"{x:g}" for x in scene.box)
    for value, label in bounds_options(scene):
        if _same_bounds(value, scene.bounds):
            return label
    return f"box B = {scene.bounds:g}"


def _same_bounds(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-9)
    return a == b


def next_bounds(scene: Scene, direction: int = 1) -> Any:
    """The bounds after (``direction`` > 0) or before ``scene``'s in the cycle; a box that is not
    in the cycle (one from the command line) starts it again."""
    options = [value for value, _ in bounds_options(scene)]
    index = None if scene.box is not None else next(
        (i for i, value in enumerate(options) if _same_bounds(value, scene.bounds)), None)
    if index is None:  # a box from the command line: start the cycle again
        return options[0]
    return options[(index + (1 if direction > 0 else -1)) % len(options)]


def next_surface(name: str, direction: int = 1) -> str:
    """The surface after (``direction`` > 0) or before ``name`` in SURFACES, wrapping around."""
    names = list(SURFACES)
    return names[(names.index(name) + (1 if direction > 0 else -1)) % len(names)]


def level_within(surface: str, c: float) -> float:
    """The level ``c`` kept if ``surface`` draws it, else that surface's standard level: the
    nodal surfaces' levels have ranges of their own."""
    try:
        return SURFACES[surface].level().check(c)
    except ParameterError:
        return 0.0


def feature_length(scene: Scene) -> float:
    """A length that suits the scene: its period, or the surface's size."""
    period = scene.period()
    return period if period is not None else 2.0 * scene.r


# -- the section plane ---------------------------------------------------------------------------
#: The section key cycles off -> these orientations -> off (and the plane the window started with,
#: if it is none of them). Each is (label, unit normal); "view" takes the normal from the camera
#: when it is chosen (pointing at the eye, so the half between the eye and the plane is cut away).
SECTION_ORIENTATIONS: tuple[tuple[str, tuple[float, float, float] | None], ...] = (
    ("z", (0.0, 0.0, 1.0)),
    ("x", (1.0, 0.0, 0.0)),
    ("y", (0.0, 1.0, 0.0)),
    ("(1,1,1)", (1.0 / math.sqrt(3.0),) * 3),
    ("view", None),
)
#: The move keys step the plane by this fraction of the scene's feature length (its period, or
#: 2r for a surface that does not repeat): pi/12 in a sham Schwarz cell.
SECTION_STEPS_PER_LENGTH = 24


def orientation_of(plane: Plane) -> str | None:
    """The label of the fixed orientation in SECTION_ORIENTATIONS that ``plane`` has, or None."""
    n = np.asarray(plane.normal)
    for label, normal in SECTION_ORIENTATIONS:
        if normal is not None and np.allclose(n, normal, atol=1e-12):
            return label
    return None


def section_step(scene: Scene, fine: bool = False) -> float:
    """How far one press of a move key moves the section plane along its normal."""
    return feature_length(scene) / SECTION_STEPS_PER_LENGTH * (FINE if fine else 1.0)


def section_limit(scene: Scene, normal: Any) -> float:
    """Largest |n . p| over the clip box (B * |n|_1 for the cube [-B, B]^3): past it the plane
    cuts nothing or everything. Unbounded scenes have no limit."""
    box = scene.clip_box()
    if box is None:
        return math.inf
    n = np.asarray(normal, dtype=np.float64)
    return float(np.sum(np.maximum(np.abs(box[0] * n), np.abs(box[1] * n))))


def step_section(scene: Scene, offset: float, normal: Any, direction: int, fine: bool = False) -> float:
    """The next offset n . p of the section plane, on the grid of :func:`section_step`, kept
    within :func:`section_limit`."""
    step = section_step(scene, fine)
    # Whole multiples of the step, not rounded to decimals: 6 steps of pi/12 are pi/2 to the last
    # bit, and the matching squircle of z = pi/2 is the one of the paper.
    k = math.floor(offset / step + 1e-9) + 1 if direction > 0 else math.ceil(offset / step - 1e-9) - 1
    new = k * step
    limit = section_limit(scene, normal)
    return float(min(max(new, -limit), limit))


def section_plane(normal: Any, offset: float) -> Plane:
    """The plane n . p = ``offset`` with unit normal ``normal`` (axis-aligned where n is an axis)."""
    n = unit(np.asarray(normal, dtype=np.float64))
    return Plane.through(n * offset, n)


def plane_spec(plane: Plane) -> str:
    """``plane`` written for ``--section`` (Plane.parse reads it back): :meth:`Plane.spec`."""
    return plane.spec()


def describe_plane(plane: Plane) -> str:
    """The plane for the overlay: 'z = pi/2', or its normal and offset."""
    if plane.axis is not None and plane.normal[AXES[plane.axis]] > 0:
        return plane.describe()
    n = plane.normal
    return f"n = ({n[0]:.3g}, {n[1]:.3g}, {n[2]:.3g}), n.p = {format_angle(plane.offset)}"
