"""``raymarch animate``: frames as a pure function of their index, pieces and resume, the file
formats, stitching, bad input, and flat memory. Everything is rendered for real, small."""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from raymarch import Camera, Renderer, Scene, cli
from raymarch.cli.animate import build_animation
from raymarch.io.encoders import frame_delay, frame_name, read_frame_text
from raymarch.io.metadata import KEY_SCENE, read_png_metadata
from raymarch.model.animation import DEFAULT_FPS, DEFAULT_FRAMES, Sweep

W, H = 32, 24
SMALL = ["--size", f"{W}x{H}"]


def animate(*args: str) -> int:
    return cli.main(["animate", "-q", *args])


def frames_in(folder: Path) -> list[Path]:
    return sorted(folder.glob("frame_*.png"))


def pixels(path: Path) -> np.ndarray:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"))


def leftovers(folder: Path) -> list[str]:
    """Temporaries or anything else that is not a finished frame."""
    return sorted(p.name for p in folder.iterdir() if not (p.name.startswith("frame_") and p.suffix == ".png"))


def parse(*args: str) -> argparse.Namespace:
    return cli.build_parser().parse_args(["animate", *args])


def gif_durations(path: Path) -> tuple[int, list[int]]:
    with Image.open(path) as image:
        durations = []
        for index in range(image.n_frames):
            image.seek(index)
            image.load()
            durations.append(image.info["duration"])
        return image.n_frames, durations


@pytest.fixture(scope="module")
def full_sweep(tmp_path_factory) -> Path:
    """The default sweep, 5 frames: h = 0, 0.75, 1.5, 2.25, 3."""
    folder = tmp_path_factory.mktemp("full") / "frames"
    assert animate(*SMALL, "--frames", "5", "-o", str(folder)) == 0
    return folder


# -- what each frame is -------------------------------------------------------------------------
def test_frame_count_order_and_metadata(full_sweep: Path):
    files = frames_in(full_sweep)
    assert [p.name for p in files] == [f"frame_{k:05d}.png" for k in range(5)]
    assert leftovers(full_sweep) == []
    for k, path in enumerate(files):
        scene, camera, settings = read_png_metadata(path)
        assert scene.surface == "triple-cos" and scene.s == 1.0 and scene.r == math.pi and scene.bounds == "cell"
        assert scene.h == 3 * k / 4  # exactly h = 3k/(N-1)
        assert settings["frame"] == k and settings["frames"] == 5 and settings["size"] == [W, H]
        assert settings["fps"] == DEFAULT_FPS and settings["animation"]["ssaa"] == 2  # supersampled by default
        assert camera == build_animation(parse(*SMALL, "--frames", "5"))[0].camera  # the default direction, framed
        assert np.allclose(camera.basis()[0], Camera().basis()[0])


def test_frame_values_are_exact():
    args = parse("--param", "h", "--from", "0", "--to", "4", "--frames", "81")
    animation, _ = build_animation(args)
    assert [animation.frame(k).scene.h for k in range(81)] == [4 * k / 80 for k in range(81)]
    assert animation.frame(20).scene.h == 1.0
    one, _ = build_animation(parse("--param", "h", "--from", "0.5", "--to", "4", "--frames", "1"))
    assert one.frame(0).scene.h == 0.5  # N = 1: the start value


def test_defaults_are_figure_9():
    animation, fps = build_animation(parse())
    assert animation.frames == DEFAULT_FRAMES and fps == DEFAULT_FPS
    assert animation.scene.surface == "triple-cos" and (animation.scene.s, animation.scene.r) == (1.0, math.pi)
    assert animation.sweeps == (Sweep("h", 0.0, 3.0),)
    assert animation.frame(0).scene.h == 0.0 and animation.frame(animation.frames - 1).scene.h == 3.0
    assert animation.frame(25).scene.h == 1.0  # the sham Schwarz surface
    assert parse().size is None  # animate picks its own default size


def test_h_1_is_the_sham_schwarz_surface(tmp_path: Path, renderer: Renderer):
    assert animate(*SMALL, "--frames", "4", "--range", "1:2", "-o", str(tmp_path)) == 0  # h = 0, 1, 2, 3
    camera = read_png_metadata(tmp_path / "frame_00001.png")[1]
    schwarz = renderer.render(Scene(surface="schwarz", c=0.0), camera, (W, H), ssaa=2)
    frame = pixels(tmp_path / "frame_00001.png")
    assert read_png_metadata(tmp_path / "frame_00001.png")[0].h == 1.0
    assert np.abs(frame.astype(float) - schwarz.astype(float)).mean() < 1.0  # < 1/255 on [0, 1]


