"""The command line: what it writes, and how it refuses bad input (one line, status 2, no file)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from raymarch import cli
from raymarch.io.metadata import KEY_CAMERA, KEY_COMMAND, KEY_RENDER, KEY_SCENE, KEY_VERSION, read_png_metadata

SMALL = ["--size", "40x30"]


def run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "raymarch.cli", *args], cwd=cwd, capture_output=True, text=True, timeout=120)


def test_render_writes_png_with_metadata(tmp_path: Path):
    out = tmp_path / "pic.png"
    assert cli.main(["render", "-q", "-o", str(out), *SMALL, "--surface", "triple-cos", "--h", "2.5"]) == 0
    with Image.open(out) as image:
        assert image.size == (40, 30) and image.mode == "RGB"
        text = dict(image.text)
    for key in (KEY_SCENE, KEY_CAMERA, KEY_RENDER, KEY_VERSION, KEY_COMMAND):
        assert key in text
    assert json.loads(text[KEY_SCENE])["h"] == 2.5
    assert text[KEY_COMMAND].startswith("raymarch render --surface triple-cos")
    scene, camera, settings = read_png_metadata(out)
    assert scene.surface == "triple-cos" and scene.h == 2.5 and settings["size"] == [40, 30]
    assert [p.name for p in tmp_path.iterdir()] == ["pic.png"]  # no temporary left behind
    mask = os.umask(0)
    os.umask(mask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~mask


def test_png_says_how_to_make_it_again(tmp_path: Path):
    first = tmp_path / "first.png"
    assert cli.main(["render", "-q", "-o", str(first), *SMALL, "--surface", "lame", "--p", "inf",
                     "--eye", "-4,3,2", "--fov", "50"]) == 0
    with Image.open(first) as image:
        command = image.text[KEY_COMMAND].split()
    again = tmp_path / "again.png"
    assert cli.main([*command[1:], "-q", "-o", str(again)]) == 0
    again_from_png = tmp_path / "again2.png"
    assert cli.main(["render", "-q", "--from-png", str(first), *SMALL, "-o", str(again_from_png)]) == 0
    a, b, c = (np.asarray(Image.open(p)) for p in (first, again, again_from_png))
    assert np.array_equal(a, b) and np.array_equal(a, c)


@pytest.mark.parametrize("aov,shape", [("depth", (30, 40)), ("normal", (30, 40, 3)), ("steps", (30, 40))])
def test_aovs_are_float32_npy(tmp_path: Path, aov: str, shape):
    out = tmp_path / f"{aov}.npy"
    assert cli.main(["render", "-q", "-o", str(out), *SMALL, "--aov", aov]) == 0
    data = np.load(out)
    assert data.dtype == np.float32 and data.shape == shape
    if aov == "depth":
        assert np.isinf(data).any() and np.isfinite(data).any()
    if aov == "normal":
        miss = np.isnan(data[..., 0])
        assert miss.any() and not miss.all()
        assert np.allclose(np.linalg.norm(data[~miss], axis=-1), 1.0, atol=1e-4)
    if aov == "steps":
        assert data.min() >= 0 and data.max() >= 2


def test_default_output_name(tmp_path: Path):
    result = run_cli("render", *SMALL, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "raymarch.png").is_file()
    assert str(tmp_path / "raymarch.png") in result.stdout


BAD_INPUT = [
    (["--s", "1.5"], "--s", "[0, 1]"),
    (["--s", "-0.1"], "--s", "[0, 1]"),
    (["--h", "4.5"], "--h", "[0, 4]"),
    (["--h", "nan"], "--h", "[0, 4]"),
    (["--r", "0"], "--r", "(0, inf)"),
    (["--r", "-1"], "--r", "(0, inf)"),
    (["--p", "0.5"], "--p", "[1, inf]"),
    (["--c", "inf"], "--c", "[-2.95, 2.95]"),
    (["--fov", "180"], "--fov", "(0, 180)"),
    (["--fov", "nan"], "--fov", "(0, 180)"),
    (["--size", "0x10"], "--size", "at least 1"),
    (["--size", "20000x10"], "--size", "1..16384"),
    (["--size", "abc"], "--size", "WIDTHxHEIGHT"),
    (["--surface", "klein"], "--surface", "schwarz"),
    (["--aov", "albedo"], "--aov", "depth"),
    (["--eye", "1,2"], "--eye", "three"),
    (["--eye", "1,2,x"], "--eye", "X,Y,Z"),
    (["--eye", "1,nan,2"], "--eye", "finite"),
    (["--eye", "1,1,1", "--target", "1,1,1"], "--eye", "equals target"),
    (["--up", "1,1,1", "--eye", "2,2,2"], "--up", "parallel"),
    (["--bounds", "-1"], "--bounds", "(0, 1e+09]"),
    (["--bounds", "wide"], "--bounds", "'none'"),
    (["--ssaa", "0"], "--ssaa", "1..8"),
    (["--ssaa", "9"], "--ssaa", "1..8"),
    (["--backend", "glx"], "--backend", "egl"),
]


@pytest.mark.parametrize("args,option,allowed", BAD_INPUT, ids=[" ".join(a) for a, _, _ in BAD_INPUT])
def test_bad_input_one_line_exit_2_no_file(tmp_path: Path, capsys, args, option, allowed):
    out = tmp_path / "out.png"
    assert cli.main(["render", "-o", str(out), "--size", "16x12", *args] if "--size" not in args
                    else ["render", "-o", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert option in err and allowed in err, err
    assert list(tmp_path.iterdir()) == []


SCHWARZ_OUTSIDE = ["2.96", "-2.96", "2.9500001", "3", "-3"]
SCHWARZ_INSIDE = ["2.95", "-2.95", "2.9", "0"]


@pytest.mark.parametrize("level", SCHWARZ_OUTSIDE + SCHWARZ_INSIDE)
def test_schwarz_levels_are_one_range(tmp_path: Path, capsys, level: str):
    """The sham Schwarz surface's levels are [-2.95, 2.95] everywhere: the command line, the
    Scene check, the nodal table and the documents (at +-3 the level set is points)."""
    from raymarch import Scene
    from raymarch.model.errors import ParameterError
    from raymarch.model.nodal import BUILTINS
    from raymarch.model.surfaces import PARAMETERS, SURFACES

    level_parameter = SURFACES["schwarz"].level()
    assert (level_parameter.low, level_parameter.high) == (PARAMETERS["c"].low, PARAMETERS["c"].high)
    assert (level_parameter.low, level_parameter.high) == BUILTINS["schwarz"].level_range == (-2.95, 2.95)
    docs = Path(__file__).resolve().parent.parent / "docs"
    assert "| [-2.95, 2.95] |" in (docs / "surfaces.md").read_text(encoding="utf-8")
    assert "`--c` level in [-2.95, 2.95]" in (docs / "guide.md").read_text(encoding="utf-8")
    out = tmp_path / "out.png"
    status = cli.main(["render", "-q", "-o", str(out), "--size", "16x12", "--surface", "schwarz", f"--c={level}"])
    err = capsys.readouterr().err
    if level in SCHWARZ_OUTSIDE:
        assert status == 2 and err.count("\n") == 1, err
        assert "--c" in err and "[-2.95, 2.95]" in err, err
        assert list(tmp_path.iterdir()) == []
        with pytest.raises(ParameterError):
            Scene(c=float(level))
    else:
        assert status == 0 and out.is_file(), err
        assert Scene(c=float(level)).c == float(level)


def test_unwritable_outputs(tmp_path: Path, capsys):
    assert cli.main(["render", "-o", str(tmp_path / "missing" / "x.png"), *SMALL]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert cli.main(["render", "-o", str(tmp_path / "x.npy"), *SMALL]) == 2
    assert ".png" in capsys.readouterr().err
    assert cli.main(["render", "--aov", "depth", "-o", str(tmp_path / "x.png"), *SMALL]) == 2
    assert ".npy" in capsys.readouterr().err
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):  # root ignores permission bits; use a read-only mount point instead
            target = Path("/proc/raymarch.png")
        else:
            target = locked / "x.png"
        assert cli.main(["render", "-o", str(target), *SMALL]) == 2
        assert "not writable" in capsys.readouterr().err
    finally:
        locked.chmod(0o700)
    assert not any(p.is_file() for p in tmp_path.rglob("*"))


def test_errors_from_the_shell_have_no_traceback(tmp_path: Path):
    result = run_cli("render", "--s", "7", cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0 and "Traceback" not in result.stderr
    assert result.stderr.startswith("raymarch render: error: --s:")
    assert list(tmp_path.iterdir()) == []


def test_negative_vector_spelling(tmp_path: Path):
    a, b = tmp_path / "a.npy", tmp_path / "b.npy"
    assert cli.main(["render", "-q", "--aov", "depth", *SMALL, "--eye", "-7,-5,4", "-o", str(a)]) == 0
    assert cli.main(["render", "-q", "--aov", "depth", *SMALL, "--eye=-7,-5,4", "-o", str(b)]) == 0
    assert np.array_equal(np.load(a), np.load(b))


def test_interrupted_write_leaves_nothing(tmp_path: Path, monkeypatch):
    from raymarch.io import files

    def explode(*args, **kwargs):
        raise KeyboardInterrupt  # after the temporary file is written, before it is renamed

    monkeypatch.setattr(files.os, "replace", explode)
    assert cli.main(["render", "-o", str(tmp_path / "x.png"), *SMALL]) == 130
    assert list(tmp_path.iterdir()) == []


def test_png_encoder_round_trips_pixels_and_text(tmp_path: Path):
    from raymarch.io.png import write_png

    rng = np.random.default_rng(7)
    for shape in [(1, 1, 3), (3, 5, 3), (64, 37, 3)]:
        rgb = rng.integers(0, 256, shape, dtype=np.uint8)
        text = {"raymarch:scene": json.dumps({"texture": "motif-π.png"}), "plain": "ascii only"}
        write_png(tmp_path / "x.png", rgb, text, compress_level=1)
        with Image.open(tmp_path / "x.png") as image:
            image.load()
            assert image.mode == "RGB" and np.array_equal(np.asarray(image), rgb)
            assert image.text == text
