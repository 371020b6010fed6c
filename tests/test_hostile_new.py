"""Hostile input to the newer commands (export-mesh, export-html, --section, huge vectors, GPU
picks): exit 2 with one line, no warning leaking out, no input changed, nothing written."""

from __future__ import annotations

import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
from raymarch.cli.main import main as raymarch


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0] and "Warning" not in err[0], err
    return err[0]


@pytest.fixture
def picture(tmp_path: Path) -> Path:
    path = tmp_path / "scene.png"
    assert raymarch(["render", "--size", "16x12", "--ssaa", "1", "-q", "-o", str(path)]) == 0
    return path


def test_export_mesh_never_writes_over_its_input(tmp_path: Path, picture: Path, capsys) -> None:
    disguised = tmp_path / "scene.stl"
    shutil.copy(picture, disguised)
    before = disguised.read_bytes()
    assert raymarch(["export-mesh", "--resolution", "8", "--from-png", str(disguised), "-o", str(disguised)]) == 2
    assert "input" in one_line(capsys) and disguised.read_bytes() == before


@pytest.mark.parametrize("size", ["0", "-1", "nan", "1e300", "1e39", "1e-320"])
def test_export_mesh_cell_sizes_are_printable_ones(tmp_path: Path, size: str, capsys) -> None:
    out = tmp_path / "x.stl"
    assert raymarch(["export-mesh", "--surface", "gyroid", "--thickness", "0.2", "--resolution", "8",
                     "--cell-size", size, "-o", str(out)]) == 2
    assert "--cell-size" in one_line(capsys) and not out.exists()


def test_a_huge_section_normal_is_a_direction_like_any_other(tmp_path: Path, capsys) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy overflow warnings would be errors here
        a, b = tmp_path / "a.png", tmp_path / "b.png"
        common = ["render", "--size", "16x12", "--ssaa", "1", "-q"]
        assert raymarch([*common, "--section", "1e300,1e300,1e300@0", "-o", str(a)]) == 0
        assert raymarch([*common, "--section", "1,1,1@0", "-o", str(b)]) == 0
    from PIL import Image

    assert np.array_equal(np.asarray(Image.open(a)), np.asarray(Image.open(b)))
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("option", ["--bounds=1e300", "--eye=1e300,0,0", "--target=1e300,0,0", "--up=1e300,1e300,1e300"])
def test_huge_coordinates_name_their_own_option(tmp_path: Path, option: str, capsys) -> None:
    assert raymarch(["render", "--size", "16x12", "-q", option, "-o", str(tmp_path / "x.png")]) == 2
    assert option.split("=")[0] in one_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_a_gpu_the_machine_does_not_have_is_bad_input(tmp_path: Path, capsys) -> None:
    assert raymarch(["render", "--size", "16x12", "-q", "--egl-device", "999", "-o", str(tmp_path / "x.png")]) == 2
    assert "--egl-device" in one_line(capsys)


@pytest.mark.parametrize("size", ["100000x100000", "16384x16384"])
def test_export_html_sizes_are_bounded(tmp_path: Path, size: str, capsys) -> None:
    assert raymarch(["export-html", "--size", size, "--ssaa", "8", "-q", "-o", str(tmp_path / "p.html")]) == 2
    assert "--size" in one_line(capsys) and list(tmp_path.iterdir()) == []
