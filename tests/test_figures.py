"""The mucube against its own float64 reference, and ``raymarch figure`` / ``raymarch gallery``:
each figure is made headless, and its panels show what the caption says."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from raymarch import Camera, Scene, cli
from raymarch.figures.base import FigureContext, FigureOptions, figure_name
from raymarch.figures.paper import FIGURES, build
from raymarch.gl.context import ContextError
from raymarch.model.curves import View2D
from raymarch.model.planes import Plane
from raymarch.model.surfaces import SURFACES

import reference_mucube
from reference import rays

PI = math.pi
TINY = ["--panel-size", "40", "--ssaa", "1"]


# -- the mucube ---------------------------------------------------------------------------------
MUCUBE_VIEWS = [
    ("cell", Scene(surface="mucube"), Camera()),
    ("extended-cell", Scene(surface="mucube", bounds=1.3 * PI), Camera(eye=(11.0, 8.5, 7.0))),
    ("2x2x2", Scene(surface="mucube", bounds=2 * PI), Camera(eye=(16.0, 12.0, 10.0))),
    ("tunnel", Scene(surface="mucube", bounds=None), Camera(eye=(0.1, 0.05, 0.02), target=(10.0, 0.6, 0.3), fov=70.0, far=60.0)),
    ("lattice", Scene(surface="mucube", bounds=None), Camera(eye=(2.9, 3.3, 3.0), target=(-3.0, -2.0, -1.0), far=40.0)),
]


@pytest.mark.parametrize("name,scene,camera", MUCUBE_VIEWS, ids=[v[0] for v in MUCUBE_VIEWS])
def test_mucube_depth_matches_reference(any_renderer, name, scene, camera):
    width, height = 64, 48
    origin, directions = rays(camera.eye, camera.target, camera.up, camera.fov, width, height)
    ref = reference_mucube.trace_rays(origin, directions, scene.clip_half_size(), camera.far)
    got = any_renderer.buffers(scene, camera, (width, height))
    ref_hit = np.isfinite(ref.depth)
    assert ref_hit.any()
    assert np.mean(ref_hit == got.hit) >= 0.995
    both = ref_hit & got.hit
    relative = np.abs(got.depth[both] - ref.depth[both]) / ref.depth[both]
    assert np.median(relative) <= 1e-4 and np.mean(relative < 1e-3) >= 0.99
    cosine = np.sum(got.normal[both] * ref.normal[both], axis=-1)
    assert np.mean(cosine > 0.999) >= 0.99
    assert np.mean(got.side[both] == ref.side[both]) >= 0.995


@pytest.fixture(scope="module")
def fc():
    try:
        context = FigureContext("egl")
    except ContextError as error:
        pytest.skip(f"egl backend unavailable here: {error}")
    yield context
    context.release()


@pytest.mark.parametrize("plane", ["z=0.3", "x=1.1", "y=-2.2", "1,2,0.5@0.7"])
def test_mucube_field_is_the_exact_signed_distance(fc, plane):
    plane = Plane.parse(plane)
    view = View2D.square(4.0)
    size = (96, 96)
    data = fc.sections.data(Scene(surface="mucube"), plane, view, size)
    rows, cols = np.mgrid[0 : size[1], 0 : size[0]]
    x, y = view.to_world(cols, rows, size)
    points = plane.point(x, y)
    exact = reference_mucube.signed_distance(points)
    assert np.max(np.abs(data[..., 0] - exact)) < 2e-5
    assert np.all(data[..., 1] <= 1.0 + 1e-5)  # |grad f| in the plane: a distance is Lipschitz 1


def test_mucube_shares_the_sham_schwarz_lattice_and_sides():
    assert SURFACES["mucube"].shader_id == 3 and SURFACES["mucube"].parameters == ()
    assert Scene(surface="mucube").period() == pytest.approx(2 * PI)
    corner, centre, mid1, mid2 = (PI / 2, PI / 2, PI / 2), (PI, PI / 2, 0.0), (2 * PI / 3, 2 * PI / 3, 0.0), (PI, PI / 3, PI / 3)
    for point in (corner, centre):  # square corners and centres lie on both surfaces
        assert abs(np.cos(point).sum()) < 1e-12
        assert reference_mucube.signed_distance(np.array([point]))[0] == pytest.approx(0.0, abs=1e-12)
    for point in (mid1, mid2):  # the edge midpoints of the sham Schwarz squares are near the faces
        assert abs(np.cos(point).sum()) < 1e-12
    rng = np.random.default_rng(1)
    points = rng.uniform(-7.0, 7.0, size=(20000, 3))
    f = np.cos(points).sum(axis=1)
    side = reference_mucube.side(points)
    sure = np.abs(f) > 1.0
    assert np.all(side[sure] == np.sign(f[sure])), "the two sides correspond where f is far from 0"
    assert np.mean(side == np.sign(f)) > 0.9


def test_render_takes_the_mucube(tmp_path: Path):
    out = tmp_path / "mucube.png"
    assert cli.main(["render", "-q", "--surface", "mucube", "--size", "40x30", "-o", str(out)]) == 0
    assert Image.open(out).size == (40, 30)


# -- raymarch figure N --------------------------------------------------------------------------
def saturated(rgb) -> bool:
    """Whether a pixel, or any pixel of a patch, carries a curve's or a surface's colour (the
    backgrounds, grids, axes and sky are grey)."""
    rgb = np.asarray(rgb, dtype=int).reshape(-1, 3)
    return bool(np.any(rgb.max(axis=-1) - rgb.min(axis=-1) > 40))


@pytest.mark.parametrize("number", sorted(FIGURES))
def test_every_figure_is_made_headless(tmp_path: Path, number: int):
    out = tmp_path / f"f{number}.png"
    name = figure_name(number)  # the paper's figures by number, the others by name
    assert cli.main(["figure", name, "-q", "-o", str(out), *TINY]) == 0
    with Image.open(out) as image:
        assert image.mode == "RGB" and image.width >= 40 and image.height >= 40
        text = dict(image.text)
        pixels = np.asarray(image)
    assert text["raymarch:figure"] == str(number)
    assert text["raymarch:command"] == f"raymarch figure {name} --panel-size 40 --ssaa 1"
    assert text["raymarch:caption"]
    assert pixels.std() > 10  # not blank
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


def test_default_output_name_and_the_stored_command_makes_it_again(tmp_path: Path):
    done = subprocess.run([sys.executable, "-m", "raymarch.cli", "figure", "7", *TINY], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "figure_7.png" in done.stdout
    first = tmp_path / "figure_7.png"
    with Image.open(first) as image:
        command = image.text["raymarch:command"].split()
    again = tmp_path / "again.png"
    assert cli.main([*command[1:], "-q", "-o", str(again)]) == 0
    assert np.array_equal(np.asarray(Image.open(first)), np.asarray(Image.open(again)))


def panel_pixel(placement, x: float, y: float):
    view, size = placement.panel.info["view"], placement.panel.info["size"]
    column, row = view.to_pixel(x, y, size)
    return int(round(float(column))), int(round(float(row)))


def figure_rgb(result, placement, x, y):
    """The 3 x 3 pixels of the figure around the world point (x, y) of a 2D panel: a world point
    falls between pixel centres, and a line of 1.5 pixels may only graze the nearest one."""
    column, row = panel_pixel(placement, x, y)
    fx, fy = placement.pixel(column, row)
    return result.image[fy - 1 : fy + 2, fx - 1 : fx + 2]


def test_figure_5_curves_pass_where_they_must(fc):
    result = build(fc, 5, FigureOptions(panel_size=240, ssaa=1))
    upper, lower = result.placements
    assert [c.p for c in upper.panel.info["curves"]][0] == 2.0 and math.isinf(upper.panel.info["curves"][-1].p)
    for placement in (upper, lower):
        for curve in placement.panel.info["curves"]:
            # Each Lamé curve crosses the diagonal at r 2^(-1/p) and passes (r, 0) and (0, r).
            d = curve.r * (2.0 ** (-1.0 / curve.p) if math.isfinite(curve.p) else 1.0)
            assert saturated(figure_rgb(result, placement, d, d)), curve.label
            assert saturated(figure_rgb(result, placement, curve.r, 0.0))
        assert not saturated(figure_rgb(result, placement, 0.3, 0.3))   # inside every curve
        assert not saturated(figure_rgb(result, placement, 1.2, -0.2))  # outside every curve
    # The lower family's tilted square passes (r/2, r/2); the upper family's square (r, r).
    assert saturated(figure_rgb(result, lower, 0.5, 0.5)) and not saturated(figure_rgb(result, upper, 0.5, 0.5))


def test_figure_6_squareness(fc):
    result = build(fc, 6, FigureOptions(panel_size=160, ssaa=1))
    overlay, *singles = result.placements
    assert len(singles) == 5
    circle, *_, square = singles
    c30 = (math.cos(PI / 6), math.sin(PI / 6))
    assert saturated(figure_rgb(result, circle, *c30)) and not saturated(figure_rgb(result, square, *c30))
    assert saturated(figure_rgb(result, square, 0.5, 0.5)) and not saturated(figure_rgb(result, circle, 0.5, 0.5))
    for placement in singles:
        assert saturated(figure_rgb(result, placement, 1.0, 0.0)) and saturated(figure_rgb(result, placement, 0.0, -1.0))
        assert not saturated(figure_rgb(result, placement, 0.2, 0.3))


def test_figure_7_overshoot_recedes(fc):
    result = build(fc, 7, FigureOptions(panel_size=160, ssaa=1))
    overlay, h0, h05, h1, h15, h2 = result.placements
    assert saturated(figure_rgb(result, h0, 0.5, 0.5)) and saturated(figure_rgb(result, h0, 1.5, 0.5))  # periodic
    assert not saturated(figure_rgb(result, h0, 1.0, 1.0))
    # h = 1.5: a loop of radius arccos(0.5)/pi r = r/3 around (r, r), and around (-r, r).
    for cx in (1.0, -1.0):
        assert saturated(figure_rgb(result, h15, cx + 1.0 / 3.0, 1.0))
        assert not saturated(figure_rgb(result, h15, cx, 1.0)) and not saturated(figure_rgb(result, h15, cx + 0.6, 1.0))
    # h = 2: nothing is left but the isolated points (r, r) + 2r Z^2.
    view, size = h2.panel.info["view"], h2.panel.info["size"]
    region = result.image[h2.y : h2.y + h2.height, h2.x : h2.x + h2.width].astype(int)
    ink = np.argwhere(region.max(axis=-1) - region.min(axis=-1) > 40)
    x, y = view.to_world(ink[:, 1], ink[:, 0], size)
    off = np.hypot(x - (np.round((x - 1) / 2) * 2 + 1), y - (np.round((y - 1) / 2) * 2 + 1))
    assert len(ink) <= 36 and np.all(off < 3 * view.pixel_size(size))


def test_figure_10_sections_and_squircles(fc):
    result = build(fc, 10, FigureOptions(panel_size=160, ssaa=1))
    cuts, faces = result.placements[:5], result.placements[5:]
    assert [p.panel.info["plane"].origin[2] for p in faces] == pytest.approx([PI, 2 * PI / 3, PI / 2, PI / 3, 0.0])
    orifice = faces[0]
    assert orifice.panel.info["match"].s == pytest.approx(0.5) and orifice.panel.info["match"].r == pytest.approx(PI / 2)
    dark_or_gold = lambda rgb: int(np.asarray(rgb, int).min()) < 120  # noqa: E731 - the fills are light
    centre = lambda rgb: np.asarray(rgb)[1, 1]  # noqa: E731
    for x, y in ((PI / 2, 0.0), (0.0, -PI / 2), (math.sqrt(2) * PI / 3 / math.sqrt(2),) * 2):
        assert dark_or_gold(figure_rgb(result, orifice, x, y))
    assert not dark_or_gold(figure_rgb(result, orifice, 0.5, 0.4))   # inside: the f > 0 fill
    assert not dark_or_gold(figure_rgb(result, orifice, 2.6, 2.6))   # outside: the f < 0 fill
    inside, outside = centre(figure_rgb(result, orifice, 0.5, 0.4)), centre(figure_rgb(result, orifice, 2.6, 2.6))
    assert inside[0] > inside[2] and outside[2] > outside[0]         # tinted like the two sides
    square = faces[2]                                                # z = pi/2: |x| + |y| = pi
    assert dark_or_gold(figure_rgb(result, square, PI / 2, PI / 2)) and not dark_or_gold(figure_rgb(result, square, 1.0, 1.0))
    for cut in cuts:
        region = result.image[cut.y : cut.y + cut.height, cut.x : cut.x + cut.width].astype(int)
        assert np.mean(region.max(axis=-1) - region.min(axis=-1) > 60) > 0.1  # the surface is there


def test_3d_figures_show_their_surfaces(fc):
    result = build(fc, 8, FigureOptions(panel_size=64, ssaa=1))
    assert len(result.placements) == 8
    for placement in result.placements:
        region = result.image[placement.y : placement.y + placement.height, placement.x : placement.x + placement.width]
        assert saturated(region[32, 32]) and not saturated(region[2, 2])  # shape in the middle, sky in the corner
    result = build(fc, 2, FigureOptions(panel_size=64, ssaa=1))
    assert [p.panel.info["scene"].surface for p in result.placements] == ["mucube", "mucube", "schwarz"]


def test_figures_1_and_4_wear_patterns(fc):
    patterned = build(fc, 1, FigureOptions(panel_size=64, ssaa=1))
    plain = build(fc, 1, FigureOptions(panel_size=64, ssaa=1, texture="none"))
    assert patterned.placements[0].panel.info["scene"].texture == "pinwheel"
    assert plain.placements[0].panel.info["scene"].texture is None
    assert plain.command == "raymarch figure 1 --texture none --panel-size 64 --ssaa 1"
    a, b = patterned.placements[0], plain.placements[0]
    cut = lambda r, p: r.image[p.y : p.y + p.height, p.x : p.x + p.width].astype(int)  # noqa: E731
    assert np.mean(np.abs(cut(patterned, a) - cut(plain, b))) > 5  # the pattern shows
    four = build(fc, 4, FigureOptions(panel_size=48, ssaa=1, texture="tiling46", texture_mode="kaleidoscope"))
    assert {p.panel.info["scene"].texture_mode for p in four.placements} == {"kaleidoscope"}


# -- bad input ----------------------------------------------------------------------------------
BAD = [
    (["figure", "11"], "unknown figure 11; known figures: 1, 2, 3, 4, 5, 6, 7, 8, 9, 10"),
    (["figure", "two"], "known figures: 1, 2, 3"),
    (["figure", "7", "--h", "2.5"], "--h: 2.5 is outside [0, 2]"),
    (["figure", "9", "--h", "0,5"], "--h: 5 is outside [0, 4]"),
    (["figure", "6", "--s", "0.5,1.5"], "--s: 1.5 is outside [0, 1]"),
    (["figure", "5", "--p", "0.5"], "--p: 0.5 is outside [1, inf]"),
    (["figure", "5", "--r", "-1"], "--r: -1 is outside (0, inf)"),
    (["figure", "5", "--r", "nan"], "--r: nan is not allowed"),
    (["figure", "9", "--p", "2"], "figure 9 does not take --p (it takes --h)"),
    (["figure", "1", "--extent", "2"], "figure 1 does not take --extent"),
    (["figure", "7", "--extent", "0"], "--extent: 0 is outside"),
    (["figure", "7", "--h", "0,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8"], "--h: 9 values; at most 8"),
    (["figure", "7", "--h", "a,b"], "is not a comma-separated list"),
    (["figure", "10", "--plane", "w=3"], "--plane"),
    (["figure", "10", "--plane", "0,0,0@1"], "not zero"),
    (["figure", "5", "--panel-size", "4"], "--panel-size: 4 is outside 16..2048"),
    (["figure", "5", "--ssaa", "9"], "--ssaa: 9 is outside 1..8"),
    (["figure", "5", "-o", "out.jpg"], "written as a .png"),
    (["figure", "5", "-o", "missing/out.png"], "does not exist"),
    (["figure", "1", "--texture", "no-such-image.png"], "--texture:"),
    (["figure", "5", "--texture", "pinwheel"], "figure 5 does not take --texture"),
]


@pytest.mark.parametrize("argv,message", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path: Path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and err.startswith("raymarch figure: error:")
    assert list(tmp_path.iterdir()) == []


def test_gallery_writes_figures_and_an_index(tmp_path: Path, capsys):
    folder = tmp_path / "gallery"
    assert cli.main(["gallery", str(folder), "--figures", "5,7,10", *TINY]) == 0
    assert sorted(p.name for p in folder.iterdir()) == ["figure_10.png", "figure_5.png", "figure_7.png", "index.html"]
    index = (folder / "index.html").read_text(encoding="utf-8")
    for number in (5, 7, 10):
        assert f'src="figure_{number}.png"' in index
        assert f"raymarch figure {number} --panel-size 40 --ssaa 1" in index
        assert FIGURES[number].caption.split(":")[0][:30] in index.replace("&#x27;", "'")
    assert "oblique squircle" in index
    assert cli.main(["gallery", str(folder / "figure_5.png")]) == 2
    assert "is not a folder" in capsys.readouterr().err
    assert cli.main(["gallery", str(tmp_path / "g2"), "--figures", "12"]) == 2
    assert not (tmp_path / "g2" / "index.html").exists()


def test_layout_falls_back_to_pillows_font(monkeypatch):
    from raymarch.figures import layout

    monkeypatch.setattr(layout, "_FONT_FILES", ("no-such-font.ttf",))
    monkeypatch.setattr(layout, "_BOLD_FILES", ())
    layout.get_font.cache_clear()
    try:
        font = layout.get_font(14)
        assert not font.unicode and font.text("s = 1/2, r = π/2, p → ∞") == "s = 1/2, r = pi/2, p -> inf"
        panel = layout.Panel(np.zeros((40, 40, 3), np.uint8), "z₀ = π", "−cos z₀", [((1.0, 0.0, 0.0), "h = 2")])
        image, placements = layout.compose([panel, panel], 2, "Figure: π", "caption ∈ ℤ²")
        assert image.shape[2] == 3 and len(placements) == 2 and placements[1].x > placements[0].x
    finally:
        layout.get_font.cache_clear()


def test_figure_9_animated_form_is_the_overshoot_sweep(tmp_path, capsys):
    from PIL import Image
    from raymarch import cli

    out = tmp_path / "fig9.gif"
    assert cli.main(["figure", "9", "--animate", "-o", str(out), "--ssaa", "1", "--panel-size", "48", "-q"]) == 0
    with Image.open(out) as gif:
        assert gif.n_frames == 101 and gif.size == (48, 48)
    assert cli.main(["figure", "5", "--animate", "-o", str(tmp_path / "x.gif")]) == 2
    assert "only figure 9" in capsys.readouterr().err
    assert not (tmp_path / "x.gif").exists()


def test_figure_9_caption_animate_default_and_figure_animate_are_one_sweep(monkeypatch, tmp_path):
    import re

    from raymarch import cli
    from raymarch.cli import animate
    from raymarch.figures.paper import get_figure

    caption = get_figure("9").caption
    command = re.search(r"raymarch animate (--[^(]*?)\s*\(", caption).group(1).split()
    default, _ = animate.build_animation(animate.parse_args([]))
    captioned, _ = animate.build_animation(animate.parse_args(command))
    assert captioned.frames == default.frames == 101
    assert all(captioned.frame(k) == default.frame(k) for k in range(default.frames))
    calls = []
    monkeypatch.setattr(animate, "render_animation", lambda *a, **k: calls.append((a, k)) or 0)
    assert cli.main(["figure", "9", "--animate", "-o", str(tmp_path / "f.gif"), "-q"]) == 0
    assert cli.main(["animate", "-o", str(tmp_path / "f.gif"), "-q"]) == 0
    (fig_args, fig_kw), (anim_args, anim_kw) = calls
    assert fig_args[1:] == anim_args[1:] and fig_kw == anim_kw  # fps, output, size, ssaa, tracing, backend ...
    assert all(fig_args[0].frame(k) == anim_args[0].frame(k) for k in range(default.frames))
