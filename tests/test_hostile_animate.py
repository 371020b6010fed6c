"""Hostile input to the animator: frame folders hold only this animation's frames, inputs are
never outputs, streams are never opened as frames, two animations never share a folder."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import numpy as np
from PIL import Image
from raymarch.animate.runner import animation_key, folder_lock
from raymarch.cli.animate import build_animation
from raymarch.cli.main import build_parser
from raymarch.cli.main import main as raymarch

SMALL = ["--size", "16x12", "--frames", "3", "--ssaa", "1", "-q"]


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


def test_a_stranger_png_in_a_frame_folder_is_never_touched(tmp_path: Path, capsys) -> None:
    folder = tmp_path / "f"
    folder.mkdir()
    stranger = folder / "frame_00002.png"
    Image.fromarray(np.full((12, 16, 3), 200, np.uint8)).save(stranger)
    before = stranger.read_bytes()
    assert raymarch(["animate", *SMALL, "-o", str(folder)]) == 2
    assert "no raymarch frame" in one_line(capsys)
    assert stranger.read_bytes() == before and sorted(p.name for p in folder.iterdir()) == ["frame_00002.png"]
    assert raymarch(["animate", *SMALL, "--overwrite", "-o", str(folder)]) == 2  # not even with --overwrite
    assert stranger.read_bytes() == before


def test_stitch_never_writes_over_its_frames(tmp_path: Path, capsys) -> None:
    folder = tmp_path / "f"
    assert raymarch(["animate", *SMALL, "-o", str(folder)]) == 0
    first = (folder / "frame_00000.png").read_bytes()
    assert raymarch(["animate", "--stitch", str(folder), "-o", str(folder / "frame_00000.png"), "-q"]) == 2
    assert "input" in one_line(capsys)
    assert (folder / "frame_00000.png").read_bytes() == first


def test_a_fifo_among_the_frames_is_not_opened(tmp_path: Path, capsys) -> None:
    folder = tmp_path / "f"
    assert raymarch(["animate", *SMALL, "-o", str(folder)]) == 0
    os.mkfifo(folder / "frame_00003.png")
    assert raymarch(["animate", "--stitch", str(folder), "-o", str(tmp_path / "x.gif"), "-q"]) == 2
    assert "regular file" in one_line(capsys)
    assert not (tmp_path / "x.gif").exists()


def test_two_animations_never_share_a_folder(tmp_path: Path, capsys) -> None:
    folder = tmp_path / "f"
    folder.mkdir()
    other, _ = build_animation(build_parser().parse_args(["animate", "--size", "16x12", "--frames", "3", "--surface", "schwarz",
                                                          "--param", "c", "--from", "0", "--to", "0.5"]))
    from raymarch.model.tracing import Tracing

    entered, release = threading.Event(), threading.Event()

    def hold() -> None:
        with folder_lock(folder, animation_key(other, (16, 12), 1, Tracing())):
            entered.set()
            release.wait(30)

    holder = threading.Thread(target=hold)
    holder.start()
    try:
        assert entered.wait(30)
        assert raymarch(["animate", *SMALL, "-o", str(folder)]) == 2
        assert "another animation" in one_line(capsys)
    finally:
        release.set()
        holder.join()
    assert raymarch(["animate", *SMALL, "-o", str(folder)]) == 0  # once it is done, the folder is free
    assert sorted(p.name for p in folder.iterdir()) == [f"frame_0000{k}.png" for k in range(3)]


def test_frame_rates_a_file_cannot_hold_are_refused(tmp_path: Path, capsys) -> None:
    for fps in ("0.001", "1e-300", "0", "-3", "nan", "5000"):
        assert raymarch(["animate", *SMALL, "--fps", fps, "-o", str(tmp_path / "x.gif")]) == 2
        one_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_a_bad_texture_creates_no_output(tmp_path: Path, capsys) -> None:
    text = tmp_path / "notes.png"
    text.write_text("not an image")
    assert raymarch(["animate", *SMALL, "--texture", str(text), "-o", str(tmp_path / "f")]) == 2
    one_line(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.png"]


def test_validation_costs_nothing_outside_the_range(tmp_path: Path, monkeypatch) -> None:
    """Work is counted, not timed: frames outside --range are never built, not even to check them."""
    from raymarch.model.animation import Animation

    built: list[int] = []
    original = Animation.frame

    def frame(self, index: int):
        built.append(index)
        return original(self, index)

    monkeypatch.setattr(Animation, "frame", frame)
    assert raymarch(["animate", "--size", "8x6", "--ssaa", "1", "-q", "--frames", "100000", "--range", "0:1",
                     "-o", str(tmp_path / "f")]) == 0
    assert [p.name for p in (tmp_path / "f").iterdir()] == ["frame_00000.png"]
    assert len(built) < 20  # the frame drawn, and the ends and middle that name the animation


def test_bench_repeats_are_bounded(capsys) -> None:
    assert raymarch(["bench", "--repeats", "100000"]) == 2
    assert "1..1000" in one_line(capsys)


def test_an_animation_never_writes_over_the_picture_it_starts_from(tmp_path: Path, capsys) -> None:
    picture = tmp_path / "start.png"
    assert raymarch(["render", "--size", "16x12", "--ssaa", "1", "-q", "-o", str(picture)]) == 0
    before = picture.read_bytes()
    assert raymarch(["animate", *SMALL, "--from-png", str(picture), "--orbit", "90", "-o", str(picture)]) == 2
    assert "input" in one_line(capsys)
    assert picture.read_bytes() == before
