"""Hostile input: every bad path, value, PNG or keyframe file is one line and exit status 2.

The property tests draw command lines for ``raymarch render`` (valid and invalid values, FIFOs,
devices, folders, the same file as input and output, long names), metadata injected into PNGs,
and keyframe tables; every case must succeed (0) or fail with at most three lines of stderr,
no traceback, no input changed byte for byte and no stray file. The plain tests pin each rule.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import signal
import socket
import stat
import struct
import subprocess
import sys
import tempfile
import tracemalloc
import warnings
import zlib
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from PIL import Image, PngImagePlugin
from raymarch import Camera, ParameterError, Renderer, Scene, Tracing, cli, render
from raymarch.gl.glpass import ReleasedError
from raymarch.io import keyframes
from raymarch.io.files import OutputError, check_writable, remove_stale_temporaries
from raymarch.io.metadata import KEY_CAMERA, KEY_RENDER, KEY_SCENE, MetadataError, read_png_metadata
from raymarch.model import schema
from raymarch.model.budget import MAX_SAMPLES, check_budget

LONG = "n" * 300
SMALL = ["--size", "8x6", "--ssaa", "1"]
PROPERTY = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


# -- helpers ----------------------------------------------------------------------------------------
def texture_bytes() -> bytes:
    buffer = io.BytesIO()
    Image.fromarray(np.random.default_rng(3).integers(0, 255, (16, 16, 3), dtype=np.uint8)).save(buffer, "PNG")
    return buffer.getvalue()


TEXTURE = texture_bytes()


def png_with_text(path: Path, chunks: dict[str, str], how: str = "text") -> Path:
    """A small PNG whose text chunks are ``chunks``: tEXt, zTXt ("zip") or iTXt ("itxt")."""
    info = PngImagePlugin.PngInfo()
    for key, value in chunks.items():
        if how == "itxt":
            info.add_itxt(key, value)
        else:
            try:
                value.encode("latin-1")
                info.add_text(key, value, zip=how == "zip")
            except UnicodeEncodeError:
                info.add_itxt(key, value, zip=how == "zip")
    Image.new("RGB", (4, 3), "orange").save(path, pnginfo=info)
    return path


def valid_chunks() -> dict[str, dict[str, Any]]:
    return {"scene": Scene().to_dict(), "camera": Camera().to_dict(),
            "render": {"size": [8, 6], "aov": "color", "ssaa": 1, "tracer": "quartic", "max_steps": 256,
                       "tolerance": None, "renderer": "llvmpipe"}}


def snapshot(folder: Path) -> dict[str, tuple[str, str]]:
    """Every entry below ``folder``: its kind and, for files, a hash of the bytes."""
    entries: dict[str, tuple[str, str]] = {}
    for root, dirs, names in os.walk(folder):
        for name in dirs + names:
            path = Path(root) / name
            mode = os.lstat(path).st_mode
            relative = str(path.relative_to(folder))
            if stat.S_ISLNK(mode):
                entries[relative] = ("link", os.readlink(path))
            elif stat.S_ISREG(mode):
                entries[relative] = ("file", hashlib.sha256(path.read_bytes()).hexdigest())
            elif stat.S_ISDIR(mode):
                entries[relative] = ("folder", "")
            else:
                entries[relative] = ("special", oct(stat.S_IFMT(mode)))
    return entries


@contextmanager
def deadline(seconds: int) -> Iterator[None]:
    """Fail instead of hanging (a FIFO opened for reading blocks until a writer comes)."""
    def expire(*_: Any) -> None:
        raise TimeoutError(f"still running after {seconds} s: an input blocked")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def run(capsys, args: list[str]) -> tuple[int, str]:
    """``raymarch ARGS`` in-process: the status and stderr, checked to be 0 or a short error."""
    with deadline(60):
        status = cli.main(args)
    err = capsys.readouterr().err
    assert status in (0, 2), (args, status, err)
    assert "Traceback" not in err and len(err.splitlines()) <= 3, (args, err)
    if status == 2:
        assert err.strip(), args
    return status, err


def devices_are_devices() -> None:
    for device in ("/dev/null", "/dev/full"):
        assert stat.S_ISCHR(os.stat(device).st_mode), f"{device} is no longer a device"


def make_device(path: Path) -> bool:
    """A character device like /dev/full (``mknod c 1 7``), where this process may make one."""
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, 7))
        return True
    except (OSError, AttributeError):
        return False


# -- a workspace of friendly and hostile paths -------------------------------------------------------
@pytest.fixture(scope="module")
def picture_bytes(tmp_path_factory) -> dict[str, bytes]:
    """Raymarch PNGs: plain, with an absolute texture path, with a texture stored relative."""
    folder = tmp_path_factory.mktemp("pictures")
    (folder / "tex.png").write_bytes(TEXTURE)
    made = {}
    for name, extra in (("pic.png", []), ("tpic.png", ["--texture", str(folder / "tex.png")]),
                        ("rpic.png", ["--texture", "tex.png"])):
        cwd = os.getcwd()
        os.chdir(folder)
        try:
            assert cli.main(["render", "-q", *SMALL, *extra, "-o", name]) == 0
        finally:
            os.chdir(cwd)
        made[name] = (folder / name).read_bytes()
    return made


def workspace(root: Path, pictures: dict[str, bytes]) -> None:
    """Files of every kind under ``root``: images, raymarch PNGs, a FIFO, a folder, devices, links."""
    (root / "tex.png").write_bytes(TEXTURE)
    for name, data in pictures.items():
        (root / name).write_bytes(data)
    (root / "bad.png").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)))
    (root / "text.txt").write_text("not an image\n")
    os.mkfifo(root / "fifo.png")
    (root / "folder").mkdir()
    os.symlink("/dev/null", root / "null.png")
    os.symlink("/dev/full", root / "full.png")
    os.symlink("pic.png", root / "link.png")
    os.link(root / "tex.png", root / "hard.png")
    make_device(root / "device.png")


def identity(path: Path) -> Any:
    """What a path names: its device and inode when it exists (through links), else its real path."""
    try:
        status = os.stat(path)
        return (status.st_dev, status.st_ino)
    except OSError:
        return os.path.realpath(path)


OUTPUTS = ["out.png", "out.npy", "tex.png", "pic.png", "hard.png", "link.png", "fifo.png", "folder", "null.png",
           "full.png", "device.png", LONG + ".png", "missing/x.png"]
TEXTURES = ["tiling46", "none", "tex.png", "fifo.png", "folder", "null.png", "missing.png", LONG + ".png", "hard.png",
            "escher", "pic.png", "bad.png", "text.txt", "device.png", "link.png"]
FROM_PNGS = ["pic.png", "tpic.png", "rpic.png", "tex.png", "fifo.png", "folder", "null.png", LONG + ".png", "link.png",
             "bad.png", "device.png"]
VALUES = st.one_of(st.sampled_from(["0", "1", "-1", "2.5", "nan", "inf", "-inf", "x", "", "1e999", "4.5", "1,2,3"]),
                   st.floats(allow_nan=True, allow_infinity=True).map(repr),
                   st.text(st.characters(blacklist_categories=("Cs",)), max_size=12))
PIECES = st.one_of(
    st.tuples(st.just("--size"), st.sampled_from(["8x6", "6x8", "0x6", "abc", "8.5x6", "-3x2", "20000x10", "7"])),
    st.tuples(st.just("--ssaa"), st.sampled_from(["1", "2", "0", "9", "x", "-1"])),
    st.tuples(st.just("--aov"), st.sampled_from(["color", "depth", "uv", "albedo"])),
    st.tuples(st.sampled_from(["--h", "--c", "--s", "--r", "--p", "--fov", "--far", "--fog", "--bounds", "--colors"]), VALUES),
    st.tuples(st.sampled_from(["--eye", "--target", "--up", "--light"]), st.sampled_from(["1,2,3", "0,0,0", "1,2", "a,b,c",
                                                                                          "nan,1,1", "8,6,5"])),
    st.tuples(st.just("--surface"), st.sampled_from(["schwarz", "triple-cos", "lame", "mucube", "klein"])),
    st.tuples(st.just("--texture"), st.sampled_from(TEXTURES)),
    st.tuples(st.just("--from-png"), st.sampled_from(FROM_PNGS)),
    st.tuples(st.just("--texture-kind"), st.sampled_from(["tile", "disk", "cube"])),
)


@PROPERTY
@given(pieces=st.lists(PIECES, max_size=6), output=st.sampled_from(OUTPUTS), huge=st.booleans())
def test_render_command_lines(picture_bytes, capsys, pieces, output, huge):
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        workspace(root, picture_bytes)
        args = ["render", "-q", *SMALL]
        for option, value in pieces:
            args += [f"{option}={value}"] if value.startswith("-") else [option, value]
        args += ["-o", output]
        if huge:  # last, so that no later --ssaa or --size lets it through
            args += ["--size", "16384x16384", "--ssaa", "8"]
        last = {option: value for option, value in pieces}  # the last of each option is the one used
        inputs = [last[o] for o in ("--texture", "--from-png") if o in last and last[o] not in ("none", "tiling46", "escher")]
        if last.get("--from-png") == "rpic.png" and "--texture" not in last:
            inputs.append("tex.png")  # the texture stored beside the picture, under its relative name
        read = {identity(root / name) for name in inputs}
        written = identity(root / output)
        before = snapshot(root)
        cwd = os.getcwd()
        os.chdir(root)
        try:
            status, err = run(capsys, args)
        finally:
            os.chdir(cwd)
        event(f"exit {status}")
        after = snapshot(root)
        devices_are_devices()
        if huge:
            assert status == 2
        changed = {name for name in before if after.get(name) != before[name]}
        added = set(after) - set(before)
        if status == 0:
            assert changed <= {output} and added <= {output}, (args, changed, added)
            assert written not in read, (args, "wrote over an input")
            assert after[output][0] == "file"
        else:
            assert not changed and not added, (args, err, changed, added)


JSON_VALUES = st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=20),
                           lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
                           max_leaves=8)
#: Values a field of the metadata may be given: fitting ones, hostile ones, anything JSON.
META_VALUES = st.one_of(
    st.sampled_from([0.5, 2, 30.0, "none", "cell", None, False, True, [1, 2, 3], [0.2, 0.4, 0.6], "tiling46", "tex.png",
                     "inf", "lame", "triple-cos", "disk", "kaleidoscope", 3, "quartic", [8, 6]]),
    st.sampled_from(["/dev/zero", "fifo.png", "../tex.png", "folder", "x" * 5000, "\0", -1, 1e308, [1, 2], {"a": 1}, "no",
                     [True, 0, 1], 10**30, "", [[[[1]]]]]),
    JSON_VALUES)


@PROPERTY
@given(data=st.data())
def test_metadata_injected_into_pngs(picture_bytes, capsys, data):
    chunks: dict[str, Any] = valid_chunks()
    texts: dict[str, str | None] = {"scene": None, "camera": None, "render": None}
    for _ in range(data.draw(st.sampled_from([0, 0, 1, 1, 2, 3]), label="changes")):
        name = data.draw(st.sampled_from(["scene", "camera", "render"]))
        how = data.draw(st.sampled_from(["field"] * 6 + ["drop", "whole", "raw", "deep", "huge", "absent"]))
        value = chunks[name]
        if how == "field" and isinstance(value, dict):
            field = data.draw(st.sampled_from([*value, "unknown"]), label="field")
            chunks[name] = {**value, field: data.draw(META_VALUES, label="value")}
        elif how == "drop" and isinstance(value, dict) and value:
            chunks[name] = {k: v for k, v in value.items() if k != data.draw(st.sampled_from(sorted(value)))}
        elif how == "whole":
            chunks[name] = data.draw(JSON_VALUES)
        elif how == "raw":
            texts[name] = data.draw(st.text(max_size=40))
        elif how == "deep":
            texts[name] = "[" * 5000 + "]" * 5000
        elif how == "huge":
            texts[name] = json.dumps({"texture": "x" * 70000})
        elif how == "absent":
            texts[name] = ""
    keys = {"scene": KEY_SCENE, "camera": KEY_CAMERA, "render": KEY_RENDER}
    chunk_text = {keys[name]: (json.dumps(chunks[name]) if text is None else text)
                  for name, text in texts.items() if text != ""}
    how = data.draw(st.sampled_from(["text", "zip", "itxt"]))
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        workspace(root, picture_bytes)
        png_with_text(root / "x.png", chunk_text, how)
        before = snapshot(root)
        cwd = os.getcwd()
        os.chdir(root)
        try:
            status, err = run(capsys, ["render", "-q", *SMALL, "--from-png", "x.png", "-o", "out.png"])
        finally:
            os.chdir(cwd)
        event(f"exit {status}")
        after = snapshot(root)
        devices_are_devices()
        assert {k: v for k, v in after.items() if k != "out.png"} == before, err
        assert ("out.png" in after) == (status == 0)
        if status == 2:
            assert err.startswith("raymarch render: error: --from-png:"), err


def toml_value(value: Any) -> str:
    """``value`` written as TOML (inline arrays and tables)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value == math.inf else "-inf" if value == -math.inf else repr(value))
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


