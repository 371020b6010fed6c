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
    from raymarch.model.animation import DEFAULT_FRAMES

    out = tmp_path / "fig9.gif"
    assert cli.main(["figure", "9", "--animate", "-o", str(out), "--ssaa", "1", "--panel-size", "48", "-q"]) == 0
    with Image.open(out) as gif:
        assert gif.n_frames == DEFAULT_FRAMES and gif.size == (48, 48)
    assert cli.main(["figure", "5", "--animate", "-o", str(tmp_path / "x.gif")]) == 2
    assert "only figure 9" in capsys.readouterr().err
    assert not (tmp_path / "x.gif").exists()


def test_figure_9_caption_animate_default_and_figure_animate_are_one_sweep(monkeypatch, tmp_path):
    import re

    from raymarch import cli
    from raymarch.cli import animate
    from raymarch.figures.paper import get_figure
    from raymarch.model.animation import DEFAULT_FRAMES

    caption = get_figure("9").caption
    command = re.search(r"raymarch animate (--[^(]*?)\s*\(", caption).group(1).split()
    default, _ = animate.build_animation(animate.parse_args([]))
    captioned, _ = animate.build_animation(animate.parse_args(command))
    assert captioned.frames == default.frames == DEFAULT_FRAMES
    assert all(captioned.frame(k) == default.frame(k) for k in range(default.frames))
    calls = []
    monkeypatch.setattr(animate, "render_animation", lambda *a, **k: calls.append((a, k)) or 0)
    assert cli.main(["figure", "9", "--animate", "-o", str(tmp_path / "f.gif"), "-q"]) == 0
    assert cli.main(["animate", "-o", str(tmp_path / "f.gif"), "-q"]) == 0
    (fig_args, fig_kw), (anim_args, anim_kw) = calls
    assert fig_args[1:] == anim_args[1:] and fig_kw == anim_kw  # fps, output, size, ssaa, tracing, backend ...
    assert all(fig_args[0].frame(k) == anim_args[0].frame(k) for k in range(default.frames))


# -- figures for print: title, caption, text size, dpi, one colour convention, vector files ---------
def _ink_rows(image, dark: int = 160) -> np.ndarray:
    """Rows of ``image`` with a pixel darker than ``dark`` (text, lines, not the white page)."""
    return np.nonzero((np.asarray(image, int).min(axis=-1) < dark).any(axis=1))[0]


def test_no_title_and_no_caption_remove_their_rows(fc):
    small = dict(panel_size=48, ssaa=1)
    full = build(fc, 7, FigureOptions(**small))
    untitled = build(fc, 7, FigureOptions(**small, title=False))
    bare = build(fc, 7, FigureOptions(**small, caption=False))
    neither = build(fc, 7, FigureOptions(**small, title=False, caption=False))
    head = full.placements[0].y - untitled.placements[0].y   # the title block: its lines and a gap
    tail = full.image.shape[0] - bare.image.shape[0]         # the caption block
    assert head > 0 and tail > 0
    assert untitled.image.shape[0] == full.image.shape[0] - head
    assert neither.image.shape[0] == full.image.shape[0] - head - tail
    assert np.array_equal(untitled.image, full.image[head:])  # exactly the title's rows are gone
    assert np.array_equal(bare.image, full.image[: full.image.shape[0] - tail])
    assert np.array_equal(neither.image, full.image[head : full.image.shape[0] - tail])
    assert len(_ink_rows(full.image[:head])) > 5 and len(_ink_rows(full.image[-tail:])) > 5  # there was text
    gap = untitled.sheet.items[0].y  # the first text is a panel title, below the page's margin
    assert len(_ink_rows(untitled.image[: int(gap)])) == 0
    assert untitled.title == full.title and bare.caption == full.caption  # kept for the file's text chunks
    assert neither.command == "raymarch figure 7 --panel-size 48 --ssaa 1 --no-title --no-caption"


def _text_height(result, text: str) -> int:
    """Rows of ink of the line ``text`` of the figure (its glyphs' height)."""
    from raymarch.figures.layout import Text

    line = next(t for t in result.sheet.items if isinstance(t, Text) and t.text == text)
    rows = _ink_rows(result.image[int(line.y) : int(line.y) + line.font.line_height, : result.image.shape[1]], 200)
    return int(rows.max() - rows.min() + 1)


