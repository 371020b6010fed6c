"""sRGB and linear light: colours are given in sRGB and shaded in linear light."""

from __future__ import annotations

import numpy as np


def linear_to_srgb8(linear: np.ndarray) -> np.ndarray:
    """Linear light in [0, 1] to 8-bit sRGB, rounded as GL stores a unorm colour."""
    c = np.clip(linear, 0.0, 1.0)
    srgb = np.where(c < 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)
    return np.round(srgb * 255.0).astype(np.uint8)


def srgb_to_linear(color: tuple[float, float, float]) -> tuple[float, float, float]:
    """An sRGB colour in [0, 1] as linear light."""
    c = np.asarray(color, dtype=np.float64)
    linear = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return tuple(float(x) for x in linear)  # type: ignore[return-value]


#: The polynomial fit of matplotlib's viridis in sRGB that shaders/lib/shade.glsl uses too.
VIRIDIS = np.array([
    [0.2777273272234177, 0.005407344544966578, 0.3340998053353061],
    [0.1050930431085774, 1.404613529898575, 1.384590162594685],
    [-0.3308618287255563, 0.214847559468213, 0.09509516302823659],
    [-4.634230498983486, -5.799100973351585, -19.33244095627987],
    [6.228269936347081, 14.17993336680509, 56.69055260068105],
    [4.776384997670288, -13.74514537774601, -65.35303263337234],
    [-5.435455855934631, 4.645852612178535, 26.3124352495832],
])


#: The same fit of matplotlib's magma (perceptually uniform, dark to light through red).
MAGMA = np.array([
    [-0.002136485053939582, -0.000749655052795221, -0.005386127855323933],
    [0.2516605407371642, 0.6775232436837668, 2.494026599312351],
    [8.353717279216625, -3.577719514958484, 0.3144679030132573],
    [-27.66873308576866, 14.26473078096533, -13.64921318813922],
    [52.17613981234068, -27.94360607168351, 12.94416944238394],
    [-50.76852536473588, 29.04658282127291, 4.23415299384598],
    [18.65570506591883, -11.48977351997711, -5.601961508734096],
])
#: The colormaps of --colormap, in the shader's order (their ids are injected as COLORMAP_*).
COLORMAPS = ("viridis", "magma", "gray")


def colormap(name: str, t: np.ndarray) -> np.ndarray:
    """Colormap ``name`` at ``t`` in [0, 1] (clamped), as sRGB in [0, 1], shape t.shape + (3,)."""
    t = np.clip(np.asarray(t, dtype=np.float64), 0.0, 1.0)[..., None]
    if name == "gray":
        return np.repeat(t, 3, axis=-1)
    srgb = np.zeros(t.shape[:-1] + (3,))
    for coefficients in (MAGMA if name == "magma" else VIRIDIS)[::-1]:
        srgb = srgb * t + coefficients
    return np.clip(srgb, 0.0, 1.0)


def viridis(t: np.ndarray) -> np.ndarray:
    """The viridis colormap at ``t`` in [0, 1] (clamped), as sRGB in [0, 1], shape t.shape + (3,)."""
    return colormap("viridis", t)