def toml_file(top: dict[str, Any], scene: dict[str, Any], camera: dict[str, Any], keys: list[dict[str, Any]]) -> str:
    lines = [f"{json.dumps(k)} = {toml_value(v)}" for k, v in top.items()]
    for name, table in (("scene", scene), ("camera", camera)):
        if table:
            lines.append(f"[{name}]")
            lines += [f"{json.dumps(k)} = {toml_value(v)}" for k, v in table.items()]
    for key in keys:
        lines.append("[[keys]]")
        lines += [f"{json.dumps(k)} = {toml_value(v)}" for k, v in key.items()]
    return "\n".join(lines) + "\n"


TOML_SCALARS = (st.booleans() | st.integers(-10, 10**6) | st.floats()
                | st.text(st.characters(blacklist_categories=("Cs",)), max_size=10))
TOML_VALUES = st.recursive(TOML_SCALARS, lambda inner: st.lists(inner, max_size=4)
                           | st.dictionaries(st.text("abc", min_size=1, max_size=3), inner, max_size=3), max_leaves=6)
#: What a keyframe file sets, each with values that fit the default triple cos surface.
KEY_GOOD = {"h": st.floats(0, 4), "s": st.floats(0.5, 1), "r": st.floats(2, 4), "fog": st.floats(0, 0.3),
            "fov": st.floats(20, 80), "far": st.floats(20, 200), "orbit": st.floats(-90, 90),
            "eye": st.sampled_from([[8, 6, 5], [6, -8, 5]]), "bounds": st.sampled_from(["cell", "none", 2.5]),
            "shadows": st.booleans()}