def test_font_size_sets_the_text_height_in_points(fc):
    from raymarch.figures.layout import Text

    heights = {}
    for points, dpi in ((6.0, None), (12.0, None), (6.0, 192.0)):
        result = build(fc, 5, FigureOptions(panel_size=120, ssaa=1, p=(1.0, 2.0), font_size=points, dpi=dpi))
        pixels = points * (dpi or 96.0) / 72.0                  # PT points at D dpi are PT * D / 72 pixels
        sizes = {t.font.size for t in result.sheet.items if isinstance(t, Text)}
        assert sizes == {round(pixels), round(1.25 * pixels), round(1.5 * pixels)}
        heights[points, dpi] = _text_height(result, "p ∈ [1, 2]")  # a panel's subtitle, in the body text
    assert heights[12.0, None] / heights[6.0, None] == pytest.approx(2.0, rel=0.12)
    assert heights[6.0, 192.0] / heights[6.0, None] == pytest.approx(2.0, rel=0.12)


def test_dpi_is_in_phys_and_scales_the_pixels(tmp_path: Path):
    import struct

    sizes = {}
    for dpi in (96, 192):
        out = tmp_path / f"f{dpi}.png"
        assert cli.main(["figure", "6", "-q", "-o", str(out), "--panel-size", "32", "--ssaa", "1", "--s", "0.5",
                         "--dpi", str(dpi)]) == 0
        data = out.read_bytes()
        at = data.index(b"pHYs")
        per_metre_x, per_metre_y, unit = struct.unpack(">IIB", data[at + 4 : at + 13])
        assert unit == 1 and per_metre_x == per_metre_y == round(dpi / 0.0254)
        assert data.index(b"pHYs") < data.index(b"IDAT")
        with Image.open(out) as image:
            assert image.info["dpi"][0] == pytest.approx(dpi, abs=0.013)  # whole pixels per metre
            sizes[dpi] = image.size
            command = image.text["raymarch:command"]
        assert command.endswith(f"--dpi {dpi}")
    # The same figure on paper: twice the pixels a side (up to the rounding of text sizes).
    assert sizes[192][0] == pytest.approx(2 * sizes[96][0], rel=0.03)
    assert sizes[192][1] == pytest.approx(2 * sizes[96][1], rel=0.03)
    again = tmp_path / "again.png"
    assert cli.main([*command.split()[1:], "-q", "-o", str(again)]) == 0
    assert np.array_equal(np.asarray(Image.open(tmp_path / "f192.png")), np.asarray(Image.open(again)))


def test_every_figure_colours_the_positive_side_alike(fc):
    from raymarch.figures.base import SIDES
    from raymarch.figures.vector import SectionArt

    assert SIDES.positive != SIDES.negative
    seen = 0
    for number in sorted(FIGURES):
        result = build(fc, number, FigureOptions(panel_size=24, ssaa=1))
        for placement in result.placements:
            scene = placement.panel.info.get("scene")
            if scene is None:
                continue
            seen += 1
            assert scene.color_positive == SIDES.positive and scene.color_negative == SIDES.negative, (number, scene)
            art = placement.panel.info.get("vector")
            if isinstance(art, SectionArt):  # the section's fills are the sides' tints
                assert (art.style.fill_positive, art.style.fill_negative) == (SIDES.fill_positive, SIDES.fill_negative)
    assert seen >= 25
    for number in (2, 3, 10):  # the captions that speak of the colours name the convention's
        assert SIDES.positive_name in FIGURES[number].caption and SIDES.negative_name in FIGURES[number].caption


def _svg(path: Path):
    import xml.etree.ElementTree as ET

    return ET.parse(path).getroot()


SVG = "{http://www.w3.org/2000/svg}"


def _panel_paths(root, kind: str):
    """(world points of each polyline, the group's matrix) of every path of ``kind`` (curve,
    section, match), in the world coordinates the SVG writes them in."""
    import re

    found = []
    for group in root.iter(SVG + "g"):
        matrix = group.get("transform")
        if not matrix:
            continue
        a, b, c, d, e, f = (float(v) for v in re.findall(r"[-+0-9.e]+", matrix))
        for path in group.iter(SVG + "path"):
            if path.get("class") != kind:
                continue
            for piece in re.findall(r"M[^M]*", path.get("d")):
                numbers = [float(v) for v in re.findall(r"[-+]?[0-9.]+(?:e[-+]?[0-9]+)?", piece)]
                found.append((np.array(numbers).reshape(-1, 2), (a, d, e, f)))
    return found


