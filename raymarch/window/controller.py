"""What the window's mouse and keys do, without a window.

The camera math (orbit, pan, zoom, fly, look) is a set of pure functions from one
:class:`~raymarch.camera.Camera` to the next. :class:`Controller` holds the explorer's state
(scene, camera, mode, the current parameter, held keys) and takes input through methods with
the same arguments GLFW passes to its callbacks, so the window installs them as they are and
tests call them directly. Every change is a new frozen Scene or Camera: the renderer turns it
into uniforms, nothing is recompiled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import glfw
import numpy as np

from ..model.camera import Camera
from ..model.planes import AXES, Plane, describe_curve, format_angle, matching_curve
from ..model.scene import CELL, Scene
from ..model.surfaces import PARAMETERS, SURFACES, ParameterError

# -- camera math ---------------------------------------------------------------------------------
#: Closest the view direction may come to the up axis when orbiting or looking (radians).
POLE_MARGIN = math.radians(1.0)
MIN_DISTANCE = 1e-3


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def rotate(vector: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation of ``vector`` about the unit ``axis`` by ``angle`` radians."""
    k = _unit(np.asarray(axis, dtype=np.float64))
    v = np.asarray(vector, dtype=np.float64)
    cos, sin = math.cos(angle), math.sin(angle)
    return v * cos + np.cross(k, v) * sin + k * np.dot(k, v) * (1.0 - cos)


