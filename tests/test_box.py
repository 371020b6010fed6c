"""--box: any axis-aligned clip box, for every command that draws, against a float64 ray
marcher of its own (a solid's caps on the box faces, the surface cut where the box ends)."""

from __future__ import annotations

import math
import shlex
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from raymarch.cli.main import main as raymarch
from raymarch.gl.renderer import Renderer
from raymarch.model.camera import Camera
from raymarch.model.errors import ParameterError
from raymarch.model.framing import default_camera
from raymarch.model.scene import Scene

import reference as ref

SIZE = (64, 48)
BOX = (-1.0, 0.5, -2.0, 2.5, 4.0, 1.25)  # off the origin, no side equal


def gyroid(p: np.ndarray) -> np.ndarray:
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    return np.sin(x) * np.cos(y) + np.sin(y) * np.cos(z) + np.sin(z) * np.cos(x)


def march_solid(c: float, box: tuple[float, ...], camera: Camera, size: tuple[int, int]) -> np.ndarray:
    """Distance along each pixel's ray to the solid gyroid > c clipped to ``box`` (inf: a miss):
    the box entry where the solid is there (a cap), else the first crossing of f = c inside the
    box, found by fine steps and bisection in float64."""
    eye, dirs = ref.rays(camera.eye, camera.target, camera.up, camera.fov, *size)
    low, high = np.array(box[:3]), np.array(box[3:])
    with np.errstate(divide="ignore", invalid="ignore"):
        a, b = (low - eye) / dirs, (high - eye) / dirs
    enter = np.maximum(np.max(np.minimum(a, b), axis=-1), 0.0)
    leave = np.min(np.maximum(a, b), axis=-1)
    depth = np.full(dirs.shape[:2], np.inf)
    inside = leave > enter
    g0 = gyroid(eye + enter[..., None] * dirs) - c
    depth[inside & (g0 > 0.0)] = enter[inside & (g0 > 0.0)]
    todo = inside & ~(g0 > 0.0)
    step = 0.01  # |grad f| <= 3: no crossing pair closer than this is missed where it matters
    t = enter.copy()
    for _ in range(int(np.max(np.where(todo, leave - enter, 0.0)) / step) + 2):
        t_next = np.minimum(t + step, leave)
        g_next = gyroid(eye + t_next[..., None] * dirs) - c
        crossed = todo & (g_next > 0.0)
        lo, hi = t.copy(), t_next.copy()
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            up = gyroid(eye + mid[..., None] * dirs) - c > 0.0
            hi, lo = np.where(up, mid, hi), np.where(up, lo, mid)
        depth[crossed] = hi[crossed]
        todo &= ~crossed & (t_next < leave)
        t = t_next
        if not todo.any():
            break
    return depth


@pytest.fixture(scope="module")
def solid() -> tuple[Scene, Camera]:
    scene = Scene(surface="gyroid", solid="positive", c=0.2, box=BOX)
    return scene, default_camera(scene, SIZE[0] / SIZE[1])


def test_a_box_clips_and_caps_as_a_float64_march_does(renderer: Renderer, solid):
    scene, camera = solid
    depth = renderer.render(scene, camera, SIZE, "depth").astype(np.float64)
    expected = march_solid(scene.c, BOX, camera, SIZE)
    hit, hit_expected = np.isfinite(depth), np.isfinite(expected)
    assert hit_expected.mean() > 0.3, "the view should show the box"
    assert np.mean(hit == hit_expected) > 0.995
    both = hit & hit_expected
    error = np.abs(depth[both] - expected[both])
    assert np.median(error) < 1e-5 and np.quantile(error, 0.99) < 1e-2, (np.median(error), np.quantile(error, 0.99))


def test_every_hit_lies_in_the_box_and_the_caps_on_its_faces(renderer: Renderer, solid):
    scene, camera = solid
    depth = renderer.render(scene, camera, SIZE, "depth").astype(np.float64)
    side = renderer.render(scene, camera, SIZE, "side")
    eye, dirs = ref.rays(camera.eye, camera.target, camera.up, camera.fov, *SIZE)
    hit = np.isfinite(depth)
    points = eye + depth[hit][:, None] * dirs[hit]
    low, high = np.array(BOX[:3]), np.array(BOX[3:])
    slack = 1e-4 * np.max(high - low)
    assert np.all(points >= low - slack) and np.all(points <= high + slack)
    caps = points[side[hit] == 2.0]
    assert len(caps) > 0.05 * hit.sum(), "a solid cut by the box shows its caps"
    on_face = np.min(np.minimum(np.abs(caps - low), np.abs(caps - high)), axis=-1)
    assert np.all(on_face < slack)


