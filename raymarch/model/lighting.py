"""The key light: where it shines from, fixed to the camera."""

from __future__ import annotations

import numpy as np

from .camera import Camera


def camera_light(camera: Camera) -> np.ndarray:
    """Unit direction towards the key light in world space: behind the eye, above and to the
    right of it (``-0.55 forward + 0.45 right + 0.70 up``, normalised), so it turns with the camera."""
    forward, right, up = camera.basis()
    light = -0.55 * forward + 0.45 * right + 0.70 * up
    return light / np.linalg.norm(light)
