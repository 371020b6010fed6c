"""No picture in docs/ can go stale: each is drawn again from the command stored in it, at its
own size, and compared with the picture pixel by pixel and region by region."""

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
#: A picture drawn again at its own size is the same picture up to float rounding at a few
#: silhouette pixels (measured on llvmpipe, 2026-12-21, every render and figure: mean difference
#: at most 0.02/255, at most 0.1% of pixels off by more than 8/255, no 16x16 block off by more
#: than 4/255 in its mean). A stale one differs over whole regions, often by little: the I-WP
#: solid's picture drawn before 7e3c0bb (faces turned from the light are in their own shadow)
#: darkened two of its caps had mean 1.41/255, 8.1% of pixels off by more than 8/255 (none by
#: more than 32/255) and 10.3% of its blocks off. It passed this test as it was: drawing at a
#: quarter of the size and comparing with the picture shrunk cannot tell these apart, because
#: the smaller render samples differently, so fresh textured pictures differed there as much as
#: that stale one (mean up to 4.4/255, 16% of pixels off by more than 8/255).
MEAN_DIFFERENCE = 0.5
PIXEL_DIFFERENCE, PIXEL_SHARE = 8.0, 0.01
BLOCK, BLOCK_DIFFERENCE, BLOCK_SHARE = 16, 4.0, 0.02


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


def block_means(image: np.ndarray, block: int) -> np.ndarray:
    """The mean colour of each whole block x block square of an (H, W, 3) picture."""
    h, w = image.shape[0] // block * block, image.shape[1] // block * block
    return image[:h, :w].reshape(h // block, block, w // block, block, -1).mean(axis=(1, 3))


def differences(fresh: np.ndarray, expected: np.ndarray) -> tuple[float, float, float]:
    """Mean difference per pixel (largest channel, /255), the share of pixels off by more than
    PIXEL_DIFFERENCE, and the share of BLOCK-sized squares whose mean colour is off by more than
    BLOCK_DIFFERENCE: a region drawn differently, however faintly, where sampling at edges is not."""
    difference = np.abs(fresh - expected).max(axis=-1)
    blocks = np.abs(block_means(fresh, BLOCK) - block_means(expected, BLOCK)).max(axis=-1)
    return float(difference.mean()), float(np.mean(difference > PIXEL_DIFFERENCE)), float(np.mean(blocks > BLOCK_DIFFERENCE))


def test_the_comparison_tells_a_region_drawn_differently_from_sampling() -> None:
    rng = np.random.default_rng(20)
    picture = rng.uniform(0, 255, (240, 320, 3))
    edges = picture.copy()
    edges[rng.random((240, 320)) < 0.005] += 60.0  # a few pixels off, as silhouettes are
    assert differences(edges, picture)[1] < PIXEL_SHARE and differences(edges, picture)[2] < BLOCK_SHARE
    faint = picture.copy()
    faint[40:100, 100:180] -= 6.0  # one face a little darker: no pixel off by more than 8/255
    assert differences(faint, picture)[1] == 0.0 and differences(faint, picture)[2] >= BLOCK_SHARE


def assert_drawn_again(path: Path, tmp_path: Path) -> None:
    """Draw the picture at ``path`` again from its stored command and compare."""
    out = tmp_path / "fresh.png"
    assert raymarch([*stored_command(path), "-o", str(out), "--quiet"]) == 0
    fresh = np.asarray(Image.open(out).convert("RGB"), dtype=np.float64)
    expected = np.asarray(Image.open(path).convert("RGB"), dtype=np.float64)
    assert fresh.shape == expected.shape
    mean, pixels, blocks = differences(fresh, expected)
    remake = f"remake it with .venv/bin/python docs/make_images.py {path.name}"
    assert mean < MEAN_DIFFERENCE, f"{path.name}: mean difference {mean:.2f}/255; {remake}"
    assert pixels < PIXEL_SHARE, f"{path.name}: {pixels:.3f} of pixels differ by more than {PIXEL_DIFFERENCE:g}/255; {remake}"
    assert blocks < BLOCK_SHARE, f"{path.name}: {blocks:.3f} of {BLOCK}x{BLOCK} blocks differ by more than {BLOCK_DIFFERENCE:g}/255; {remake}"


@pytest.mark.parametrize("entry", RENDERS, ids=[str(e["file"]) for e in RENDERS])
def test_a_rendered_picture_is_what_its_stored_command_draws(entry, tmp_path: Path) -> None:
    assert_drawn_again(IMAGES / str(entry["file"]), tmp_path)


@pytest.mark.parametrize("entry", PATTERNS, ids=[str(e["file"]) for e in PATTERNS])
def test_a_pattern_tile_is_the_built_in_pattern(entry) -> None:
    picture = np.asarray(Image.open(IMAGES / str(entry["file"])))
    assert np.array_equal(picture, np.asarray(builtin(str(entry["pattern"]), int(entry["size"]))))  # type: ignore[call-overload]


@pytest.mark.parametrize("entry", FIGURES, ids=[str(e["file"]) for e in FIGURES])
def test_a_figure_is_what_its_stored_command_draws(entry, tmp_path: Path) -> None:
    assert_drawn_again(IMAGES / str(entry["file"]), tmp_path)