def test_frames_equal_single_renders(full_sweep: Path, renderer: Renderer):
    for k in (0, 3):
        camera = read_png_metadata(full_sweep / frame_name(k, 5))[1]
        still = renderer.render(Scene(surface="triple-cos", h=0.75 * k), camera, (W, H), ssaa=2)
        assert np.array_equal(pixels(full_sweep / frame_name(k, 5)), still)


def test_the_default_sweep_shows_the_surface_in_every_frame(tmp_path: Path, renderer: Renderer):
    """Its first and last frames (h = 0 and h = 3) both draw a good part of the picture; h = 4,
    where the old sweep ended, draws nothing at all."""
    first, last = tmp_path / "first", tmp_path / "last"
    assert animate("--size", "64x64", "--ssaa", "1", "--range", "0:1", "-o", str(first)) == 0
    assert animate("--size", "64x64", "--ssaa", "1", "--range", f"{DEFAULT_FRAMES - 1}:{DEFAULT_FRAMES}", "-o", str(last)) == 0
    for path in (first / frame_name(0, DEFAULT_FRAMES), last / frame_name(DEFAULT_FRAMES - 1, DEFAULT_FRAMES)):
        scene, camera, _ = read_png_metadata(path)
        hit = np.isfinite(renderer.render(scene, camera, (64, 64), "depth"))
        assert hit.mean() > 0.08, (scene.h, hit.mean())
    assert scene.h == 3.0 and not np.isfinite(renderer.render(scene.replace(h=4.0), camera, (64, 64), "depth")).any()


def test_easing_pingpong_and_orbit():
    smooth, _ = build_animation(parse("--param", "c", "--from", "-1", "--to", "1", "--surface", "schwarz",
                                      "--frames", "5", "--ease", "smooth"))
    assert [smooth.frame(k).scene.c for k in range(5)] == pytest.approx([-1, -0.6875, 0, 0.6875, 1])
    loop, _ = build_animation(parse("--param", "h", "--from", "0", "--to", "4", "--frames", "8", "--pingpong"))
    assert [loop.frame(k).scene.h for k in range(8)] == [0, 1, 2, 3, 4, 3, 2, 1]
    orbit, _ = build_animation(parse("--orbit", "360", "--frames", "4", "--eye=4,0,1"))
    eyes = [orbit.frame(k).camera.eye for k in range(4)]
    assert eyes == [pytest.approx(e, abs=1e-12) for e in [(4, 0, 1), (0, 4, 1), (-4, 0, 1), (0, -4, 1)]]
    assert all(orbit.frame(k).scene.h == 1.0 for k in range(4))  # an orbit alone keeps h: the sham Schwarz surface
    quarter, _ = build_animation(parse("--orbit", "90", "--frames", "3", "--eye=4,0,1"))
    assert quarter.frame(2).camera.eye == pytest.approx((0, 4, 1), abs=1e-12)  # a partial orbit reaches its end
    two, _ = build_animation(parse("--param", "h", "--from", "0", "--to", "2", "--param", "r", "--from", "2",
                                   "--to", "3", "--frames", "3"))
    assert [(two.frame(k).scene.h, two.frame(k).scene.r) for k in range(3)] == [(0, 2), (1, 2.5), (2, 3)]