HOSTILE = st.one_of(st.sampled_from(["wide", "x", [1], {"a": 1}, True, "no", 5, -1, 1e308, math.inf, math.nan, 100001, 1.5,
                                     "../x.png", "/dev/null", "lame", "schwarz", "mucube", "klein", [0, 0, 0], "smooth"]),
                    TOML_VALUES)


@PROPERTY
@given(data=st.data())
def test_keyframe_tables(capsys, data):
    top = data.draw(st.fixed_dictionaries({}, optional={"frames": st.integers(2, 12), "fps": st.sampled_from([20, 25.0]),
                                                         "ease": st.sampled_from(["linear", "smooth"])}))
    scene = data.draw(st.fixed_dictionaries({}, optional={"surface": st.just("triple-cos"), "h": st.floats(0, 4),
                                                           "fog": st.floats(0, 0.3), "shadows": st.booleans(),
                                                           "bounds": st.sampled_from(["cell", "none", 3.0]),
                                                           "color_positive": st.just([1, 0.5, 0])}))
    camera = data.draw(st.fixed_dictionaries({}, optional={"fov": st.floats(20, 80), "eye": st.just([8, 6, 5])}))
    keys: list[dict[str, Any]] = []
    frame = 0
    for _ in range(data.draw(st.integers(0, 3))):
        names = data.draw(st.lists(st.sampled_from(sorted(KEY_GOOD)), min_size=1, max_size=2, unique=True))
        keys.append({"frame": frame, **{name: data.draw(KEY_GOOD[name], label=name) for name in names}})
        frame += data.draw(st.integers(1, 3))
    if "frames" in top and keys:
        top["frames"] = max(top["frames"], keys[-1]["frame"] + 1)
    tables = {"top": top, "scene": scene, "camera": camera}
    for _ in range(data.draw(st.sampled_from([0, 0, 1, 1, 2]), label="changes")):
        where = data.draw(st.sampled_from(["top", "scene", "camera", *(["key"] if keys else [])]))
        table = data.draw(st.sampled_from(keys)) if where == "key" else tables[where]
        known = {"top": ["frames", "fps", "ease"], "scene": ["surface", "c", "h", "p", "fog", "bounds", "shadows", "texture",
                                                            "colors", "light"],
                 "camera": ["eye", "fov", "far", "up"], "key": ["frame", "ease", *KEY_GOOD, "p", "c", "surface"]}[where]
        field = data.draw(st.sampled_from([*known, "unknown"]), label=f"{where} field")
        table[field] = data.draw(HOSTILE, label="value")
    kind = data.draw(st.sampled_from(["toml"] * 8 + ["latin-1", "garbage", "deep", "huge"]))
    text = toml_file(top, scene, camera, keys)
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        path = root / "keys.toml"
        if kind == "latin-1":
            path.write_bytes(text.encode("utf-8") + "# caf\xe9\n".encode("latin-1"))
        elif kind == "garbage":
            path.write_bytes(data.draw(st.binary(max_size=60)))
        elif kind == "deep":
            path.write_text("a = " + "[" * 3000 + "]" * 3000 + "\n")
        elif kind == "huge":
            path.write_text(text + "# " + "x" * keyframes.MAX_KEYFRAME_BYTES + "\n")
        else:
            path.write_text(text, encoding="utf-8")
        before = snapshot(root)
        status, err = run(capsys, ["animate", "-q", *SMALL, "--frames", "2", "--keyframes", str(path), "-o", str(root / "out")])
        event(f"exit {status}")
        after = snapshot(root)
        assert after["keys.toml"] == before["keys.toml"]
        if status == 0:
            assert all(name == "out" or name.startswith("out/frame_") for name in set(after) - set(before)), after
        else:
            assert after == before, err


