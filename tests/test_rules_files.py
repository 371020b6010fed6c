"""The file rules of issue 22: an output is never an input (through symbolic and hard links), a
command that writes into a folder writes only names it owns there, a file named by a picture's
metadata is a regular file inside the picture's own folder, closed and full standard streams
change neither the work nor the exit status, and the last tracebacks are one-line errors."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from raymarch import Camera, ParameterError, Scene
from raymarch.cli.main import main as raymarch
from raymarch.io.files import InputError, OutputError, atomic_path, check_folder_output, file_inside, same_file
from raymarch.io.metadata import read_png_metadata, write_picture

SMALL = ["--size", "16x12", "--ssaa", "1", "-q"]
TINY_FIGURE = ["--panel-size", "40", "--ssaa", "1", "-q"]


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0] and "Warning" not in err[0], err
    return err[0]


def snapshot(folder: Path) -> dict[str, bytes | str]:
    """Every entry under ``folder`` (links not followed): a file's bytes, or what the entry is."""
    entries: dict[str, bytes | str] = {}
    for path in sorted(folder.rglob("*")):
        name = str(path.relative_to(folder))
        if path.is_symlink():
            entries[name] = f"link to {os.readlink(path)}"
        elif path.is_fifo():
            entries[name] = "fifo"
        elif path.is_dir():
            entries[name] = "folder"
        else:
            entries[name] = path.read_bytes()
    return entries


@pytest.fixture
def picture(tmp_path: Path) -> Path:
    """A small raymarch PNG (an image file that also serves as a texture)."""
    path = tmp_path / "picture.png"
    assert raymarch(["render", "--size", "16x16", "--ssaa", "1", "-q", "-o", str(path)]) == 0  # square: a tile
    return path


# -- rule 1: an output is never an input ----------------------------------------------------------------
def test_same_file_sees_through_symbolic_and_hard_links(tmp_path: Path) -> None:
    real = tmp_path / "real.png"
    real.write_bytes(b"x")
    (tmp_path / "soft.png").symlink_to(real)
    (tmp_path / "chain.png").symlink_to(tmp_path / "soft.png")
    os.link(real, tmp_path / "hard.png")
    (tmp_path / "folder").symlink_to(tmp_path, target_is_directory=True)
    other = tmp_path / "other.png"
    other.write_bytes(b"x")
    for alias in ("soft.png", "chain.png", "hard.png", "folder/real.png", "folder/folder/real.png", "./real.png"):
        assert same_file(tmp_path / alias, real), alias
    assert not same_file(other, real)  # equal bytes, another file
    assert not same_file(tmp_path / "missing.png", real)
    assert not same_file(tmp_path / "folder" / ".." / "real.png", real)  # the link's .., as the kernel reads it
    assert not same_file("bad\0name", real)


def _aliases(texture: Path) -> dict[str, Path]:
    """The texture itself, a symbolic link to it, a hard link to it, and it through a linked folder."""
    folder = texture.parent
    (folder / "soft.png").symlink_to(texture.name)
    os.link(texture, folder / "hard.png")
    (folder / "via").symlink_to(".", target_is_directory=True)
    return {"itself": texture, "symlink": folder / "soft.png", "hard link": folder / "hard.png",
            "linked folder": folder / "via" / texture.name}