def _tuple(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _turn(direction: np.ndarray, up: np.ndarray, yaw: float, pitch: float) -> np.ndarray:
    """``direction`` turned by ``yaw`` about ``up`` and by ``pitch`` towards ``up``, never past
    POLE_MARGIN from either pole."""
    up = _unit(up)
    d = rotate(direction, up, yaw)
    polar = math.acos(float(np.clip(np.dot(_unit(d), up), -1.0, 1.0)))  # 0 looks straight up
    wanted = float(np.clip(polar - pitch, POLE_MARGIN, math.pi - POLE_MARGIN))
    side = np.cross(d, up)
    if np.linalg.norm(side) < 1e-12:  # started on a pole: any side will do
        side = np.cross(up, [1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.cross(up, [0.0, 1.0, 0.0])
    return rotate(d, side, polar - wanted)


def orbit(camera: Camera, yaw: float, pitch: float) -> Camera:
    """Move the eye around the target: ``yaw`` radians about the up axis (positive turns the
    eye to its right, so the picture turns left), ``pitch`` radians up over the target.
    The distance to the target is kept; the eye never crosses the poles."""
    target = np.asarray(camera.target, dtype=np.float64)
    offset = np.asarray(camera.eye, dtype=np.float64) - target
    # The eye going right around the target turns the view direction left, and up turns it down.
    direction = _turn(-offset, np.asarray(camera.up), yaw, -pitch)
    return camera.replace(eye=_tuple(target - direction))


def look(camera: Camera, yaw: float, pitch: float) -> Camera:
    """Turn the view about the eye (fly mode): ``yaw`` to the right, ``pitch`` up, radians.
    The target stays at the same distance ahead."""
    eye = np.asarray(camera.eye, dtype=np.float64)
    forward = np.asarray(camera.target, dtype=np.float64) - eye
    direction = _turn(forward, np.asarray(camera.up), -yaw, pitch)
    return camera.replace(target=_tuple(eye + direction))


def pan(camera: Camera, right: float, up: float) -> Camera:
    """Move eye and target together by ``right`` and ``up`` world units in the picture plane."""
    _, r, u = camera.basis()
    shift = right * r + up * u
    return camera.replace(eye=_tuple(np.add(camera.eye, shift)), target=_tuple(np.add(camera.target, shift)))


def zoom(camera: Camera, factor: float) -> Camera:
    """Scale the eye's distance to the target by ``factor`` (< 1 comes closer)."""
    target = np.asarray(camera.target, dtype=np.float64)
    offset = np.asarray(camera.eye, dtype=np.float64) - target
    distance = float(np.linalg.norm(offset))
    wanted = float(np.clip(distance * factor, MIN_DISTANCE, max(camera.far, distance)))
    return camera.replace(eye=_tuple(target + offset * (wanted / distance)))


def dolly_to(camera: Camera, distance: float) -> Camera:
    """The camera at ``distance`` from its target, on the same line of sight."""
    return zoom(camera, distance / camera.distance())


def fly(camera: Camera, forward: float, right: float, up: float) -> Camera:
    """Move eye and target together: ``forward`` along the line of sight, ``right`` across it,
    ``up`` along the camera's up axis (world units)."""
    f, r, _ = camera.basis()
    u = _unit(np.asarray(camera.up, dtype=np.float64))
    shift = forward * f + right * r + up * u
    return camera.replace(eye=_tuple(np.add(camera.eye, shift)), target=_tuple(np.add(camera.target, shift)))


def pixel_size(camera: Camera, height: float) -> float:
    """World units per screen unit at the target's distance, for a view ``height`` units tall."""
    return camera.distance() * camera.pixel_angle(height)


def approach(current: np.ndarray | float, goal: np.ndarray | float, dt: float, tau: float) -> Any:
    """Exponential approach of ``current`` to ``goal`` with time constant ``tau``: the same
    result in one step of ``dt`` as in many smaller steps that add up to it."""
    keep = math.exp(-dt / tau) if tau > 0 else 0.0
    return goal + (current - goal) * keep


def approach_distance(velocity: np.ndarray, goal: np.ndarray, dt: float, tau: float) -> np.ndarray:
    """Distance covered in ``dt`` while the velocity approaches ``goal`` exponentially (the
    exact integral of :func:`approach`, so motion does not depend on the frame rate)."""
    if tau <= 0:
        return goal * dt
    return goal * dt + (velocity - goal) * tau * (1.0 - math.exp(-dt / tau))


# -- parameters ----------------------------------------------------------------------------------
#: Additive steps (coarse) for the bounded parameters; r is stepped by a factor.
STEPS = {"c": 0.1, "s": 0.05, "h": 0.1, "p": 0.25}
R_FACTOR = 1.1
P_LADDER = (8.0, 16.0, 32.0, 64.0, math.inf)  # above 8 the Lame power doubles, then is the cube
FINE = 0.1  # shift steps a tenth as far


def _grid_step(value: float, step: float, direction: int) -> float:
    k = math.floor(value / step + 1e-9) + 1 if direction > 0 else math.ceil(value / step - 1e-9) - 1
    return round(k * step, 10)


def step_parameter(name: str, value: float, direction: int, fine: bool = False) -> float:
    """The next value of parameter ``name`` up (``direction`` > 0) or down from ``value``,
    kept inside the parameter's range."""
    parameter = PARAMETERS[name]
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


def bounds_options(scene: Scene) -> list[tuple[Any, str]]:
    """The bounds that the bounds key cycles through, with their labels."""
    period = scene.period()
    if period is None:
        return [(CELL, "whole surface"), (None, "unbounded")]
    return [(CELL, "one cell"), (period, "2x2x2 cells"), (1.5 * period, "3x3x3 cells"), (None, "unbounded")]


def describe_bounds(scene: Scene) -> str:
    for value, label in bounds_options(scene):
        if _same_bounds(value, scene.bounds):
            return label
    return f"box B = {scene.bounds:g}"


def _same_bounds(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-9)
    return a == b


def next_bounds(scene: Scene, direction: int = 1) -> Any:
    options = [value for value, _ in bounds_options(scene)]
    index = next((i for i, value in enumerate(options) if _same_bounds(value, scene.bounds)), None)
    if index is None:  # a box from the command line: start the cycle again
        return options[0]
    return options[(index + (1 if direction > 0 else -1)) % len(options)]


def next_surface(name: str, direction: int = 1) -> str:
    names = list(SURFACES)
    return names[(names.index(name) + (1 if direction > 0 else -1)) % len(names)]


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


def section_step(scene: Scene, fine: bool = False) -> float:
    """How far one press of a move key moves the section plane along its normal."""
    return feature_length(scene) / SECTION_STEPS_PER_LENGTH * (FINE if fine else 1.0)


def section_limit(scene: Scene, normal: Any) -> float:
    """Largest |n . p| over the clip box [-B, B]^3 (B * |n|_1): past it the plane cuts nothing
    or everything. Unbounded scenes have no limit."""
    half = scene.clip_half_size()
    return math.inf if half is None else half * float(np.sum(np.abs(np.asarray(normal, dtype=np.float64))))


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
    n = _unit(np.asarray(normal, dtype=np.float64))
    return Plane.through(n * offset, n)


def plane_spec(plane: Plane) -> str:
    """``plane`` written for ``--section`` (Plane.parse reads it back)."""
    n = plane.normal
    if plane.axis is not None and n[AXES[plane.axis]] > 0:
        return f"{plane.axis}={float(plane.origin[AXES[plane.axis]])!r}"
    return ",".join(repr(float(x)) for x in n) + f"@{plane.offset!r}"


def describe_plane(plane: Plane) -> str:
    """The plane for the overlay: 'z = pi/2', or its normal and offset."""
    if plane.axis is not None and plane.normal[AXES[plane.axis]] > 0:
        return plane.describe()
    n = plane.normal
    return f"n = ({n[0]:.3g}, {n[1]:.3g}, {n[2]:.3g}), n.p = {format_angle(plane.offset)}"


# -- keys ----------------------------------------------------------------------------------------
#: Number keys choose a parameter by its place in PARAMETERS: 1 c, 2 s, 3 r, 4 h, 5 p.
NUMBER_KEYS = {glfw.KEY_1 + i: name for i, name in enumerate(list(PARAMETERS)[:9])}

@dataclass(frozen=True)
class Binding:
    """Keys that run one :class:`Controller` action (``action_<name>``); ``repeat`` also runs it
    on key repeat. ``label`` and ``help`` make the overlay's key list."""

    keys: tuple[int, ...]
    action: str
    label: str
    help: str
    repeat: bool = False


#: The key map. A new key is one more Binding and one more ``action_`` method.
BINDINGS: tuple[Binding, ...] = (
    Binding((glfw.KEY_UP, glfw.KEY_EQUAL, glfw.KEY_KP_ADD, glfw.KEY_PAGE_UP), "step_up", "Up/Down", "step (shift: fine)", True),
    Binding((glfw.KEY_DOWN, glfw.KEY_MINUS, glfw.KEY_KP_SUBTRACT, glfw.KEY_PAGE_DOWN), "step_down", "", "", True),
    Binding((glfw.KEY_RIGHT, glfw.KEY_TAB), "next_parameter", "Left/Right", "parameter"),
    Binding((glfw.KEY_LEFT,), "previous_parameter", "", ""),
    Binding(tuple(NUMBER_KEYS), "select_parameter", f"1-{len(NUMBER_KEYS)}", " ".join(NUMBER_KEYS.values())),
    Binding((glfw.KEY_N,), "cycle_surface", "N", "surface"),
    Binding((glfw.KEY_B,), "cycle_bounds", "B", "bounds"),
    Binding((glfw.KEY_T,), "cycle_texture", "T", "pattern (shift: mode)"),
    Binding((glfw.KEY_X,), "cycle_section", "X", "section plane (shift: back)"),
    Binding((glfw.KEY_RIGHT_BRACKET,), "section_forward", "[ ]", "move section (shift: fine)", True),
    Binding((glfw.KEY_LEFT_BRACKET,), "section_back", "", "", True),
    Binding((glfw.KEY_F,), "toggle_fly", "F", "fly (WASD, Q/E)"),
    Binding((glfw.KEY_R,), "reset", "R", "reset (shift: all)"),
    Binding((glfw.KEY_H,), "toggle_overlay", "H", "overlay"),
    Binding((glfw.KEY_P,), "screenshot", "P", "screenshot"),
    Binding((glfw.KEY_ESCAPE,), "quit", "Esc", "quit"),
)
SHIFT_KEYS = frozenset((glfw.KEY_LEFT_SHIFT, glfw.KEY_RIGHT_SHIFT))
#: The parameter that is current when a surface is chosen.
FIRST_PARAMETER = {"schwarz": "c", "triple-cos": "h", "lame": "p"}
MOUSE_HELP = (("L drag", "orbit (fly: look)"), ("R drag", "pan"), ("wheel", "zoom"))

#: Fly keys: (forward, right, up) unit directions while held.
FLY_KEYS = {
    glfw.KEY_W: (1, 0, 0), glfw.KEY_S: (-1, 0, 0), glfw.KEY_D: (0, 1, 0), glfw.KEY_A: (0, -1, 0),
    glfw.KEY_E: (0, 0, 1), glfw.KEY_Q: (0, 0, -1),
}

ORBIT_RADIANS_PER_HEIGHT = math.pi  # dragging across the view's height turns half a circle
LOOK_RADIANS_PER_HEIGHT = 0.5 * math.pi
ZOOM_PER_NOTCH = 0.85
ZOOM_TAU = 0.08      # seconds: the wheel's zoom glides to its goal
FLY_TAU = 0.12       # seconds: fly speed follows the keys with this lag
FLY_SPEED = 0.25     # feature lengths (periods) per second
SETTLE_S = 0.15      # no change for this long: the picture is refined to full resolution
MESSAGE_S = 3.0


class Controller:
    """The explorer's state and its input handlers (GLFW callback signatures).

    ``version`` counts changes to ``scene`` or ``camera``; ``idle_for`` is the time since the
    last one, in the controller's own clock advanced by :meth:`update`.
    """

    def __init__(self, scene: Scene, camera: Camera, view_size: tuple[int, int] = (800, 600),
                 section: Plane | None = None):
        self.initial_scene, self.initial_camera, self.initial_section = scene, camera, section
        self.scene, self.camera = scene, camera
        self.view_size = (max(int(view_size[0]), 1), max(int(view_size[1]), 1))
        self.parameter = first_parameter(scene)
        self.fly_mode = False
        self.fly_speed = FLY_SPEED * feature_length(scene)
        self.overlay_visible = True
        self.version = 0
        self.clock = 0.0
        self.changed_at = -math.inf
        self.message = ""
        self.message_at = -math.inf
        self.screenshot_requests = 0
        self.quit_requested = False
        self._cursor: tuple[float, float] | None = None
        self._drag: str | None = None  # "orbit", "pan" or "look"
        self._held: set[int] = set()
        self._shift = False
        self._zoom_goal: float | None = None
        self._velocity = np.zeros(3)
        # The section plane: None (off) or a Plane; its place in the cycle of the section key.
        self.section: Plane | None = section
        self.section_choice: str | None = None if section is None else (self._orientation_of(section) or "start")

    # -- state ----------------------------------------------------------------------------------
    @property
    def idle_for(self) -> float:
        return self.clock - self.changed_at

    @property
    def animating(self) -> bool:
        """Whether the picture keeps changing without further input (zoom glide, fly keys)."""
        return self._zoom_goal is not None or bool(self._fly_keys()) or bool(np.any(self._velocity))

    @property
    def dragging(self) -> str | None:
        return self._drag

    def set_camera(self, camera: Camera) -> None:
        if camera != self.camera:
            self.camera = camera
            self._touch()

    def set_scene(self, scene: Scene) -> None:
        if scene != self.scene:
            self.scene = scene
            self._touch()

    def say(self, text: str) -> None:
        self.message, self.message_at = text, self.clock

    @property
    def current_message(self) -> str:
        return self.message if self.clock - self.message_at < MESSAGE_S else ""

    def _touch(self) -> None:
        self.version += 1
        self.changed_at = self.clock

    # -- the section plane ------------------------------------------------------------------------
    def _section_cycle(self) -> list[str | None]:
        cycle: list[str | None] = [None, *(label for label, _ in SECTION_ORIENTATIONS)]
        if self.initial_section is not None and self._orientation_of(self.initial_section) is None:
            cycle.append("start")
        return cycle

    @staticmethod
    def _orientation_of(plane: Plane) -> str | None:
        n = np.asarray(plane.normal)
        for label, normal in SECTION_ORIENTATIONS:
            if normal is not None and np.allclose(n, normal, atol=1e-12):
                return label
        return None

    def _set_section_plane(self, plane: Plane | None) -> None:
        """Show ``plane`` (None: no section), placing it in the section key's cycle."""
        choice = None if plane is None else (self._orientation_of(plane) or "start")
        if plane != self.section or choice != self.section_choice:
            self.section, self.section_choice = plane, choice
            self._touch()

    @property
    def section_match(self) -> Any:
        """The paper's plane curve that the section is (raymarch.sections.matching_curve), or None."""
        return None if self.section is None else matching_curve(self.scene, self.section)

    def section_text(self) -> list[str]:
        """Overlay lines about the section plane (none while it is off)."""
        plane = self.section
        if plane is None:
            return []
        step = section_step(self.scene)
        lines = [f"section: {describe_plane(plane)}   (step {format_angle(step)})"]
        match = self.section_match
        if match is not None:
            lines.append(f"section curve (black) = {describe_curve(match)} (gold)")
        elif plane.axis is None:
            lines.append("no matching squircle: the plane is oblique")
        elif self.scene.surface in ("schwarz", "triple-cos", "lame"):
            lines.append("no matching curve: the section is empty or a point here")
        else:
            lines.append(f"no matching curve for {self.scene.surface}")
        return lines

    # -- time -----------------------------------------------------------------------------------
    def update(self, dt: float) -> None:
        """Advance the clock by ``dt`` seconds and apply motion that goes on by itself."""
        dt = max(float(dt), 0.0)
        self.clock += dt
        if self._zoom_goal is not None:
            distance = self.camera.distance()
            glide = math.exp(approach(math.log(distance), math.log(self._zoom_goal), dt, ZOOM_TAU))
            if abs(math.log(glide / self._zoom_goal)) < 1e-4:
                glide, self._zoom_goal = self._zoom_goal, None
            self.set_camera(dolly_to(self.camera, glide))
        goal = np.zeros(3)
        if self.fly_mode:
            for key in self._fly_keys():
                goal += FLY_KEYS[key]
            if np.any(goal):
                goal = goal / np.linalg.norm(goal) * self.fly_speed * (4.0 if self._shift else 1.0)
        moved = approach_distance(self._velocity, goal, dt, FLY_TAU)
        self._velocity = approach(self._velocity, goal, dt, FLY_TAU)
        if not np.any(goal) and np.linalg.norm(self._velocity) < 1e-3 * self.fly_speed:
            self._velocity = np.zeros(3)
        if np.any(moved):
            self.set_camera(fly(self.camera, *moved))

    def _fly_keys(self) -> list[int]:
        return [key for key in FLY_KEYS if key in self._held] if self.fly_mode else []

    # -- GLFW callbacks -------------------------------------------------------------------------
    def on_key(self, window: Any, key: int, scancode: int, action: int, mods: int) -> None:
        if action == glfw.RELEASE:
            self._held.discard(key)
        elif action == glfw.PRESS:
            self._held.add(key)
        # Held shift keys, or the modifier reported with another key (shift may have been held
        # before the window had focus); the shift key's own release must turn it off.
        self._shift = bool(self._held & SHIFT_KEYS) or (key not in SHIFT_KEYS and bool(mods & glfw.MOD_SHIFT))
        if action == glfw.RELEASE:
            return
        for binding in BINDINGS:
            if key in binding.keys and (action == glfw.PRESS or binding.repeat):
                getattr(self, f"action_{binding.action}")(key, mods)
                return

    def on_mouse_button(self, window: Any, button: int, action: int, mods: int) -> None:
        if action == glfw.PRESS and self._drag is None:
            if button == glfw.MOUSE_BUTTON_RIGHT or button == glfw.MOUSE_BUTTON_MIDDLE or (
                button == glfw.MOUSE_BUTTON_LEFT and mods & glfw.MOD_SHIFT
            ):
                self._drag = "pan"
            elif button == glfw.MOUSE_BUTTON_LEFT:
                self._drag = "look" if self.fly_mode else "orbit"
            self._zoom_goal = None
        elif action == glfw.RELEASE:
            self._drag = None

    def on_cursor_pos(self, window: Any, x: float, y: float) -> None:
        previous, self._cursor = self._cursor, (float(x), float(y))
        if self._drag is None or previous is None:
            return
        dx, dy = x - previous[0], y - previous[1]
        height = float(self.view_size[1])
        if self._drag == "orbit":
            turn = ORBIT_RADIANS_PER_HEIGHT / height
            self.set_camera(orbit(self.camera, -dx * turn, dy * turn))
        elif self._drag == "look":
            turn = LOOK_RADIANS_PER_HEIGHT / height
            self.set_camera(look(self.camera, dx * turn, -dy * turn))
        elif self._drag == "pan":  # the point at the target's depth follows the cursor
            unit = pixel_size(self.camera, height)
            self.set_camera(pan(self.camera, -dx * unit, dy * unit))

    def on_scroll(self, window: Any, xoffset: float, yoffset: float) -> None:
        if not yoffset:
            return
        if self.fly_mode:
            self.fly_speed = float(np.clip(self.fly_speed * 1.25 ** yoffset, 1e-3, 1e4))
            self.say(f"fly speed {self.fly_speed:.3g} per second")
            return
        start = self._zoom_goal if self._zoom_goal is not None else self.camera.distance()
        self._zoom_goal = float(np.clip(start * ZOOM_PER_NOTCH ** yoffset, MIN_DISTANCE, self.camera.far))

    def on_window_focus(self, window: Any, focused: int) -> None:
        if not focused:  # releases that happen elsewhere never reach us
            self._held.clear()
            self._drag = None
            self._shift = False

    def on_window_size(self, window: Any, width: int, height: int) -> None:
        if width > 0 and height > 0:
            self.view_size = (int(width), int(height))

    def settle(self) -> None:
        """Finish any glide at once (the zoom lands on its goal, flying stops)."""
        if self._zoom_goal is not None:
            self.set_camera(dolly_to(self.camera, self._zoom_goal))
            self._zoom_goal = None
        self._velocity = np.zeros(3)

    # -- actions (one per Binding) --------------------------------------------------------------
    def _parameters(self) -> tuple[str, ...]:
        return self.scene.family.parameters

    def action_step_up(self, key: int, mods: int) -> None:
        self._step(+1, bool(mods & glfw.MOD_SHIFT))

    def action_step_down(self, key: int, mods: int) -> None:
        self._step(-1, bool(mods & glfw.MOD_SHIFT))

    def _step(self, direction: int, fine: bool) -> None:
        name = self.parameter
        if name is None:
            self.say(f"{self.scene.surface} has no parameters")
            return
        old = getattr(self.scene, name)
        new = step_parameter(name, old, direction, fine)
        if new == old:
            self.say(f"{name} is at the end of {PARAMETERS[name].describe_range()}")
            return
        self.set_scene(self.scene.replace(**{name: new}))

    def action_next_parameter(self, key: int, mods: int) -> None:
        self._cycle_parameter(-1 if mods & glfw.MOD_SHIFT else 1)

    def action_previous_parameter(self, key: int, mods: int) -> None:
        self._cycle_parameter(-1)

    def _cycle_parameter(self, direction: int) -> None:
        names = self._parameters()
        if not names:
            return
        index = names.index(self.parameter) if self.parameter in names else -1
        self.parameter = names[(index + direction) % len(names)]

    def action_select_parameter(self, key: int, mods: int) -> None:
        name = NUMBER_KEYS[key]
        if name in self._parameters():
            self.parameter = name
        else:
            reads = f"it reads {', '.join(self._parameters())}" if self._parameters() else "it has none"
            self.say(f"{self.scene.surface} does not read {name}; {reads}")

    def action_cycle_surface(self, key: int, mods: int) -> None:
        direction = -1 if mods & glfw.MOD_SHIFT else 1
        surface = self.scene.surface
        for _ in range(len(SURFACES) - 1):
            surface = next_surface(surface, direction)
            try:  # a surface may refuse settings the scene has (e.g. a pattern it cannot carry)
                scene = self.scene.replace(surface=surface)
            except ParameterError as error:
                self.say(f"skipped {surface}: {error}")
                continue
            self.set_scene(scene)
            break
        if self.parameter not in self._parameters():
            self.parameter = first_parameter(self.scene)

    def action_cycle_bounds(self, key: int, mods: int) -> None:
        self.set_scene(self.scene.replace(bounds=next_bounds(self.scene, -1 if mods & glfw.MOD_SHIFT else 1)))
        self.say(f"bounds: {describe_bounds(self.scene)}")

    def action_cycle_texture(self, key: int, mods: int) -> None:
        from ..io.textures import BUILTIN
        from ..model.scene import TEXTURED_SURFACES

        if self.scene.surface not in TEXTURED_SURFACES:
            self.say(f"{self.scene.surface} does not carry the {{4,6}} tiling; patterns need {', '.join(TEXTURED_SURFACES)}")
            return
        if mods & glfw.MOD_SHIFT:
            mode = "kaleidoscope" if self.scene.texture_mode == "chiral" else "chiral"
            self.set_scene(self.scene.replace(texture_mode=mode))
            self.say(f"pattern mode: {mode}")
            return
        # Off, the built-ins, and the pattern the window started with if it is another one.
        cycle: list[str | None] = [None, *BUILTIN]
        if self.initial_scene.texture is not None and self.initial_scene.texture not in cycle:
            cycle.append(self.initial_scene.texture)
        current = cycle.index(self.scene.texture) if self.scene.texture in cycle else 0
        texture = cycle[(current + 1) % len(cycle)]
        kind = self.initial_scene.texture_kind if texture == self.initial_scene.texture else "tile"
        self.set_scene(self.scene.replace(texture=texture, texture_kind=kind))
        self.say(f"pattern: {texture or 'off'}")

    def action_cycle_section(self, key: int, mods: int) -> None:
        cycle = self._section_cycle()
        index = cycle.index(self.section_choice) if self.section_choice in cycle else 0
        choice = cycle[(index + (-1 if mods & glfw.MOD_SHIFT else 1)) % len(cycle)]
        if choice is None:
            self._set_section_plane(None)
            self.say("section off")
            return
        offset = self.section.offset if self.section is not None else (
            self.initial_section.offset if self.initial_section is not None else 0.0)
        if choice == "start":
            normal = self.initial_section.normal  # type: ignore[union-attr]
        else:
            normal = dict(SECTION_ORIENTATIONS)[choice]
            if normal is None:  # facing the camera: the normal points back at the eye
                normal = tuple(-self.camera.basis()[0])
        limit = section_limit(self.scene, normal)
        plane = section_plane(normal, min(max(offset, -limit), limit))
        self.section, self.section_choice = plane, choice
        self._touch()
        self.say(f"section: {describe_plane(plane)}")

    def action_section_forward(self, key: int, mods: int) -> None:
        self._move_section(+1, bool(mods & glfw.MOD_SHIFT))

    def action_section_back(self, key: int, mods: int) -> None:
        self._move_section(-1, bool(mods & glfw.MOD_SHIFT))

    def _move_section(self, direction: int, fine: bool) -> None:
        plane = self.section
        if plane is None:
            self.say("no section plane: X shows one")
            return
        offset = step_section(self.scene, plane.offset, plane.normal, direction, fine)
        if offset == plane.offset or math.isclose(offset, plane.offset, rel_tol=0.0, abs_tol=1e-12):
            self.say("the section plane is at the edge of the box")
            return
        self.section = section_plane(plane.normal, offset)
        self._touch()

    def action_toggle_fly(self, key: int, mods: int) -> None:
        self.fly_mode = not self.fly_mode
        self._velocity = np.zeros(3)
        if self._drag in ("orbit", "look"):
            self._drag = "look" if self.fly_mode else "orbit"
        self.say("fly mode: WASD to move, Q/E down/up, drag to look" if self.fly_mode else "orbit mode")

    def action_reset(self, key: int, mods: int) -> None:
        self._zoom_goal, self._velocity, self.fly_mode = None, np.zeros(3), False
        self.set_camera(self.initial_camera)
        if mods & glfw.MOD_SHIFT:
            self.set_scene(self.initial_scene)
            self._set_section_plane(self.initial_section)
            if self.parameter not in self._parameters():
                self.parameter = first_parameter(self.scene)
        self.say("reset camera and scene" if mods & glfw.MOD_SHIFT else "reset camera")

    def action_toggle_overlay(self, key: int, mods: int) -> None:
        self.overlay_visible = not self.overlay_visible

    def action_screenshot(self, key: int, mods: int) -> None:
        self.screenshot_requests += 1

    def action_quit(self, key: int, mods: int) -> None:
        self.quit_requested = True

    # -- text for the overlay -------------------------------------------------------------------
    def status_lines(self) -> list[str]:
        scene, camera = self.scene, self.camera
        lines = [f"{scene.surface}: {scene.family.title}"]
        values = []
        for name in self._parameters():
            value = getattr(scene, name)
            text = f"{name} = {value:.4g}" if math.isfinite(value) else f"{name} = inf"
            values.append(f"[{text}]" if name == self.parameter else f" {text} ")
        if self.parameter is None:
            lines.append("no parameters")
        else:
            lines.append("  ".join(values) + f"   in {PARAMETERS[self.parameter].describe_range()}")
        lines.append(f"bounds: {describe_bounds(scene)}   mode: {'fly' if self.fly_mode else 'orbit'}")
        eye = ", ".join(f"{x:.2f}" for x in camera.eye)
        lines.append(f"eye ({eye})  distance {camera.distance():.3g}  fov {camera.fov:g}")
        return lines + self.section_text()


def first_parameter(scene: Scene) -> str | None:
    """The parameter that is current when ``scene``'s surface is chosen (None if it has none)."""
    names = scene.family.parameters
    name = FIRST_PARAMETER.get(scene.surface)
    return name if name in names else (names[0] if names else None)


def key_help() -> list[tuple[str, str]]:
    """(keys, what they do) for the overlay, from the key map."""
    rows = [(label, text) for label, text in MOUSE_HELP]
    rows += [(b.label, b.help) for b in BINDINGS if b.label]
    return rows

