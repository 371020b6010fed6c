"""Path-traced stills (issue 23, docs/math.md §8): one seed gives the same bits (in any tiling),
another seed other bits; the noise falls as 1/sqrt(N); the first hit of every camera ray is the
raster's; a white furnace returns the sky's radiance (energy is conserved); a PNG and its stored
command draw the same bits again; the options are bounded when they are parsed."""

from __future__ import annotations

import shlex
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from raymarch.cli.main import main as raymarch
from raymarch.gl import pathtracer as pathtracer_module
from raymarch.gl.context import ContextError
from raymarch.gl.pathtracer import PathTracer
from raymarch.io.metadata import read_png_metadata
from raymarch.model.camera import Camera
from raymarch.model.errors import ParameterError
from raymarch.model.framing import default_camera
from raymarch.model.pathtracing import MAX_PATH_SAMPLES, PathTracing
from raymarch.model.scene import Scene

SIZE = (32, 24)
WHITE = (1.0, 1.0, 1.0)
#: A bare surface, a capped solid, a sheet, a convex Lame solid, and the unbounded lattice.
SCENES = {
    "bare": Scene(),
    "solid": Scene(surface="gyroid", solid="positive"),
    "sheet": Scene(surface="schwarz-d", thickness=0.3),
    "lame": Scene(surface="lame", p=3.0),
    "unbounded": Scene(bounds=None),
}


def camera_for(scene: Scene) -> Camera:
    if scene.bounds is None:
        return Camera(eye=(0.4, 0.3, 0.2), target=(5.0, 1.5, 0.8), fov=70.0, far=30.0)
    return default_camera(scene, SIZE[0] / SIZE[1], Camera())


@pytest.fixture(scope="module")
def tracer():
    try:
        pt = PathTracer(backend="egl")
    except ContextError as error:
        pytest.skip(f"egl backend unavailable here: {error}")
    yield pt
    pt.release()


def srgb_to_linear64(value: float) -> float:
    """The sRGB decoding, in float64, written out here (not the package's)."""
    return value / 12.92 if value <= 0.04045 else ((value + 0.055) / 1.055) ** 2.4


# -- determinism ----------------------------------------------------------------------------------
def test_one_seed_gives_the_same_bits_and_another_seed_other_bits(tracer, monkeypatch):
    scene, camera = SCENES["solid"], camera_for(SCENES["solid"])
    first = tracer.sums(scene, camera, SIZE, PathTracing(samples=3, seed=11))
    again = tracer.sums(scene, camera, SIZE, PathTracing(samples=3, seed=11))
    other = tracer.sums(scene, camera, SIZE, PathTracing(samples=3, seed=12))
    assert first.tobytes() == again.tobytes()
    assert first.tobytes() != other.tobytes()
    hit = first[..., 3] > 0
    assert np.mean(first[..., :3][hit] != other[..., :3][hit]) > 0.9  # the paths differ, not a few pixels
    # Tiles change neither a pixel's random numbers nor the order of its sum.
    monkeypatch.setattr(pathtracer_module, "PATH_TILE", 10)
    assert len(tracer.tiles(SIZE)) == 12
    assert tracer.sums(scene, camera, SIZE, PathTracing(samples=3, seed=11)).tobytes() == first.tobytes()


def test_each_pass_adds_one_sample_in_a_fixed_order(tracer):
    """Pass i adds sample i of every pixel to the sum of the passes before: a picture can be
    continued, and the float32 sums are those of numpy's additions in that order."""
    scene, camera = SCENES["bare"], camera_for(SCENES["bare"])
    paths = PathTracing(samples=1, seed=5)
    s0 = tracer.sums(scene, camera, SIZE, paths)
    s1 = tracer.sums(scene, camera, SIZE, paths, first=1)
    s2 = tracer.sums(scene, camera, SIZE, paths, first=2)
    assert (s0 + s1 + s2).tobytes() == tracer.sums(scene, camera, SIZE, paths.replace(samples=3)).tobytes()
    assert (s1 + s2).tobytes() == tracer.sums(scene, camera, SIZE, paths.replace(samples=2), first=1).tobytes()
    assert s0.tobytes() != s1.tobytes()


# -- noise ----------------------------------------------------------------------------------------
def noise(tracer: PathTracer, samples: int, pairs: int = 4) -> float:
    """The root mean square of the difference of two independent seeds' pictures, over pixels,
    channels and ``pairs`` pairs of seeds (default scene, linear light)."""
    scene, camera = SCENES["bare"], camera_for(SCENES["bare"])
    squares = []
    for pair in range(pairs):
        a = tracer.linear_color(scene, camera, SIZE, PathTracing(samples=samples, seed=2 * pair + 1))
        b = tracer.linear_color(scene, camera, SIZE, PathTracing(samples=samples, seed=2 * pair + 2))
        squares.append(np.mean((a[..., :3] - b[..., :3]) ** 2))
    return float(np.sqrt(np.mean(squares)))