@settings(max_examples=60, deadline=None)
@given(field=st.sampled_from(sorted(schema.SCENE_FIELDS) + sorted(schema.CAMERA_FIELDS) + sorted(schema.TRACING_FIELDS)),
       value=st.one_of(st.none(), st.booleans(), st.integers(-10**30, 10**30), st.floats(), st.text(max_size=5),
                       st.lists(st.integers(0, 2) | st.floats(0, 1) | st.text(max_size=2), max_size=4),
                       st.dictionaries(st.text(max_size=2), st.integers(), max_size=2), st.just(10**5000),
                       st.just(object()), st.just(b"abc"), st.just(np.array([1.0, 2.0, 3.0]))))
def test_python_api_raises_parameter_errors_only(field, value):
    cls = Scene if field in schema.SCENE_FIELDS else Camera if field in schema.CAMERA_FIELDS else Tracing
    try:
        cls(**{field: value})
    except ParameterError as error:
        assert "\n" not in str(error) and len(str(error)) < 400


# -- rule 1: outputs ----------------------------------------------------------------------------------
def test_output_that_is_an_input_is_refused(tmp_path, capsys):
    texture = tmp_path / "tex.png"
    texture.write_bytes(TEXTURE)
    before = texture.read_bytes()
    assert cli.main(["render", *SMALL, "--texture", str(texture), "-o", str(texture)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "-o:" in err and "--texture input" in err and str(texture) in err, err
    assert texture.read_bytes() == before
    picture = tmp_path / "a.png"
    assert cli.main(["render", "-q", *SMALL, "-o", str(picture)]) == 0
    before = picture.read_bytes()
    assert cli.main(["render", *SMALL, "--from-png", str(picture), "-o", str(picture)]) == 2
    assert "--from-png input" in capsys.readouterr().err
    os.symlink(picture, tmp_path / "link.png")
    os.link(picture, tmp_path / "hard.png")
    for other in (tmp_path / "link.png", tmp_path / "hard.png", tmp_path / "." / "a.png"):
        assert cli.main(["render", *SMALL, "--from-png", str(picture), "-o", str(other)]) == 2
        assert "--from-png input" in capsys.readouterr().err
    assert picture.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "hard.png", "link.png", "tex.png"]


def test_outputs_that_are_not_regular_files(tmp_path, capsys):
    os.mkfifo(tmp_path / "fifo.png")
    (tmp_path / "folder.png").mkdir()
    server = socket.socket(socket.AF_UNIX)
    server.bind(str(tmp_path / "socket.png"))
    targets = [Path("/dev/null"), Path("/dev/full"), tmp_path / "fifo.png", tmp_path / "folder.png", tmp_path / "socket.png"]
    if make_device(tmp_path / "device.png"):
        targets.append(tmp_path / "device.png")
    try:
        for target in targets:
            with deadline(30):
                assert cli.main(["render", *SMALL, "-o", str(target)]) == 2
            err = capsys.readouterr().err
            assert err.count("\n") == 1 and str(target) in err and "-o:" in err, err
            assert "not a regular file" in err or "folder" in err, err
            with pytest.raises(OutputError):
                check_writable(target)
    finally:
        server.close()
    devices_are_devices()
    assert stat.S_ISFIFO(os.stat(tmp_path / "fifo.png").st_mode)


def test_check_writable_names_the_input(tmp_path):
    source = tmp_path / "in.png"
    source.write_bytes(TEXTURE)
    os.symlink(source, tmp_path / "via-link.png")
    with pytest.raises(OutputError, match="--keyframes input"):
        check_writable(tmp_path / "via-link.png", "-o", inputs=[("--keyframes", source)])
    with pytest.raises(OutputError, match="input"):
        check_writable(source, inputs=[tmp_path / ".." / tmp_path.name / "in.png"])
    assert check_writable(tmp_path / "new.png", inputs=[source, ("--texture", tmp_path / "missing.png")]) == tmp_path / "new.png"
    assert check_writable(source, inputs=[tmp_path / "other.png"]) == source  # an output that is no input may be replaced


def pid_never_used() -> int:
    try:
        return int(Path("/proc/sys/kernel/pid_max").read_text())  # ids are below it
    except (OSError, ValueError):
        return 2**22 + 1


def test_stale_temporaries_of_killed_runs_are_removed(tmp_path, capsys):
    # What a killed run left, proved its own by its claim, goes; files merely named like
    # temporaries (an old raymarch's names included) are no run's and stay (tests/test_rules_runs.py).
    script = ("import os, sys; from pathlib import Path; from raymarch.io import claims\n"
              "claim = claims.make_claim(Path(sys.argv[1]))\n"
              "print(claim.temporary('out.png')); print(claim.temporary('other.png')); os._exit(0)\n")
    made = subprocess.run([sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True, timeout=120,
                          check=True)
    stale = [Path(line) for line in made.stdout.split()]
    dead = pid_never_used()
    kept = [tmp_path / f".out.png.{dead}.abcd1234.tmp", tmp_path / ".out.png.k2j3h4g5.tmp",
            tmp_path / f".out.png.{os.getpid()}.live0000.tmp", tmp_path / f".out.png.1.png.{dead}.abcd1234.tmp"]
    for path in kept:
        path.write_bytes(b"half a picture")
    assert cli.main(["render", "-q", *SMALL, "-o", str(tmp_path / "out.png")]) == 0
    assert not any(p.exists() for p in stale)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["out.png", *(p.name for p in kept)])
    assert remove_stale_temporaries(tmp_path / "out.png") == []


def test_interrupted_run_leaves_a_temporary_the_next_run_removes(tmp_path):
    script = ("import os, signal, sys; from raymarch.io import files; from raymarch import cli\n"
              "real = os.replace\n"
              "files.os.replace = lambda *a: os.kill(os.getpid(), signal.SIGKILL)\n"
              "cli.main(['render', '-q', '--size', '8x6', '--ssaa', '1', '-o', sys.argv[1]])\n")
    out = tmp_path / "out.png"
    result = subprocess.run([sys.executable, "-c", script, str(out)], capture_output=True, timeout=120)
    assert result.returncode == -signal.SIGKILL
    left = sorted(p.name for p in tmp_path.iterdir())  # the temporary, and the claim that proves it the run's
    assert len(left) == 2 and left[0].startswith(".out.png.") and left[0].endswith(".tmp"), left
    assert left[1].startswith(".raymarch.") and left[1].endswith(".claim"), left
    assert cli.main(["render", "-q", *SMALL, "-o", str(out)]) == 0
    assert [p.name for p in tmp_path.iterdir()] == ["out.png"]


# -- rule 2: inputs -----------------------------------------------------------------------------------
def hostile_inputs(tmp_path: Path) -> list[Path]:
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "folder").mkdir()
    found = [tmp_path / "fifo", tmp_path / "folder", Path("/dev/null"), Path("/dev/zero")]
    if make_device(tmp_path / "device"):
        found.append(tmp_path / "device")
    return found