def test_keyframes(tmp_path: Path, full_sweep: Path):
    keys = tmp_path / "keys.toml"
    keys.write_text(
        'fps = 20\n[scene]\nsurface = "triple-cos"\n[camera]\nfov = 40\n'
        "[[keys]]\nframe = 0\nh = 0.0\nfov = 45\nbounds = \"cell\"\n"
        '[[keys]]\nframe = 4\nh = 4.0\n'
        '[[keys]]\nframe = 6\nh = 2.0\nease = "smooth"\nbounds = 2.5\n'
        "[[keys]]\nframe = 8\nh = 0.0\n"
    )
    animation, fps = build_animation(parse("--keyframes", str(keys)))
    assert animation.frames == 9 and fps == 20
    assert [animation.frame(k).scene.h for k in range(9)] == pytest.approx([0, 1, 2, 3, 4, 3, 2, 1, 0])
    assert animation.frame(7).scene.h == pytest.approx(1.0)  # smooth, symmetric at the middle of its segment
    assert animation.frame(5).scene.bounds == "cell" and animation.frame(6).scene.bounds == 2.5  # held
    assert all(animation.frame(k).camera.fov == 45 for k in range(9))  # one key: held all along
    layered = tmp_path / "layered.toml"  # the options given beat the file, which beats --from-png
    layered.write_text('[scene]\nfog = 0.1\nbounds = 3.0\ncolor_positive = [1, 0, 0]\n[[keys]]\nframe = 2\nh = 2\n')
    still = tmp_path / "still.png"
    assert cli.main(["render", "-q", *SMALL, "--surface", "triple-cos", "--fov", "30", "--fog", "0.3", "-o", str(still)]) == 0
    scene = build_animation(parse("--keyframes", str(layered), "--from-png", str(still), "--bounds", "2"))[0].frame(0)
    assert (scene.scene.fog, scene.scene.bounds, scene.scene.color_positive) == (0.1, 2.0, (1.0, 0.0, 0.0))
    assert scene.camera.fov == 30 and scene.scene.surface == "triple-cos" and scene.scene.h == 2
    out, swept = tmp_path / "keyed", tmp_path / "swept"
    # One eye for both: with none, each is framed to what all its own frames draw.
    assert animate(*SMALL, "--keyframes", str(keys), "--range", "0:5", "--eye=8.2,6.4,5.4", "-o", str(out)) == 0
    assert animate(*SMALL, "--frames", "5", "--param", "h", "--from", "0", "--to", "4", "--eye=8.2,6.4,5.4",
                   "-o", str(swept)) == 0
    for k in range(5):  # linear keys 0 -> 4 over frames 0..4 are the sweep of h from 0 to 4 in 5 frames
        assert np.array_equal(pixels(out / frame_name(k, 9)), pixels(swept / frame_name(k, 5)))


