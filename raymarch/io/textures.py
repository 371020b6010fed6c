"""Pattern images for the surface: built-in {4,6} patterns drawn with numpy, and users' images.

A *tile* image is read as the Klein-model picture of one square of the {4,6} tiling: the square
fills the image, its edges are the image's edges and its centre is the image's centre. A *disk*
image is the Poincare-disk picture of a pattern with (2,4,6) symmetry, one square centred in the
disk with its edge midpoints on the axes. Both are square RGBA arrays, row 0 at the top.
"""

from __future__ import annotations

import math
import os
import warnings
from functools import lru_cache
from pathlib import Path
from struct import error as struct_error
from typing import Callable, Mapping

import numpy as np
from PIL import Image, UnidentifiedImageError

from ..model.errors import ParameterError
from .files import InputError, check_input, open_input

#: Largest image accepted (pixels per side, and pixels in all: 64 megapixels, 8192 x 8192),
#: checked from the header before anything is decoded; and the side textures are reduced to
#: for the GPU.
MAX_IMAGE_SIDE = 16384
MAX_IMAGE_PIXELS = 1 << 26
MAX_TEXTURE_SIDE = 2048
#: The image formats a texture may have (Pillow's names): plain raster formats whose headers
#: give the size; nothing that runs an interpreter (EPS) or has no header.
IMAGE_FORMATS = ("PNG", "JPEG", "WEBP", "GIF", "BMP", "TIFF", "PPM")

#: In the Klein model the square's half side is 1/sqrt(3) (vertices at radius sqrt(2/3)).
KLEIN_HALF_SIDE = 1.0 / math.sqrt(3.0)


class TextureError(ParameterError):
    """A pattern that cannot be used: reported as ``--texture: ...``."""

    def __init__(self, message: str) -> None:
        super().__init__("texture", message)


