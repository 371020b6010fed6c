"""Light as exact as the geometry: the shadow and ao AOVs against an independent float64 reference.

For every hit pixel the reference places the hit point from the renderer's depth, lifts it off
the surface along the normal that faces the eye, and traces rays towards the light with the
float64 tracer of tests/reference.py, inside the clip box only (what is drawn). Where the light
ray and a cone of rays around it all meet drawn geometry, the light must be blocked; where a
cone of wide half-angle meets nothing drawn, the light must be full.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from raymarch import Camera, Renderer, Scene

import reference as ref

SIZE = (48, 36)
CLEAR_ANGLE = 0.25    # radians: the penumbra is 1/8 rad wide, so this is well clear of it
BLOCKED_ANGLE = 0.03  # every ray this close to the light ray meets drawn geometry


def cone(light: np.ndarray, angle: float, count: int = 12) -> np.ndarray:
    """``count`` unit directions at ``angle`` from ``light`` around it, and ``light`` itself."""
    helper = np.eye(3)[int(np.argmin(np.abs(light)))]
    u = np.cross(light, helper)
    u /= np.linalg.norm(u)
    v = np.cross(light, u)
    phis = np.linspace(0.0, 2.0 * math.pi, count, endpoint=False)
    ring = [math.cos(angle) * light + math.sin(angle) * (math.cos(f) * u + math.sin(f) * v) for f in phis]
    return np.array([light, *ring])


def reference_visibility(scene: Scene, camera: Camera, depth: np.ndarray, light: np.ndarray):
    """Per hit pixel: (blocked: all rays within BLOCKED_ANGLE meet drawn geometry,
    clear: no ray within CLEAR_ANGLE does)."""
    params = {name: getattr(scene, name) for name in ("c", "s", "r", "h", "p")}
    origin, dirs = ref.rays(camera.eye, camera.target, camera.up, camera.fov, *SIZE)
    hit = np.isfinite(depth)
    points = np.asarray(origin, dtype=np.float64) + depth[..., None].astype(np.float64) * dirs
    points = points[hit]
    view = dirs[hit]
    normal = ref.gradient(scene.surface, params, points)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    facing = np.where((np.sum(normal * view, axis=-1) > 0.0)[:, None], -normal, normal)
    scale = (scene.period() or 2.0 * scene.r) / 4.0
    start = points + facing * (2e-3 * scale)
    bounds = scene.clip_half_size()

    def meets(directions: np.ndarray) -> np.ndarray:
        found = np.zeros((len(directions), len(start)), dtype=bool)
        for k, direction in enumerate(directions):
            rays = np.broadcast_to(direction, start.shape)
            d, _, _ = ref.trace_rays(scene.surface, params, bounds, start, rays, far=camera.far)
            found[k] = np.isfinite(d)
        return found

    near = meets(cone(light, BLOCKED_ANGLE))
    wide = np.vstack([meets(cone(light, a, 16)) for a in (CLEAR_ANGLE / 3.0, 2.0 * CLEAR_ANGLE / 3.0, CLEAR_ANGLE)])
    return hit, near.all(axis=0), ~wide.any(axis=0)


VIEWS = [
    (Scene(), Camera(), (0.3, 0.5, 0.8)),
    (Scene(c=0.6), Camera(eye=(5.0, -3.0, 2.5)), (-0.6, 0.2, 0.75)),
    (Scene(surface="triple-cos", h=2.5), Camera(eye=(4.0, 5.0, 3.5)), (0.1, -0.4, 0.9)),
    (Scene(surface="triple-cos", s=0.7, r=2.5, h=0.0), Camera(eye=(-4.0, 4.5, 3.0)), (0.7, 0.7, 0.1)),
    (Scene(surface="lame", p=3.0, r=1.2, bounds=1.0), Camera(eye=(4.0, 3.0, 2.5)), (0.2, 0.9, 0.4)),
    (Scene(bounds=None), Camera(eye=(0.1, 0.0, 0.0), target=(10.0, 0.5, 0.3), fov=70.0), (0.5, -0.3, 0.8)),
    (Scene(bounds=6.0), Camera(eye=(9.0, 7.0, 6.0)), (-0.3, 0.8, 0.5)),
]


@pytest.fixture(scope="module")
def renderer():
    with Renderer() as r:
        yield r


@pytest.mark.parametrize("index", range(len(VIEWS)))
def test_shadow_follows_drawn_geometry_only(renderer, index: int) -> None:
    scene, camera, light = VIEWS[index]
    light = np.asarray(light) / np.linalg.norm(light)
    scene = scene.replace(light=tuple(light))
    depth = renderer.render(scene, camera, SIZE, "depth")
    shadow = renderer.render(scene, camera, SIZE, "shadow")
    hit, blocked, clear = reference_visibility(scene, camera, depth, light)
    assert np.array_equal(np.isfinite(shadow), hit)
    values = shadow[hit]
    assert np.all((values >= 0.0) & (values <= 1.0))
    assert blocked.sum() + clear.sum() > 0.3 * hit.sum(), "the view should decide most pixels"
    wrong_blocked = np.mean(values[blocked] > 0.1) if blocked.any() else 0.0
    wrong_clear = np.mean(values[clear] < 0.9) if clear.any() else 0.0
    assert wrong_blocked <= 0.01, f"{wrong_blocked:.3f} of blocked pixels are lit"
    assert wrong_clear <= 0.01, f"{wrong_clear:.3f} of clear pixels are shadowed"


def test_random_lights_and_views(renderer) -> None:
    rng = np.random.default_rng(20261215)
    for _ in range(3):
        light = rng.normal(size=3)
        light /= np.linalg.norm(light)
        eye = rng.normal(size=3)
        eye = eye / np.linalg.norm(eye) * rng.uniform(5.0, 8.0)
        scene = Scene(c=float(rng.uniform(-0.8, 0.8)), light=tuple(light))
        camera = Camera(eye=tuple(eye), fov=float(rng.uniform(35.0, 60.0)))
        depth = renderer.render(scene, camera, SIZE, "depth")
        shadow = renderer.render(scene, camera, SIZE, "shadow")
        hit, blocked, clear = reference_visibility(scene, camera, depth, light)
        values = shadow[hit]
        assert np.mean(values[blocked] > 0.1) <= 0.01 if blocked.any() else True
        assert np.mean(values[clear] < 0.9) <= 0.01 if clear.any() else True


def test_geometry_outside_the_box_casts_no_shadow(renderer) -> None:
    """The default cell lit from a direction whose rays leave the box: the drawn surface's
    exterior faces see the light, though the lattice beyond the box would block it."""
    scene = Scene(light=(0.3, 0.5, 0.8))
    unbounded_light = Scene(light=(0.3, 0.5, 0.8), bounds=None)
    camera = Camera()
    shadow = renderer.render(scene, camera, SIZE, "shadow")
    depth = renderer.render(scene, camera, SIZE, "depth")
    hit, blocked, _ = reference_visibility(scene, camera, depth, np.asarray(scene.light))
    assert np.mean(shadow[hit] > 0.9) > 0.3
    assert unbounded_light.clip_half_size() is None  # the same light on the whole lattice shadows far more
    whole_hit = np.isfinite(renderer.render(unbounded_light, camera, SIZE, "depth"))
    whole_shadow = renderer.render(unbounded_light, camera, SIZE, "shadow")
    assert np.mean(whole_shadow[whole_hit] < 0.1) > np.mean(shadow[hit] < 0.1)


def test_ambient_occlusion_is_a_visibility_of_drawn_geometry(renderer) -> None:
    camera = Camera()
    sphere = Scene(surface="lame", p=2.0, r=1.5, bounds=None)
    ao = renderer.render(sphere, camera, SIZE, "ao")
    hit = np.isfinite(renderer.render(sphere, camera, SIZE, "depth"))
    assert np.array_equal(np.isfinite(ao), hit) and hit.any()
    assert ao[hit].min() > 0.99  # nothing occludes a lone convex surface
    inside = Camera(eye=(0.3, 0.2, 0.1), target=(10.0, 3.0, 2.0), fov=70.0)
    lattice = Scene(surface="mucube", bounds=None)
    ao = renderer.render(lattice, inside, SIZE, "ao")
    assert np.all((ao >= 0.0) & (ao <= 1.0) | np.isnan(ao))
    assert np.nanquantile(ao, 0.05) < 0.5 and np.nanquantile(ao, 0.5) > 0.8  # the mucube's inner corners are dark
    # The same hit points in one cell and in the whole lattice: removing geometry only adds light.
    for surface in ("mucube", "schwarz"):
        cell, whole = Scene(surface=surface), Scene(surface=surface, bounds=None)
        depth = renderer.render(cell, inside, SIZE, "depth")
        same = np.isfinite(depth) & np.isclose(depth, renderer.render(whole, inside, SIZE, "depth"), rtol=1e-5)
        assert same.sum() > 100
        assert np.all(renderer.render(cell, inside, SIZE, "ao")[same] >= renderer.render(whole, inside, SIZE, "ao")[same] - 1e-3)


def test_the_light_is_the_scenes_and_shading_uses_the_shadow(renderer) -> None:
    camera = Camera()
    lit_from_x = Scene(light=(1.0, 0.0, 0.0), shadows=True)
    lit_from_minus_x = Scene(light=(-1.0, 0.0, 0.0), shadows=True)
    a = renderer.render(lit_from_x, camera, SIZE).astype(float)
    b = renderer.render(lit_from_minus_x, camera, SIZE).astype(float)
    assert np.abs(a - b).mean() > 5.0
    off = renderer.render(lit_from_x.replace(shadows=False), camera, SIZE).astype(float)
    shadow = renderer.render(lit_from_x, camera, SIZE, "shadow")
    dark = np.nan_to_num(shadow, nan=1.0) < 0.05
    assert dark.any()
    assert (off[dark].mean(axis=-1) - a[dark].mean(axis=-1)).mean() > 3.0  # shadowed pixels lose their direct light