def test_the_noise_falls_as_one_over_the_square_root_of_the_samples(tracer):
    n4, n16, n64 = noise(tracer, 4), noise(tracer, 16), noise(tracer, 64)
    assert 1.6 < n4 / n16 < 2.5 and 1.6 < n16 / n64 < 2.5, (n4, n16, n64)
    assert 3.2 < n4 / n64 < 5.0, (n4, n64)  # sqrt(16) = 4


# -- the first hit ----------------------------------------------------------------------------------
@pytest.mark.parametrize("name", list(SCENES))
def test_the_first_hit_is_the_rasters(tracer, name):
    scene, camera = SCENES[name], camera_for(SCENES[name])
    raster = tracer.raster.render(scene, camera, SIZE, "depth")
    traced = tracer.depth(scene, camera, SIZE)
    assert np.isfinite(raster).any() and np.array_equal(traced, raster)
    # Sample 0 of every path is that ray: with one sample, coverage is exactly the raster's hits.
    one = tracer.sums(scene, camera, SIZE, PathTracing(samples=1, seed=3))
    assert np.array_equal(one[..., 3] > 0.5, np.isfinite(raster))


def test_the_cli_depth_is_the_rasters(tmp_path: Path):
    common = ["render", "--size", "32x24", "--surface", "gyroid", "--thickness", "0.3", "--aov", "depth", "-q"]
    assert raymarch([*common, "-o", str(tmp_path / "raster.npy")]) == 0
    assert raymarch([*common, "--path-samples", "4", "-o", str(tmp_path / "paths.npy")]) == 0
    assert np.array_equal(np.load(tmp_path / "raster.npy"), np.load(tmp_path / "paths.npy"))


# -- energy -----------------------------------------------------------------------------------------
FURNACE = PathTracing(samples=16, seed=9, key_light=0.0, specular=0.0)


@pytest.mark.parametrize("name", ["bare", "solid", "sheet"])
def test_a_white_furnace_returns_the_skys_radiance(tracer, name):
    """Albedo 1, no key light, a uniform sky: every path carries the sky's radiance back, however
    often it bounces (Russian roulette only adds noise), so every pixel converges to it."""
    grey = 0.8
    expected = srgb_to_linear64(grey)
    scene = SCENES[name].replace(color_positive=WHITE, color_negative=WHITE, cap_color=WHITE,
                                 sky_top=(grey,) * 3, sky_bottom=(grey,) * 3)
    linear = tracer.linear_color(scene, camera_for(scene), SIZE, FURNACE)
    covered = linear[..., 3] == 1.0
    assert covered.mean() > 0.2
    values = linear[..., :3][covered]
    assert abs(values.mean() / expected - 1.0) < 0.02, values.mean() / expected
    assert abs(np.median(values) / expected - 1.0) < 0.02
    assert np.allclose(linear[..., :3][linear[..., 3] == 0.0], expected, rtol=1e-6)  # misses see the sky


def test_a_convex_solid_returns_its_albedo_times_the_sky(tracer):
    """On a convex surface every bounce escapes: each path returns albedo x sky exactly."""
    albedo, sky = 0.5, 0.7
    scene = SCENES["lame"].replace(color_positive=(albedo,) * 3, color_negative=(albedo,) * 3,
                                   sky_top=(sky,) * 3, sky_bottom=(sky,) * 3)
    linear = tracer.linear_color(scene, camera_for(scene), SIZE, FURNACE.replace(samples=4))
    covered = linear[..., 3] == 1.0
    assert covered.sum() > 50
    assert np.allclose(linear[..., :3][covered], srgb_to_linear64(albedo) * srgb_to_linear64(sky), rtol=1e-5)


def test_the_glossy_layer_creates_no_energy(tracer):
    scene = SCENES["bare"].replace(color_positive=WHITE, color_negative=WHITE, sky_top=WHITE, sky_bottom=WHITE)
    linear = tracer.linear_color(scene, camera_for(scene), SIZE, PathTracing(samples=16, seed=4, key_light=0.0))
    values = linear[..., :3][linear[..., 3] == 1.0]
    assert 0.85 < values.mean() < 1.01, values.mean()


