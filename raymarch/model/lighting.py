"""The key light: where it shines from, fixed to the camera; and how many directions ambient occlusion takes."""

from __future__ import annotations

import numpy as np

from .camera import Camera


def camera_light(camera: Camera) -> np.ndarray:
    """Unit direction towards the key light in world space: behind the eye, above and to the
    right of it (``-0.55 forward + 0.45 right + 0.70 up``, normalised), so it turns with the camera."""
    forward, right, up = camera.basis()
    light = -0.55 * forward + 0.45 * right + 0.70 * up
    return light / np.linalg.norm(light)


#: Directions of the ambient-occlusion estimate per pixel of a frame drawn while the view moves
#: (the window's previews, the page's quick frames): none, so nothing occludes the fill light
#: until the view stops. On llvmpipe one direction's short march costs 8 to 19% of a frame
#: (docs/performance.md), and a few directions a pixel are grainy; the still frame that follows
#: takes many.
AO_SAMPLES_MOVING = 0
#: Directions per pixel of a still, over all its supersamples together (each pass takes its share,
#: at least AO_SAMPLES_LEAST): the standard error of the open fraction is at most 0.5 / sqrt(64) =
#: 0.06, less where the visibility is smooth (the directions are stratified).
AO_SAMPLES_STILL = 64
AO_SAMPLES_LEAST = 8
#: Directions per pixel of the window's still frame (one sample per pixel, refined in strips when
#: the view stops): the share of one pass of a 2 x 2 still, what its screenshots are.
AO_SAMPLES_REFINE = 16
#: Directions per pixel of the ``ao`` AOV, which has one sample per pixel: a standard error of at most 0.03.
AO_SAMPLES_AOV = 256


def ao_samples(ssaa: int = 1) -> int:
    """Directions of the occlusion estimate in each pass of a still supersampled ``ssaa`` x ``ssaa``:
    :data:`AO_SAMPLES_STILL` shared among the passes, at least :data:`AO_SAMPLES_LEAST` each."""
    passes = max(int(ssaa), 1) ** 2
    return max(AO_SAMPLES_LEAST, -(-AO_SAMPLES_STILL // passes))
