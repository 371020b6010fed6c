"""Every nodal surface and formulas of the user's own, traced as exactly as the sham Schwarz
surface: depth against an independent float64 reference (dense sampling and bisection of the
hand-written fields of tests/reference_nodal.py), sheets, solids and their caps, curvatures."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from raymarch import Camera, ParameterError, Renderer, Scene
from raymarch.cli.main import main as raymarch

import reference as ref
import reference_nodal as nodal_ref

SIZE = (40, 30)
STEP = 0.004  # reference sampling along each ray, in world units


def drawn(values: np.ndarray, c: float, thickness: float, solid: str | None) -> np.ndarray:
    """The field whose zero set is drawn, positive inside a sheet or solid."""
    h = values - c
    if thickness > 0.0:
        return thickness - np.abs(h)
    return -h if solid == "negative" else h


def reference_depth(fn, scene: Scene, camera: Camera, far: float = 100.0) -> tuple[np.ndarray, np.ndarray]:
    """(depth, caps) per pixel: the first zero of the drawn field inside the clip box, found by
    sampling every STEP and bisecting in float64; caps where a solid meets the box first."""
    origin, dirs = ref.rays(camera.eye, camera.target, camera.up, camera.fov, *SIZE)
    o = np.broadcast_to(np.asarray(origin, dtype=np.float64), dirs.shape).reshape(-1, 3)
    d = dirs.reshape(-1, 3)
    bounds = scene.clip_half_size()
    t0, t1 = np.zeros(len(d)), np.full(len(d), far)
    if bounds is not None:
        with np.errstate(divide="ignore", invalid="ignore"):
            a, b = (-bounds - o) / d, (bounds - o) / d
        t0 = np.maximum(np.max(np.minimum(a, b), axis=1), 0.0)
        t1 = np.minimum(np.min(np.maximum(a, b), axis=1), far)
    depth = np.full(len(d), np.inf)
    caps = np.zeros(len(d), dtype=bool)
    g = lambda t, i: drawn(nodal_ref.evaluate(fn, o[i] + t[..., None] * d[i]), scene.c, scene.thickness, scene.solid)  # noqa: E731
    solid = scene.thickness > 0.0 or scene.solid is not None
    for i in np.nonzero(t0 < t1)[0]:
        if solid and t0[i] > 0.0 and g(np.array(t0[i]), i) > 0.0:
            depth[i], caps[i] = t0[i], True
            continue
        ts = np.append(np.arange(t0[i], t1[i], STEP), t1[i])
        values = g(ts, i)
        change = np.nonzero(np.sign(values[1:]) != np.sign(values[0]))[0]
        if not len(change):
            continue
        lo, hi = ts[change[0]], ts[change[0] + 1]
        side = np.sign(values[0])
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if np.sign(g(np.array(mid), i)) == side:
                lo = mid
            else:
                hi = mid
        depth[i] = 0.5 * (lo + hi)
    return depth.reshape(SIZE[1], SIZE[0]), caps.reshape(SIZE[1], SIZE[0])


def compare(renderer: Renderer, scene: Scene, camera: Camera, fn, far: float = 100.0) -> None:
    depth = renderer.render(scene, camera, SIZE, "depth").astype(np.float64)
    expected, caps = reference_depth(fn, scene, camera, far)
    hit, hit_ref = np.isfinite(depth), np.isfinite(expected)
    assert hit_ref.sum() > 0.1 * hit_ref.size, "the view should show the surface"
    assert np.mean(hit == hit_ref) >= 0.995, f"masks agree on {np.mean(hit == hit_ref):.4f} of pixels"
    both = hit & hit_ref
    error = np.abs(depth[both] - expected[both]) / expected[both]
    assert np.median(error) < 1e-4 and np.quantile(error, 0.98) < 1e-2, f"median {np.median(error):.2e}"
    if caps.any():
        side = renderer.render(scene, camera, SIZE, "side")
        assert np.mean(side[caps] == 2.0) > 0.98  # caps are the third side


@pytest.fixture(scope="module")
def renderer():
    with Renderer() as r:
        yield r


CAMERAS = [Camera(), Camera(eye=(5.0, -7.0, 4.0)), Camera(eye=(-6.0, 5.0, -6.5), fov=40.0)]


@pytest.mark.parametrize("name", [n for n in nodal_ref.BUILTINS if n != "schwarz"])
def test_every_built_in_against_its_formula(renderer, name: str) -> None:
    low, high = Scene(surface=name).family.levels  # type: ignore[misc]
    level = 0.3 * low if name in ("iwp", "lidinoid") else 0.0
    compare(renderer, Scene(surface=name, c=level), CAMERAS[hash(name) % 3], nodal_ref.BUILTINS[name])


@pytest.mark.parametrize("seed", range(4))
def test_random_formulas_against_their_trees(renderer, seed: int) -> None:
    text, fn = nodal_ref.random_formula(random.Random(seed), depth=2)
    scene = Scene(surface="formula", formula=text)
    compare(renderer, scene, CAMERAS[seed % 3], fn)


@pytest.mark.parametrize("scene", [
    Scene(surface="gyroid", thickness=0.3),
    Scene(surface="schwarz-d", thickness=0.15, c=0.2),
    Scene(surface="schwarz", solid="negative"),
    Scene(surface="iwp", solid="positive", c=-1.0),
    Scene(surface="gyroid", solid="negative", bounds=4.0),
], ids=["gyroid-sheet", "d-sheet", "p-solid", "iwp-solid", "gyroid-box"])
def test_sheets_solids_and_caps_against_the_reference(renderer, scene: Scene) -> None:
    compare(renderer, scene, Camera(eye=(7.0, 5.5, 4.5)), nodal_ref.BUILTINS[scene.surface])


def test_unbounded_lattice(renderer) -> None:
    camera = Camera(eye=(0.4, 0.3, 0.2), target=(6.0, 2.0, 1.0), fov=60.0, far=12.0)
    compare(renderer, Scene(surface="gyroid", bounds=None), camera, nodal_ref.BUILTINS["gyroid"], far=12.0)


def test_the_sham_schwarz_surface_is_the_same_through_the_engine(renderer) -> None:
    camera = Camera()
    special = renderer.render(Scene(), camera, SIZE, "depth")
    engine = renderer.render(Scene(surface="formula", formula="cos x + cos y + cos z"), camera, SIZE, "depth")
    assert np.array_equal(np.isfinite(special), np.isfinite(engine))
    hit = np.isfinite(special)
    assert np.median(np.abs(special[hit] - engine[hit]) / special[hit]) < 1e-5


def test_steps_stay_few(renderer) -> None:
    """The default tracer's high-order steps: 99% of rays within 64 evaluations, none capped."""
    for name in ("gyroid", "schwarz-d", "neovius", "iwp", "fischer-koch-s", "lidinoid", "split-p"):
        steps = renderer.render(Scene(surface=name), Camera(), SIZE, "steps")
        assert np.quantile(steps, 0.99) <= 64, f"{name}: p99 {np.quantile(steps, 0.99)}"
        assert steps.max() < renderer.tracing.max_steps


