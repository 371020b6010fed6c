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
