"""Finding a TrueType font on this machine, with Pillow's own font as the fallback.

One finder for every text raymarch rasterises: the window's overlay asks for a monospaced font
(:data:`MONO_FONTS`), the figures for DejaVu Sans (:data:`SANS_FONTS`, :data:`SANS_BOLD_FONTS`).
"""

from __future__ import annotations

from typing import Any, Sequence

from PIL import Image, ImageDraw, ImageFont

#: Monospaced fonts, tried in order (a bare name is looked up in Pillow's font path).
MONO_FONTS = (
    "DejaVuSansMono.ttf",
    "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf",
    "/usr/share/fonts/TTF/DejaVuSansMono.ttf",
    "/usr/share/fonts/dejavu/DejaVuSansMono.ttf",
    "/Library/Fonts/Menlo.ttc",
    "/System/Library/Fonts/Menlo.ttc",
    "C:/Windows/Fonts/consola.ttf",
)
#: DejaVu Sans, which has the mathematical signs of the figures (π, ∞, −, ⌊ ⌋).
SANS_FONTS = ("DejaVuSans.ttf", "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
              "/usr/share/fonts/dejavu/DejaVuSans.ttf", "/usr/local/share/fonts/DejaVuSans.ttf")
SANS_BOLD_FONTS = ("DejaVuSans-Bold.ttf", "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf",
                   "/usr/share/fonts/dejavu/DejaVuSans-Bold.ttf")


def truetype(candidates: Sequence[str], pixels: int) -> ImageFont.FreeTypeFont | None:
    """The first of ``candidates`` (file names or paths) that opens, at ``pixels``; None if none does."""
    for name in candidates:
        try:
            return ImageFont.truetype(name, pixels)
        except OSError:
            continue
    return None


def default_font(pixels: int) -> tuple[Any, bool]:
    """Pillow's own font at ``pixels`` and True (Pillow >= 10.1 scales it), or, with an older
    Pillow, its fixed bitmap font and False."""
    try:
        return ImageFont.load_default(size=pixels), True
    except TypeError:
        return ImageFont.load_default(), False


def find_font(candidates: Sequence[str], pixels: int) -> Any:
    """The first of ``candidates`` that is installed, at ``pixels``; else Pillow's own font."""
    font = truetype(candidates, pixels)
    return font if font is not None else default_font(pixels)[0]


def has_glyph(font: Any, ch: str) -> bool:
    """Whether ``font`` draws ``ch`` differently from a character no font has (its 'missing' box)."""
    def drawn(text: str) -> bytes:
        image = Image.new("L", (64, 64))
        ImageDraw.Draw(image).text((4, 4), text, font=font, fill=255)
        return image.tobytes()

    try:
        return drawn(ch) != drawn("\ue000")
    except Exception:  # pragma: no cover - any failure means: do not trust the font
        return False