# -- pieces, resume, interruption ---------------------------------------------------------------
def test_range_pieces_equal_the_full_run(tmp_path: Path, full_sweep: Path):
    pieces = tmp_path / "pieces"
    assert animate(*SMALL, "--frames", "5", "--range", ":2", "-o", str(pieces)) == 0
    assert [p.name for p in frames_in(pieces)] == ["frame_00000.png", "frame_00001.png"]
    result = subprocess.run([sys.executable, "-m", "raymarch.cli", "animate", "-q", *SMALL, "--frames", "5",
                             "--range", "2:5", "-o", str(pieces)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert [p.name for p in frames_in(pieces)] == [p.name for p in frames_in(full_sweep)]
    for piece, whole in zip(frames_in(pieces), frames_in(full_sweep)):
        assert np.array_equal(pixels(piece), pixels(whole)), piece.name
        assert json.loads(Image.open(piece).text[KEY_SCENE]) == json.loads(Image.open(whole).text[KEY_SCENE])
    assert leftovers(pieces) == []


class CountingRenders:
    """Counts Renderer.render calls; raises KeyboardInterrupt at call number ``fail_at``."""

    def __init__(self, monkeypatch, fail_at: int | None = None):
        self.calls = 0
        self.fail_at = fail_at
        original = Renderer.render

        def render(renderer, *args, **kwargs):
            self.calls += 1
            if self.fail_at is not None and self.calls == self.fail_at:
                raise KeyboardInterrupt
            return original(renderer, *args, **kwargs)

        monkeypatch.setattr(Renderer, "render", render)


def test_resume_after_interruption(tmp_path: Path, full_sweep: Path, monkeypatch, capsys):
    out = tmp_path / "frames"
    counter = CountingRenders(monkeypatch, fail_at=4)  # Ctrl-C while drawing the 4th frame
    assert animate(*SMALL, "--frames", "5", "-o", str(out)) == 130
    assert "interrupted" in capsys.readouterr().err
    assert [p.name for p in frames_in(out)] == [frame_name(k, 5) for k in range(3)]  # the 3 drawn are kept
    assert leftovers(out) == []
    for path in frames_in(out):
        assert read_frame_text(path) is not None  # complete
        assert np.array_equal(pixels(path), pixels(full_sweep / path.name))
    monkeypatch.undo()
    counter = CountingRenders(monkeypatch)
    assert animate(*SMALL, "--frames", "5", "-o", str(out)) == 0
    assert counter.calls == 2  # only the missing frames
    # A frame cut short (as by a crash of something else) is drawn again; a file merely named
    # like a temporary is no run's (no claim proves it) and is left alone (tests/test_rules_runs.py).
    damaged = out / frame_name(1, 5)
    damaged.write_bytes(damaged.read_bytes()[: damaged.stat().st_size // 2])
    (out / f".{frame_name(3, 5)}.x1y2z3.tmp").write_bytes(b"partial")
    assert animate(*SMALL, "--frames", "5", "-o", str(out)) == 0
    assert counter.calls == 3
    assert leftovers(out) == [f".{frame_name(3, 5)}.x1y2z3.tmp"]
    (out / f".{frame_name(3, 5)}.x1y2z3.tmp").unlink()
    for piece, whole in zip(frames_in(out), frames_in(full_sweep)):
        assert np.array_equal(pixels(piece), pixels(whole)), piece.name
    assert animate(*SMALL, "--frames", "5", "-o", str(out)) == 0  # nothing left to do
    assert counter.calls == 3


@pytest.mark.parametrize("signal_name", ["SIGINT", "SIGTERM"])
def test_real_signals_keep_frames_and_leave_no_temporaries(tmp_path: Path, signal_name: str):
    import signal
    import time

    def run_until(out: Path, started) -> subprocess.CompletedProcess:
        # One sample a pixel: frames come fast enough that the signal lands in the loop, not in the imports.
        # The child starts with the signals at their defaults, as from a terminal: a runner started
        # in the background passes SIGINT on ignored, and an ignored signal stays ignored.
        process = subprocess.Popen([sys.executable, "-m", "raymarch.cli", "animate", "-q", "--size", "96x72", "--ssaa",
                                    "1", "--frames", "5000", "-o", str(out)], stdout=subprocess.PIPE,
                                   stderr=subprocess.PIPE, text=True, restore_signals=True,
                                   preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        deadline = time.monotonic() + 120
        while not started() and time.monotonic() < deadline and process.poll() is None:
            time.sleep(0.02)
        process.send_signal(getattr(signal, signal_name))
        out_, err = process.communicate(timeout=60)
        return subprocess.CompletedProcess(process.args, process.returncode, out_, err)

    folder = tmp_path / "frames"
    result = run_until(folder, lambda: len(list(folder.glob("frame_*.png"))) >= 3)
    code = 128 + getattr(signal, signal_name)  # 130 for SIGINT, 143 for SIGTERM
    assert result.returncode == code and "interrupted" in result.stderr, result.stderr
    assert len(frames_in(folder)) >= 3 and leftovers(folder) == []
    assert all(read_frame_text(p) is not None for p in frames_in(folder))
    def clip_started() -> bool:
        try:
            return any(p.name.startswith(".clip.gif.") and p.stat().st_size > 10_000 for p in tmp_path.iterdir())
        except FileNotFoundError:
            return False

    result = run_until(tmp_path / "clip.gif", clip_started)
    assert result.returncode == code, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames"]


def test_folder_of_another_animation_is_refused(tmp_path: Path, full_sweep: Path, capsys):
    out = tmp_path / "frames"
    out.mkdir()
    (out / "frame_00002.png").write_bytes((full_sweep / "frame_00002.png").read_bytes())
    before = (out / "frame_00002.png").read_bytes()
    assert animate(*SMALL, "--frames", "5", "--param", "h", "--from", "0", "--to", "2", "-o", str(out)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "another animation" in err and "--overwrite" in err, err
    assert [p.name for p in out.iterdir()] == ["frame_00002.png"] and (out / "frame_00002.png").read_bytes() == before
    assert animate(*SMALL, "--frames", "5", "--param", "h", "--from", "0", "--to", "2", "-o", str(out), "--overwrite") == 0
    assert read_png_metadata(out / "frame_00002.png")[0].h == 1.0


@pytest.mark.parametrize("suffix", [".gif", ".webp", ".png", ".mp4"])
def test_interrupted_file_leaves_nothing(tmp_path: Path, monkeypatch, suffix: str):
    CountingRenders(monkeypatch, fail_at=3)
    assert animate(*SMALL, "--frames", "5", "-o", str(tmp_path / f"clip{suffix}")) == 130
    assert list(tmp_path.iterdir()) == []


def test_encoder_failure_is_one_line(tmp_path: Path, monkeypatch, capsys):
    from raymarch.io import encoders

    def full_disk(self, frame, rgb):
        raise encoders.OutputError("-o", "cannot write frame (No space left on device)")

    monkeypatch.setattr(encoders.FolderSink, "prepare", full_disk)
    assert animate(*SMALL, "--frames", "5", "-o", str(tmp_path / "frames")) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "No space left" in err
    assert frames_in(tmp_path / "frames") == []


# -- file formats -------------------------------------------------------------------------------
@pytest.mark.parametrize("suffix", [".gif", ".webp", ".png"])
@pytest.mark.parametrize("fps", [20.0, 30.0])
def test_animated_images_count_and_durations(tmp_path: Path, suffix: str, fps: float):
    out = tmp_path / f"sweep{suffix}"
    assert animate(*SMALL, "--frames", "6", "--fps", f"{fps:g}", "-o", str(out)) == 0
    count, durations = gif_durations(out)
    assert count == 6
    if suffix == ".gif":
        assert durations == [10 * frame_delay(k, fps, 100) for k in range(6)]
    elif suffix == ".webp":
        assert durations == [frame_delay(k, fps, 1000) for k in range(6)]
    else:
        assert durations == [pytest.approx(1000 / fps)] * 6
    assert sum(durations) == pytest.approx(6000 / fps, abs=1)
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


def test_apng_frames_are_lossless(tmp_path: Path, full_sweep: Path):
    out = tmp_path / "sweep.png"
    assert animate(*SMALL, "--frames", "5", "-o", str(out)) == 0
    with Image.open(out) as image:
        assert image.n_frames == 5 and getattr(image, "is_animated", False)
        for k in range(5):
            image.seek(k)
            assert np.array_equal(np.asarray(image.convert("RGB")), pixels(full_sweep / frame_name(k, 5))), k


def test_gif_frames_look_like_the_frames(tmp_path: Path, full_sweep: Path):
    out = tmp_path / "sweep.gif"
    assert animate(*SMALL, "--frames", "5", "-o", str(out)) == 0
    with Image.open(out) as image:
        for k in range(5):
            image.seek(k)
            diff = np.abs(np.asarray(image.convert("RGB")).astype(float) - pixels(full_sweep / frame_name(k, 5)))
            assert diff.mean() < 3.0, k  # quantised to 256 colours


@pytest.mark.parametrize("suffix", [".gif", ".png", ""])
def test_worker_threads_keep_frame_order(tmp_path: Path, suffix: str):
    one, many = tmp_path / f"one{suffix}", tmp_path / f"many{suffix}"
    assert animate(*SMALL, "--frames", "12", "--threads", "1", "-o", str(one)) == 0
    assert animate(*SMALL, "--frames", "12", "--threads", "4", "--queue", "2", "-o", str(many)) == 0
    if suffix:
        assert one.read_bytes() == many.read_bytes()
    else:
        assert [pixels(p).tobytes() for p in frames_in(one)] == [pixels(p).tobytes() for p in frames_in(many)]


@pytest.mark.parametrize("size", ["32x24", "33x25"])
def test_mp4_frame_count(tmp_path: Path, size: str):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "sweep.mp4"
    assert animate("--size", size, "--frames", "7", "--fps", "14", "-o", str(out)) == 0
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert frames == 7 and seconds == pytest.approx(0.5, abs=0.08)
    assert [p.name for p in tmp_path.iterdir()] == ["sweep.mp4"]


def test_mp4_without_the_video_extra(tmp_path: Path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import fails
    assert animate(*SMALL, "--frames", "3", "-o", str(tmp_path / "x.mp4")) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and ".[video]" in err and "imageio-ffmpeg" in err, err
    assert list(tmp_path.iterdir()) == []


def test_stitch(tmp_path: Path, full_sweep: Path, capsys):
    gif = tmp_path / "joined.gif"
    assert animate("--stitch", str(full_sweep), "-o", str(gif)) == 0
    assert gif_durations(gif) == (5, [40] * 5)  # the fps stored in the frames
    assert animate("--stitch", str(full_sweep), "--range", "1:4", "--fps", "10", "-o", str(tmp_path / "part.webp")) == 0
    assert gif_durations(tmp_path / "part.webp") == (3, [100] * 3)
    if pytest.importorskip("imageio_ffmpeg"):
        import imageio_ffmpeg

        assert animate("--stitch", str(full_sweep), "-o", str(tmp_path / "joined.mp4")) == 0
        assert imageio_ffmpeg.count_frames_and_secs(str(tmp_path / "joined.mp4"))[0] == 5
    gappy = tmp_path / "gappy"
    gappy.mkdir()
    for k in (0, 1, 4):
        (gappy / frame_name(k, 5)).write_bytes((full_sweep / frame_name(k, 5)).read_bytes())
    capsys.readouterr()
    assert animate("--stitch", str(gappy), "-o", str(tmp_path / "gappy.gif")) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "2..3" in err and "--range" in err, err
    assert not (tmp_path / "gappy.gif").exists()


# -- the command line ---------------------------------------------------------------------------
def test_default_output_in_the_current_folder(tmp_path: Path):
    result = subprocess.run([sys.executable, "-m", "raymarch.cli", "animate", *SMALL, "--frames", "3"],
                            cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["raymarch.gif"]
    assert str(tmp_path / "raymarch.gif") in result.stdout
    assert "frame" not in result.stderr  # no progress bar: not a terminal


def test_progress_bar_only_on_a_terminal(tmp_path: Path, monkeypatch, capsys):
    assert cli.main(["animate", *SMALL, "--frames", "3", "-o", str(tmp_path / "a.gif")]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and "a.gif" in captured.out
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert cli.main(["animate", *SMALL, "--frames", "3", "-o", str(tmp_path / "b.gif")]) == 0
    assert "frame" in capsys.readouterr().err  # tqdm: 3/3 [..., frame/s]
    assert cli.main(["animate", "-q", *SMALL, "--frames", "3", "-o", str(tmp_path / "c.gif")]) == 0
    assert capsys.readouterr() == ("", "")


BAD_INPUT = [
    (["--param", "q", "--from", "0", "--to", "1"], "--param", "c, s, r, h, p"),
    (["--param", "h", "--from", "0", "--to", "5"], "--to", "[0, 4]"),
    (["--param", "h", "--from", "-1", "--to", "4"], "--from", "[0, 4]"),
    (["--param", "s", "--from", "0", "--to", "1.5"], "--to", "[0, 1]"),
    (["--param", "p", "--from", "1", "--to", "inf", "--surface", "lame"], "--to", "finite"),
    (["--param", "c", "--from", "0", "--to", "1"], "--param", "does not read c"),
    (["--param", "h", "--from", "0"], "--param", "--to"),
    (["--from", "0", "--to", "1"], "--from", "--param"),
    (["--param", "h", "--from", "0", "--to", "1", "--param", "h", "--from", "1", "--to", "2"], "--param", "twice"),
    (["--surface", "schwarz"], "nothing to animate", "--param"),
    (["--h", "2"], "--h", "--param h"),
    (["--frames", "0"], "--frames", "1..100000"),
    (["--frames", "-3"], "--frames", "1..100000"),
    (["--range", "5"], "--range", "START:STOP"),
    (["--range", "3:2"], "--range", "START:STOP"),
    (["--range", "0:9", "--frames", "5"], "--range", "<= 5"),
    (["--range", "a:b"], "--range", "START:STOP"),
    (["--fps", "0"], "--fps", "(0, 1000]"),
    (["--fps", "nan"], "--fps", "(0, 1000]"),
    (["--fps", "200"], "--fps", "GIF"),
    (["--ssaa", "0"], "--ssaa", "1..8"),
    (["--size", "0x3"], "--size", "at least 1"),
    (["--size", "20000x10"], "--size", "1.."),
    (["--orbit", "inf"], "--orbit", "finite"),
    (["--eye", "1,1,1", "--target", "1,1,1"], "--eye", "equals target"),
    (["--ease", "bouncy"], "--ease", "linear"),
    (["--compress-level", "12"], "--compress-level", "0..9"),
    (["--threads", "0"], "--threads", "1..64"),
    (["--param", "fov", "--from", "30", "--to", "190", "--frames", "9"], "--fov", "frame"),
]


@pytest.mark.parametrize("args,option,allowed", BAD_INPUT, ids=[" ".join(a) for a, _, _ in BAD_INPUT])
def test_bad_input_one_line_exit_2_nothing_written(tmp_path: Path, monkeypatch, capsys, args, option, allowed):
    monkeypatch.chdir(tmp_path)
    size = [] if "--size" in args else SMALL
    assert cli.main(["animate", *size, "--frames", "3", *args] if "--frames" not in args
                    else ["animate", *size, *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert err.startswith("raymarch animate: error: ") and option in err and allowed in err, err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("target,message", [
    ("missing/frames", "does not exist"),
    ("missing/x.gif", "does not exist"),
    ("clip.avi", "unknown output type"),
    ("afile", "not a folder"),
])
def test_bad_outputs(tmp_path: Path, capsys, target: str, message: str):
    if target == "afile":
        (tmp_path / "afile").write_bytes(b"")
    before = sorted(tmp_path.iterdir())
    assert animate(*SMALL, "--frames", "3", "-o", str(tmp_path / target)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert sorted(tmp_path.iterdir()) == before


def test_unwritable_output(tmp_path: Path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        target = Path("/proc/raymarch-frames") if os.access(locked, os.W_OK) else locked / "frames"
        assert animate(*SMALL, "--frames", "3", "-o", str(target)) == 2
        assert "not writable" in capsys.readouterr().err
        target = Path("/proc/raymarch.gif") if os.access(locked, os.W_OK) else locked / "x.gif"
        assert animate(*SMALL, "--frames", "3", "-o", str(target)) == 2
        assert "not writable" in capsys.readouterr().err
    finally:
        locked.chmod(0o700)
    assert list(locked.iterdir()) == []


@pytest.mark.parametrize("content,message", [
    ("frames = 0\n", "frames"),
    ("[[keys]]\nframe = 0\nq = 1\n", "unknown field(s) q"),
    ("[[keys]]\nframe = 3\nh = 1\n[[keys]]\nframe = 2\nh = 2\n", "must come after"),
    ("[[keys]]\nframe = 0\nh = 1\n[[keys]]\nframe = 2\nh = 9\n", "outside [0, 4]"),
    ("[[keys]]\nframe = 0\neye = [1, 2]\n", "three numbers"),
    ("this is not toml", "not valid TOML"),
    ("[scene]\nsurface = 'klein'\n[[keys]]\nframe = 1\nh = 1\n", "klein"),
])
def test_bad_keyframe_files(tmp_path: Path, capsys, content: str, message: str):
    keys = tmp_path / "keys.toml"
    keys.write_text(content)
    assert animate(*SMALL, "--keyframes", str(keys), "-o", str(tmp_path / "out")) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert [p.name for p in tmp_path.iterdir()] == ["keys.toml"]


def test_stitch_refuses_animation_options(tmp_path: Path, full_sweep: Path, capsys):
    assert animate("--stitch", str(full_sweep), "--param", "h", "--from", "0", "--to", "1", "-o", str(tmp_path / "x.gif")) == 2
    assert "--param" in capsys.readouterr().err
    assert animate("--stitch", str(full_sweep), "-o", str(tmp_path / "folder")) == 2
    assert "folder" in capsys.readouterr().err
    assert animate("--stitch", str(tmp_path / "nowhere"), "-o", str(tmp_path / "x.gif")) == 2
    assert "not a folder" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_bench_mode(capsys):
    assert cli.main(["animate", "--bench", "--frames", "3", *SMALL]) == 0
    out = capsys.readouterr().out
    for label in ("render only", "PNG frames", "GIF", "CPUs", "llvmpipe" if "llvmpipe" in out else "machine"):
        assert label in out, out


# -- memory -------------------------------------------------------------------------------------
def rss_mib() -> float:
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


@pytest.mark.parametrize("suffix", ["", ".gif", ".webp"])
def test_memory_stays_flat(tmp_path: Path, suffix: str):
    """400 frames of 128x96 are 14 MiB of pixels: holding them (or leaking them) would show.
    One sample a pixel: supersampling renders more, but holds no more frames."""
    small = ["--size", "128x96", "--ssaa", "1", "--param", "h", "--from", "0", "--to", "4"]
    assert animate(*small, "--frames", "30", "-o", str(tmp_path / f"warm{suffix}")) == 0
    before = rss_mib()
    assert animate(*small, "--frames", "400", "-o", str(tmp_path / f"long{suffix}")) == 0
    grown = rss_mib() - before
    assert grown < 5.0, f"RSS grew by {grown:.1f} MiB over 400 frames"
    if suffix:
        assert gif_durations(tmp_path / f"long{suffix}")[0] == 400
    else:
        assert len(frames_in(tmp_path / "long")) == 400
