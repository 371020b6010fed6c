"""Rendered depth, normals and sides against the independent float64 reference, on both
headless backends."""

from __future__ import annotations

import numpy as np
import pytest

from views import VIEWS, View, reference_for

MASK_AGREEMENT = 0.995
MEDIAN_RELATIVE_DEPTH = 1e-4


@pytest.mark.parametrize("view", VIEWS, ids=[v.name for v in VIEWS])
def test_depth_matches_reference(any_renderer, view: View):
    ref = reference_for(view)
    got = any_renderer.buffers(view.scene, view.camera, view.size)
    ref_hit, got_hit = np.isfinite(ref.depth), got.hit
    assert ref_hit.any(), "the view must show the surface"
    assert (~ref_hit).any() or view.scene.bounds is None, "a bounded view should show some background"
    agreement = np.mean(ref_hit == got_hit)
    assert agreement >= MASK_AGREEMENT, f"hit masks agree on {agreement:.4f} of pixels"
    both = ref_hit & got_hit
    relative = np.abs(got.depth[both] - ref.depth[both]) / ref.depth[both]
    assert np.median(relative) <= MEDIAN_RELATIVE_DEPTH, f"median relative depth error {np.median(relative):.2e}"
    # Nearly every pixel is exact; the few that are not sit on silhouettes.
    assert np.mean(relative < 1e-3) >= 0.99
    cosine = np.sum(got.normal[both] * ref.normal[both], axis=-1)
    assert np.median(cosine) > 1 - 1e-6 and np.mean(cosine > 0.999) >= 0.99
    assert np.mean(got.side[both] == ref.side[both]) >= 0.995
    assert np.all(np.isnan(got.normal[~got_hit])) and np.all(np.isinf(got.depth[~got_hit]))


def test_backends_draw_the_same_picture(renderer, osmesa_renderer):
    view = VIEWS[0]
    a = renderer.render(view.scene, view.camera, (96, 72), ssaa=2).astype(float)
    b = osmesa_renderer.render(view.scene, view.camera, (96, 72), ssaa=2).astype(float)
    assert np.mean(np.abs(a - b)) < 1.0
    da = renderer.render(view.scene, view.camera, (96, 72), aov="depth")
    db = osmesa_renderer.render(view.scene, view.camera, (96, 72), aov="depth")
    assert np.array_equal(np.isinf(da), np.isinf(db))
    finite = np.isfinite(da)
    assert np.allclose(da[finite], db[finite], rtol=1e-5)


def random_views(count: int, seed: int):
    """Scenes and cameras drawn at random: parameters over their whole ranges, every kind of
    bounds, wide and narrow lenses, so the comparison is not tuned to hand-picked views."""
    import math

    from raymarch import Camera, Scene

    rng = np.random.default_rng(seed)
    views = []
    for i in range(count):
        kind = ("schwarz", "triple-cos", "lame")[i % 3]
        if kind == "schwarz":
            params = dict(c=float(rng.uniform(-2.5, 2.5)))
        elif kind == "triple-cos":
            params = dict(s=float(rng.choice([rng.uniform(0, 1), 1.0, 1e-3])), r=float(rng.uniform(0.5, 3)), h=float(rng.uniform(0, 4)))
        else:
            params = dict(p=float(rng.choice([1.0, rng.uniform(1, 3), rng.uniform(3, 50), math.inf])), r=float(rng.uniform(0.5, 3)))
        bounds = [None, "cell", float(rng.uniform(1, 6))][i % 3 if kind != "lame" else (i // 3) % 3]
        scene = Scene(surface=kind, bounds=bounds, **params)
        scale = math.pi if kind == "schwarz" else scene.r
        eye = rng.normal(size=3)
        eye = eye / np.linalg.norm(eye) * rng.uniform(1.5, 5) * scale
        camera = Camera(eye=tuple(eye), target=tuple(rng.normal(size=3) * scale * 0.3), fov=float(rng.uniform(25, 80)), far=60.0)
        views.append(View(f"random-{i}-{kind}", scene, camera, (48, 36)))
    return views


RANDOM = random_views(18, seed=2026)


@pytest.mark.parametrize("view", RANDOM, ids=[v.name for v in RANDOM])
def test_random_views_match_reference(any_renderer, view: View):
    ref = reference_for(view)
    got = any_renderer.buffers(view.scene, view.camera, view.size)
    ref_hit = np.isfinite(ref.depth)
    assert np.mean(ref_hit == got.hit) >= MASK_AGREEMENT
    both = ref_hit & got.hit
    if both.any():
        relative = np.abs(got.depth[both] - ref.depth[both]) / ref.depth[both]
        assert np.median(relative) <= MEDIAN_RELATIVE_DEPTH
