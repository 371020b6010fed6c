"""What the window's mouse and keys do, without a window.

:class:`Controller` holds the explorer's state (scene, camera, mode, the current parameter, the
section plane, held keys) and takes input through methods with the same arguments GLFW passes
to its callbacks, so the window installs them as they are and tests call them directly; the
codes it reads are those of :mod:`raymarch.window.keys`, so it needs no window library. The
camera moves are :mod:`raymarch.model.navigation`'s and the scene's steps
:mod:`raymarch.window.settings`'. Every change is a new frozen Scene or Camera: the renderer
turns it into uniforms, nothing is recompiled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..io.textures import BUILTIN
from ..model.camera import Camera
from ..model.curves import Curve
from ..model.errors import ParameterError
from ..model.navigation import MIN_DISTANCE, approach, approach_distance, dolly_to, fly, look, orbit, pan, pixel_size
from ..model.planes import Plane, matching_curve
from ..model.scene import TEXTURED_SURFACES, Scene
from ..model.surfaces import PARAMETERS, SURFACES
from . import keys
from .hud import section_lines, status_lines
from .settings import (
    SECTION_ORIENTATIONS,
    describe_bounds,
    describe_plane,
    feature_length,
    first_parameter,
    level_within,
    next_bounds,
    next_surface,
    orientation_of,
    section_limit,
    section_plane,
    step_parameter,
    step_section,
)

# -- keys ----------------------------------------------------------------------------------------
#: Number keys choose a parameter by its place in PARAMETERS: 1 c, 2 s, 3 r, 4 h, 5 p.
NUMBER_KEYS = dict(zip(keys.DIGIT_KEYS, PARAMETERS))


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
    Binding((keys.KEY_UP, keys.KEY_EQUAL, keys.KEY_KP_ADD, keys.KEY_PAGE_UP), "step_up", "Up/Down", "step (shift: fine)", True),
    Binding((keys.KEY_DOWN, keys.KEY_MINUS, keys.KEY_KP_SUBTRACT, keys.KEY_PAGE_DOWN), "step_down", "", "", True),
    Binding((keys.KEY_RIGHT, keys.KEY_TAB), "next_parameter", "Left/Right", "parameter"),
    Binding((keys.KEY_LEFT,), "previous_parameter", "", ""),
    Binding(tuple(NUMBER_KEYS), "select_parameter", f"1-{len(NUMBER_KEYS)}", " ".join(NUMBER_KEYS.values())),
    Binding((keys.KEY_N,), "cycle_surface", "N", "surface"),
    Binding((keys.KEY_B,), "cycle_bounds", "B", "bounds"),
    Binding((keys.KEY_T,), "cycle_texture", "T", "pattern (shift: mode)"),
    Binding((keys.KEY_X,), "cycle_section", "X", "section plane (shift: back)"),
    Binding((keys.KEY_RIGHT_BRACKET,), "section_forward", "[ ]", "move section (shift: fine)", True),
    Binding((keys.KEY_LEFT_BRACKET,), "section_back", "", "", True),
    Binding((keys.KEY_F,), "toggle_fly", "F", "fly (WASD, Q/E)"),
    Binding((keys.KEY_R,), "reset", "R", "reset (shift: all)"),
    Binding((keys.KEY_H,), "toggle_overlay", "H", "overlay"),
    Binding((keys.KEY_P,), "screenshot", "P", "screenshot"),
    Binding((keys.KEY_ESCAPE,), "quit", "Esc", "quit"),
)
SHIFT_KEYS = frozenset((keys.KEY_LEFT_SHIFT, keys.KEY_RIGHT_SHIFT))
MOUSE_HELP = (("L drag", "orbit (fly: look)"), ("R drag", "pan"), ("wheel", "zoom"))

#: Fly keys: (forward, right, up) unit directions while held.
FLY_KEYS = {
    keys.KEY_W: (1, 0, 0), keys.KEY_S: (-1, 0, 0), keys.KEY_D: (0, 1, 0), keys.KEY_A: (0, -1, 0),
    keys.KEY_E: (0, 0, 1), keys.KEY_Q: (0, 0, -1),
}

ORBIT_RADIANS_PER_HEIGHT = math.pi  # dragging across the view's height turns half a circle
LOOK_RADIANS_PER_HEIGHT = 0.5 * math.pi
ZOOM_PER_NOTCH = 0.85
ZOOM_TAU = 0.08      # seconds: the wheel's zoom glides to its goal
FLY_TAU = 0.12       # seconds: fly speed follows the keys with this lag
FLY_SPEED = 0.25     # feature lengths (periods) per second
MESSAGE_S = 3.0      # seconds a message stays in the overlay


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
        self.section_choice: str | None = None if section is None else (orientation_of(section) or "start")

    # -- state ----------------------------------------------------------------------------------
    @property
    def idle_for(self) -> float:
        """Seconds (of the controller's clock) since the scene or camera last changed."""
        return self.clock - self.changed_at

    @property
    def animating(self) -> bool:
        """Whether the picture keeps changing without further input (zoom glide, fly keys)."""
        return self._zoom_goal is not None or bool(self._fly_keys()) or bool(np.any(self._velocity))

    @property
    def dragging(self) -> str | None:
        """The drag going on: "orbit", "pan", "look", or None."""
        return self._drag

    def set_camera(self, camera: Camera) -> None:
        """Show ``camera`` (a change only if it differs)."""
        if camera != self.camera:
            self.camera = camera
            self._touch()

    def set_scene(self, scene: Scene) -> None:
        """Show ``scene`` (a change only if it differs)."""
        if scene != self.scene:
            self.scene = scene
            self._touch()

    def say(self, text: str) -> None:
        """Show ``text`` in the overlay for MESSAGE_S seconds."""
        self.message, self.message_at = text, self.clock

    @property
    def current_message(self) -> str:
        """The message said less than MESSAGE_S seconds ago, or ''."""
        return self.message if self.clock - self.message_at < MESSAGE_S else ""

    def _touch(self) -> None:
        self.version += 1
        self.changed_at = self.clock

    # -- the section plane ------------------------------------------------------------------------
    def _section_cycle(self) -> list[str | None]:
        cycle: list[str | None] = [None, *(label for label, _ in SECTION_ORIENTATIONS)]
        if self.initial_section is not None and orientation_of(self.initial_section) is None:
            cycle.append("start")
        return cycle

    def _set_section_plane(self, plane: Plane | None) -> None:
        """Show ``plane`` (None: no section), placing it in the section key's cycle."""
        choice = None if plane is None else (orientation_of(plane) or "start")
        if plane != self.section or choice != self.section_choice:
            self.section, self.section_choice = plane, choice
            self._touch()

    @property
    def section_match(self) -> Curve | None:
        """The paper's plane curve that the section is (:func:`raymarch.model.planes.matching_curve`), or None."""
        return None if self.section is None else matching_curve(self.scene, self.section)

    def section_text(self) -> list[str]:
        """Overlay lines about the section plane (none while it is off)."""
        return section_lines(self.scene, self.section, self.section_match)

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
        """GLFW's key callback: track held keys and shift, run the key's Binding."""
        if action == keys.RELEASE:
            self._held.discard(key)
        elif action == keys.PRESS:
            self._held.add(key)
        # Held shift keys, or the modifier reported with another key (shift may have been held
        # before the window had focus); the shift key's own release must turn it off.
        self._shift = bool(self._held & SHIFT_KEYS) or (key not in SHIFT_KEYS and bool(mods & keys.MOD_SHIFT))
        if action == keys.RELEASE:
            return
        for binding in BINDINGS:
            if key in binding.keys and (action == keys.PRESS or binding.repeat):
                getattr(self, f"action_{binding.action}")(key, mods)
                return

    def on_mouse_button(self, window: Any, button: int, action: int, mods: int) -> None:
        """GLFW's mouse-button callback: start (orbit, look or pan) or end a drag."""
        if action == keys.PRESS and self._drag is None:
            if button == keys.MOUSE_BUTTON_RIGHT or button == keys.MOUSE_BUTTON_MIDDLE or (
                button == keys.MOUSE_BUTTON_LEFT and mods & keys.MOD_SHIFT
            ):
                self._drag = "pan"
            elif button == keys.MOUSE_BUTTON_LEFT:
                self._drag = "look" if self.fly_mode else "orbit"
            self._zoom_goal = None
        elif action == keys.RELEASE:
            self._drag = None

    def on_cursor_pos(self, window: Any, x: float, y: float) -> None:
        """GLFW's cursor callback: move the camera by the drag since the last position."""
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
            unit = pixel_size(self.camera, self.view_size[1])
            self.set_camera(pan(self.camera, -dx * unit, dy * unit))

    def on_scroll(self, window: Any, xoffset: float, yoffset: float) -> None:
        """GLFW's scroll callback: set the zoom's goal (fly mode: the fly speed)."""
        if not yoffset:
            return
        if self.fly_mode:
            self.fly_speed = float(np.clip(self.fly_speed * 1.25 ** yoffset, 1e-3, 1e4))
            self.say(f"fly speed {self.fly_speed:.3g} per second")
            return
        start = self._zoom_goal if self._zoom_goal is not None else self.camera.distance()
        self._zoom_goal = float(np.clip(start * ZOOM_PER_NOTCH ** yoffset, MIN_DISTANCE, self.camera.far))

    def on_window_focus(self, window: Any, focused: int) -> None:
        """GLFW's focus callback: losing focus lets go of every key and drag."""
        if not focused:  # releases that happen elsewhere never reach us
            self._held.clear()
            self._drag = None
            self._shift = False

    def on_window_size(self, window: Any, width: int, height: int) -> None:
        """GLFW's window-size callback: the size drags are measured against."""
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
        """Step the current parameter up (shift: a fine step)."""
        self._step(+1, bool(mods & keys.MOD_SHIFT))

    def action_step_down(self, key: int, mods: int) -> None:
        """Step the current parameter down (shift: a fine step)."""
        self._step(-1, bool(mods & keys.MOD_SHIFT))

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
        """Make the surface's next parameter current (shift: the previous one)."""
        self._cycle_parameter(-1 if mods & keys.MOD_SHIFT else 1)

    def action_previous_parameter(self, key: int, mods: int) -> None:
        """Make the surface's previous parameter current."""
        self._cycle_parameter(-1)

    def _cycle_parameter(self, direction: int) -> None:
        names = self._parameters()
        if not names:
            return
        index = names.index(self.parameter) if self.parameter in names else -1
        self.parameter = names[(index + direction) % len(names)]

    def action_select_parameter(self, key: int, mods: int) -> None:
        """Make the number key's parameter current, if the surface reads it."""
        name = NUMBER_KEYS[key]
        if name in self._parameters():
            self.parameter = name
        else:
            reads = f"it reads {', '.join(self._parameters())}" if self._parameters() else "it has none"
            self.say(f"{self.scene.surface} does not read {name}; {reads}")

    def action_cycle_surface(self, key: int, mods: int) -> None:
        """Show the next surface (shift: the previous one), skipping those that refuse the scene."""
        direction = -1 if mods & keys.MOD_SHIFT else 1
        surface = self.scene.surface
        for _ in range(len(SURFACES) - 1):
            surface = next_surface(surface, direction)
            if surface == "formula" and self.scene.formula is None:
                continue  # a formula is typed on the command line (--formula), not cycled to
            try:  # a surface may refuse settings the scene has (e.g. a pattern it cannot carry)
                scene = self.scene.replace(surface=surface, c=level_within(surface, self.scene.c))
            except ParameterError as error:
                self.say(f"skipped {surface}: {error}")
                continue
            self.set_scene(scene)
            break
        if self.parameter not in self._parameters():
            self.parameter = first_parameter(self.scene)

    def action_cycle_bounds(self, key: int, mods: int) -> None:
        """Show the next bounds of the cycle (shift: the previous one)."""
        self.set_scene(self.scene.replace(bounds=next_bounds(self.scene, -1 if mods & keys.MOD_SHIFT else 1)))
        self.say(f"bounds: {describe_bounds(self.scene)}")

    def action_cycle_texture(self, key: int, mods: int) -> None:
        """Show the next pattern, or none (shift: switch chiral and kaleidoscope mode)."""
        if self.scene.surface not in TEXTURED_SURFACES:
            self.say(f"{self.scene.surface} does not carry the {{4,6}} tiling; patterns need {', '.join(TEXTURED_SURFACES)}")
            return
        if mods & keys.MOD_SHIFT:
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
        """Show the section plane's next orientation, or none (shift: the previous one)."""
        cycle = self._section_cycle()
        index = cycle.index(self.section_choice) if self.section_choice in cycle else 0
        choice = cycle[(index + (-1 if mods & keys.MOD_SHIFT else 1)) % len(cycle)]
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
        """Move the section plane one step along its normal (shift: a fine step)."""
        self._move_section(+1, bool(mods & keys.MOD_SHIFT))

    def action_section_back(self, key: int, mods: int) -> None:
        """Move the section plane one step back along its normal (shift: a fine step)."""
        self._move_section(-1, bool(mods & keys.MOD_SHIFT))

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
        """Switch between orbit and fly mode."""
        self.fly_mode = not self.fly_mode
        self._velocity = np.zeros(3)
        if self._drag in ("orbit", "look"):
            self._drag = "look" if self.fly_mode else "orbit"
        self.say("fly mode: WASD to move, Q/E down/up, drag to look" if self.fly_mode else "orbit mode")

    def action_reset(self, key: int, mods: int) -> None:
        """Back to the starting camera (shift: the starting scene and section too)."""
        self._zoom_goal, self._velocity, self.fly_mode = None, np.zeros(3), False
        self.set_camera(self.initial_camera)
        if mods & keys.MOD_SHIFT:
            self.set_scene(self.initial_scene)
            self._set_section_plane(self.initial_section)
            if self.parameter not in self._parameters():
                self.parameter = first_parameter(self.scene)
        self.say("reset camera and scene" if mods & keys.MOD_SHIFT else "reset camera")

    def action_toggle_overlay(self, key: int, mods: int) -> None:
        """Show or hide the overlay."""
        self.overlay_visible = not self.overlay_visible

    def action_screenshot(self, key: int, mods: int) -> None:
        """Ask the window for a screenshot of the next frame."""
        self.screenshot_requests += 1

    def action_quit(self, key: int, mods: int) -> None:
        """Ask the window to close."""
        self.quit_requested = True

    # -- text for the overlay -------------------------------------------------------------------
    def status_lines(self) -> list[str]:
        """Overlay lines about the scene, the camera and the section plane."""
        return status_lines(self.scene, self.camera, self.parameter, self.fly_mode) + self.section_text()


def key_help() -> list[tuple[str, str]]:
    """(keys, what they do) for the overlay, from the key map."""
    rows = [(label, text) for label, text in MOUSE_HELP]
    rows += [(b.label, b.help) for b in BINDINGS if b.label]
    return rows

