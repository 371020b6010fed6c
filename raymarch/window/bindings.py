"""The window's key map: which keys run which :class:`~raymarch.window.controller.Controller`
action, and the key list of the overlay. Codes are :mod:`raymarch.window.keys`' (GLFW's)."""

from __future__ import annotations

from dataclasses import dataclass

from ..model.surfaces import PARAMETERS
from . import keys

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
    Binding((keys.KEY_F,), "frame_all", "F", "frame all"),
    Binding((keys.KEY_G,), "toggle_fly", "G", "fly (WASD, Q/E)"),
    Binding((keys.KEY_R,), "reset", "R", "reset (shift: all)"),
    Binding((keys.KEY_H,), "toggle_overlay", "H", "keys"),
    Binding((keys.KEY_P,), "screenshot", "P", "screenshot"),
    Binding((keys.KEY_F11,), "toggle_fullscreen", "F11", "fullscreen"),
    Binding((keys.KEY_ESCAPE,), "quit", "Esc", "quit"),
)
SHIFT_KEYS = frozenset((keys.KEY_LEFT_SHIFT, keys.KEY_RIGHT_SHIFT))
MOUSE_HELP = (("L drag", "orbit (fly: look)"), ("R drag", "pan"), ("wheel", "zoom to cursor"),
              ("double-click", "orbit centre"))

#: Fly keys: (forward, right, up) unit directions while held.
FLY_KEYS = {
    keys.KEY_W: (1, 0, 0), keys.KEY_S: (-1, 0, 0), keys.KEY_D: (0, 1, 0), keys.KEY_A: (0, -1, 0),
    keys.KEY_E: (0, 0, 1), keys.KEY_Q: (0, 0, -1),
}


def key_help() -> list[tuple[str, str]]:
    """(keys, what they do) for the overlay, from the key map."""
    rows = [(label, text) for label, text in MOUSE_HELP]
    rows += [(b.label, b.help) for b in BINDINGS if b.label]
    return rows