# -- the hyperbolic square --------------------------------------------------------------------
def klein_grid(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Klein coordinates of the pixel centres of a size x size tile (y up), exactly symmetric
    under the square's eight symmetries."""
    centres = (np.arange(size) + 0.5) / size * 2.0 - 1.0
    x, y = np.meshgrid(centres, -centres)
    return x * KLEIN_HALF_SIDE, y * KLEIN_HALF_SIDE


def geodesic_distance(x: np.ndarray, y: np.ndarray, a: float, b: float, c: float) -> np.ndarray:
    """Hyperbolic distance from Klein points to the geodesic a x + b y = c (a straight chord)."""
    weight = np.sqrt(np.maximum(1.0 - x * x - y * y, 1e-12))
    return np.arcsinh(np.abs(a * x + b * y - c) / (weight * math.sqrt(a * a + b * b - c * c)))


def hyperbolic_radius(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Distance from the centre: tanh(d) is the Klein radius."""
    return np.arctanh(np.minimum(np.hypot(x, y), 1 - 1e-12))


def _smooth_step(edge: float, width: float, value: np.ndarray) -> np.ndarray:
    """1 below edge - width/2, 0 above edge + width/2: anti-aliased thresholds."""
    return np.clip(0.5 - (value - edge) / width, 0.0, 1.0)


def _rgba(color: np.ndarray, alpha: np.ndarray | None = None) -> np.ndarray:
    out = np.empty(color.shape[:2] + (4,), dtype=np.uint8)
    out[..., :3] = np.clip(np.round(color * 255.0), 0, 255)
    out[..., 3] = 255 if alpha is None else np.clip(np.round(alpha * 255.0), 0, 255)
    return out


def _quarter_turn_symmetric(image: np.ndarray) -> np.ndarray:
    """Rebuild an even-sized image from its top-left quadrant turned four times: exact C4
    symmetry, whatever ties the formulas break on the diagonals."""
    n = image.shape[0] // 2
    quadrant = image[:n, :n]
    out = np.empty_like(image)
    out[:n, :n] = quadrant
    out[:n, n:] = np.rot90(quadrant, -1)
    out[n:, n:] = np.rot90(quadrant, 2)
    out[n:, :n] = np.rot90(quadrant, 1)
    return out


def _square_lines(x: np.ndarray, y: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Coverage of the square's edges, of its four mirrors, and of hyperbolic circles about its
    centre, all of constant hyperbolic width; and the Euclidean-to-hyperbolic scale."""
    h = KLEIN_HALF_SIDE
    pixel = 2.0 * h / size
    scale = 1.0 / np.maximum(1 - x * x - y * y, 1e-9)  # roughly, hyperbolic length of a Klein unit
    aa = pixel * scale
    mirrors = np.minimum.reduce([geodesic_distance(x, y, 1, 0, 0), geodesic_distance(x, y, 0, 1, 0),
                                 geodesic_distance(x, y, 1, -1, 0), geodesic_distance(x, y, 1, 1, 0)])
    edges = np.minimum.reduce([geodesic_distance(x, y, 1, 0, h), geodesic_distance(x, y, 1, 0, -h),
                               geodesic_distance(x, y, 0, 1, h), geodesic_distance(x, y, 0, 1, -h)])
    radius = hyperbolic_radius(x, y)
    ring = np.abs(radius / 0.25 - np.round(radius / 0.25)) * 0.25
    rings = _smooth_step(0.012, aa, ring) * (radius > 0.1)
    return _smooth_step(0.05, aa, edges), _smooth_step(0.012, aa, mirrors), rings, aa


def _ink(color: np.ndarray, coverage: np.ndarray, ink: np.ndarray, strength: float = 1.0) -> np.ndarray:
    c = strength * coverage[..., None]
    return color * (1 - c) + ink * c


INK = np.array([0.10, 0.12, 0.20])


def tiling46(size: int = 1024) -> np.ndarray:
    """The {4,6} tiling: the square's edges and its mirrors drawn as geodesics of constant
    hyperbolic width (so they thin out towards the vertices, as in a Poincare picture), with
    hyperbolic circles about the centre. It has all eight symmetries of the square, so it suits
    both mapping modes."""
    x, y = klein_grid(size)
    edges, mirrors, rings, _ = _square_lines(x, y, size)
    radius = hyperbolic_radius(x, y)
    color = np.empty(x.shape + (3,))
    color[:] = np.array([0.95, 0.88, 0.72])
    fade = np.clip(radius / 1.15, 0, 1)
    color = color * (1 - 0.25 * fade)[..., None] + np.array([0.80, 0.45, 0.25]) * 0.25 * fade[..., None]
    color = _ink(color, rings, INK, 0.45)
    color = _ink(color, mirrors, INK, 0.7)
    color = _ink(color, edges, INK)
    return _rgba(color)


def triangles246(size: int = 1024) -> np.ndarray:
    """The (2,4,6) triangle tiling: each square cut by its mirrors into eight triangles coloured
    alternately, as the hyperbolic triangle group's checkerboard. A reflection swaps the colours,
    so this pattern has quarter-turn symmetry only: use the chiral mode."""
    x, y = klein_grid(size)
    edges, mirrors, rings, _ = _square_lines(x, y, size)
    parity = (x > 0) ^ (y > 0) ^ (np.abs(x) > np.abs(y))
    color = np.where(parity[..., None], np.array([0.96, 0.90, 0.78]), np.array([0.78, 0.30, 0.18]))
    color = _ink(color, rings, INK, 0.35)
    color = _ink(color, mirrors, INK, 0.8)
    color = _ink(color, edges, INK)
    return _quarter_turn_symmetric(_rgba(color))


def pinwheel(size: int = 1024) -> np.ndarray:
    """A chiral motif with quarter-turn symmetry only: four curling, striped comma-shaped
    creatures chasing each other round the square's centre, on a plain ground that meets the
    square's edges, so neighbouring squares join under the half turn about each edge midpoint."""
    x, y = klein_grid(size)
    h = KLEIN_HALF_SIDE
    r = np.hypot(x, y) / h
    theta = np.arctan2(y, x)
    color = np.empty(x.shape + (3,))
    ground = np.array([0.12, 0.28, 0.45])
    color[:] = ground
    # One creature per quarter turn: a logarithmic-spiral body swept round the centre.
    body_color = np.array([0.97, 0.62, 0.16])
    stripe_color = np.array([0.86, 0.18, 0.20])
    coverage = np.zeros(x.shape)
    stripes = np.zeros(x.shape)
    eyes = np.zeros(x.shape)
    pixel = 2.0 / size
    for quarter in range(4):
        phase = theta - quarter * math.pi / 2.0
        # Position along the body, 0 at the head (outside) to 1 at the tail (curled inwards).
        along = np.mod(phase - 1.6 * np.log(np.maximum(r, 1e-6) / 0.74), 2 * math.pi) / (1.3 * math.pi)
        spine = 0.74 * np.exp(-(1.3 * math.pi * np.clip(along, 0, 1)) / 1.6)
        width = 0.16 * np.sin(math.pi * np.clip(along, 0, 1) ** 0.55) * spine / 0.74 + 0.004
        inside = (along <= 1.0) & (np.abs(r - spine) < width)
        edge = np.clip((width - np.abs(r - spine)) / pixel, 0.0, 1.0) * (along <= 1.0)
        coverage = np.maximum(coverage, edge)
        stripes = np.maximum(stripes, inside * (np.sin(along * 9 * math.pi) > 0.55))
        head = np.hypot(r * np.cos(phase - 0.12) - 0.70, r * np.sin(phase - 0.12))
        eyes = np.maximum(eyes, np.clip((0.035 - head) / pixel, 0.0, 1.0))
    creature = np.where(stripes[..., None] > 0, stripe_color, body_color)
    color = color * (1 - coverage[..., None]) + creature * coverage[..., None]
    color = color * (1 - eyes[..., None]) + np.array([0.02, 0.02, 0.05]) * eyes[..., None]
    # A thin lighter rim along the square's edges (symmetric about every edge midpoint).
    rim = np.clip((0.03 - (1.0 - np.maximum(np.abs(x), np.abs(y)) / h)) / pixel, 0.0, 1.0)
    color = color * (1 - 0.6 * rim[..., None]) + np.array([0.85, 0.90, 0.95]) * 0.6 * rim[..., None]
    return _quarter_turn_symmetric(_rgba(color))


BUILTIN: Mapping[str, Callable[[int], np.ndarray]] = {"tiling46": tiling46, "triangles246": triangles246, "pinwheel": pinwheel}


@lru_cache(maxsize=8)
def builtin(name: str, size: int = 1024) -> np.ndarray:
    """The built-in pattern ``name`` at ``size`` x ``size`` (read-only, cached)."""
    image = BUILTIN[name](size)
    image.setflags(write=False)
    return image


# -- users' images ----------------------------------------------------------------------------
def _check_file(path: Path) -> os.stat_result:
    """The status of an image path that is a regular file; a TextureError otherwise."""
    try:
        return check_input(path, "texture")
    except InputError as error:
        detail = error.detail
        if detail.endswith("does not exist"):
            detail += f" (built-in patterns: {', '.join(BUILTIN)})"
        raise TextureError(detail) from None


def load_image(path: str | os.PathLike[str], kind: str = "tile") -> np.ndarray:
    """A user's tile or disk image as a square RGBA uint8 array; palette, greyscale, 16-bit and
    alpha images are converted, anything unusable raises TextureError.

    Only regular files are opened, only the :data:`IMAGE_FORMATS`, and the size in the header is
    checked (at most :data:`MAX_IMAGE_SIDE` per side and :data:`MAX_IMAGE_PIXELS` in all) before
    any pixel is decoded."""
    path = Path(path)
    _check_file(path)
    try:
        with open_input(path, "texture") as handle, warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)  # an error here, not a printed warning
            with Image.open(handle, formats=IMAGE_FORMATS) as image:
                width, height = image.size
                if max(width, height) > MAX_IMAGE_SIDE or width * height > MAX_IMAGE_PIXELS:
                    raise TextureError(f"{path} is {width}x{height}; images may be at most {MAX_IMAGE_SIDE} pixels per side "
                                       f"and {MAX_IMAGE_PIXELS // 2**20} megapixels")
                if kind == "tile" and width != height:
                    raise TextureError(f"{path} is {width}x{height}; a tile must be square")
                image.load()
                rgba = _to_rgba(image)
    except (TextureError, InputError) as error:
        if isinstance(error, InputError):
            raise TextureError(error.detail) from None
        raise
    except (Image.DecompressionBombError, Image.DecompressionBombWarning) as error:
        raise TextureError(f"{path} is too large to decode ({_one_line(error)})") from None
    except UnidentifiedImageError:
        raise TextureError(f"{path} is not a readable image (formats: {', '.join(IMAGE_FORMATS)})") from None
    except (OSError, ValueError, SyntaxError, EOFError, MemoryError, struct_error) as error:
        raise TextureError(f"{path} could not be read: {_one_line(error)}") from None
    if kind == "disk" and width != height:  # the disk is the largest centred square
        side = min(width, height)
        top, left = (height - side) // 2, (width - side) // 2
        rgba = rgba[top : top + side, left : left + side]
    return np.ascontiguousarray(rgba)


def _one_line(error: BaseException) -> str:
    text = " ".join(str(error).split()) or type(error).__name__
    return text if len(text) <= 200 else text[:197] + "..."


def _to_rgba(image: Image.Image) -> np.ndarray:
    if image.mode in ("I;16", "I;16B", "I;16L", "I"):
        data = np.asarray(image, dtype=np.float64)
        top = 65535.0 if data.max() > 255 else 255.0
        grey = np.clip(np.round(data / top * 255.0), 0, 255).astype(np.uint8)
        return np.dstack([grey, grey, grey, np.full_like(grey, 255)])
    if image.mode == "F":
        data = np.asarray(image, dtype=np.float64)
        span = max(float(data.max() - data.min()), 1e-12)
        grey = np.round((data - data.min()) / span * 255.0).astype(np.uint8)
        return np.dstack([grey, grey, grey, np.full_like(grey, 255)])
    if image.mode in ("RGB;16", "RGBA;16") or (image.mode == "RGB" and np.asarray(image).dtype != np.uint8):
        image = image.convert("RGB")
    return np.asarray(image.convert("RGBA"), dtype=np.uint8)


def texture_key(texture: str, kind: str) -> str:
    """A key for ``texture`` (a built-in name or a path) that changes when the file does, found
    without reading the image. A path must be a regular file (never a FIFO, a device or a folder)."""
    if texture in BUILTIN:
        return f"builtin:{texture}"
    path = Path(texture)
    if os.sep not in texture and "." not in texture and not os.path.lexists(texture):
        raise TextureError(f"unknown pattern {texture!r}; built-in patterns are {', '.join(BUILTIN)}, or give an image path")
    stat = _check_file(path)
    return f"file:{path.resolve()}:{stat.st_mtime_ns}:{stat.st_size}:{kind}"


def resolve(texture: str, kind: str) -> tuple[np.ndarray, str]:
    """The RGBA array for ``texture`` (a built-in name or a path) and its :func:`texture_key`."""
    key = texture_key(texture, kind)
    return (builtin(texture) if texture in BUILTIN else load_image(texture, kind)), key


def for_gpu(image: np.ndarray) -> np.ndarray:
    """Reduced to at most MAX_TEXTURE_SIDE (area-averaged) and flipped so GL's t runs upwards."""
    if max(image.shape[:2]) > MAX_TEXTURE_SIDE:
        reduced = Image.fromarray(image, "RGBA").resize((MAX_TEXTURE_SIDE, MAX_TEXTURE_SIDE), Image.Resampling.BOX)
        image = np.asarray(reduced)
    return np.ascontiguousarray(image[::-1])
