"""The paper's identities, checked on rendered pixels."""

from __future__ import annotations

import math

import numpy as np
import pytest
from raymarch import Camera, Scene

import reference

PI = math.pi


def hit_points(camera: Camera, depth: np.ndarray) -> np.ndarray:
    origin, dirs = reference.rays(camera.eye, camera.target, camera.up, camera.fov, depth.shape[1], depth.shape[0])
    return origin + depth[..., None].astype(np.float64) * dirs


def test_triple_cos_at_s1_r_pi_h1_is_the_sham_schwarz_surface(renderer):
    camera = Camera(eye=(7.5, -5.0, 6.0))
    schwarz = renderer.buffers(Scene(surface="schwarz", c=0.0), camera, (64, 48))
    triple = renderer.buffers(Scene(surface="triple-cos", s=1.0, r=PI, h=1.0), camera, (64, 48))
    assert np.mean(schwarz.hit == triple.hit) >= 0.999
    both = schwarz.hit & triple.hit
    assert np.median(np.abs(schwarz.depth[both] / triple.depth[both] - 1)) < 1e-5
    assert np.mean(schwarz.side[both] == triple.side[both]) >= 0.999
    a = renderer.render(Scene(surface="schwarz"), camera, (64, 48)).astype(float)
    b = renderer.render(Scene(surface="triple-cos", s=1.0, r=PI, h=1.0), camera, (64, 48)).astype(float)
    assert np.mean(np.abs(a - b)) < 1.0


@pytest.mark.parametrize("s", [1e-4, 0.0])
@pytest.mark.parametrize("r", [0.7, 2.0])
def test_small_squareness_is_the_sphere_of_radius_r(renderer, s, r):
    camera = Camera(eye=(3.0 * r, 2.0 * r, 1.5 * r))
    depth = renderer.render(Scene(surface="triple-cos", s=s, r=r, h=0.0), camera, (48, 48), aov="depth")
    hit = np.isfinite(depth)
    assert hit.mean() > 0.2
    radius = np.linalg.norm(hit_points(camera, depth)[hit], axis=-1)
    assert np.max(np.abs(radius / r - 1)) < 0.005
    # The silhouette is where the sphere's tangent cone from the eye says it is.
    origin, dirs = reference.rays(camera.eye, camera.target, camera.up, camera.fov, 48, 48)
    closest = np.linalg.norm(np.cross(dirs, -origin), axis=-1)
    inside = closest < r * 0.99
    outside = closest > r * 1.01
    assert hit[inside].all() and not hit[outside].any()


@pytest.mark.parametrize("r", [1.0, 2.5])
def test_sham_octahedron_vertices_on_the_axes_at_distance_r(renderer, r):
    # The vertex is the tip of a 45-degree double cone, where f only touches zero along the axis
    # itself, so look at it through the four pixels around the axis, whose rays pass within a
    # hair of it (a narrow field of view makes the hair thin).
    scene = Scene(surface="triple-cos", s=1.0, r=r, h=0.0, bounds=r * 1.2)
    for axis in range(3):
        for sign in (1.0, -1.0):
            eye = [0.0, 0.0, 0.0]
            eye[axis] = sign * 5.0 * r
            up = (0.0, 0.0, 1.0) if axis != 2 else (0.0, 1.0, 0.0)
            camera = Camera(eye=tuple(eye), up=up, fov=0.5)
            depth = renderer.render(scene, camera, (32, 32), aov="depth")
            points = hit_points(camera, depth)
            centre = points[15:17, 15:17].reshape(-1, 3)
            assert np.allclose(centre[:, axis], sign * r, rtol=2e-3)
            hit = np.isfinite(depth)
            assert hit.all()


def test_lame_p1_is_the_octahedron(renderer):
    r = 2.0
    camera = Camera(eye=(5.0, 3.0, 4.0))
    buffers = renderer.buffers(Scene(surface="lame", p=1.0, r=r), camera, (64, 48))
    points = hit_points(camera, buffers.depth)[buffers.hit]
    assert len(points) > 300
    assert np.max(np.abs(np.abs(points).sum(axis=-1) / r - 1)) < 1e-4
    normals = buffers.normal[buffers.hit].astype(np.float64)
    # Away from the edges each normal is one of the eight face normals (+-1, +-1, +-1)/sqrt(3).
    on_face = np.min(np.abs(points), axis=-1) > 0.05
    assert np.allclose(np.abs(normals[on_face]), 1 / math.sqrt(3), atol=1e-4)
    assert np.all(np.sign(normals[on_face]) == np.sign(points[on_face]))


@pytest.mark.parametrize("shift", [(2 * PI, 0, 0), (-2 * PI, 4 * PI, 2 * PI), (2 * PI * 1592, -2 * PI * 1591, 2 * PI * 1590)])
def test_shifting_the_camera_by_a_period_changes_nothing(renderer, shift):
    scene = Scene(bounds=None)
    camera = Camera(eye=(2.8, 0.4, 0.3), target=(-3.0, 1.0, 0.5), far=50.0)
    moved = camera.replace(eye=tuple(np.add(camera.eye, shift)), target=tuple(np.add(camera.target, shift)))
    a = renderer.buffers(scene, camera, (64, 48))
    b = renderer.buffers(scene, moved, (64, 48))
    assert np.array_equal(a.hit, b.hit)
    assert np.allclose(a.depth[a.hit], b.depth[b.hit], rtol=1e-5)
    ca = renderer.render(scene, camera, (64, 48)).astype(float)
    cb = renderer.render(scene, moved, (64, 48)).astype(float)
    assert np.mean(np.abs(ca - cb)) < 0.5


def test_shifting_by_pi_pi_pi_swaps_the_two_sides(renderer):
    scene = Scene(bounds=None)
    camera = Camera(eye=(2.8, 0.4, 0.3), target=(-3.0, 1.0, 0.5), far=50.0)
    moved = camera.replace(eye=tuple(np.add(camera.eye, PI)), target=tuple(np.add(camera.target, PI)))
    a = renderer.buffers(scene, camera, (64, 48))
    b = renderer.buffers(scene, moved, (64, 48))
    assert np.mean(a.hit == b.hit) >= 0.998
    both = a.hit & b.hit
    assert np.mean(a.side[both] == -b.side[both]) >= 0.998
    # The eye sits where f > 0 (it sees that side everywhere); moved, it sits where f < 0.
    assert np.all(a.side[a.hit] == 1.0) and np.all(b.side[b.hit] == -1.0)
    swapped = scene.replace(color_positive=scene.color_negative, color_negative=scene.color_positive)
    ca = renderer.render(swapped, camera, (64, 48)).astype(float)
    cb = renderer.render(scene, moved, (64, 48)).astype(float)
    assert np.mean(np.abs(ca - cb)) < 1.0
    plain = renderer.render(scene, camera, (64, 48)).astype(float)
    assert np.mean(np.abs(plain - cb)) > 5.0  # the swap is visible