def test_vector_figure_curves_lie_on_their_equations(tmp_path: Path):
    cases = [
        # figure, options, the curve's equation g(x, y) = 0 written out in float64
        ("5", ["--p", "1.5"], lambda x, y: np.abs(x) ** 1.5 + np.abs(y) ** 1.5 - 1.0),
        ("6", ["--s", "0.5", "--r", "2"], lambda x, y: np.cos(0.5 * PI * x / 2) + np.cos(0.5 * PI * y / 2) - 1 - math.cos(0.5 * PI)),
        ("7", ["--h", "1.5"], lambda x, y: np.cos(PI * x) + np.cos(PI * y) + 1.5),
    ]
    for number, options, equation in cases:
        out = tmp_path / f"figure_{number}.svg"
        assert cli.main(["figure", number, "-q", "-o", str(out), "--panel-size", "64", "--ssaa", "1", *options]) == 0
        assert not (tmp_path / f"figure_{number}.png").exists()
        root = _svg(out)
        assert root.tag == SVG + "svg" and root.find(SVG + "desc").text.startswith(FIGURES[int(number)].caption)
        paths = _panel_paths(root, "curve")
        points = np.concatenate([p for p, _ in paths])
        assert len(points) > 200, number
        assert np.max(np.abs(equation(points[:, 0], points[:, 1]))) < 1e-6, number
        width, height = (float(v) for v in root.get("viewBox").split()[2:])
        for polyline, (a, d, e, f) in paths:  # y up in the world, down on the page, one scale
            assert a > 0 and d == -a
            page = polyline * (a, d) + (e, f)
            assert np.all((page >= 0) & (page <= (width, height)))
        texts = "".join(t.text or "" for t in root.iter(SVG + "text"))
        assert "0" in texts and "r" in texts                   # the tick labels are text
        metadata = root.find(SVG + "metadata")[0]
        assert metadata.get("command").startswith(f"raymarch figure {number} --")


def test_vector_figure_10_sections_and_embedded_cuts(tmp_path: Path):
    import base64
    import io

    out, png = tmp_path / "f10.svg", tmp_path / "f10.png"
    assert cli.main(["figure", "10", "-q", "-o", str(png), "--vector", str(out), "--panel-size", "64", "--ssaa", "1",
                     "--z", "2pi/3,pi/2", "--dpi", "144"]) == 0
    root = _svg(out)
    z0 = (2 * PI / 3, PI / 2)
    with Image.open(png) as image:
        width, height = image.size
    assert root.get("width") == f"{round(width * 72 / 144, 3):g}pt" and root.get("viewBox") == f"0 0 {width} {height}"
    for kind in ("section", "match"):
        paths = _panel_paths(root, kind)
        assert len(paths) >= 2
        residuals = []
        for polyline, _ in paths:  # z = z0 in (x, y): cos x + cos y + cos z0 = 0, for one of the planes
            residuals.append(min(np.max(np.abs(np.cos(polyline[:, 0]) + np.cos(polyline[:, 1]) + math.cos(z)))
                                 for z in z0))
        assert max(residuals) < 1e-6, kind
    fills = [p for p in root.iter(SVG + "path") if p.get("class") == "fill-positive"]
    assert len(fills) == 2 and all(p.get("fill-rule") == "nonzero" for p in fills)
    images = [i for i in root.iter(SVG + "image")]
    assert len(images) == 2                                    # the two cuts, traced in 3D, as pictures
    data = images[0].get("{http://www.w3.org/1999/xlink}href").split(",", 1)[1]
    with Image.open(io.BytesIO(base64.b64decode(data))) as cut:
        assert cut.size == (96, 96)                            # 64 layout pixels at 144 dpi


def test_gallery_takes_the_print_options(tmp_path: Path):
    folder = tmp_path / "g"
    argv = ["gallery", str(folder), "--figures", "6,9", "-q", "--no-caption", "--dpi", "120", "--font-size", "5", "--svg", *TINY]
    assert cli.main(argv) == 0
    assert sorted(p.name for p in folder.iterdir()) == ["figure_6.png", "figure_6.svg", "figure_9.png", "figure_9.svg",
                                                        "index.html"]
    with Image.open(folder / "figure_6.png") as image:
        assert image.text["raymarch:command"] == ("raymarch figure 6 --panel-size 40 --ssaa 1 --no-caption --font-size 5 "
                                                  "--dpi 120")
        assert image.info["dpi"][0] == pytest.approx(120, abs=0.013)
    index = (folder / "index.html").read_text(encoding="utf-8")
    assert 'href="figure_6.svg"' in index and FIGURES[6].caption[:40] in index.replace("&#x27;", "'")
    assert _svg(folder / "figure_9.svg").find(SVG + "metadata")[0].get("gallery") == "1"
    assert cli.main([*argv, "--overwrite"]) == 0                  # its own SVGs are replaced
    (folder / "figure_6.svg").write_text("<svg/>")                 # someone else's is not
    assert cli.main([*argv, "--overwrite"]) == 2


