"""--ground catches the key light's shadow under the clip box; --outline draws silhouette lines."""
from __future__ import annotations

import numpy as np
import pytest
from raymarch.cli.main import main as raymarch
from raymarch.gl.renderer import Renderer
from raymarch.model.camera import Camera
from raymarch.model.scene import Scene

import reference as ref

SIZE = (96, 72)
# Looking down at the box from above and aside, the key light straight overhead: the shadow of
# the drawn geometry on the ground is the box's footprint where a vertical line meets the surface.
CAMERA = Camera(eye=(9.0, 7.0, 6.0), target=(0.0, 0.0, -2.0), fov=60.0)
LIGHT = (0.0, 0.0, 1.0)


@pytest.fixture(scope="module")
def renderer():
    with Renderer() as r:
        yield r


def rays(camera: Camera, size: tuple[int, int]) -> np.ndarray:
    """Unit ray directions of the pixel centres, (H, W, 3) float64, row 0 at the top (as the AOVs):
    tests/reference.py's pinhole camera."""
    return ref.rays(camera.eye, camera.target, camera.up, camera.fov, *size)[1]


def schwarz_meets_vertical(x: np.ndarray, y: np.ndarray, b: float) -> np.ndarray:
    """Whether the line (x, y, z), |z| <= b, crosses cos x + cos y + cos z = 0 (float64)."""
    z = np.linspace(-b, b, 801)
    f = np.cos(x)[..., None] + np.cos(y)[..., None] + np.cos(z)
    return (f.min(axis=-1) < 0.0) & (f.max(axis=-1) > 0.0)


def test_the_ground_is_dark_where_the_shadow_of_the_geometry_falls(renderer):
    scene = Scene(surface="schwarz", ground=True, light=LIGHT, ao_radius=0.3)
    b = scene.clip_half_size()
    image = renderer.render(scene, CAMERA, SIZE).astype(np.float64).mean(axis=-1)
    plain = renderer.render(scene.replace(ground=False), CAMERA, SIZE).astype(np.float64).mean(axis=-1)
    depth = renderer.render(scene, CAMERA, SIZE, "depth")
    d = rays(CAMERA, SIZE)
    eye = np.asarray(CAMERA.eye, dtype=np.float64)
    with np.errstate(divide="ignore"):
        t = (-b * 1.03 - eye[2]) / d[..., 2]
    p = eye + t[..., None] * d
    ground = ~np.isfinite(depth) & (d[..., 2] < 0.0) & (np.hypot(p[..., 0], p[..., 1]) < 1.5 * b)
    shadowed = ground & (np.abs(p[..., 0]) < b - 0.1) & (np.abs(p[..., 1]) < b - 0.1) \
        & schwarz_meets_vertical(p[..., 0], p[..., 1], b)
    lit = ground & ((np.abs(p[..., 0]) > b + 0.3) | (np.abs(p[..., 1]) > b + 0.3))
    assert shadowed.sum() > 30 and lit.sum() > 100
    # the ground is drawn where the surface is missed, and only there
    assert np.abs(image - plain)[ground].mean() > 20 and np.array_equal(image[np.isfinite(depth)], plain[np.isfinite(depth)])
    assert np.median(image[shadowed]) < 0.6 * np.median(image[lit])


def test_the_ground_needs_a_clip_box(tmp_path, capsys):
    out = tmp_path / "g.png"
    assert raymarch(["render", "--bounds", "none", "--ground", "--size", "8x6", "-o", str(out), "-q"]) == 2
    assert "--ground" in capsys.readouterr().err and not out.exists()


def test_the_outline_darkens_silhouettes_and_leaves_flat_interiors(renderer):
    scene = Scene(surface="schwarz")
    camera = Camera(eye=(7.0, 5.0, 4.0))
    plain = renderer.render(scene, camera, SIZE).astype(np.int64)
    lined = renderer.render(scene.replace(outline=1), camera, SIZE).astype(np.int64)
    depth = renderer.render(scene, camera, SIZE, "depth").astype(np.float64)
    normal = renderer.render(scene, camera, SIZE, "normal").astype(np.float64)
    hit = np.isfinite(depth)
    pad = np.pad(hit, 1, constant_values=False)
    neighbours_miss = ~pad[:-2, 1:-1] | ~pad[2:, 1:-1] | ~pad[1:-1, :-2] | ~pad[1:-1, 2:]
    silhouette = hit & neighbours_miss
    assert silhouette.sum() > 50
    assert np.all(lined[silhouette] == 0)
    # flat interiors: the 3 x 3 block around the pixel all hit, depth within 2%, normals within 10 degrees
    d = np.pad(np.where(hit, depth, np.nan), 1, constant_values=np.nan)
    n = np.pad(np.nan_to_num(normal), ((1, 1), (1, 1), (0, 0)))
    flat = hit.copy()
    h, w = hit.shape
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            dn = d[1 + dy:1 + dy + h, 1 + dx:1 + dx + w]
            nn = n[1 + dy:1 + dy + h, 1 + dx:1 + dx + w]
            with np.errstate(invalid="ignore"):
                flat &= np.isfinite(dn) & (np.abs(dn - depth) < 0.02 * depth) & (np.sum(nn * normal, axis=-1) > 0.985)
    assert flat.sum() > 0.3 * hit.sum()
    assert np.array_equal(lined[flat], plain[flat])
    assert np.array_equal(lined[~hit], plain[~hit])  # one pixel wide: lines lie on the hits


def test_ground_and_outline_are_remade_from_the_png(tmp_path):
    first, again = tmp_path / "a.png", tmp_path / "b.png"
    assert raymarch(["render", "--ground", "--outline", "2", "--size", "48x36", "--ssaa", "1", "-o", str(first), "-q"]) == 0
    assert raymarch(["render", "--from-png", str(first), "-o", str(again), "-q"]) == 0
    from PIL import Image
    a, b = Image.open(first), Image.open(again)
    assert np.array_equal(np.asarray(a), np.asarray(b))
    assert "--ground --outline 2" in a.text["raymarch:command"]