@pytest.mark.parametrize("option", ["--texture", "--from-png"])
def test_inputs_must_be_regular_files(tmp_path, capsys, option):
    for path in hostile_inputs(tmp_path):
        with deadline(30):
            assert cli.main(["render", *SMALL, option, str(path), "-o", str(tmp_path / "out.png")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"{option}:" in err and "is not a regular file" in err, err
    assert not (tmp_path / "out.png").exists()


def test_keyframe_inputs_must_be_regular_files(tmp_path):
    for path in hostile_inputs(tmp_path):
        with deadline(30), pytest.raises(ParameterError, match="is not a regular file"):
            keyframes.load(path)


def test_image_pixels_are_bounded_before_decoding(tmp_path, capsys):
    def header_only(name: str, width: int, height: int) -> Path:
        def chunk(kind: bytes, body: bytes) -> bytes:
            return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
        data = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(b"\x00" * 64)) + chunk(b"IEND", b""))
        (tmp_path / name).write_bytes(data)
        return tmp_path / name

    for path in (header_only("a.png", 9000, 9000), header_only("b.png", 10000, 9500), header_only("c.png", 16000, 16000)):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            tracemalloc.start()
            assert cli.main(["render", *SMALL, "--texture", str(path), "-o", str(tmp_path / "out.png")]) == 2
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            assert peak < 64 << 20, f"{peak} bytes: the header should be refused before any pixel is decoded"
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--texture:" in err and "Warning" not in err, err
        assert not [w for w in caught if issubclass(w.category, Image.DecompressionBombWarning)]


def test_keyframe_files_are_bounded(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * keyframes.MAX_KEYFRAME_BYTES + "\n")
    with pytest.raises(ParameterError, match="more than"):
        keyframes.load(big)


