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
from raymarch.model.lighting import AO_SAMPLES_LEAST, AO_SAMPLES_MOVING, AO_SAMPLES_STILL, ao_samples

import reference as ref
import reference_ao as rao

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
    assert np.nanquantile(ao, 0.05) < 0.65 and np.nanquantile(ao, 0.5) > 0.8  # the mucube's inner corners are dark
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


# -- ambient occlusion against tests/reference_ao.py ----------------------------------------------

AO_SIZE = (40, 30)
AO_PIXELS = 150  # hit pixels compared per view (the reference casts 256 rays of 128 steps from each)
PI = math.pi

AO_VIEWS = {
    # Inside a gyroid tunnel: the line (x, pi/2, 0) runs along a channel without meeting the surface.
    "gyroid-tunnel": (Scene(surface="gyroid", bounds=None),
                      Camera(eye=(0.0, PI / 2, 0.0), target=(10.0, PI / 2 + 0.8, 0.5), fov=70.0, far=40.0)),
    # Schwarz P near pinching off (c = 0.8): the necks between its blobs are creases; a longer reach.
    "schwarz-creases": (Scene(c=0.8, bounds=2 * PI, ao_radius=PI), Camera(eye=(14.0, 10.0, 8.0), fov=45.0)),
    # The mucube's square faces meet at right angles: inner corners and edges.
    "mucube-corners": (Scene(surface="mucube"), Camera(eye=(6.5, 5.0, 4.0))),
    # A solid with its caps (ao 1 there by definition) and the concave walls of its tunnels.
    "schwarz-solid": (Scene(solid="negative", c=0.5), Camera(eye=(6.5, 5.0, 4.0))),
}


def ao_reach(scene: Scene) -> tuple[float, float]:
    """The occlusion radius (the scene's, or a quarter period) and the lift off the surface."""
    scale = (scene.period() or scene.r) / 4.0
    return (scene.ao_radius or scale), 2e-3 * scale


