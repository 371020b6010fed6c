"""Text for fonts that have only ASCII: the one map of the mathematical signs raymarch writes
(pi, inf, minus, ...) to ASCII spellings, and cutting and wrapping lines to a width in characters.

The window's overlay (:mod:`raymarch.gl.overlay`) and the figures' fallback font
(:mod:`raymarch.figures.layout`) both spell out text with :func:`ascii_text`.
"""

from __future__ import annotations

from typing import Sequence

#: ASCII spellings of the characters outside ASCII that plane and curve descriptions, figure
#: titles and captions use.
ASCII = {
    "π": "pi", "∞": "inf", "−": "-", "⌊": "floor(", "⌋": ")", "²": "^2", "³": "^3", "·": ".",
    "√": "sqrt", "≤": "<=", "≥": ">=", "∈": "in", "→": "->", "×": "x", "∇": "grad ", "₀": "0",
    "≈": "~", "“": '"', "”": '"', "’": "'", "–": "-", "—": "-", "…": "...", "é": "e", "ℤ": "Z",
    "ᵢ": "_i", "±": "+-", "§": "section ",
}


def ascii_text(text: str) -> str:
    """``text`` with the characters of :data:`ASCII` spelled out (others are left as they are)."""
    return "".join(ASCII.get(ch, ch) for ch in text) if not text.isascii() else text


def fit(text: str, columns: int) -> str:
    """``text`` cut to ``columns`` characters, with an ellipsis where it was cut."""
    return text if len(text) <= columns else text[: max(columns - 3, 1)] + "..."


def wrap(items: Sequence[str], columns: int, separator: str = "   ") -> list[str]:
    """``items`` joined by ``separator`` into lines of at most ``columns`` characters
    (an item longer than a line gets a line of its own, cut to fit)."""
    lines: list[str] = []
    for item in items:
        if lines and len(lines[-1]) + len(separator) + len(item) <= columns:
            lines[-1] += separator + item
        else:
            lines.append(fit(item, columns))
    return lines