PRINT_BAD = [
    (["figure", "5", "--font-size", "2"], "--font-size: 2 is outside [4, 72] points"),
    (["figure", "5", "--dpi", "5000"], "--dpi: 5000 is outside [24, 1200]"),
    (["figure", "1", "--dpi", "1200"], "pixels a side; at most 4096"),
    (["figure", "5", "-o", "a.svg", "--vector", "b.svg"], "already the vector figure"),
    (["figure", "5", "--vector", "b.png"], "written as a .svg"),
    (["figure", "9", "--animate", "--no-title"], "--no-title is a print option of the still figure"),
]


@pytest.mark.parametrize("argv,message", PRINT_BAD, ids=[" ".join(a) for a, _ in PRINT_BAD])
def test_bad_print_options_are_one_line_and_write_nothing(tmp_path: Path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err
    assert list(tmp_path.iterdir()) == []


def test_pdf_figure_is_one_page_of_paths_text_and_pictures(tmp_path: Path):
    import re
    import zlib

    out = tmp_path / "f7.pdf"
    assert cli.main(["figure", "7", "-q", "-o", str(out), "--panel-size", "48", "--ssaa", "1", "--h", "1.5",
                     "--dpi", "150"]) == 0
    data = out.read_bytes()
    assert data.startswith(b"%PDF-1.4") and data.rstrip().endswith(b"%%EOF")
    xref = int(data.rsplit(b"startxref", 1)[1].split()[0])
    count = int(data[xref:].split(b"\n")[1].split()[1])
    offsets = [int(line.split()[0]) for line in data[xref:].split(b"\n")[3 : 3 + count - 1]]
    assert all(data[o:].startswith(b"%d 0 obj" % n) for n, o in enumerate(offsets, start=1))  # the table is right
    streams = {}
    for number, body in re.findall(rb"(\d+) 0 obj\n(.*?)\nendobj", data, re.S):
        if b"stream\n" in body:
            head, raw = body.split(b"stream\n", 1)
            raw = raw.rsplit(b"\nendstream", 1)[0]
            streams[int(number)] = (head, zlib.decompress(raw) if b"/FlateDecode" in head else raw)
    fonts = [head for head, _ in streams.values() if b"/Length1" in head]
    assert fonts and all(len(raw) < 200_000 for head, raw in streams.values() if b"/Length1" in head)  # subsets
    assert b"/Subtype /Type0" in data and b"/ToUnicode" in data
    media = re.search(rb"/MediaBox \[0 0 ([0-9.]+) ([0-9.]+)\]", data)
    content = next(raw for _, raw in streams.values() if raw.startswith(b"0.48 0 0 -0.48 0 ")).decode("latin-1")
    height = float(content.split()[5])                         # the sheet's pixels at 150 dpi, y down
    assert float(media.group(2)) == pytest.approx(height) and float(media.group(1)) > 0
    assert content.count(" Tj") > 10                           # titles, labels, legend, caption are text
    command = re.search(rb"/RaymarchCommand <FEFF([0-9A-F]+)>", data).group(1)
    assert bytes.fromhex(command.decode()).decode("utf-16-be") == "raymarch figure 7 --h 1.5 --panel-size 48 --ssaa 1 --dpi 150"
    # The curves are the paths drawn with round caps; their points are on cos(pi x) + cos(pi y) = -1.5.
    points = []
    for block in re.findall(r"q [^\n]* 1 J 1 j\n(.*?)\n[SB] Q", content, re.S):
        points += [tuple(map(float, m)) for m in re.findall(r"(-?[0-9.]+) (-?[0-9.]+) [ml]", block)]
    points = np.array(points)
    assert len(points) > 200
    assert np.max(np.abs(np.cos(PI * points[:, 0]) + np.cos(PI * points[:, 1]) + 1.5)) < 1e-6
