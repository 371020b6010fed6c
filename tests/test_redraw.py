"""Pictures redraw exactly: every option that made a picture is in its metadata and in its stored
command, and both give back the same pixels; an option beside --from-png changes only itself."""

from __future__ import annotations

import shlex
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from raymarch.cli.main import main as raymarch

MATRIX = [
    ["--size", "37x23", "--ssaa", "2"],
    ["--size", "30x20", "--ssaa", "1", "--tracer", "taylor", "--max-steps", "40", "--tolerance", "0.002"],
    ["--size", "32x24", "--light=0.2,-0.5,0.8", "--color-positive", "#ff2200", "--color-negative", "0.1,0.9,0.3"],
    ["--size", "32x24", "--background", "0.9,0.9,0.8", "--no-shadows", "--fog", "0.05"],
    ["--size", "32x24", "--background", "transparent", "--surface", "triple-cos", "--h", "2.5"],
    ["--size", "32x24", "--surface", "gyroid", "--thickness", "0.25", "--c", "0.1"],
    ["--size", "32x24", "--formula", "cos 2x + cos y + cos z", "--solid", "positive", "--bounds", "2pi"],
    ["--size", "32x24", "--surface", "neovius", "--color-by", "mean-curvature"],
    ["--size", "40x30", "--surface", "gyroid", "--color-by", "z", "--colorbar", "bottom", "--ao-radius", "2.5"],
    ["--size", "32x24", "--color-by", "x", "--colorbar", "none", "--ssaa", "3"],
    ["--size", "32x24", "--texture", "pinwheel", "--texture-mode", "kaleidoscope", "--colors", "3", "--eye=pi,4.2,0",
     "--target=pi,pi/2,0", "--fov", "60"],
]


def pixels(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path))


@pytest.mark.parametrize("options", MATRIX, ids=[" ".join(o[2:5]) for o in MATRIX])
def test_a_picture_redraws_from_its_metadata_and_its_command(tmp_path: Path, options: list[str]) -> None:
    first = tmp_path / "first.png"
    assert raymarch(["render", *options, "-q", "-o", str(first)]) == 0
    again = tmp_path / "again.png"
    assert raymarch(["render", "--from-png", str(first), "-q", "-o", str(again)]) == 0
    assert np.array_equal(pixels(first), pixels(again))
    command = shlex.split(Image.open(first).text["raymarch:command"])
    assert command[:2] == ["raymarch", "render"]
    replayed = tmp_path / "replayed.png"
    assert raymarch([*command[1:], "-q", "-o", str(replayed)]) == 0
    assert np.array_equal(pixels(first), pixels(replayed))


def test_an_option_beside_from_png_changes_only_itself(tmp_path: Path) -> None:
    first = tmp_path / "first.png"
    assert raymarch(["render", "--size", "40x30", "--ssaa", "2", "--tracer", "cubic", "-q", "-o", str(first)]) == 0
    bigger = tmp_path / "bigger.png"
    assert raymarch(["render", "--from-png", str(first), "--size", "80x60", "-q", "-o", str(bigger)]) == 0
    settings = Image.open(bigger).text["raymarch:render"]
    assert Image.open(bigger).size == (80, 60) and '"ssaa": 2' in settings and '"tracer": "cubic"' in settings


def test_an_animation_frame_redraws_at_its_own_size(tmp_path: Path) -> None:
    frames = tmp_path / "frames"
    assert raymarch(["animate", "--size", "24x18", "--frames", "3", "--ssaa", "2", "-q", "-o", str(frames)]) == 0
    frame = frames / "frame_00001.png"
    again = tmp_path / "again.png"
    assert raymarch(["render", "--from-png", str(frame), "-q", "-o", str(again)]) == 0
    assert Image.open(again).size == (24, 18)
    assert np.array_equal(pixels(frame), pixels(again))


def test_render_refuses_parameters_its_surface_does_not_read(tmp_path: Path, capsys) -> None:
    assert raymarch(["render", "--h", "2", "--size", "8x6", "-q", "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "--h" in err and "schwarz" in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []
