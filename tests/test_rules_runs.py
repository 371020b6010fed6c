"""The rules of issue 22 about runs: what a run may remove (only what its claim proves its own),
which frames may be stitched together (one animation's, whole ones), how every long command
ends on SIGINT, SIGTERM or SIGHUP (clean, exit 128 + signal), and how much work a command line
may ask for (every count bounded when the options are parsed)."""

from __future__ import annotations

import json
import os
import signal
import socket
import struct
import subprocess
import sys
import time
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from raymarch import Camera, Scene
from raymarch.animate.runner import animation_key
from raymarch.cli.animate import build_animation, parse_args
from raymarch.cli.main import main as raymarch
from raymarch.io import claims
from raymarch.io.encoders import read_frame_text
from raymarch.io.files import remove_stale_temporaries
from raymarch.io.png import png_chunk
from raymarch.model.animation import Animation
from raymarch.model.errors import ParameterError
from raymarch.model.tracing import Tracing

SMALL = ["--size", "16x12", "--ssaa", "1", "-q"]
FRAMES = ["animate", *SMALL, "--frames", "4"]


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0] and "Warning" not in err[0], err
    return err[0]


def snapshot(folder: Path) -> dict[str, bytes | str]:
    """Every entry under ``folder``: a file's bytes, a link's target."""
    found: dict[str, bytes | str] = {}
    for path in sorted(folder.rglob("*")):
        name = str(path.relative_to(folder))
        if path.is_symlink():
            found[name] = "-> " + os.readlink(path)
        elif path.is_file():
            found[name] = path.read_bytes()
    return found


def leftovers(folder: Path) -> list[str]:
    """Temporaries and claims anywhere under ``folder``."""
    return sorted(p.name for p in folder.rglob(".*") if p.name.endswith((".tmp", ".claim")))


def pixels(path: Path) -> np.ndarray:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"))


# -- rule 3: a sweep removes only what a claim proves a dead run's --------------------------------
def look_alikes(folder: Path) -> list[Path]:
    """Users' files named as raymarch names its temporaries and locks, now and in the past."""
    token = "0123456789abcdef"
    made = {".out.png.12345.abcdefgh.tmp": b"mine", ".out.png.k2j3h4g5.tmp": b"mine too",
            f".out.png.{os.getpid()}.live0000.tmp": b"a live-looking id",
            ".raymarch.run.0123456789abcdef": b"an old lock's name", ".frame_00001.png.99999.x1y2z3ab.tmp": b"frame-like",
            f".out.png.{token}.abcdefgh.tmp": b"a token's name", f".raymarch.{token}.claim": b"not json",
            f".frame_00001.png.{'f' * 16}.abcdefgh.tmp": b"no claim at all"}
    for name, data in made.items():
        (folder / name).write_bytes(data)
    return [folder / name for name in made]


def test_look_alike_names_survive_every_command(tmp_path: Path) -> None:
    folder = tmp_path / "work"
    folder.mkdir()
    kept = look_alikes(folder)
    before = snapshot(folder)
    assert raymarch(["render", *SMALL, "-o", str(folder / "out.png")]) == 0
    assert raymarch(["animate", *SMALL, "--frames", "2", "-o", str(folder)]) == 0
    assert raymarch(["animate", "--stitch", str(folder), "-q", "-o", str(folder / "out.gif")]) == 0
    assert raymarch(["export-mesh", "--resolution", "8", "--surface", "gyroid", "--thickness", "0.3",
                     "-o", str(folder / "out.stl")]) == 0
    assert raymarch(["export-html", *SMALL, "-o", str(folder / "out.html")]) == 0
    assert raymarch(["figure", "3", "--panel-size", "16", "--ssaa", "1", "-q", "-o", str(folder / "figure.png")]) == 0
    after = snapshot(folder)
    assert {name: after.get(name) for name in before} == before  # every look-alike, byte for byte
    made = sorted(set(after) - set(before))
    assert made == ["figure.png", "frame_00000.png", "frame_00001.png", "out.gif", "out.html", "out.png", "out.stl"]
    assert all(p.exists() for p in kept)


def leave_like_a_killed_run(folder: Path, *names: str, wait: bool = False) -> tuple[list[Path], subprocess.Popen]:
    """A real raymarch process that makes its claim and temporaries in ``folder`` and dies without
    clearing them (``wait``: stays alive until its standard input closes)."""
    script = ("import os, sys; from pathlib import Path; from raymarch.io import claims\n"
              "claim = claims.make_claim(Path(sys.argv[1]))\n"
              "for name in sys.argv[2:]:\n    print(claim.temporary(name), flush=True)\n"
              f"{'sys.stdin.read()' if wait else ''}\n"
              "os._exit(0)\n")
    process = subprocess.Popen([sys.executable, "-c", script, str(folder), *names], stdin=subprocess.PIPE,
                               stdout=subprocess.PIPE, text=True)
    assert process.stdout is not None
    made = [Path(process.stdout.readline().strip()) for _ in names]
    assert all(path.is_file() for path in made)
    return made, process


def test_a_killed_runs_leftovers_are_swept_and_a_live_runs_are_kept(tmp_path: Path) -> None:
    dead, process = leave_like_a_killed_run(tmp_path, "out.png", "frame_00000.png")
    process.communicate(timeout=60)
    live, running = leave_like_a_killed_run(tmp_path, "out.png", wait=True)
    try:
        assert raymarch(["render", *SMALL, "-o", str(tmp_path / "out.png")]) == 0
        assert not any(p.exists() for p in dead)
        assert all(p.exists() for p in live)  # its run is still writing: its lock is held
        assert len(leftovers(tmp_path)) == 2  # the live run's temporary and claim
    finally:
        running.communicate("", timeout=60)  # now it dies too, leaving them
    assert remove_stale_temporaries(tmp_path / "anything") == live
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"]


def claim_record(token: str, **fields) -> bytes:
    record = {"raymarch": "claim", "token": token, "pid": 2**22 + 1, "host": socket.gethostname(), "boot": None,
              "started": None, **fields}
    return json.dumps(record).encode()


def test_a_claim_proves_only_what_its_own_name_and_record_say(tmp_path: Path) -> None:
    outside = tmp_path / "outside"
    outside.mkdir()
    folder = tmp_path / "folder"
    folder.mkdir()
    a, b, c, d = "a" * 16, "b" * 16, "c" * 16, "d" * 16
    (folder / claims.claim_name(a)).write_bytes(claim_record(b))  # a record of another token
    (outside / "real.claim").write_bytes(claim_record(c))  # a dead run's record, reached through a link
    (folder / claims.claim_name(c)).symlink_to(outside / "real.claim")
    (folder / claims.claim_name(d)).write_bytes(claim_record(d, host="elsewhere"))  # another machine, fresh
    temporaries = [folder / f".x.png.{token}.abcdefgh.tmp" for token in (a, b, c, d)]
    for path in temporaries:
        path.write_bytes(b"kept")
    before = snapshot(tmp_path)
    assert remove_stale_temporaries(folder / "x.png") == []
    assert snapshot(tmp_path) == before
    old = time.time() - 2 * claims.STALE_AFTER_S  # untouched for two days: that machine's run is gone
    os.utime(folder / claims.claim_name(d), (old, old))
    assert remove_stale_temporaries(folder / "x.png") == [temporaries[3]]
    assert not (folder / claims.claim_name(d)).exists()


def test_links_named_like_locks_and_temporaries_are_never_followed(tmp_path: Path, capsys) -> None:
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "precious").write_bytes(b"precious")
    folder = tmp_path / "frames"
    folder.mkdir()
    animation, fps = build_animation(parse_args([*SMALL, "--frames", "3"]))
    key = animation_key(animation, (16, 12), 1, Tracing(), fps)
    links = {f".raymarch.run.{key}": outside / "made-by-old-lock", ".raymarch.run.other": outside / "precious",
             claims.claim_name("e" * 16): outside / "made-by-claim",
             f".frame_00000.png.{'e' * 16}.abcdefgh.tmp": outside / "precious"}
    for name, target in links.items():
        (folder / name).symlink_to(target)
    before = snapshot(tmp_path)
    assert raymarch(["animate", *SMALL, "--frames", "3", "-o", str(folder)]) == 0
    assert raymarch(["render", *SMALL, "-o", str(folder / "still.png")]) == 0
    after = snapshot(tmp_path)
    assert sorted(p.name for p in outside.iterdir()) == ["precious"]  # nothing made through a link
    assert {name: after.get(name) for name in before} == before
    assert sorted(set(after) - set(before)) == ["frames/frame_00000.png", "frames/frame_00001.png",
                                                "frames/frame_00002.png", "frames/still.png"]


