"""What the window's mouse and keys do, without a window.

:class:`Controller` holds the explorer's state (scene, camera, mode, the current parameter, the
section plane, held keys) and takes input through methods with the same arguments GLFW passes
to its callbacks, so the window installs them as they are and tests call them directly; the
codes it reads are those of :mod:`raymarch.window.keys`, so it needs no window library. The
camera moves are :mod:`raymarch.model.navigation`'s and the scene's steps
:mod:`raymarch.window.settings`'. Every change is a new frozen Scene or Camera: the renderer
turns it into uniforms, nothing is recompiled.

The key map is :mod:`raymarch.window.bindings`' and the section plane's keys
:class:`~raymarch.window.section_keys.SectionKeys`'. F frames the scene
(:func:`raymarch.model.framing.frame_scene`), and B frames it again when the box grows; the
wheel zooms towards the point under the cursor and a double-click makes it the target, through
the ``picker`` the window hands over (:mod:`raymarch.window.pointer` has the geometry).
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from ..io.textures import BUILTIN
from ..model.camera import Camera
from ..model.errors import ParameterError
from ..model.framing import frame_scene, inside_corners, scene_extent
from ..model.navigation import approach, approach_distance, fly, look, orbit, pan, pixel_size
from ..model.planes import Plane
from ..model.scene import TEXTURED_SURFACES, Scene
from ..model.surfaces import PARAMETERS, SURFACES
from . import keys
from .bindings import BINDINGS, FLY_KEYS, NUMBER_KEYS, SHIFT_KEYS, Binding, key_help
from .hud import status_lines
from .pointer import DOUBLE_CLICK_S, DOUBLE_CLICK_UNITS, scale_about, zoom_limit
from .section_keys import SectionKeys
from .settings import (
    describe_bounds,
    feature_length,
    first_parameter,
    level_within,
    next_bounds,
    next_surface,
    orientation_of,
    step_parameter,
)

__all__ = ["BINDINGS", "Binding", "Controller", "Picker", "key_help"]

#: What the window hands the controller to find the world point under the cursor: (x, y) in
#: screen units -> the point, or None where the cursor is on the sky.
Picker = Callable[[float, float], "np.ndarray | None"]

ORBIT_RADIANS_PER_HEIGHT = math.pi  # dragging across the view's height turns half a circle
LOOK_RADIANS_PER_HEIGHT = 0.5 * math.pi
ZOOM_PER_NOTCH = 0.85
ZOOM_TAU = 0.08      # seconds: the wheel's zoom glides to its goal
FLY_TAU = 0.12       # seconds: fly speed follows the keys with this lag
FLY_SPEED = 0.25     # feature lengths (periods) per second
MESSAGE_S = 3.0      # seconds a message stays in the overlay
HINT_S = 4.0         # seconds the "H: keys" hint stays while the overlay is hidden at the start
HINT_FADE_S = 1.0    # of which the last are a fade
HINT = "H: keys"


class Controller(SectionKeys):
    """The explorer's state and its input handlers (GLFW callback signatures).

    ``version`` counts changes to ``scene`` or ``camera``; ``idle_for`` is the time since the
    last one, in the controller's own clock advanced by :meth:`update`. ``picker`` finds the
    world point under the cursor (the window's renderer); without one the wheel zooms towards
    the target and double-clicks do nothing.
    """

    def __init__(self, scene: Scene, camera: Camera, view_size: tuple[int, int] = (800, 600),
                 section: Plane | None = None, picker: Picker | None = None, overlay: bool = True):
        self.initial_scene, self.initial_camera, self.initial_section = scene, camera, section
        self.scene, self.camera = scene, camera
        self.view_size = (max(int(view_size[0]), 1), max(int(view_size[1]), 1))
        self.parameter = first_parameter(scene)
        self.fly_mode = False
        self.fly_speed = FLY_SPEED * feature_length(scene)
        self.overlay_visible = overlay
        self.hint = "" if overlay else HINT  # shown while the overlay is hidden, until it fades
        self.picker = picker
        self.fullscreen_requests = 0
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
        self._zoom_left = 0.0  # log of the zoom factor still to glide through
        self._zoom_pivot: np.ndarray | None = None
        self._last_click: tuple[float, float, float] | None = None  # clock, x, y of a left press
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
        return self._zoom_pivot is not None or bool(self._fly_keys()) or bool(np.any(self._velocity))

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

    @property
    def hint_alpha(self) -> float:
        """Opacity of the start-up hint (:data:`HINT`): 1 for the first seconds, then fading to 0
        at HINT_S; 0 once the overlay has been shown."""
        if not self.hint or self.overlay_visible:
            return 0.0
        return float(min(max((HINT_S - self.clock) / HINT_FADE_S, 0.0), 1.0))

    @property
    def aspect(self) -> float:
        """Width over height of the view."""
        return self.view_size[0] / self.view_size[1]

    def _touch(self) -> None:
        self.version += 1
        self.changed_at = self.clock

    # -- time -----------------------------------------------------------------------------------
    def update(self, dt: float) -> None:
        """Advance the clock by ``dt`` seconds and apply motion that goes on by itself."""
        dt = max(float(dt), 0.0)
        self.clock += dt
        if self._zoom_pivot is not None:
            # The factor left decays exponentially; scalings about one point compose, so the
            # glide does not depend on the frame rate.
            left = approach(self._zoom_left, 0.0, dt, ZOOM_TAU)
            if abs(left) < 1e-4:
                left = 0.0
            self._zoom_by(self._zoom_left - left)
            self._zoom_left = left
            if left == 0.0:
                self._zoom_pivot = None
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
        """GLFW's mouse-button callback: start (orbit, look or pan) or end a drag; a left
        double-click sets the orbit centre."""
        if action == keys.PRESS and button == keys.MOUSE_BUTTON_LEFT and not mods & keys.MOD_SHIFT:
            self._left_press()
        if action == keys.PRESS and self._drag is None:
            if button == keys.MOUSE_BUTTON_RIGHT or button == keys.MOUSE_BUTTON_MIDDLE or (
                button == keys.MOUSE_BUTTON_LEFT and mods & keys.MOD_SHIFT
            ):
                self._drag = "pan"
            elif button == keys.MOUSE_BUTTON_LEFT:
                self._drag = "look" if self.fly_mode else "orbit"
            self._stop_zoom()
        elif action == keys.RELEASE:
            self._drag = None

    def on_cursor_pos(self, window: Any, x: float, y: float) -> None:
        """GLFW's cursor callback: move the camera by the drag since the last position."""
        previous, self._cursor = self._cursor, (float(x), float(y))
        click = self._last_click
        if click is not None and math.hypot(x - click[1], y - click[2]) > DOUBLE_CLICK_UNITS:
            self._last_click = None  # a drag, or the cursor went elsewhere: no double-click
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
        pivot = self._point_under_cursor()
        self._zoom_pivot = np.asarray(self.camera.target if pivot is None else pivot, dtype=np.float64)
        wanted = self._zoom_left + yoffset * math.log(ZOOM_PER_NOTCH)
        self._zoom_left = zoom_limit(self.camera, self._zoom_pivot, wanted)
        if self._zoom_left == 0.0:
            self._zoom_pivot = None

    # -- the point under the cursor ---------------------------------------------------------------
    def _point_under_cursor(self) -> np.ndarray | None:
        """The surface point (or section sheet) under the cursor, or None (sky, no picker)."""
        if self.picker is None or self._cursor is None:
            return None
        point = self.picker(*self._cursor)
        return None if point is None else np.asarray(point, dtype=np.float64)

    def _zoom_by(self, log_factor: float) -> None:
        if log_factor and self._zoom_pivot is not None:
            self.set_camera(scale_about(self.camera, self._zoom_pivot, math.exp(log_factor)))

    def _stop_zoom(self) -> None:
        self._zoom_left, self._zoom_pivot = 0.0, None

    def _left_press(self) -> None:
        """A left press: the second of two close together sets the orbit centre."""
        x, y = self._cursor if self._cursor is not None else (0.0, 0.0)
        last, self._last_click = self._last_click, (self.clock, x, y)
        if last is None or self.clock - last[0] > DOUBLE_CLICK_S or math.hypot(x - last[1], y - last[2]) > DOUBLE_CLICK_UNITS:
            return
        self._last_click = None
        self.set_orbit_centre()

    def set_orbit_centre(self) -> None:
        """Look at the point under the cursor from where the eye is: it becomes the target, the
        centre that orbits turn about and that pans and zooms measure from."""
        point = self._point_under_cursor()
        if point is None:
            self.say("nothing under the cursor to orbit about")
            return
        try:
            camera = self.camera.replace(target=tuple(float(v) for v in point))
        except ParameterError as error:  # the point is the eye, or straight above it
            self.say(f"cannot orbit about that point: {error.detail}")
            return
        self._stop_zoom()
        self.set_camera(camera)
        self.say("orbit centre: " + ", ".join(f"{v:.3g}" for v in point))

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
        if self._zoom_pivot is not None:
            self._zoom_by(self._zoom_left)
            self._stop_zoom()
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
        level = self.scene.family.level(self.scene.formula) if name == "c" else None
        new = step_parameter(name, old, direction, fine, level)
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
        """Show the next bounds of the cycle (shift: the previous one); a box that grows, or
        that the eye would be inside, is framed again (:func:`raymarch.model.framing.frame_scene`)."""
        before = scene_extent(self.scene)
        self.set_scene(self.scene.replace(bounds=next_bounds(self.scene, -1 if mods & keys.MOD_SHIFT else 1), box=None))
        after = scene_extent(self.scene)
        grew = after is not None and before is not None and bool(np.any(after[1] - after[0] > before[1] - before[0]))
        if grew or inside_corners(self.camera.eye, after):
            self._frame()
            self.say(f"bounds: {describe_bounds(self.scene)} (framed)")
        else:
            self.say(f"bounds: {describe_bounds(self.scene)}")

    def _frame(self) -> None:
        self._stop_zoom()
        self._velocity = np.zeros(3)
        self.set_camera(frame_scene(self.scene, self.camera, self.aspect))

    def action_frame_all(self, key: int, mods: int) -> None:
        """Frame the whole scene: look at the box centre along the same direction, from the
        distance that shows all of the box (:func:`raymarch.model.framing.frame_scene`)."""
        self._frame()
        self.say("framed the box" if scene_extent(self.scene) is not None else "framed the origin (no box)")

    def action_toggle_fullscreen(self, key: int, mods: int) -> None:
        """Ask the window to switch between fullscreen and its window."""
        self.fullscreen_requests += 1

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

    def action_toggle_fly(self, key: int, mods: int) -> None:
        """Switch between orbit and fly mode."""
        self.fly_mode = not self.fly_mode
        self._velocity = np.zeros(3)
        if self._drag in ("orbit", "look"):
            self._drag = "look" if self.fly_mode else "orbit"
        self.say("fly mode: WASD to move, Q/E down/up, drag to look" if self.fly_mode else "orbit mode")

    def action_reset(self, key: int, mods: int) -> None:
        """Back to the starting camera (shift: the starting scene and section too)."""
        self._stop_zoom()
        self._velocity, self.fly_mode = np.zeros(3), False
        self.set_camera(self.initial_camera)
        if mods & keys.MOD_SHIFT:
            self.set_scene(self.initial_scene)
            self._set_section_plane(self.initial_section)
            if self.parameter not in self._parameters():
                self.parameter = first_parameter(self.scene)
        self.say("reset camera and scene" if mods & keys.MOD_SHIFT else "reset camera")

    def action_toggle_overlay(self, key: int, mods: int) -> None:
        """Show or hide the overlay (the start-up hint goes for good)."""
        self.overlay_visible = not self.overlay_visible
        self.hint = ""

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

