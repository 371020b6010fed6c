"""The GLFW input codes the window's controller reads, as plain ints (values of the GLFW 3 spec).

Kept here so that the controller, and its tests, need no window library: GLFW hands its
callbacks these same numbers. ``tests/test_keys.py`` checks each against pyGLFW's constant of
the same name.
"""

from __future__ import annotations

# -- actions (the ``action`` argument of key and mouse-button callbacks) ----------------------------
RELEASE = 0
PRESS = 1
REPEAT = 2

# -- modifier bits (the ``mods`` argument) ---------------------------------------------------------
MOD_SHIFT = 0x0001

# -- mouse buttons ---------------------------------------------------------------------------------
MOUSE_BUTTON_LEFT = 0
MOUSE_BUTTON_RIGHT = 1
MOUSE_BUTTON_MIDDLE = 2

# -- printable keys --------------------------------------------------------------------------------
KEY_MINUS = 45
KEY_0 = 48
KEY_1 = 49
KEY_2 = 50
KEY_3 = 51
KEY_4 = 52
KEY_5 = 53
KEY_6 = 54
KEY_7 = 55
KEY_8 = 56
KEY_9 = 57
KEY_EQUAL = 61
KEY_A = 65
KEY_B = 66
KEY_D = 68
KEY_E = 69
KEY_F = 70
KEY_G = 71
KEY_H = 72
KEY_N = 78
KEY_P = 80
KEY_Q = 81
KEY_R = 82
KEY_S = 83
KEY_T = 84
KEY_W = 87
KEY_X = 88
KEY_LEFT_BRACKET = 91
KEY_RIGHT_BRACKET = 93

# -- function keys ---------------------------------------------------------------------------------
KEY_ESCAPE = 256
KEY_TAB = 258
KEY_RIGHT = 262
KEY_LEFT = 263
KEY_DOWN = 264
KEY_UP = 265
KEY_PAGE_UP = 266
KEY_PAGE_DOWN = 267
KEY_F11 = 300
KEY_KP_SUBTRACT = 333
KEY_KP_ADD = 334
KEY_LEFT_SHIFT = 340
KEY_RIGHT_SHIFT = 344

#: The digit keys in order, 1 to 9 (the number keys that choose a parameter).
DIGIT_KEYS = (KEY_1, KEY_2, KEY_3, KEY_4, KEY_5, KEY_6, KEY_7, KEY_8, KEY_9)
