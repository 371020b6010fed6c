"""``render --colorbar``: a bar of the colormap beside or below a picture coloured by a scalar,
labelled with the quantity and its range; stored in the PNG so that --from-png redraws it."""

from __future__ import annotations

import json
import shlex
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from raymarch.cli.main import main as raymarch
from raymarch.figures.colorbar import QUANTITIES, geometry, ticks
from raymarch.model.color import COLORMAPS, colormap
from raymarch.model.nodal import COLOR_BY
from raymarch.model.polys import default_color_range
from raymarch.model.scene import Scene

SIZE = (64, 48)


def render(tmp_path: Path, name: str, *options: str) -> tuple[np.ndarray, dict, str]:
    out = tmp_path / name
    assert raymarch(["render", "--size", f"{SIZE[0]}x{SIZE[1]}", "--ssaa", "1", "-q", *options, "-o", str(out)]) == 0
    with Image.open(out) as image:
        return np.asarray(image.convert("RGB")), json.loads(image.text["raymarch:render"]), image.text["raymarch:command"]


def test_a_bar_comes_with_color_by_and_not_without(tmp_path: Path) -> None:
    plain, settings, _ = render(tmp_path, "plain.png")
    assert plain.shape[:2] == (SIZE[1], SIZE[0]) and "colorbar" not in settings
    barred, settings, command = render(tmp_path, "z.png", "--color-by", "z")
    assert barred.shape[0] == SIZE[1] and barred.shape[1] > SIZE[0] + 20  # a strip on the right
    assert settings["colorbar"] == "right" and settings["size"] == list(SIZE)  # the picture's size, not the PNG's
    assert np.array_equal(barred[:, : SIZE[0]], render(tmp_path, "none.png", "--color-by", "z", "--colorbar", "none")[0])
    none, settings, command = render(tmp_path, "none.png", "--color-by", "z", "--colorbar", "none")
    assert none.shape[:2] == (SIZE[1], SIZE[0]) and settings["colorbar"] == "none" and "--colorbar none" in command
    below, settings, _ = render(tmp_path, "below.png", "--color-by", "z", "--colorbar", "bottom")
    assert below.shape[1] == SIZE[0] and below.shape[0] > SIZE[1] + 20 and settings["colorbar"] == "bottom"
    strip = below[SIZE[1]:].astype(int)
    assert (strip.sum(axis=-1) < 200).sum() > 30, "tick labels and the quantity's name are drawn in dark ink"


@pytest.mark.parametrize("place,name", [("right", "viridis"), ("bottom", "magma"), ("right", "gray")])
def test_the_bar_is_the_colormap_sampled_at_its_pixels(tmp_path: Path, place: str, name: str) -> None:
    picture, _, _ = render(tmp_path, "bar.png", "--surface", "gyroid", "--color-by", "mean-curvature", "--colormap", name,
                           "--colorbar", place)
    low, high = default_color_range(Scene(surface="gyroid", color_by="mean-curvature"))
    x0, y0, x1, y1 = geometry(SIZE, place, QUANTITIES["mean-curvature"], low, high).bar
    assert x1 - x0 >= 6 and y1 - y0 >= 6
    bar = picture[y0:y1, x0:x1].astype(int)
    count = (y1 - y0) if place == "right" else (x1 - x0)
    t = (np.arange(count) + 0.5) / count  # each pixel's centre along the bar, low end first
    expected = np.round(colormap(name, t) * 255.0).astype(int)
    if place == "right":  # the high end at the top
        assert np.array_equal(bar, np.broadcast_to(expected[::-1, None, :], bar.shape))
    else:
        assert np.array_equal(bar, np.broadcast_to(expected[None, :, :], bar.shape))
    # The rows just outside the bar are its frame, not the colormap.
    assert not np.array_equal(picture[y0 - 1, x0:x1].astype(int), bar[0])


def test_the_ticks_are_the_range_s_ends_and_round_values_between() -> None:
    marks = ticks(-3.14159, 3.14159)
    assert marks[0] == (-3.14159, "−3.14") and marks[-1] == (3.14159, "3.14")
    assert [text for _, text in marks[1:-1]] == ["−2", "0", "2"]
    assert [text for _, text in ticks(0.0, 1.0)] == ["0", "0.25", "0.5", "0.75", "1"]
    assert set(QUANTITIES) == set(COLOR_BY) - {"side"} and len(COLORMAPS) == 3


def test_the_bar_redraws_from_the_png_and_its_command(tmp_path: Path) -> None:
    first = tmp_path / "first.png"
    options = ["--size", "48x36", "--ssaa", "1", "--color-by", "x", "--color-range=-2,2.5", "--colorbar", "bottom"]
    assert raymarch(["render", *options, "-q", "-o", str(first)]) == 0
    again, replayed = tmp_path / "again.png", tmp_path / "replayed.png"
    assert raymarch(["render", "--from-png", str(first), "-q", "-o", str(again)]) == 0
    command = shlex.split(Image.open(first).text["raymarch:command"])
    assert "--colorbar" in command and command[command.index("--colorbar") + 1] == "bottom"
    assert raymarch([*command[1:], "-q", "-o", str(replayed)]) == 0
    for other in (again, replayed):
        assert np.array_equal(np.asarray(Image.open(first)), np.asarray(Image.open(other))), other.name
    # An option beside --from-png changes only itself: the bar moves, the rest stays.
    moved = tmp_path / "moved.png"
    assert raymarch(["render", "--from-png", str(first), "--colorbar", "right", "-q", "-o", str(moved)]) == 0
    assert Image.open(moved).size[1] == 36 and Image.open(moved).size[0] > 48


def test_a_bar_without_a_scalar_is_refused(tmp_path: Path, capsys) -> None:
    out = tmp_path / "x.png"
    assert raymarch(["render", "--size", "16x12", "--colorbar", "right", "-q", "-o", str(out)]) == 2
    assert not out.exists() and "--colorbar" in capsys.readouterr().err
    assert raymarch(["render", "--size", "16x12", "--color-by", "z", "--colorbar", "bottom", "--aov", "depth",
                     "-q", "-o", str(tmp_path / "d.npy")]) == 2
