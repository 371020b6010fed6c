"""Patterns on the surface: the uv AOV at the tiling's known points, handedness in chiral mode,
no seams across mirror lines, symmetric views render alike, and bad images are refused."""

from __future__ import annotations

import math
import os
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from raymarch import Camera, Scene, cli
from raymarch.io.textures import BUILTIN, builtin, load_image

import reference

PI = math.pi
ODD = (41, 31)  # odd sizes put a pixel centre exactly on the target


def centre_uv(renderer, scene: Scene, point, direction, distance=1.2):
    direction = np.asarray(direction, float) / np.linalg.norm(direction)
    eye = np.asarray(point) + distance * direction
    up = (0.0, 0.0, 1.0) if abs(direction[2]) < 0.9 else (0.0, 1.0, 0.0)
    camera = Camera(eye=tuple(eye), target=tuple(point), up=up, fov=20.0)
    depth = renderer.render(scene, camera, ODD, aov="depth")
    assert depth[ODD[1] // 2, ODD[0] // 2] == pytest.approx(distance, rel=1e-3)  # the point is what is seen
    return renderer.render(scene, camera, ODD, aov="uv")[ODD[1] // 2, ODD[0] // 2]


# The tiling's points on cos x + cos y + cos z = 0 and a direction they are seen from.
S_POINTS = [((PI, PI / 2, 0.0), (0, 1, 0)), ((PI / 2, -PI, 0.0), (1, 0, 0)), ((0.0, PI, -PI / 2), (0, 0, -1))]
C_POINTS = [((PI / 2, PI / 2, PI / 2), (1, 1, 1)), ((-PI / 2, PI / 2, -PI / 2), (-1, 1, -1))]
M_POINTS = [((2 * PI / 3, 2 * PI / 3, 0.0), (1, 1, 0)), ((PI, PI / 3, PI / 3), (0, 1, 1)), ((-PI / 3, -PI, PI / 3), (-1, 0, 1))]


@pytest.mark.parametrize("mode", ["chiral", "kaleidoscope"])
def test_uv_reads_centre_corner_and_midpoint(renderer, mode):
    scene = Scene(bounds=2 * PI, texture="tiling46", texture_mode=mode)
    for point, direction in S_POINTS:
        assert np.allclose(centre_uv(renderer, scene, point, direction), 0.5, atol=0.02), point
    for point, direction in C_POINTS:
        uv = centre_uv(renderer, scene, point, direction)
        assert np.all(np.minimum(uv, 1 - uv) < 0.02), (point, uv)
    for point, direction in M_POINTS:
        uv = centre_uv(renderer, scene, point, direction)
        off = np.abs(uv - 0.5)
        assert sorted(off.round(2).tolist()) == pytest.approx([0.0, 0.5], abs=0.02), (point, uv)


def test_uv_on_the_triple_cos_family_uses_the_scaled_coordinates(renderer):
    # s = 1, r = 2, h = 1: the sham Schwarz surface scaled by 2 / pi; S sits at (2, 1, 0).
    scene = Scene(surface="triple-cos", s=1.0, r=2.0, h=1.0, bounds=4.0, texture="tiling46")
    assert np.allclose(centre_uv(renderer, scene, (2.0, 1.0, 0.0), (0, 1, 0), 0.8), 0.5, atol=0.02)


def world_points(camera: Camera, depth: np.ndarray) -> np.ndarray:
    origin, dirs = reference.rays(camera.eye, camera.target, camera.up, camera.fov, depth.shape[1], depth.shape[0])
    return origin + depth[..., None].astype(np.float64) * dirs


@np.errstate(invalid="ignore")
def handedness(renderer, scene: Scene, camera: Camera, size=(96, 72)) -> np.ndarray:
    """Sign of the uv map's orientation against the surface normal, per usable pixel."""
    depth = renderer.render(scene, camera, size, aov="depth")
    normal = renderer.render(scene, camera, size, aov="normal").astype(np.float64)
    uv, square = renderer.tile_coordinates(scene, camera, size)
    p = world_points(camera, depth)
    ex, ey = p[:-1, 1:] - p[:-1, :-1], p[1:, :-1] - p[:-1, :-1]
    du, dv = uv[:-1, 1:] - uv[:-1, :-1], uv[1:, :-1] - uv[:-1, :-1]
    same = (square[:-1, :-1] == square[:-1, 1:]) & (square[:-1, :-1] == square[1:, :-1])
    d0 = depth[:-1, :-1]
    smooth = (np.abs(depth[:-1, 1:] - d0) < 0.02 * d0) & (np.abs(depth[1:, :-1] - d0) < 0.02 * d0)
    det = du[..., 0] * dv[..., 1] - du[..., 1] * dv[..., 0]
    facing = np.sum(normal[:-1, :-1] * np.cross(ex, ey), axis=-1)
    usable = same & smooth & np.isfinite(det) & (np.abs(det) > 1e-6) & (np.abs(facing) > 1e-9)
    return np.sign(det[usable] * facing[usable]), square[:-1, :-1][usable]


VIEWS = [Camera(), Camera(eye=(-7.0, 5.0, -4.0)), Camera(eye=(2.0, -9.0, 4.0), up=(0.0, 1.0, 0.0))]


@pytest.mark.parametrize("camera", VIEWS, ids=["default", "below", "side"])
def test_chiral_mode_has_one_handedness_on_every_square(renderer, camera):
    signs, squares = handedness(renderer, Scene(texture="pinwheel", texture_mode="chiral"), camera)
    assert len(np.unique(squares)) >= 6
    assert abs(signs.mean()) > 0.995  # one handedness, up to a few pixels on folds
    mirrored, mirrored_squares = handedness(renderer, Scene(texture="pinwheel", texture_mode="kaleidoscope"), camera)
    per_square = [np.sign(mirrored[mirrored_squares == q].mean()) for q in np.unique(mirrored_squares)]
    assert len(set(per_square)) == 2  # the kaleidoscope mirrors: the measure can tell


def smooth_tile(path: Path, symmetric: bool) -> Path:
    n = 128
    c = (np.arange(n) + 0.5) / n - 0.5
    u, v = np.meshgrid(c, c)
    value = (u * u + v * v) * 2.0 if symmetric else (u + 0.5)  # D4-symmetric, or a ramp that is not
    Image.fromarray(np.clip(np.round(40 + 200 * value), 0, 255).astype(np.uint8), "L").save(path)
    return path


@np.errstate(invalid="ignore")
def seam_metric(renderer, scene: Scene, camera: Camera, size=(160, 120)) -> float:
    color = renderer.render(scene.replace(shadows=False), camera, size).astype(np.float64)
    depth = renderer.render(scene, camera, size, aov="depth")
    jumps = []
    for axis in (0, 1):
        a, b = (depth[:-1], depth[1:]) if axis == 0 else (depth[:, :-1], depth[:, 1:])
        ca, cb = (color[:-1], color[1:]) if axis == 0 else (color[:, :-1], color[:, 1:])
        continuous = np.isfinite(a) & np.isfinite(b) & (np.abs(a - b) < 0.01 * a)
        jumps.append(np.abs(ca - cb).max(axis=-1)[continuous])
    return float(np.percentile(np.concatenate(jumps), 99.9))


@pytest.mark.parametrize("mode", ["kaleidoscope", "chiral"])
def test_no_seams_across_mirror_lines(renderer, tmp_path, mode):
    camera = Camera(eye=(7.0, 5.5, 4.5))
    plain = seam_metric(renderer, Scene(), camera)  # lighting alone changes this much per pixel
    smooth = seam_metric(renderer, Scene(texture=str(smooth_tile(tmp_path / "smooth.png", True)), texture_mode=mode), camera)
    seamed = seam_metric(renderer, Scene(texture=str(smooth_tile(tmp_path / "ramp.png", False)), texture_mode=mode), camera)
    assert smooth <= plain + 6.0, (smooth, plain)
    assert seamed > 4 * smooth  # a tile without the symmetry does jump: the metric can fail


def rotate(v):  # 120 degrees about (1, 1, 1): x -> y -> z -> x
    return (v[2], v[0], v[1])


@pytest.mark.parametrize("texture,mode", [("tiling46", "kaleidoscope"), ("pinwheel", "chiral"), ("triangles246", "chiral")])
def test_symmetric_views_render_alike(renderer, texture, mode):
    scene = Scene(texture=texture, texture_mode=mode)
    camera = Camera(eye=(8.0, 3.0, 5.0), up=(0.0, 0.0, 1.0))
    turned = Camera(eye=rotate(camera.eye), target=rotate(camera.target), up=rotate(camera.up))
    a = renderer.render(scene, camera, (96, 72)).astype(float)
    b = renderer.render(scene, turned, (96, 72)).astype(float)
    assert np.mean(np.abs(a - b)) < 1.0
    plain = renderer.render(scene.replace(texture=None), camera, (96, 72)).astype(float)
    assert np.mean(np.abs(a - plain)) > 10.0  # the pattern is really there


def test_colour_classes_recolour_squares(renderer):
    camera = Camera()
    a = renderer.render(Scene(texture="pinwheel"), camera, (96, 72)).astype(float)
    b = renderer.render(Scene(texture="pinwheel", colors=3), camera, (96, 72)).astype(float)
    assert np.mean(np.abs(a - b)) > 5.0


def test_disk_images_are_read_through_the_poincare_conversion(renderer, tmp_path):
    # A disk picture whose grey level is the Poincare radius, and a tile whose grey level is the
    # Poincare radius of each Klein point, worked out here: drawn on the surface they must agree.
    n = 512
    c = (np.arange(n) + 0.5) / n * 2 - 1
    x, y = np.meshgrid(c, -c)
    Image.fromarray(np.round(np.clip(np.hypot(x, y), 0, 1) * 255).astype(np.uint8), "L").save(tmp_path / "disk.png")
    klein = np.hypot(x, y) / math.sqrt(3.0)
    poincare = klein / (1.0 + np.sqrt(1.0 - klein**2))
    Image.fromarray(np.round(poincare * 255).astype(np.uint8), "L").save(tmp_path / "tile.png")
    assert poincare.max() < math.tanh(math.acosh(math.sqrt(3.0)) / 2.0) + 1e-3  # vertices at 0.5176
    camera = Camera(eye=(6.5, 5.0, 4.0))
    disk = renderer.render(Scene(texture=str(tmp_path / "disk.png"), texture_kind="disk"), camera, (96, 72)).astype(float)
    tile = renderer.render(Scene(texture=str(tmp_path / "tile.png"), texture_kind="tile"), camera, (96, 72)).astype(float)
    wrong = renderer.render(Scene(texture=str(tmp_path / "disk.png"), texture_kind="tile"), camera, (96, 72)).astype(float)
    assert np.mean(np.abs(disk - tile)) < 1.5
    assert np.mean(np.abs(wrong - tile)) > 3 * np.mean(np.abs(disk - tile))


BAD = {
    "missing": lambda d: d / "nothing.png",
    "corrupt": lambda d: (d / "corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4) or d / "corrupt.png",
    "truncated": lambda d: _truncated(d),
    "not square": lambda d: Image.new("RGB", (64, 32), "red").save(d / "wide.png") or d / "wide.png",
    "too large": lambda d: _huge_header(d),
}


def _truncated(d: Path) -> Path:
    Image.fromarray(np.random.default_rng(1).integers(0, 255, (256, 256, 3), dtype=np.uint8)).save(d / "full.png")
    data = (d / "full.png").read_bytes()
    (d / "cut.png").write_bytes(data[: len(data) // 2])
    return d / "cut.png"


def _huge_header(d: Path) -> Path:
    """A PNG whose header claims 20000 x 20000 pixels (a decompression bomb), a few bytes long."""
    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    header = struct.pack(">IIBBBBB", 20000, 20000, 8, 2, 0, 0, 0)
    data = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(b"\x00" * 64)) + chunk(b"IEND", b"")
    (d / "huge.png").write_bytes(data)
    return d / "huge.png"


@pytest.mark.parametrize("case", list(BAD))
def test_bad_images_one_line_exit_2(tmp_path, capsys, case):
    images = tmp_path / "images"
    images.mkdir()
    path = BAD[case](images)
    out = tmp_path / "out.png"
    assert cli.main(["render", "--size", "16x12", "--texture", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("raymarch render: error: --texture:"), err
    assert not out.exists()


def test_unknown_pattern_lists_the_built_ins(capsys, tmp_path):
    assert cli.main(["render", "--size", "16x12", "--texture", "escher", "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert all(name in err for name in BUILTIN)


@pytest.mark.parametrize("mode", ["P", "L", "LA", "RGBA", "I;16"])
def test_usable_images_are_converted(tmp_path, renderer, mode):
    base = Image.fromarray(np.random.default_rng(2).integers(0, 255, (32, 32, 3), dtype=np.uint8))
    if mode == "I;16":
        image = Image.fromarray((np.asarray(base.convert("L"), dtype=np.uint16) * 257).astype(np.uint16))
    else:
        image = base.convert(mode)
    image.save(tmp_path / "tile.png")
    rgba = load_image(tmp_path / "tile.png")
    assert rgba.shape == (32, 32, 4) and rgba.dtype == np.uint8
    picture = renderer.render(Scene(texture=str(tmp_path / "tile.png")), Camera(), (32, 24))
    assert picture.shape == (24, 32, 3)


def test_texture_only_on_tiled_surfaces():
    with pytest.raises(ValueError, match="texture"):
        Scene(surface="lame", texture="tiling46")


def test_uv_aov_from_the_cli(tmp_path):
    out = tmp_path / "uv.npy"
    assert cli.main(["render", "-q", "--size", "40x30", "--aov", "uv", "-o", str(out)]) == 0
    uv = np.load(out)
    assert uv.shape == (30, 40, 2) and uv.dtype == np.float32
    hit = np.isfinite(uv[..., 0])
    assert hit.any() and (~hit).any() and np.all((uv[hit] >= 0) & (uv[hit] <= 1))


def test_builtins_have_their_symmetries():
    tiling = builtin("tiling46").astype(int)
    assert np.array_equal(tiling, np.rot90(tiling)) and np.array_equal(tiling, tiling[:, ::-1])
    triangles = builtin("triangles246").astype(int)
    assert np.array_equal(triangles, np.rot90(triangles)) and not np.array_equal(triangles, triangles[:, ::-1])
    wheel = builtin("pinwheel").astype(int)
    assert np.array_equal(wheel, np.rot90(wheel))
    assert not np.array_equal(wheel, wheel[:, ::-1])  # chiral: no mirror symmetry
    edge = wheel[0]
    assert np.array_equal(edge, edge[::-1])  # symmetric about the edge midpoint


def test_an_image_is_decoded_once_for_many_frames(renderer, tmp_path, monkeypatch):
    import raymarch.io.textures as textures

    Image.new("RGB", (32, 32), "orange").save(tmp_path / "tile.png")
    reads = []
    original = textures.load_image
    monkeypatch.setattr(textures, "load_image", lambda *a, **k: reads.append(a) or original(*a, **k))
    scene = Scene(texture=str(tmp_path / "tile.png"))
    for _ in range(3):  # three frames, four supersampling passes each
        renderer.render(scene, Camera(), (24, 18), ssaa=2)
    assert len(reads) == 1
    Image.new("RGB", (32, 32), "blue").save(tmp_path / "tile.png")  # a changed file is read again
    os.utime(tmp_path / "tile.png", ns=(1, 10**18))
    renderer.render(scene, Camera(), (24, 18))
    assert len(reads) == 2
