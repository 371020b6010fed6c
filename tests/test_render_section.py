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
from raymarch.model.planes import Plane, matching_curve


def test_render_section_is_the_cut_view(tmp_path: Path) -> None:
    out = tmp_path / "cut.png"
    assert raymarch(["render", "--section", "z=pi/2", "--size", "48x36", "--ssaa", "2", "-q", "-o", str(out)]) == 0
    scene, camera, plane = Scene(), Camera(), Plane.parse("z=pi/2")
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
    common = ["--surface", "lame", "--size", "48x36", "--ssaa", "1", "-q"]
    assert raymarch(["render", *common, "--section", "z=1", "-o", str(cut)]) == 0
    assert raymarch(["render", *common, "-o", str(plain)]) == 0
    top = np.asarray(Image.open(cut))[:4].astype(float)
    assert np.abs(top - np.asarray(Image.open(plain))[:4].astype(float)).max() <= 2.0
