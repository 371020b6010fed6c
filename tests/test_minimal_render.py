"""The drawn true minimal surfaces against points of the exact ones, computed independently from
the Weierstrass-Enneper representation (tests/reference_minimal.py): each exact point is looked
at along its normal from close by, and the traced depth must put the hit on it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from raymarch import Camera, Renderer, Scene, Tracing

import reference_minimal as exact

PERIOD = 2.0 * math.pi
STAND_OFF = 0.4


def hit_errors(renderer: Renderer, scene: Scene, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """|traced depth - STAND_OFF| for rays from p + STAND_OFF n towards each exact point p."""
    errors = []
    for p, n in zip(points, normals):
        n = n / np.linalg.norm(n)
        up = (0.0, 0.0, 1.0) if abs(n[2]) < 0.9 else (1.0, 0.0, 0.0)
        camera = Camera(eye=tuple(p + STAND_OFF * n), target=tuple(p), up=up, fov=1.0, far=2.0)
        errors.append(abs(renderer.depth_at(scene, camera, (1, 1), (0, 0)) - STAND_OFF))
    return np.asarray(errors)


@pytest.fixture(scope="module")
def renderer():
    with Renderer(tracing=Tracing(tolerance=1e-6)) as r:
        yield r


@pytest.mark.parametrize("name", ["minimal-p", "minimal-d", "minimal-g"])
def test_the_drawn_true_surface_passes_through_the_exact_points(renderer, name: str) -> None:
    points, normals = exact.exact_points(name, count=40, seed=11)
    true = hit_errors(renderer, Scene(surface=name, bounds=None), points, normals)
    seen = true < 0.05  # rays that meet another sheet first are not about this point
    assert seen.mean() > 0.8
    assert true[seen].mean() <= 2e-5 * PERIOD and true[seen].max() <= 2e-4 * PERIOD, (true[seen].mean(), true[seen].max())
    sham = hit_errors(renderer, Scene(surface=name, blend=0.0, bounds=None), points, normals)
    assert sham[seen].mean() > 10.0 * max(true[seen].mean(), 1e-7)  # the sham is measurably farther


def test_true_distance_colouring_needs_a_known_true_surface() -> None:
    from raymarch import ParameterError

    assert Scene(surface="gyroid", color_by="true-distance").true_poly() is not None
    with pytest.raises(ParameterError, match="true-distance"):
        Scene(surface="neovius", color_by="true-distance")
    with pytest.raises(ParameterError, match="blend"):
        Scene(surface="minimal-p", blend=1.5)


def test_a_blend_sweep_is_one_program_and_each_frame_is_its_blend(renderer) -> None:
    camera = Camera()
    size = (32, 24)
    renderer.render(Scene(surface="minimal-g", blend=0.0), camera, size, "depth")
    programs = len(renderer._programs)
    directions = camera.ray_directions(size)
    for b in (0.25, 0.6, 1.0):
        scene = Scene(surface="minimal-g", blend=b)
        depth = renderer.render(scene, camera, size, "depth").astype(np.float64)
        hit = np.isfinite(depth)
        points = np.asarray(camera.eye) + depth[hit][:, None] * directions[hit]
        poly = scene.poly()
        distance = np.abs(poly.value(points)) / np.linalg.norm(poly.gradient(points), axis=-1)
        assert hit.sum() > 100 and np.median(distance / depth[hit]) < 1e-5
    assert len(renderer._programs) == programs  # the blend is a uniform: nothing recompiled
