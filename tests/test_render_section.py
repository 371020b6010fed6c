"""Cut views headless: ``render --section`` draws what the window's section view shows, with the
matching squircle, redraws from its PNG, and ends a compact surface's sheet at its box."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image
from raymarch import Camera, Scene
from raymarch.cli.main import main as raymarch
from raymarch.gl.context import create_context
from raymarch.gl.sections import SectionRenderer
from raymarch.io.metadata import read_png_metadata
from raymarch.model.planes import Plane, matching_curve


def test_render_section_is_the_cut_view(tmp_path: Path) -> None:
    out = tmp_path / "cut.png"
    assert raymarch(["render", "--section", "z=pi/2", "--size", "48x36", "--ssaa", "2", "-q", "-o", str(out)]) == 0
    plane = Plane.parse("z=pi/2")
    scene, camera, _ = read_png_metadata(out)  # the default view, framed
    assert scene == Scene() and camera.eye != Camera().eye
    ctx = create_context()
    try:
        with SectionRenderer(ctx) as sections:
            expected = sections.cut(scene, camera, plane, (48, 36), matching_curve(scene, plane), ssaa=2)
    finally:
        ctx.release()
    assert np.array_equal(np.asarray(Image.open(out)), expected)
    settings = Image.open(out).text["raymarch:render"]
    assert "squircle" in settings and '"section": "z=' in settings
    again = tmp_path / "again.png"
    assert raymarch(["render", "--from-png", str(out), "-q", "-o", str(again)]) == 0
    assert np.array_equal(np.asarray(Image.open(again)), expected)


def test_a_compact_surface_cut_does_not_tint_the_sky(tmp_path: Path) -> None:
    cut, plain = tmp_path / "cut.png", tmp_path / "plain.png"
    # The old default view, whose top rows are sky (the fitted framing fills them with the surface).
    common = ["--surface", "lame", "--size", "48x36", "--ssaa", "1", "-q", "--eye=8.2,6.4,5.4", "--target=0,0,0"]
    assert raymarch(["render", *common, "--section", "z=1", "-o", str(cut)]) == 0
    assert raymarch(["render", *common, "-o", str(plain)]) == 0
    top = np.asarray(Image.open(cut))[:4].astype(float)
    assert np.abs(top - np.asarray(Image.open(plain))[:4].astype(float)).max() <= 2.0


def test_sections_of_every_kind_of_surface_are_of_that_surface() -> None:
    """The section passes are compiled for the scene's surface, nodal ones included: f on the
    plane z = 0.5 is the hand-written gyroid's (and a blend's is its polynomial's)."""
    from raymarch.model.curves import View2D

    import reference_nodal as nodal_ref

    view, size, plane = View2D.square(3.0), (24, 24), Plane.parse("z=0.5")
    columns, rows = np.meshgrid(np.arange(size[0]), np.arange(size[1]))
    x, y = view.to_world(columns, rows, size)
    points = np.stack([x, y, np.full_like(x, 0.5)], axis=-1)
    ctx = create_context()
    try:
        with SectionRenderer(ctx) as sections:
            gyroid = sections.data(Scene(surface="gyroid", c=0.2), plane, view, size)[..., 0]
            blend = Scene(surface="minimal-p", blend=0.5)
            blended = sections.data(blend, plane, view, size)[..., 0]
    finally:
        ctx.release()
    assert np.allclose(gyroid, nodal_ref.evaluate(nodal_ref.BUILTINS["gyroid"], points) - 0.2, atol=2e-5)
    assert np.allclose(blended, blend.poly().value(points), atol=2e-4)
