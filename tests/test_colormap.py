"""The colormaps of --color-by against matplotlib's published end and middle colours, and the
shader's against the host's: a picture coloured by z over a known range."""

from __future__ import annotations

import numpy as np
import pytest
from raymarch import Camera, Renderer, Scene
from raymarch.model.color import colormap

# matplotlib's tables at 0, 0.5 and 1 (sRGB).
KNOWN = {
    "viridis": [(0.267004, 0.004874, 0.329415), (0.127568, 0.566949, 0.550556), (0.993248, 0.906157, 0.143936)],
    "magma": [(0.001462, 0.000466, 0.013866), (0.716387, 0.214982, 0.474720), (0.987053, 0.991438, 0.749504)],
}


@pytest.mark.parametrize("name", sorted(KNOWN))
def test_the_fits_follow_matplotlib(name: str) -> None:
    got = colormap(name, np.array([0.0, 0.5, 1.0]))
    assert np.abs(got - np.array(KNOWN[name])).max() < 0.03


def test_the_shader_colours_by_the_same_map() -> None:
    """Unlit colours are hard to read back, so compare ratios: the brightest and darkest hits of
    a picture coloured by z in gray and in viridis follow the host's maps in order."""
    camera = Camera(eye=(0.0, -9.0, 0.5), target=(0.0, 0.0, 0.0))
    with Renderer() as renderer:
        for name in ("gray", "viridis", "magma"):
            scene = Scene(color_by="z", color_range=(-3.2, 3.2), colormap=name, shadows=False)
            image = renderer.render(scene, camera, (24, 48)).astype(float)
            depth = renderer.render(scene, camera, (24, 48), "depth")
            rows = [row for row in range(48) if np.isfinite(depth[row]).any()]
            top = image[rows[0]][np.isfinite(depth[rows[0]])].mean(axis=0)
            bottom = image[rows[-1]][np.isfinite(depth[rows[-1]])].mean(axis=0)
            high, low = colormap(name, np.array([0.95, 0.05]))
            # The channel the map raises most from bottom to top rises in the picture too.
            channel = int(np.argmax(high - low))
            assert top[channel] > bottom[channel], name