def test_the_key_light_and_its_shadows_add_light(tracer):
    scene, camera = SCENES["solid"], camera_for(SCENES["solid"])
    paths = PathTracing(samples=8, seed=2)
    lit = tracer.linear_color(scene, camera, SIZE, paths)[..., :3].mean()
    dark = tracer.linear_color(scene, camera, SIZE, paths.replace(key_light=0.0))[..., :3].mean()
    unshadowed = tracer.linear_color(scene.replace(shadows=False), camera, SIZE, paths)[..., :3].mean()
    assert dark < lit < unshadowed


# -- what the raster draws ----------------------------------------------------------------------------
def test_patterns_colourings_fog_and_transparency_are_traced(tracer):
    camera = camera_for(SCENES["bare"])
    for scene in (Scene(texture="tiling46"), Scene(color_by="z"), Scene(fog=0.3), Scene(surface="gyroid", color_by="mean-curvature")):
        picture = tracer.color(scene, camera, SIZE, PathTracing(samples=2, seed=1))
        assert picture.shape == (24, 32, 3) and picture.std() > 5
    transparent = Scene(transparent=True)
    picture = tracer.color(transparent, camera, SIZE, PathTracing(samples=1))
    raster = tracer.raster.render(transparent, camera, SIZE, "depth")
    assert picture.shape == (24, 32, 4) and np.array_equal(picture[..., 3] == 255, np.isfinite(raster))
    assert np.all(picture[..., 3][~np.isfinite(raster)] == 0)


def test_bad_settings_are_parameter_errors(tracer):
    for changes in ({"samples": 0}, {"samples": MAX_PATH_SAMPLES + 1}, {"samples": 2.5}, {"seed": -1}, {"seed": 2**32},
                    {"specular": float("nan")}, {"max_bounces": 0}):
        with pytest.raises(ParameterError):
            PathTracing(**changes)
    with pytest.raises(ParameterError, match="aov"):
        tracer.render(Scene(), Camera(), SIZE, PathTracing(samples=1), aov="normal")


# -- the command line ---------------------------------------------------------------------------------
def pixels(path: Path) -> bytes:
    return Image.open(path).tobytes()


def test_a_path_traced_png_is_drawn_again_bit_for_bit(tmp_path: Path):
    picture = tmp_path / "picture.png"
    options = ["--size", "32x24", "--surface", "gyroid", "--solid", "negative", "--bounds", "2.5", "--fog", "0.05"]
    assert raymarch(["render", *options, "--path-samples", "3", "--seed", "77", "-o", str(picture), "-q"]) == 0
    _, _, stored = read_png_metadata(picture)
    assert stored["path_samples"] == 3 and stored["seed"] == 77 and stored["ssaa"] == 1
    command = Image.open(picture).text["raymarch:command"]
    words = shlex.split(command)
    assert words[:2] == ["raymarch", "render"] and "--path-samples" in words and "--ssaa" not in words
    from_png, from_command, reseeded = tmp_path / "from_png.png", tmp_path / "from_command.png", tmp_path / "other.png"
    assert raymarch(["render", "--from-png", str(picture), "-o", str(from_png), "-q"]) == 0
    assert raymarch([*words[1:], "-o", str(from_command), "-q"]) == 0
    assert raymarch(["render", "--from-png", str(picture), "--seed", "78", "-o", str(reseeded), "-q"]) == 0
    assert pixels(from_png) == pixels(picture) == pixels(from_command) != pixels(reseeded)


@pytest.mark.parametrize("options, words", [
    (["--path-samples", "0"], ["--path-samples", "0 is outside 1..4096"]),
    (["--path-samples", "4097"], ["--path-samples", "outside 1..4096"]),
    (["--path-samples", "many"], ["--path-samples", "not a whole number"]),
    (["--path-samples", "2", "--seed", "4294967296"], ["--seed", "outside 0..4294967295"]),
    (["--seed", "3"], ["--seed", "--path-samples"]),
    (["--path-samples", "2", "--ssaa", "2"], ["--ssaa", "--path-samples"]),
    (["--path-samples", "2", "--ao-radius", "1"], ["--ao-radius", "--path-samples"]),
    (["--path-samples", "2", "--aov", "normal"], ["--aov", "color, depth"]),
    (["--path-samples", "2", "--section", "z=0"], ["--section", "--path-samples"]),
])
def test_options_are_checked_before_any_work(tmp_path: Path, capsys, options, words):
    out = tmp_path / ("x.npy" if "normal" in options else "x.png")
    assert raymarch(["render", "--size", "8x6", *options, "-o", str(out)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and all(word in lines[0] for word in words), lines
    assert not out.exists()