# -- rule 4: stitching joins one animation's whole frames ----------------------------------------
def test_stitching_refuses_frames_of_two_animations(tmp_path: Path, capsys) -> None:
    folder = tmp_path / "f"
    assert raymarch([*FRAMES, "-o", str(folder)]) == 0
    # a partial redraw with other parameters: frames 0 and 1 of another sweep
    assert raymarch([*FRAMES, "--param", "h", "--from", "0", "--to", "2", "--range", "0:2", "--overwrite",
                     "-o", str(folder)]) == 0
    before = snapshot(tmp_path)
    assert raymarch(["animate", "--stitch", str(folder), "-q", "-o", str(tmp_path / "x.gif")]) == 2
    line = one_line(capsys)
    assert "frame_00002.png" in line and "another animation" in line, line
    assert snapshot(tmp_path) == before
    assert raymarch(["animate", "--stitch", str(folder), "--range", "0:2", "-q", "-o", str(tmp_path / "x.gif")]) == 0


def test_stitching_refuses_a_redraw_at_another_fps(tmp_path: Path, capsys) -> None:
    folder = tmp_path / "f"
    assert raymarch([*FRAMES, "-o", str(folder)]) == 0
    assert raymarch([*FRAMES, "--fps", "10", "--range", "3:4", "--overwrite", "-o", str(folder)]) == 0
    assert raymarch(["animate", "--stitch", str(folder), "-q", "-o", str(tmp_path / "x.gif")]) == 2
    line = one_line(capsys)
    assert "frame_00003.png" in line and "fps" in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]


def test_a_resume_at_another_fps_is_refused_naming_it(tmp_path: Path, capsys) -> None:
    folder = tmp_path / "f"
    assert raymarch([*FRAMES, "-o", str(folder)]) == 0
    before = snapshot(tmp_path)
    assert raymarch([*FRAMES, "--fps", "10", "-o", str(folder)]) == 2
    line = one_line(capsys)
    assert "--fps 25 there, 10 here" in line and "--overwrite" in line, line
    assert snapshot(tmp_path) == before
    assert raymarch([*FRAMES, "--fps", "10", "-o", str(folder), "--overwrite"]) == 0  # drawn again, at 10 fps
    assert raymarch(["animate", "--stitch", str(folder), "-q", "-o", str(tmp_path / "x.gif")]) == 0