def test_curvatures_against_the_exact_formulas(renderer) -> None:
    """Mean and Gaussian curvature of cos x + cos y + cos z = 0.4 at the hits, from the closed
    forms of its gradient and Hessian in float64."""
    scene, camera = Scene(surface="formula", formula="cos x + cos y + cos z", c=0.4), Camera()
    k = renderer.render(scene, camera, SIZE, "curvature").astype(np.float64)
    depth = renderer.render(scene, camera, SIZE, "depth").astype(np.float64)
    origin, dirs = ref.rays(camera.eye, camera.target, camera.up, camera.fov, *SIZE)
    hit = np.isfinite(depth)
    p = np.asarray(origin) + depth[..., None] * dirs
    p = p[hit]
    g = -np.sin(p)
    h = np.zeros((len(p), 3, 3))
    for i in range(3):
        h[:, i, i] = -np.cos(p[:, i])
    g2 = np.sum(g * g, axis=1)
    trace = np.trace(h, axis1=1, axis2=2)
    mean = (g2 * trace - np.einsum("ni,nij,nj->n", g, h, g)) / (2.0 * g2 ** 1.5)
    adjugate = np.linalg.det(h)[:, None, None] * np.linalg.inv(h)
    gaussian = np.einsum("ni,nij,nj->n", g, adjugate, g) / g2 ** 2
    assert np.allclose(k[hit][:, 0], mean, atol=2e-3) and np.allclose(k[hit][:, 1], gaussian, atol=2e-3)
    assert np.all(np.isnan(k[~hit]))


def test_formula_errors_are_one_line(capsys) -> None:
    for bad in ["tan(x)", "cos(cos x)", "x^0.5", "cos x / cos y", "cos x +", "__import__('os')", "1e999 * cos x",
                "(cos x + cos y + cos z)^12", "cos(sqrt(2) x)", "", "cos x + cos y"]:
        assert raymarch(["render", "--formula", bad, "--size", "8x6", "-o", "/tmp/unused.png", "-q"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "Traceback" not in err[0] and "--formula" in err[0], err


def test_what_the_engine_refuses() -> None:
    with pytest.raises(ParameterError, match="thickness"):
        Scene(surface="lame", thickness=0.2)
    with pytest.raises(ParameterError, match="texture"):
        Scene(surface="gyroid", texture="tiling46")
    with pytest.raises(ParameterError, match="texture"):
        Scene(surface="triple-cos", s=0.5, texture="tiling46")
    with pytest.raises(ParameterError, match="texture"):
        Scene(surface="triple-cos", h=2.5, texture="tiling46")
    with pytest.raises(ParameterError, match="c"):
        Scene(surface="gyroid", c=2.0)
    with pytest.raises(ParameterError, match="solid"):
        Scene(surface="gyroid", thickness=0.2, solid="positive")
    assert math.isclose(Scene(surface="formula", formula="cos 2x + cos y + cos z").period(), 2.0 * math.pi)
    assert math.isclose(Scene(surface="formula", formula="cos 2x + cos 2y + cos 2z").period(), math.pi)


def test_the_shader_knows_the_engine_without_building_the_polynomial() -> None:
    from raymarch.model.surfaces import SURFACES

    for name in SURFACES:
        base = Scene(surface=name, formula="cos x + cos y + cos z" if name == "formula" else None)
        variants = [base]
        if name in ("schwarz", "gyroid", "minimal-p"):
            variants += [base.replace(thickness=0.2), base.replace(solid="negative"), base.replace(color_by="true-distance")]
        for scene in variants:
            assert scene.drawn_by_engine == (scene.poly() is not None), (name, scene.thickness, scene.solid, scene.color_by)