# -- rule 3: one schema per format --------------------------------------------------------------------
def metadata_error(tmp_path: Path, capsys, **chunks: Any) -> str:
    texts = {key: (value if isinstance(value, str) else json.dumps(value))
             for key, value in {KEY_SCENE: chunks.get("scene", Scene().to_dict()),
                                KEY_CAMERA: chunks.get("camera", Camera().to_dict()),
                                KEY_RENDER: chunks.get("render", {})}.items()}
    png_with_text(tmp_path / "x.png", texts)
    assert cli.main(["render", *SMALL, "--from-png", str(tmp_path / "x.png"), "-o", str(tmp_path / "out.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and not (tmp_path / "out.png").exists(), err
    return err.strip()


def test_metadata_errors_name_the_field(tmp_path, capsys):
    x = tmp_path / "x.png"
    assert metadata_error(tmp_path, capsys, camera={**Camera().to_dict(), "fov": "x"}) == (
        f'raymarch render: error: --from-png: {x}: camera.fov must be a number in (0, 180), not "x"')
    cases = [
        ({"camera": {**Camera().to_dict(), "fov": 200}}, "camera.fov is 200, outside (0, 180)"),
        ({"scene": [1, 2]}, "scene must be an object"),
        ({"scene": {**Scene().to_dict(), "wings": 2}}, "unknown field(s) wings"),
        ({"scene": {**Scene().to_dict(), "shadows": "no"}}, "scene.shadows must be true or false"),
        ({"scene": {**Scene().to_dict(), "bounds": True}}, "scene.bounds must be"),
        ({"scene": {**Scene().to_dict(), "texture": 5}}, "scene.texture must be"),
        ({"scene": {**Scene().to_dict(), "texture": "x" * 5000}}, "scene.texture must be"),
        ({"scene": {**Scene().to_dict(), "color_positive": [1, 2]}}, "scene.color_positive must be"),
        ({"scene": {**Scene().to_dict(), "surface": {"a": 1}}}, "scene.surface must be one of"),
        ({"scene": {**Scene().to_dict(), "colors": 1.5}}, "scene.colors must be a whole number"),
        ({"camera": {**Camera().to_dict(), "eye": [1, 2, None]}}, "camera.eye[2] must be"),
        ({"camera": {**Camera().to_dict(), "eye": [0, 0, 0]}}, "eye equals target"),
        ({"render": {"ssaa": 99}}, "render.ssaa is 99, outside 1..8"),
        ({"render": {"size": [8.5, 6]}}, "render.size[0] must be a whole number"),
        ({"render": "[]"}, "render must be an object"),
        ({"scene": "[" * 40 + "]" * 40}, "nests more than"),
        ({"scene": '{"c": NaN}'}, "scene is not JSON"),
        ({"scene": "{" + " " * 70000 + "}"}, "text chunk raymarch:scene is 70017 bytes, more than 65536"),
        ({"scene": "not json"}, "scene is not JSON"),
    ]
    for chunks, expected in cases:
        err = metadata_error(tmp_path, capsys, **chunks)
        assert err.startswith(f"raymarch render: error: --from-png: {x}: ") and expected in err, (chunks, err)


def test_metadata_without_a_scene_or_not_a_png(tmp_path, capsys):
    png_with_text(tmp_path / "plain.png", {"Title": "hello"})
    (tmp_path / "text.png").write_text("hello")
    for name, expected in (("plain.png", "carries no raymarch scene"), ("text.png", "not a PNG file")):
        assert cli.main(["render", *SMALL, "--from-png", str(tmp_path / name), "-o", str(tmp_path / "out.png")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and expected in err, err


def test_metadata_round_trips(tmp_path):
    scene = Scene(surface="lame", p=math.inf, r=2.0, bounds=None, light=(0.0, 0.0, 1.0), transparent=True, fog=0.1)
    camera = Camera(eye=(-4.0, 3.0, 2.0), fov=50.0)
    from raymarch.io.metadata import write_picture

    write_picture(tmp_path / "x.png", np.zeros((6, 8, 4), np.uint8), scene, camera, ssaa=2, tracing=Tracing(tolerance=1e-4),
                  extra={"frame": 3, "frames": 9, "fps": 25.0, "section": "x=1", "section_curve": None})
    stored_scene, stored_camera, settings = read_png_metadata(tmp_path / "x.png")
    assert stored_scene == scene and stored_camera == camera
    assert settings["size"] == [8, 6] and settings["frame"] == 3 and settings["tolerance"] == 1e-4


def test_metadata_errors_are_metadata_errors(tmp_path):
    png_with_text(tmp_path / "x.png", {KEY_SCENE: "{}", KEY_CAMERA: '{"far": -1}'})
    with pytest.raises(MetadataError, match="camera.far is -1"):
        read_png_metadata(tmp_path / "x.png")


KEYFRAME_CASES = [
    ("[camera]\nfov = 'wide'\n", "camera.fov must be a number in (0, 180)"),
    ("[[keys]]\nframe = 0\nfov = 'wide'\n", "key 1: fov must be a number"),
    ("[scene]\nfog = 'x'\n", "scene.fog must be a number"),
    ("[[keys]]\nframe = 0\nfog = 'x'\n", "key 1: fog must be a number"),
    ("[scene]\ntexture = 5\n", "scene.texture must be a path"),
    ("[scene]\nsurface = {a = 1}\n", "scene.surface must be one of"),
    ("[[keys]]\nframe = 0\nsurface = {a = 1}\n", "key 1: surface must be one of"),
    ("ease = [1]\n", "ease must be one of linear, smooth"),
    ("[[keys]]\nframe = 0\nh = 1\nease = [1]\n", "key 1: ease must be one of"),
    ("frames = 100001\n", "frames is 100001, outside 1..100000"),
    ("frames = 1e3\n", "frames must be a whole number"),
    ("frames = 10\n[[keys]]\nframe = 10\nh = 1\n", "frame 10 lies beyond frame 9"),
    ("[[keys]]\nframe = 100000\nh = 1\n", "lies beyond frame 99999"),
    ("[scene]\nsurface = 'schwarz'\n[[keys]]\nframe = 0\np = 2\n", "the schwarz surface (at frame 0) does not read p"),
    ("[[keys]]\nframe = 0\nsurface = 'lame'\n[[keys]]\nframe = 5\nsurface = 'schwarz'\n[[keys]]\nframe = 6\np = 3\n",
     "key 3: the schwarz surface (at frame 6) does not read p"),
    ("[scene]\nsurface = 'mucube'\nh = 2\n", "scene.h: no surface of this file (mucube) reads h"),
    ("[scene]\nshadows = 'no'\n", "scene.shadows must be true or false"),
    ("[[keys]]\nframe = 0\nshadows = 'no'\n", "key 1: shadows must be true or false"),
    ("[scene]\nbounds = true\n", "scene.bounds must be"),
    ("[[keys]]\nframe = 0\nbounds = true\n", "key 1: bounds must be"),
    ("[[keys]]\nframe = 0\nh = inf\n", "must be"),
    ("[[keys]]\nframe = 0\norbit = nan\n", "key 1: orbit must be a finite number"),
    ("[[keys]]\nframe = 0\neye = [1, 2, 'x']\n", "key 1: eye[2] must be a finite number"),
    ("fps = 0\n", "fps is 0, outside (0, 1000]"),
    ("[camera]\nlens = 50\n", "unknown field(s) lens"),
    ("a = " + "[" * 3000 + "]" * 3000 + "\n", "not valid TOML"),
    ("frames = 1" + "0" * 5000 + "\n", "not valid TOML"),
]


@pytest.mark.parametrize("content,message", KEYFRAME_CASES, ids=[m for _, m in KEYFRAME_CASES])
def test_bad_keyframe_tables(tmp_path, content, message):
    path = tmp_path / "keys.toml"
    path.write_text(content)
    with pytest.raises(ParameterError) as error:
        keyframes.load(path)
    assert message in str(error.value) and "\n" not in str(error.value), str(error.value)
    assert str(error.value).startswith(f"keyframes: {path}: ")


def test_keyframe_file_that_is_not_utf8(tmp_path, capsys):
    path = tmp_path / "keys.toml"
    path.write_bytes("[[keys]]\nframe = 0\nh = 1 # caf\xe9\n".encode("latin-1"))
    with pytest.raises(ParameterError, match="is not UTF-8 text"):
        keyframes.load(path)
    assert cli.main(["animate", *SMALL, "--keyframes", str(path), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "UTF-8" in err


def test_good_keyframes_still_load(tmp_path):
    path = tmp_path / "keys.toml"
    path.write_text('frames = 9\nfps = 20\n[scene]\nsurface = "lame"\np = inf\nbounds = "none"\n[camera]\neye = [8, 6, 5]\n'
                    "[[keys]]\nframe = 0\np = 2.0\nbounds = 2\n[[keys]]\nframe = 8\np = 8.0\nshadows = false\n")
    loaded = keyframes.load(path)
    assert loaded.frames == 9 and loaded.scene == {"surface": "lame", "p": math.inf, "bounds": "none"}
    assert loaded.camera == {"eye": (8.0, 6.0, 5.0)} and {t.name for t in loaded.tracks} == {"p", "bounds", "shadows"}


WRONG_TYPES = [
    (Scene, {"c": "x"}), (Scene, {"c": None}), (Scene, {"c": True}), (Scene, {"surface": [1]}), (Scene, {"fog": "x"}),
    (Scene, {"texture": 5}), (Scene, {"texture": ""}), (Scene, {"texture": "a\0b"}), (Scene, {"bounds": True}),
    (Scene, {"shadows": "no"}), (Scene, {"transparent": 1}), (Scene, {"colors": 2.0}), (Scene, {"colors": 10**5000}),
    (Scene, {"light": "abc"}), (Scene, {"color_positive": "101"}), (Scene, {"texture_kind": ["tile"]}),
    (Camera, {"fov": None}), (Camera, {"fov": "45"}), (Camera, {"far": [1]}), (Camera, {"eye": "abc"}),
    (Camera, {"eye": {1, 2, 3}}), (Camera, {"up": (True, 0, 1)}), (Tracing, {"max_steps": "a"}),
    (Tracing, {"max_steps": 2.7}), (Tracing, {"tracer": [1]}), (Tracing, {"tolerance": "x"}), (Tracing, {"refine_steps": None}),
]


@pytest.mark.parametrize("cls,kwargs", WRONG_TYPES, ids=[f"{c.__name__}-{next(iter(k))}" for c, k in WRONG_TYPES])
def test_wrong_types_are_parameter_errors(cls, kwargs):
    with pytest.raises(ParameterError) as error:
        cls(**kwargs)
    assert isinstance(error.value, ValueError) and "\n" not in str(error.value)


def test_replace_with_an_unknown_field():
    with pytest.raises(ParameterError, match="unknown field"):
        Scene().replace(wings=2)
    with pytest.raises(ParameterError, match="unknown field"):
        Camera().replace(lens=50)


def test_sizes_are_whole_numbers(renderer):
    for size in [(64.9, 48.9), (64.0, 48), "64", (True, 4), (8,), None]:
        with pytest.raises(ParameterError, match="size"):
            renderer.render(Scene(), Camera(), size)
    assert renderer.render(Scene(), Camera(), (np.int64(8), 6)).shape == (6, 8, 3)
    with pytest.raises(ParameterError, match="size"):
        render(size=(64.9, 48.9))


def test_renderer_arguments_are_checked(renderer):
    with pytest.raises(ParameterError, match="scene"):
        renderer.render("schwarz", Camera(), (8, 6))
    with pytest.raises(ParameterError, match="camera"):
        renderer.render(Scene(), None, (8, 6))
    with pytest.raises(ParameterError, match="aov"):
        renderer.render(Scene(), Camera(), (8, 6), aov=["depth"])
    with pytest.raises(ParameterError, match="tracing"):
        Renderer(tracing="quartic")
    with pytest.raises(ParameterError, match="renderer"):
        render(size=(8, 6), renderer="egl")
    with pytest.raises(ParameterError, match="renderer"):
        render(size=(8, 6), renderer=renderer, tracing=Tracing())


def test_a_released_renderer_says_so():
    r = Renderer()
    r.release()
    for call in (lambda: r.render(Scene(), Camera(), (8, 6)), lambda: render(size=(8, 6), renderer=r),
                 lambda: r.buffers(Scene(), Camera(), (8, 6))):
        with pytest.raises(ReleasedError, match="has been released; make a new one"):
            call()


# -- rule 4: metadata opens no file on its own --------------------------------------------------------
def test_stored_textures_need_the_user(tmp_path, capsys, monkeypatch):
    (tmp_path / "tex.png").write_bytes(TEXTURE)
    monkeypatch.chdir(tmp_path)
    assert cli.main(["render", "-q", *SMALL, "--texture", str(tmp_path / "tex.png"), "-o", "absolute.png"]) == 0
    assert cli.main(["render", "-q", *SMALL, "--texture", "tex.png", "-o", "relative.png"]) == 0
    (tmp_path / "sub").mkdir()
    os.replace("relative.png", "sub/relative.png")
    for picture in ("absolute.png", "sub/relative.png"):
        assert cli.main(["render", *SMALL, "--from-png", picture, "-o", "out.png"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "was drawn with the texture" in err and "pass --texture" in err, err
        assert not Path("out.png").exists()
    assert cli.main(["render", "-q", *SMALL, "--from-png", "absolute.png", "--texture", "tex.png", "-o", "out.png"]) == 0
    assert cli.main(["render", "-q", *SMALL, "--from-png", "absolute.png", "--texture", "none", "-o", "out2.png"]) == 0
    os.replace("sub/relative.png", "relative.png")  # beside its texture again: used
    assert cli.main(["render", "-q", *SMALL, "--from-png", "relative.png", "-o", "out3.png"]) == 0
    assert read_png_metadata(Path("out3.png"))[0].texture == "tex.png"


# -- rule 5: bounded work -----------------------------------------------------------------------------
def test_pixel_budget(tmp_path, capsys, monkeypatch):
    def no_gl(*args, **kwargs):
        raise AssertionError("the budget must refuse before any GL work")

    monkeypatch.setattr("raymarch.cli.render.Renderer", no_gl)
    assert cli.main(["render", "--size", "16384x16384", "--ssaa", "8", "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--size:" in err and "samples" in err and "2^28" in err, err
    with pytest.raises(ParameterError, match="samples"):
        check_budget((16384, 16384), 2)
    check_budget((16384, 16384), 1, available=1 << 40)
    assert 16384 * 16384 == MAX_SAMPLES
    with pytest.raises(ParameterError, match="GiB"):
        check_budget((4096, 4096), 1, available=1 << 20)
    assert list(tmp_path.iterdir()) == []


# -- rules 6 and 7: standard output and long names ----------------------------------------------------
def test_info_into_a_full_device_or_a_closed_pipe(tmp_path):
    command = [sys.executable, "-m", "raymarch.cli", "info"]
    with open("/dev/full", "w") as full:
        result = subprocess.run(command, stdout=full, stderr=subprocess.PIPE, text=True, timeout=120, cwd=tmp_path)
    assert result.returncode == 1 and "Traceback" not in result.stderr and result.stderr.count("\n") == 1, result.stderr
    assert "standard output" in result.stderr
    read, write = os.pipe()
    os.close(read)
    try:
        result = subprocess.run(command, stdout=write, stderr=subprocess.PIPE, text=True, timeout=120, cwd=tmp_path)
    finally:
        os.close(write)
    assert result.returncode == 1 and result.stderr == "", result.stderr
    shell = subprocess.run(f"{sys.executable} -m raymarch.cli info | head -c0", shell=True, capture_output=True,
                           text=True, timeout=120, cwd=tmp_path)
    assert "Traceback" not in shell.stderr and "Exception ignored" not in shell.stderr, shell.stderr


def test_broken_stdout_in_process(monkeypatch, capsys):
    class Broken(io.StringIO):
        def write(self, text: str) -> int:
            raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(sys, "stdout", Broken())
    assert cli.main(["info"]) == 1
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("option", ["-o", "--texture", "--from-png"])
def test_long_names_are_one_line(tmp_path, capsys, option):
    long = str(tmp_path / (LONG + ".png"))
    args = ["render", *SMALL, option, long] + (["-o", str(tmp_path / "out.png")] if option != "-o" else [])
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "too long" in err and f"{option}:" in err, err
    assert list(tmp_path.iterdir()) == []


# -- rule 9 and bookkeeping ---------------------------------------------------------------------------
def rss_mib() -> float:
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def test_render_with_a_renderer_reuses_it(renderer):
    first = render(Scene(), Camera(), (16, 12), renderer=renderer)
    programs = dict(renderer._programs)
    for _ in range(3):
        render(Scene(c=0.3), Camera(), (16, 12), renderer=renderer)
    before = rss_mib()
    for _ in range(30):
        picture = render(Scene(c=0.3), Camera(), (16, 12), renderer=renderer)
    assert rss_mib() - before < 10
    assert renderer._programs == programs and picture.shape == first.shape
    assert not renderer.released


def test_copies_of_limits_agree():
    from raymarch.gl.renderer import AOVS, MAX_SSAA
    from raymarch.io import metadata
    from raymarch.model.animation import MAX_FPS

    assert all(schema.Word().check("aov", name) == name for name in AOVS)
    assert metadata.MAX_STORED_SSAA == MAX_SSAA and keyframes.MAX_FPS == MAX_FPS
    import dataclasses

    for cls, fields in ((Scene, schema.SCENE_FIELDS), (Camera, schema.CAMERA_FIELDS), (Tracing, schema.TRACING_FIELDS)):
        assert [f.name for f in dataclasses.fields(cls)] == list(fields)


def test_a_window_too_big_for_any_display_is_refused_before_it_opens(capsys) -> None:
    from raymarch.cli.main import main as run_cli

    assert run_cli(["view", "--size", "100000x100000", "--frames", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "8192" in err[0] and "Traceback" not in err[0]