@pytest.mark.parametrize("alias", ["itself", "symlink", "hard link", "linked folder"])
def test_figure_never_writes_over_its_texture(tmp_path: Path, picture: Path, alias: str, capsys) -> None:
    output = _aliases(picture)[alias]
    before = snapshot(tmp_path)
    assert raymarch(["figure", "1", *TINY_FIGURE, "--texture", str(picture), "-o", str(output)]) == 2
    assert "--texture input" in one_line(capsys)
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("option", ["--texture", "--from-png"])
@pytest.mark.parametrize("alias", ["itself", "symlink", "hard link"])
def test_a_screenshot_never_writes_over_an_input(tmp_path: Path, picture: Path, option: str, alias: str,
                                                 capsys) -> None:
    output = _aliases(picture)[alias]
    before = snapshot(tmp_path)
    # Refused before any window is opened: this runs where no display is.
    assert raymarch(["view", option, str(picture), "--frames", "1", "--screenshot", str(output)]) == 2
    assert f"{option} input" in one_line(capsys)
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("command", [
    ["render", *SMALL],
    ["export-html", "--size", "16x12", "-q"],
    ["animate", "--surface", "schwarz", "--orbit", "90", "--frames", "2", "--size", "16x12", "-q"],
])
def test_every_drawing_command_refuses_its_texture_through_a_hard_link(tmp_path: Path, picture: Path,
                                                                       command: list[str], capsys) -> None:
    output = _aliases(picture)["hard link"]
    if command[0] == "export-html":
        os.link(picture, output.with_suffix(".html"))
        output = output.with_suffix(".html")
    before = snapshot(tmp_path)
    assert raymarch([*command, "--texture", str(picture), "-o", str(output)]) == 2
    assert "--texture input" in one_line(capsys)
    assert snapshot(tmp_path) == before


def test_a_gallery_never_writes_over_the_texture_it_reads(tmp_path: Path, capsys) -> None:
    from raymarch.figures.base import FigureOptions
    from raymarch.figures.gallery import write_gallery

    folder = tmp_path / "gallery"
    options = FigureOptions(panel_size=40, ssaa=1)
    write_gallery(folder, [1], options, quiet=True)
    texture = folder / "figure_1.png"  # the gallery's own figure, used as the texture of the next
    before = snapshot(tmp_path)
    with pytest.raises(OutputError, match="is the --texture input"):
        write_gallery(folder, [1], FigureOptions(panel_size=40, ssaa=1, texture=str(texture)), quiet=True,
                      overwrite=True)
    assert snapshot(tmp_path) == before


# -- rule 2: writing into a folder ------------------------------------------------------------------------
GALLERY = ["--figures", "5", *TINY_FIGURE]


def test_a_gallery_leaves_a_users_index_and_figures_alone(tmp_path: Path, picture: Path, capsys) -> None:
    folder = tmp_path / "site"
    folder.mkdir()
    (folder / "index.html").write_text("<p>my own page</p>")
    (folder / "notes.txt").write_text("mine")
    before = snapshot(tmp_path)
    for extra in ([], ["--overwrite"]):
        assert raymarch(["gallery", str(folder), *GALLERY, *extra]) == 2
        line = one_line(capsys)
        assert "index.html" in line and "in the way" in line
        assert snapshot(tmp_path) == before
    (folder / "index.html").unlink()
    shutil.copy(picture, folder / "figure_5.png")  # a raymarch PNG, but no gallery's
    before = snapshot(tmp_path)
    for extra in ([], ["--overwrite"]):
        assert raymarch(["gallery", str(folder), *GALLERY, *extra]) == 2
        assert "figure_5.png" in one_line(capsys)
        assert snapshot(tmp_path) == before


@pytest.mark.parametrize("kind", ["fifo", "symlink", "dangling symlink", "folder"])
def test_a_gallery_never_touches_what_is_not_a_file_in_its_way(tmp_path: Path, kind: str, capsys) -> None:
    folder = tmp_path / "site"
    folder.mkdir()
    target = tmp_path / "elsewhere.png"
    target.write_bytes(b"someone else's")
    in_the_way = folder / "figure_5.png"
    if kind == "fifo":
        os.mkfifo(in_the_way)
    elif kind == "symlink":
        in_the_way.symlink_to(target)
    elif kind == "dangling symlink":
        in_the_way.symlink_to(tmp_path / "nothing.png")
    else:
        in_the_way.mkdir()
    before = snapshot(tmp_path)
    for extra in ([], ["--overwrite"]):
        assert raymarch(["gallery", str(folder), *GALLERY, *extra]) == 2
        line = one_line(capsys)
        assert "figure_5.png" in line and "in the way" in line
        assert snapshot(tmp_path) == before