def compared_ao(renderer, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The AOV and the reference at up to AO_PIXELS hit pixels (not caps) of the view, and the AOV on the caps."""
    scene, camera = AO_VIEWS[name]
    ao = renderer.render(scene, camera, AO_SIZE, "ao")
    depth = renderer.render(scene, camera, AO_SIZE, "depth")
    side = renderer.render(scene, camera, AO_SIZE, "side")
    pixels = np.argwhere(np.isfinite(depth) & (side != 2.0))
    pixels = pixels[np.random.default_rng(5).permutation(len(pixels))[:AO_PIXELS]]
    radius, lift = ao_reach(scene)
    bound = scene.clip_half_size()
    options = {"per_side": 16, "steps": 128}
    if scene.surface == "mucube":
        want = rao.mucube_ao(camera, AO_SIZE, pixels, radius, bound, lift, **options)
    else:
        field = rao.drawn_field(scene.surface, {}, scene.c, scene.thickness)
        want = rao.reference_ao(field, camera, AO_SIZE, depth, radius, bound, lift, pixels, **options)
    kept = np.isfinite(want)  # the grid walk may miss a pixel's ray at an edge the shader's hit
    return ao[pixels[kept, 0], pixels[kept, 1]], want[kept], ao[side == 2.0]


@pytest.mark.parametrize("name", list(AO_VIEWS))
def test_ambient_occlusion_is_the_open_fraction_of_the_hemisphere(renderer, name: str) -> None:
    got, want, caps = compared_ao(renderer, name)
    assert len(got) >= 60
    error = np.abs(got - want)
    rho = spearman(got, want)
    assert np.median(error) <= 0.12 and np.quantile(error, 0.9) <= 0.12, (np.median(error), np.quantile(error, 0.9))
    assert rho >= 0.7, rho
    # Creases: the tenth of the pixels the reference finds darkest are all in the darker half of
    # the AOV, on average within its darkest 30%; where the reference is below 0.7, the AOV is below 0.8.
    creases = want <= np.quantile(want, 0.1)
    percentile = np.array([np.mean(got <= value) for value in got[creases]])
    assert np.all(percentile <= 0.5) and percentile.mean() <= 0.3, percentile
    assert np.all(got[want < 0.7] < 0.8)
    if name in ("schwarz-creases", "mucube-corners"):  # necks and inner edges close much of the hemisphere
        assert np.sum(want < 0.7) >= 3
    assert np.all(caps == 1.0), "a cap sees the whole outside of the box"


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    """Spearman's rank correlation (ties share their mean rank)."""
    def ranks(x: np.ndarray) -> np.ndarray:
        order = np.argsort(x, kind="stable")
        r = np.empty(len(x))
        r[order] = np.arange(len(x), dtype=np.float64)
        for value in np.unique(x):  # ties: the mean of their ranks
            same = x == value
            r[same] = r[same].mean()
        return r
    return float(np.corrcoef(ranks(a), ranks(b))[0, 1])


def test_ambient_occlusion_inside_a_sphere_has_its_closed_form(renderer) -> None:
    """On the inside of a sphere of radius rho, a direction at angle theta from the normal meets
    the sphere after the chord 2 rho cos theta: ao = 1 - (R / 2 rho)^2 for R <= 2 rho."""
    rho = 1.5
    inside = Camera(eye=(0.2, -0.1, 0.3), target=(3.0, 1.0, 0.5), fov=80.0)
    for radius in (None, 2.0, 2.8):
        scene = Scene(surface="lame", p=2.0, r=rho, bounds=None, ao_radius=radius)
        ao = renderer.render(scene, inside, AO_SIZE, "ao")
        assert np.isfinite(ao).all()
        expected = rao.sphere_ao(radius or rho, rho)
        assert abs(np.mean(ao) - expected) < 0.01 and np.quantile(np.abs(ao - expected), 0.9) < 0.05, (radius, np.mean(ao))


def test_the_ao_radius_is_the_reach_of_occlusion(renderer) -> None:
    scene, camera = AO_VIEWS["gyroid-tunnel"]
    near = renderer.render(scene.replace(ao_radius=0.3), camera, AO_SIZE, "ao")
    default = renderer.render(scene, camera, AO_SIZE, "ao")
    far = renderer.render(scene.replace(ao_radius=2.0 * PI), camera, AO_SIZE, "ao")
    assert np.all(near >= default - 1e-6) and np.all(default >= far - 1e-6)  # the same directions, a longer reach
    assert np.mean(near) > np.mean(default) + 0.03 and np.mean(default) > np.mean(far) + 0.1


def test_occlusion_darkens_the_fill_light_of_creases(renderer) -> None:
    """The shaded picture: pixels with low ao are darker than the same scene drawn with an ao
    radius too short to occlude anything (the key light is off, so only the fill light is left)."""
    scene, camera = AO_VIEWS["schwarz-creases"]
    scene = scene.replace(shadows=False)
    ao = renderer.render(scene, camera, AO_SIZE, "ao")
    shaded = renderer.render(scene, camera, AO_SIZE, ssaa=2).astype(float).mean(axis=-1)
    open_ = renderer.render(scene.replace(ao_radius=1e-4), camera, AO_SIZE, ssaa=2).astype(float).mean(axis=-1)
    dark = np.nan_to_num(ao, nan=1.0) < 0.7
    lit = np.nan_to_num(ao, nan=0.0) > 0.9
    assert dark.sum() > 10 and lit.sum() > 10
    darker = open_ - shaded
    assert darker[dark].mean() > 5.0 and darker[dark].mean() > 2.0 * darker[lit].mean()
    assert np.all(darker[np.isfinite(ao)] >= -1.0)  # occlusion only ever takes light away


def test_stills_share_occlusion_directions_among_supersamples() -> None:
    assert ao_samples(1) == AO_SAMPLES_STILL and ao_samples(2) * 4 == AO_SAMPLES_STILL
    assert all(ao_samples(n) >= AO_SAMPLES_LEAST and ao_samples(n) * n * n >= AO_SAMPLES_STILL for n in range(1, 9))
    assert AO_SAMPLES_MOVING == 0  # moving frames draw none: even one direction costs 8-19% of a frame on llvmpipe


def roughness(picture: np.ndarray) -> float:
    """The median of how far each inner pixel's brightness lies from the mean of its four neighbours."""
    g = picture.astype(float).mean(axis=-1)
    return float(np.median(np.abs(g[1:-1, 1:-1] - 0.25 * (g[:-2, 1:-1] + g[2:, 1:-1] + g[1:-1, :-2] + g[1:-1, 2:]))))


def test_a_still_shows_no_occlusion_noise(renderer) -> None:
    """Supersampling averages each pixel's occlusion estimates: a still is hardly rougher than the
    same still without occlusion (a reach too short to meet anything), and much rougher with as
    few directions in each pass but no sharing among them; a moving frame draws no occlusion."""
    scene, camera = AO_VIEWS["gyroid-tunnel"]
    scene = scene.replace(shadows=False, ao_radius=2.0)
    still = roughness(renderer.render(scene, camera, AO_SIZE, ssaa=3))
    unoccluded = scene.replace(ao_radius=1e-4)
    smooth = roughness(renderer.render(unoccluded, camera, AO_SIZE, ssaa=3))
    few = roughness(renderer.color(scene, camera, AO_SIZE, ao_samples=ao_samples(3)))  # 8 directions, one pass
    assert still < smooth + 0.5 < few, (still, smooth, few)
    moving = renderer.color(scene, camera, AO_SIZE, ao_samples=AO_SAMPLES_MOVING)
    assert np.array_equal(moving, renderer.color(unoccluded, camera, AO_SIZE))