def test_the_cube_as_a_box_draws_what_bounds_draws(renderer: Renderer):
    camera = Camera(eye=(6.0, -5.0, 4.0))
    for scene in (Scene(surface="gyroid", thickness=0.3, bounds=2.0), Scene(bounds=2.0, ground=True)):
        as_box = scene.replace(bounds="cell", box=(-2.0, -2.0, -2.0, 2.0, 2.0, 2.0))
        assert np.array_equal(renderer.render(scene, camera, SIZE, "color"), renderer.render(as_box, camera, SIZE, "color"))


def test_a_box_moved_by_a_period_draws_the_same_seen_from_as_far(renderer: Renderer):
    period = 2.0 * math.pi
    scene = Scene(surface="gyroid", thickness=0.25, box=BOX)
    camera = Camera(eye=(5.0, 6.5, 2.5), target=(0.75, 2.25, -0.375))
    moved = scene.replace(box=tuple(x + period * (i % 3 == 0) for i, x in enumerate(BOX)))
    moved_camera = camera.replace(eye=(camera.eye[0] + period, *camera.eye[1:]), target=(0.75 + period, 2.25, -0.375))
    a = renderer.render(scene, camera, SIZE, "depth")
    b = renderer.render(moved, moved_camera, SIZE, "depth")
    hit = np.isfinite(a) & np.isfinite(b)
    assert np.mean(np.isfinite(a) == np.isfinite(b)) > 0.995 and hit.mean() > 0.2
    assert np.median(np.abs(a[hit] - b[hit])) < 1e-4


def test_the_stored_command_and_the_png_remake_a_box_picture(tmp_path: Path):
    out = tmp_path / "box.png"
    assert raymarch(["render", "--surface", "gyroid", "--solid", "negative", "--box=-1,0.5,-2,2.5,4,1.25",
                     "--size", "40x30", "--ssaa", "1", "-q", "-o", str(out)]) == 0
    command = Image.open(out).text["raymarch:command"]
    assert "--box=-1.0,0.5,-2.0,2.5,4.0,1.25" in command and "--bounds" not in command
    again, from_png = tmp_path / "again.png", tmp_path / "from_png.png"
    assert raymarch([*shlex.split(command)[1:], "-q", "-o", str(again)]) == 0
    assert raymarch(["render", "--from-png", str(out), "-q", "-o", str(from_png)]) == 0
    for path in (again, from_png):
        assert np.array_equal(np.asarray(Image.open(path)), np.asarray(Image.open(out)))
    # A cube given beside a picture's box replaces it.
    assert raymarch(["render", "--from-png", str(out), "--bounds", "2", "-q", "-o", str(tmp_path / "cube.png")]) == 0


@pytest.mark.parametrize("box, words", [
    ("1,2,3,4,5", "must have six numbers"),
    ("0,0,0,1,-1,1", "is empty"),
    ("0,0,0,1,1,2e9", "within +-1e+09"),
    ("0,0,0,1,1,x", "is not X0,Y0,Z0,X1,Y1,Z1"),
])
def test_a_bad_box_is_one_line_and_exit_2(box: str, words: str, tmp_path: Path, capsys):
    assert raymarch(["render", f"--box={box}", "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "--box" in err and words in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "x.png").exists()


def test_a_box_and_a_cube_together_are_refused(tmp_path: Path, capsys):
    assert raymarch(["render", "--box=0,0,0,1,1,1", "--bounds", "2", "-o", str(tmp_path / "x.png")]) == 2
    assert "give one of --box and --bounds" in capsys.readouterr().err
    with pytest.raises(ParameterError, match="box"):
        Scene(box=(0.0, 0.0, 0.0, 1.0, 1.0, 1.0), bounds=2.0)