def test_a_gallery_replaces_only_its_own_files_and_only_with_overwrite(tmp_path: Path, capsys) -> None:
    folder = tmp_path / "site"
    assert raymarch(["gallery", str(folder), *GALLERY]) == 0
    assert sorted(p.name for p in folder.iterdir()) == ["figure_5.png", "index.html"]
    (folder / "notes.txt").write_text("mine")
    before = snapshot(tmp_path)
    assert raymarch(["gallery", str(folder), *GALLERY]) == 2  # an earlier run's files: only with --overwrite
    line = one_line(capsys)
    assert "--overwrite" in line and ("figure_5.png" in line or "index.html" in line)
    assert snapshot(tmp_path) == before
    assert raymarch(["gallery", str(folder), *GALLERY, "--overwrite"]) == 0
    assert sorted(p.name for p in folder.iterdir()) == ["figure_5.png", "index.html", "notes.txt"]
    assert (folder / "notes.txt").read_text() == "mine"


def test_a_refused_gallery_leaves_no_folder_behind(tmp_path: Path, capsys) -> None:
    for argv in (["--figures", "5", "--panel-size", "0"], ["--figures", "nan"], ["--figures", "5", "--ssaa", "0"]):
        assert raymarch(["gallery", str(tmp_path / "new" / "site"), *argv]) == 2
        one_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_the_folder_rule_itself(tmp_path: Path) -> None:
    mine, theirs = tmp_path / "mine.txt", tmp_path / "theirs.txt"
    mine.write_text("mine")
    theirs.write_text("theirs")
    owned = lambda path: path.read_text() == "mine"  # noqa: E731
    assert check_folder_output(tmp_path, "new.txt", owned) == tmp_path / "new.txt"
    assert check_folder_output(tmp_path, "mine.txt", owned, overwrite=True) == mine
    with pytest.raises(OutputError, match="earlier run"):
        check_folder_output(tmp_path, "mine.txt", owned)
    with pytest.raises(OutputError, match="not a file this command wrote"):
        check_folder_output(tmp_path, "theirs.txt", owned, overwrite=True)
    (tmp_path / "link.txt").symlink_to(mine)  # a link to its own file is still a link
    with pytest.raises(OutputError, match="symbolic link"):
        check_folder_output(tmp_path, "link.txt", owned, overwrite=True)
    with pytest.raises(OutputError, match="input"):
        check_folder_output(tmp_path, "mine.txt", owned, overwrite=True, inputs=[("--texture", mine)])


def test_atomic_writes_never_replace_what_is_not_a_file(tmp_path: Path) -> None:
    fifo = tmp_path / "fifo.png"
    os.mkfifo(fifo)
    (tmp_path / "folder.png").mkdir()
    for path in (fifo, tmp_path / "folder.png"):
        with pytest.raises(OutputError, match="not a regular file"):
            with atomic_path(path) as temporary:
                temporary.write_bytes(b"x")
    assert fifo.is_fifo() and (tmp_path / "folder.png").is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo.png", "folder.png"]


