"""No picture in docs/ can go stale: each is drawn again from the command stored in it, and
compared with the picture (renders small, figures at their own size)."""

from __future__ import annotations

import re
import shlex
import tomllib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from raymarch.cli.main import main as raymarch
from raymarch.io.textures import builtin

DOCS = Path(__file__).resolve().parent.parent / "docs"
IMAGES = DOCS / "images"
SHRINK = 4


def listed() -> list[dict[str, object]]:
    with open(DOCS / "images.toml", "rb") as handle:
        return list(tomllib.load(handle)["image"])


def stored_command(path: Path) -> list[str]:
    text = Image.open(path).text.get("raymarch:command")
    assert text, f"{path.name} carries no raymarch:command"
    words = shlex.split(text)
    assert words[0] == "raymarch"
    return words[1:]


def test_every_picture_is_listed_with_the_command_that_makes_it() -> None:
    names = {str(entry["file"]) for entry in listed()}
    assert names == {p.name for p in IMAGES.glob("*.png")}
    for entry in listed():
        if "command" in entry:
            listed_words = shlex.split(str(entry["command"]))
            assert stored_command(IMAGES / str(entry["file"]))[0] == listed_words[0]


def test_every_picture_in_the_docs_is_one_of_the_list() -> None:
    names = {str(entry["file"]) for entry in listed()}
    for page in [*DOCS.glob("*.md"), DOCS.parent / "README.md"]:
        for name in re.findall(r"images/([\w.\-]+\.png)", page.read_text()):
            assert name in names, f"{page.name} shows images/{name}, which docs/images.toml does not make"


RENDERS = [e for e in listed() if str(e.get("command", "")).startswith("render")]
FIGURES = [e for e in listed() if str(e.get("command", "")).startswith("figure")]
PATTERNS = [e for e in listed() if "pattern" in e]


@pytest.mark.parametrize("entry", RENDERS, ids=[str(e["file"]) for e in RENDERS])
def test_a_rendered_picture_is_what_its_stored_command_draws(entry, tmp_path: Path) -> None:
    path = IMAGES / str(entry["file"])
    picture = Image.open(path).convert("RGB")
    width, height = picture.size
    words = stored_command(path)
    # A pattern's texels need more pixels than shading does to be filtered alike.
    shrink = 2 if "--texture" in words else SHRINK
    size = words.index("--size")
    words[size + 1] = f"{width // shrink}x{height // shrink}"
    out = tmp_path / "small.png"
    assert raymarch([*words, "-o", str(out), "--quiet"]) == 0
    fresh = np.asarray(Image.open(out).convert("RGB"), dtype=np.float64)
    expected = np.asarray(picture.reduce(shrink), dtype=np.float64)[: fresh.shape[0], : fresh.shape[1]]
    difference = np.abs(fresh - expected).max(axis=-1)
    # Edges differ by the sampling; anything drawn differently differs over whole regions.
    assert difference.mean() < 4.0, f"{path.name}: mean difference {difference.mean():.2f}/255"
    assert np.mean(difference > 32.0) < 0.04, f"{path.name}: {np.mean(difference > 32.0):.3f} of pixels differ"


@pytest.mark.parametrize("entry", PATTERNS, ids=[str(e["file"]) for e in PATTERNS])
def test_a_pattern_tile_is_the_built_in_pattern(entry) -> None:
    picture = np.asarray(Image.open(IMAGES / str(entry["file"])))
    assert np.array_equal(picture, np.asarray(builtin(str(entry["pattern"]), int(entry["size"]))))  # type: ignore[call-overload]


@pytest.mark.parametrize("entry", FIGURES, ids=[str(e["file"]) for e in FIGURES])
def test_a_figure_is_what_its_stored_command_draws(entry, tmp_path: Path) -> None:
    path = IMAGES / str(entry["file"])
    out = tmp_path / "figure.png"
    assert raymarch([*stored_command(path), "-o", str(out), "--quiet"]) == 0
    fresh = np.asarray(Image.open(out).convert("RGB"), dtype=np.float64)
    expected = np.asarray(Image.open(path).convert("RGB"), dtype=np.float64)
    assert fresh.shape == expected.shape
    difference = np.abs(fresh - expected).max(axis=-1)
    assert np.mean(difference > 8.0) < 0.01, f"{path.name}: {np.mean(difference > 8.0):.3f} of pixels differ by more than 8/255"
