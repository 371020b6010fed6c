"""The drawn field sampled on a grid by the GPU (shaders/grid.frag), with the GLSL the renderer
traces: the samples marching cubes meshes (raymarch export-mesh)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.scene import Scene
from .glpass import GLPass
from .nodal import nodal_prelude
from .uniforms import scene_uniforms, shader_surface

#: Most pixels one slab's framebuffer has (4 samples each, float32: 64 MiB read back at a time).
SLAB_PIXELS = 1 << 22


class GridSampler(GLPass):
    """Writes a scene's drawn field at the points of a cubic grid into float32 framebuffers, a
    slab of z-planes at a time, and reads them back into one (N, N, N) array indexed x, y, z."""

    fragment = "grid.frag"

    def sample(self, scene: Scene, origin: float, step: float, n: int, out: np.ndarray | None = None) -> np.ndarray:
        """The drawn field at the points (origin + i step, origin + j step, origin + k step) for
        i, j, k in 0..n−1, as float32 of shape (n, n, n) (written into ``out`` when given)."""
        self.check_alive()
        if n < 1 or n > self.max_size:
            raise ValueError(f"a grid of {n} points per side is outside 1..{self.max_size}")
        values = np.empty((n, n, n), dtype=np.float32) if out is None else out
        if values.shape != (n, n, n) or values.dtype != np.float32:
            raise ValueError(f"out must be float32 of shape {(n, n, n)}")
        blocks = max(1, min(self.max_size // n, SLAB_PIXELS // (n * n), -(-n // 4)))
        poly = scene.poly()
        prelude = "" if poly is None else nodal_prelude(poly)
        defines = {"SURFACE_FIXED": shader_surface(scene)}
        uniforms: dict[str, Any] = {**scene_uniforms(scene), "u_grid_origin": (origin,) * 3,
                                    "u_grid_step": float(step), "u_grid_rows": n}
        with self.current():
            for first in range(0, n, 4 * blocks):
                count = min(blocks, -(-(n - first) // 4))
                framebuffer = self.target(n, n * count, "data")
                uniforms["u_grid_first"] = first
                self.draw_program(defines, uniforms, framebuffer, prelude)
                slab = self.read(framebuffer, (n, n * count), True)  # (count * n, n, 4): rows are y
                slab = slab.reshape(count, n, n, 4).transpose(2, 1, 0, 3).reshape(n, n, 4 * count)
                planes = min(4 * count, n - first)
                values[:, :, first:first + planes] = slab[:, :, :planes]
        return values