# -- rule 6: files named by metadata -----------------------------------------------------------------------
def _picture_naming(path: Path, texture: str) -> Path:
    """A raymarch PNG at ``path`` whose metadata names ``texture``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    write_picture(path, np.zeros((6, 8, 3), np.uint8), Scene(texture=texture), Camera())
    return path


@pytest.fixture
def secret(tmp_path: Path, picture: Path) -> Path:
    """An image the user keeps elsewhere, which no picture may open on its own word."""
    private = tmp_path / "private"
    private.mkdir()
    return Path(shutil.copy(picture, private / "secret.png"))


@pytest.mark.parametrize("layout", ["symlink beside", "symlinked folder", "absolute", "dotdot", "link to /etc"])
@pytest.mark.parametrize("command", ["render", "export-html"])
def test_metadata_never_opens_a_file_outside_the_pictures_folder(tmp_path: Path, secret: Path, layout: str,
                                                                 command: str, capsys) -> None:
    shipped = tmp_path / "shipped"
    shipped.mkdir()
    name = {"symlink beside": "tex.png", "symlinked folder": "textures/tex.png", "absolute": str(secret),
            "dotdot": "../private/secret.png", "link to /etc": "shadow.png"}[layout]
    if layout == "symlink beside":
        (shipped / "tex.png").symlink_to(secret)
    elif layout == "symlinked folder":
        (shipped / "textures").symlink_to(secret.parent, target_is_directory=True)
        (secret.parent / "tex.png").write_bytes(secret.read_bytes())
    elif layout == "link to /etc":
        (shipped / "shadow.png").symlink_to("/etc/shadow" if os.path.exists("/etc/shadow") else "/etc/passwd")
    png = _picture_naming(shipped / "scene.png", name)
    before = snapshot(tmp_path)
    out = tmp_path / ("out.html" if command == "export-html" else "out.png")
    argv = [command, "--from-png", str(png), "-o", str(out), "-q"] + (["--ssaa", "1"] if command == "render" else [])
    assert raymarch(argv) == 2
    line = one_line(capsys)
    assert "raymarch:scene" in line and "texture" in line and "--texture" in line
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("kind", ["fifo", "folder", "missing"])
def test_metadata_names_only_a_regular_file(tmp_path: Path, kind: str, capsys) -> None:
    png = _picture_naming(tmp_path / "scene.png", "tex.png")
    if kind == "fifo":
        os.mkfifo(tmp_path / "tex.png")  # never opened: it would block
    elif kind == "folder":
        (tmp_path / "tex.png").mkdir()
    before = snapshot(tmp_path)
    assert raymarch(["render", *SMALL, "--from-png", str(png), "-o", str(tmp_path / "out.png")]) == 2
    assert "raymarch:scene" in one_line(capsys)
    assert snapshot(tmp_path) == before


def test_metadata_may_name_a_file_inside_the_pictures_folder(tmp_path: Path, picture: Path, capsys) -> None:
    folder = tmp_path / "shipped"
    (folder / "textures").mkdir(parents=True)
    shutil.copy(picture, folder / "tex.png")
    shutil.copy(picture, folder / "textures" / "tex.png")
    for name in ("tex.png", "textures/tex.png", "./tex.png"):
        png = _picture_naming(folder / f"scene-{name.replace('/', '-')}.png", name)
        out = tmp_path / "out.png"
        assert raymarch(["render", *SMALL, "--from-png", str(png), "-o", str(out)]) == 0, capsys.readouterr().err
        assert Path(read_png_metadata(out)[0].texture or "").resolve() == (folder / name).resolve()


def test_the_inside_rule_itself(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "a.png").write_bytes(b"x")
    (tmp_path / "up").symlink_to("..", target_is_directory=True)
    (tmp_path / "inner").symlink_to("sub", target_is_directory=True)  # inside, but a link all the same
    assert file_inside(tmp_path, "sub/a.png", "--from-png") == tmp_path / "sub" / "a.png"
    for name, reason in (("", "relative path"), ("/etc/passwd", "relative path"), ("../x.png", "relative path"),
                         ("sub/../../x.png", "relative path"), ("up/sub/a.png", "symbolic link"),
                         ("inner/a.png", "symbolic link"), ("sub", "not a regular file"),
                         ("nope.png", "not there"), ("sub/a.png/b", "not there"), ("a\0b", "relative path")):
        with pytest.raises(InputError, match=reason):
            file_inside(tmp_path, name, "--from-png")


# -- rule 7: closed and full standard streams -------------------------------------------------------------
def _shell(command: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``command`` in sh, raymarch run as ``python -m raymarch``; stderr is captured unless redirected."""
    raymarch_command = f"{sys.executable} -m raymarch"
    return subprocess.run(["sh", "-c", command.replace("raymarch", raymarch_command, 1)], cwd=cwd, text=True,
                          capture_output=True, timeout=240)


