"""Every tracer is safe: depth agrees with the float64 reference and no hit is lost."""

from __future__ import annotations

import numpy as np
import pytest
from raymarch import Camera, Renderer, Scene, Tracing
from raymarch.model.tracing import TRACERS

from views import VIEWS, View, reference_for


@pytest.fixture(scope="module")
def tracers():
    renderers = {name: Renderer(backend="egl", tracing=Tracing(tracer=name)) for name in TRACERS}
    yield renderers
    for r in renderers.values():
        r.release()


@pytest.mark.parametrize("view", VIEWS, ids=[v.name for v in VIEWS])
def test_every_tracer_matches_the_reference(tracers, view: View):
    ref = reference_for(view)
    ref_hit = np.isfinite(ref.depth)
    steps = {}
    for name, renderer in tracers.items():
        got = renderer.buffers(view.scene, view.camera, view.size)
        assert np.mean(ref_hit == got.hit) >= 0.995, name
        # No tracer loses a hit the reference finds, beyond the mask tolerance.
        assert np.sum(ref_hit & ~got.hit) <= 0.005 * ref_hit.size, name
        both = ref_hit & got.hit
        relative = np.abs(got.depth[both] - ref.depth[both]) / ref.depth[both]
        assert np.median(relative) <= 1e-4, name
        assert np.mean(relative < 1e-3) >= 0.99, name
        steps[name] = float(got.steps.mean())
    # The higher-order bounds are what the tracers are for: they must take fewer evaluations.
    assert steps["quartic"] <= steps["hart"]


@pytest.mark.parametrize("tracer", list(TRACERS))
def test_far_from_the_origin_the_lattice_stays_exact(tracers, tracer):
    # 1e4 from the origin a float32 position has a resolution of about 1e-3: without folding
    # into the period cell, depth would be off by that much.
    offset = np.array([1e4, -1e4, 1e4])
    camera = Camera(eye=tuple(offset + [2.9, 0.3, 0.2]), target=tuple(offset + [-3.0, 1.0, 0.5]), far=30.0)
    view = View("far", Scene(bounds=None), camera, (48, 36))
    ref = reference_for(view)
    got = tracers[tracer].buffers(view.scene, view.camera, view.size)
    ref_hit = np.isfinite(ref.depth)
    assert np.mean(ref_hit == got.hit) >= 0.995
    both = ref_hit & got.hit
    assert np.median(np.abs(got.depth[both] - ref.depth[both]) / ref.depth[both]) <= 1e-4


def test_small_squareness_traces_in_few_steps(tracers):
    # s -> 0 is the sphere; the global bound 2 sqrt(3)/k would crawl, the local ones do not.
    scene = Scene(surface="triple-cos", s=1e-3, r=1.0, h=0.0)
    camera = Camera(eye=(3.0, 2.0, 1.5))
    for name, renderer in tracers.items():
        steps = renderer.render(scene, camera, (32, 32), aov="steps")
        assert np.percentile(steps, 99) <= 64, name


def test_unknown_tracer_is_refused():
    with pytest.raises(ValueError, match="tracer"):
        Tracing(tracer="magic")
