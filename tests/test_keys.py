"""The controller's key codes are GLFW's: each constant of raymarch.window.keys equals pyGLFW's."""

from __future__ import annotations

import pytest
from raymarch.window import keys

glfw = pytest.importorskip("glfw")

CODES = {name: value for name, value in vars(keys).items() if name.isupper() and isinstance(value, int)}


def test_there_are_codes():
    assert {"KEY_ESCAPE", "KEY_1", "PRESS", "RELEASE", "REPEAT", "MOD_SHIFT", "MOUSE_BUTTON_LEFT"} <= set(CODES)


@pytest.mark.parametrize("name", sorted(CODES))
def test_code_is_glfws(name):
    assert CODES[name] == getattr(glfw, name)


def test_digit_keys_run_from_1_to_9():
    assert keys.DIGIT_KEYS == tuple(getattr(glfw, f"KEY_{i}") for i in range(1, 10))