@pytest.mark.parametrize("redirect", [">&-", ">/dev/full", "2>&-", "2>/dev/full", ">&- 2>&-"])
def test_closed_or_full_streams_keep_the_exit_status(tmp_path: Path, redirect: str) -> None:
    done = _shell(f"raymarch render --size 16x12 --ssaa 1 -o x.png {redirect}", tmp_path)
    assert done.returncode == 0 and "Traceback" not in done.stderr and (tmp_path / "x.png").is_file(), done.stderr
    assert done.stderr.count("\n") <= 1  # at most: the report was lost
    if redirect == ">/dev/full":
        assert "standard output" in done.stderr
    bad = _shell(f"raymarch render --size 0 -o y.png {redirect}", tmp_path)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and not (tmp_path / "y.png").exists()
    if "2>" in redirect:
        assert bad.stdout == "" and bad.stderr == ""  # the error never lands on standard output
    else:
        assert bad.stderr.count("\n") == 1 and "--size" in bad.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.png"]


def test_a_closed_stdout_fails_only_commands_whose_output_it_is(tmp_path: Path) -> None:
    printed = _shell("raymarch formula 'cos(x) + cos(y) + cos(z)' >&-", tmp_path)
    assert printed.returncode == 1 and printed.stderr.count("\n") == 1 and "standard output" in printed.stderr
    figure = _shell("raymarch figure 5 --panel-size 40 --ssaa 1 -o f.png >/dev/full", tmp_path)
    assert figure.returncode == 0 and (tmp_path / "f.png").is_file() and "Traceback" not in figure.stderr