def rewrite_image_data(path: Path, how: str) -> None:
    """Replace a PNG's image data, every chunk's CRC still right: random bytes, a valid stream
    of half the rows, or a valid stream of black rows (pixels that decode but are not the drawn ones)."""
    data, pos, chunks = path.read_bytes(), 8, []
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        chunks.append((data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]))
        pos += 12 + length
    width, height = struct.unpack(">II", chunks[0][1][:8])
    raw = zlib.decompress(b"".join(body for kind, body in chunks if kind == b"IDAT"))
    body = {"garbage": np.random.default_rng(1).bytes(len(raw) // 3 + 64),
            "short": zlib.compress(raw[: len(raw) // 2]),
            "black": zlib.compress(bytes(len(raw)))}[how]
    out, placed = [data[:8]], False
    for kind, chunk in chunks:
        if kind == b"IDAT":
            if not placed:
                out.append(png_chunk(b"IDAT", body))
            placed = True
        else:
            out.append(png_chunk(kind, chunk))
    path.write_bytes(b"".join(out))
    assert read_frame_text(path) is not None  # every checksum is right: only decoding tells


@pytest.mark.parametrize("how", ["garbage", "short", "black"])
def test_frames_garbled_inside_valid_checksums_are_caught(tmp_path: Path, how: str, capsys) -> None:
    folder = tmp_path / "f"
    assert raymarch([*FRAMES, "-o", str(folder)]) == 0
    drawn = pixels(folder / "frame_00001.png")
    rewrite_image_data(folder / "frame_00001.png", how)
    before = snapshot(tmp_path)
    assert raymarch(["animate", "--stitch", str(folder), "-q", "-o", str(tmp_path / "x.gif")]) == 2
    line = one_line(capsys)
    assert "frame_00001.png" in line and "damaged" in line, line
    assert snapshot(tmp_path) == before  # no output, no temporary
    assert raymarch([*FRAMES, "-o", str(folder)]) == 0  # the same command finds and redraws it
    assert np.array_equal(pixels(folder / "frame_00001.png"), drawn)
    assert raymarch(["animate", "--stitch", str(folder), "-q", "-o", str(tmp_path / "x.gif")]) == 0
    assert leftovers(tmp_path) == []


# -- rule 5: SIGINT, SIGTERM and SIGHUP end every long command alike ----------------------------
def wait_for_temporary(folder: Path, process: subprocess.Popen, limit: float = 120.0) -> str:
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline and process.poll() is None:
        for path in folder.rglob(".*.tmp"):
            return path.name
        time.sleep(0.005)
    process.kill()
    raise AssertionError(f"no temporary appeared: {process.communicate()}")


def killed(command: list[str], folder: Path, signum: int, slow: bool) -> tuple[subprocess.CompletedProcess, str]:
    """Run ``raymarch COMMAND``, send ``signum`` once its temporary is there. With ``slow`` the
    rename of the temporary waits (so the signal surely comes while the output is written): on
    the main thread until the signal, on an encoder thread (a folder's frames) for 2 s."""
    prelude = ("import os, sys, threading, time\nreal = os.replace\n"
               "def slow(a, b, **k):\n"
               "    time.sleep(600 if threading.current_thread() is threading.main_thread() else 2)\n"
               "    return real(a, b, **k)\n"
               "os.replace = slow\n") if slow else "import sys\n"
    script = prelude + "from raymarch.cli.main import main\nsys.exit(main(sys.argv[1:]))\n"
    process = subprocess.Popen([sys.executable, "-c", script, *command], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    name = wait_for_temporary(folder, process)
    process.send_signal(signum)
    out, err = process.communicate(timeout=120)
    return subprocess.CompletedProcess(process.args, process.returncode, out, err), name


def output_of(temporary: str) -> str:
    """``out.stl`` for ``.out.stl.TOKEN.XXXXXXXX.tmp``."""
    match = claims.TEMPORARY.fullmatch(temporary)
    assert match is not None, temporary
    return temporary[1:].rsplit(".", 3)[0]


# One signal: every command shares the handler (raymarch.io.interrupts), and the other two are
# sent to other commands below; what is particular to export-mesh is being killed mid-write.
@pytest.mark.parametrize("signum", [signal.SIGTERM])
def test_export_mesh_killed_while_writing_leaves_nothing(tmp_path: Path, signum: int) -> None:
    out = tmp_path / "big.obj"  # OBJ is text: a 160^3 sheet takes seconds to write
    result, name = killed(["export-mesh", "--surface", "gyroid", "--thickness", "0.3", "--resolution", "160",
                           "-o", str(out)], tmp_path, signum, slow=False)
    assert result.returncode == 128 + signum, result.stderr
    assert "interrupted" in result.stderr and "Traceback" not in result.stderr, result.stderr
    assert output_of(name) == "big.obj" and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command, signum", [
    (["render", *SMALL, "-o", "{d}/out.png"], signal.SIGHUP),
    (["export-html", *SMALL, "-o", "{d}/page.html"], signal.SIGTERM),
    (["figure", "3", "--panel-size", "16", "--ssaa", "1", "-q", "-o", "{d}/figure.png"], signal.SIGINT),
    (["gallery", "{d}/gallery", "--figures", "3", "--panel-size", "16", "--ssaa", "1", "-q"], signal.SIGTERM),
    (["animate", *SMALL, "--frames", "3", "-o", "{d}/clip.gif"], signal.SIGHUP),
    (["animate", *SMALL, "--frames", "3", "--chunk-index", "1", "--chunk-count", "3", "-o", "{d}/frames"], signal.SIGTERM),
], ids=["render", "export-html", "figure", "gallery", "animate", "animate-chunk"])
def test_every_long_command_ends_alike_on_a_signal(tmp_path: Path, command: list[str], signum: int) -> None:
    result, name = killed([part.format(d=tmp_path) for part in command], tmp_path, signum, slow=True)
    assert result.returncode == 128 + signum, result.stderr
    assert "interrupted" in result.stderr and "Traceback" not in result.stderr, result.stderr
    assert leftovers(tmp_path) == []  # temporaries removed, claims and locks released
    if name.startswith(".frame_"):  # a folder keeps the frames already rendered, each one whole
        assert all(read_frame_text(path) is not None for path in tmp_path.rglob("frame_*.png"))
    else:
        assert not any(p.name == output_of(name) for p in tmp_path.rglob("*"))


def test_an_ignored_hangup_stays_ignored(tmp_path: Path) -> None:
    script = ("import signal, sys\nsignal.signal(signal.SIGHUP, signal.SIG_IGN)\n"  # as nohup leaves it
              "from raymarch.io.interrupts import signals_interrupt\n"
              "with signals_interrupt():\n    assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN\n"
              "    assert signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL\n")
    subprocess.run([sys.executable, "-c", script], check=True, timeout=60)


# -- rule 8: every count a command line gives is bounded when it is parsed -----------------------
@pytest.mark.parametrize("argv, option, bound", [
    (["animate", "--frames", "1000000000"], "--frames", "1..100000"),
    (["animate", "--frames", "100001", "--range", "0:1"], "--frames", "1..100000"),
    (["animate", "--frames", "0"], "--frames", "1..100000"),
    (["animate", "--frames", "9" * 5000], "--frames", "whole number"),
    (["animate", "--bench", "--repeat", "1000"], "--repeat", "1..100"),
    (["animate", "--frames", "10", "--chunk-index", "0", "--chunk-count", "1000000000"], "--chunk-count", "1..100000"),
    (["bench", "--sweep-frames", "1000000000"], "--sweep-frames", "2..100000"),
    (["bench", "--sweep-frames", "1"], "--sweep-frames", "2..100000"),
    (["bench", "--repeats", "0"], "--repeats", "1..1000"),
    (["bench", "--grid", "100000"], "--grid", "8..512"),
    (["view", "--frames", "1000000000"], "--frames", "1..100000"),
])
def test_counts_are_bounded_when_parsed(tmp_path: Path, argv: list[str], option: str, bound: str, capsys,
                                        monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    started = time.perf_counter()
    assert raymarch([*argv, "-o", str(tmp_path / "x.gif")] if argv[0] == "animate" else argv) == 2
    line = one_line(capsys)
    assert option in line and bound in line, line
    assert time.perf_counter() - started < 20  # refused before any frame is built
    assert list(tmp_path.iterdir()) == []


def test_a_batch_systems_chunk_count_is_bounded_too(tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.setenv("SLURM_ARRAY_TASK_ID", "0")
    monkeypatch.setenv("SLURM_ARRAY_TASK_COUNT", "1000000000")
    assert raymarch(["animate", *SMALL, "--frames", "3", "-o", str(tmp_path / "x.gif")]) == 2
    line = one_line(capsys)
    assert "--chunk-count" in line and "1..100000" in line and "Slurm" in line, line
    assert list(tmp_path.iterdir()) == []


def test_an_animation_is_bounded_whatever_makes_it() -> None:
    for frames in (0, 100_001, 10**9, 2.5, True):
        with pytest.raises(ParameterError, match="frames"):
            Animation(Scene(), Camera(), frames)  # type: ignore[arg-type]
    assert Animation(Scene(), Camera(), 100_000).frames == 100_000