def test_a_missing_stdout_in_process(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.setattr(sys, "stdout", None)  # what Python makes of a descriptor 1 closed at start
    assert raymarch(["render", "--size", "16x12", "--ssaa", "1", "-o", str(tmp_path / "x.png")]) == 0
    assert (tmp_path / "x.png").is_file()
    assert raymarch(["render", "--size", "0", "-o", str(tmp_path / "y.png")]) == 2
    assert "--size" in one_line(capsys)


# -- rule 12: the last tracebacks --------------------------------------------------------------------------
@pytest.mark.parametrize("option", ["--grid=0", "--grid=-5", "--grid=100000", "--sweep-frames=100000000",
                                    "--repeats=-1"])
def test_bench_refuses_before_any_work(option: str, monkeypatch, capsys) -> None:
    def no_work(*args, **kwargs):
        raise AssertionError("bench must refuse its options before measuring anything")

    monkeypatch.setattr("raymarch.cli.bench.bench_tracers", no_work)
    assert raymarch(["bench", "--size", "8x8", option]) == 2
    assert option.split("=")[0] in one_line(capsys)


@pytest.mark.parametrize("figures", ["nan", "inf", "-inf", "1e300", "-1", "0", "1.5", "12", ",", "five", "5,nan"])
def test_gallery_figures_are_figures(tmp_path: Path, figures: str, capsys) -> None:
    assert raymarch(["gallery", str(tmp_path / "g"), f"--figures={figures}", *TINY_FIGURE]) == 2
    line = one_line(capsys)
    assert "--figures" in line and len(line) < 300
    assert list(tmp_path.iterdir()) == []


def test_gallery_figures_by_name_and_once(tmp_path: Path) -> None:
    from raymarch.cli.figure import _figures

    assert _figures("5,7,5,5.0") == (5, 7)
    assert _figures("sham,10") == (11, 10)


@pytest.mark.parametrize("call", [
    "Explorer('gyroid')", "Explorer(camera='front')", "Explorer(size=('a', 'b'))", "Explorer(size=0)",
    "Explorer(size=(10**9, 1))", "Explorer(tracing='hart')", "Explorer(ssaa=0)",
    "render_html(size=('a', 'b'))", "render_html(size=(1,))", "render_html(size=5)", "render_html(size=(nan, 1))",
    "render_html(size=(100000, 100000))", "render_html(tracing='hart')", "render_html(patterns=5)",
    "render_html(patterns=[5])", "render_html('gyroid')", "show('gyroid')", "show(size=(0, 0))",
])
def test_the_python_api_raises_parameter_errors(call: str) -> None:
    pytest.importorskip("anywidget")
    from raymarch.web.page import render_html
    from raymarch.web.widget import Explorer, show

    with pytest.raises(ParameterError):
        eval(call, {"Explorer": Explorer, "show": show, "render_html": render_html, "nan": math.nan})


@pytest.mark.parametrize("backend", ["x", "", 5, None, "EGL "])
def test_an_unknown_backend_is_a_parameter_error(backend: object) -> None:
    from raymarch import Renderer, render

    for call in (lambda: Renderer(backend=backend), lambda: render(size=(8, 6), backend=backend)):  # type: ignore[arg-type]
        with pytest.raises(ParameterError, match="backend"):
            call()


def test_a_picture_is_saved_only_over_a_regular_file(tmp_path: Path, picture: Path) -> None:
    pytest.importorskip("anywidget")
    from raymarch.web.widget import show

    drawn = show(Scene(texture=str(picture)), size=(8, 6), ssaa=1)
    fifo = tmp_path / "fifo.png"
    os.mkfifo(fifo)
    before = snapshot(tmp_path)
    for path in (fifo, picture):  # a FIFO, and the texture the picture was drawn with
        with pytest.raises(OutputError):
            drawn.save(path)  # type: ignore[union-attr]
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("entry", ["lock folder", "lock fifo", "claim folder", "claim fifo", "temporary fifo"])
def test_odd_entries_in_a_frame_folder_are_left_alone(tmp_path: Path, entry: str, capsys) -> None:
    folder = tmp_path / "frames"
    folder.mkdir()
    name = {"lock folder": ".raymarch.run.0123abcd", "lock fifo": ".raymarch.run.0123abcd",
            "claim folder": ".raymarch.0123456789abcdef.claim", "claim fifo": ".raymarch.0123456789abcdef.claim",
            "temporary fifo": ".frame_00000.png.0123456789abcdef.abcdefgh.tmp"}[entry]
    if entry.endswith("folder"):
        (folder / name).mkdir()
    else:
        os.mkfifo(folder / name)
    status = raymarch(["animate", "--frames", "2", "--size", "16x12", "-q", "-o", str(folder)])
    err = capsys.readouterr().err
    assert status in (0, 2) and "Traceback" not in err and err.count("\n") <= 1, err
    assert (folder / name).is_dir() if entry.endswith("folder") else (folder / name).is_fifo()
    if status == 0:
        assert sorted(p.name for p in folder.iterdir()) == sorted([name, "frame_00000.png", "frame_00001.png"])


@pytest.mark.parametrize("kind", ["fifo", "folder", "dangling symlink"])
def test_a_frame_place_taken_is_one_line(tmp_path: Path, kind: str, capsys) -> None:
    folder = tmp_path / "frames"
    folder.mkdir()
    place = folder / "frame_00001.png"
    if kind == "fifo":
        os.mkfifo(place)
    elif kind == "folder":
        place.mkdir()
    else:
        place.symlink_to(tmp_path / "nowhere.png")
    before = snapshot(tmp_path)
    assert raymarch(["animate", "--frames", "2", "--size", "16x12", "-q", "-o", str(folder)]) == 2
    assert "frame_00001.png" in one_line(capsys)
    assert snapshot(tmp_path) == before
