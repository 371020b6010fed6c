"""Writing results: PNGs that say how they were made, float AOVs as .npy, never half-written."""

from __future__ import annotations

import json
import os
import shlex
import struct
import tempfile
import zlib
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator, Mapping

import numpy as np
from PIL import Image

from ..model.camera import Camera
from ..model.scene import Scene
from ..model.tracing import Tracing

#: Text chunk keys in every PNG.
KEY_SCENE, KEY_CAMERA, KEY_RENDER, KEY_VERSION, KEY_COMMAND = (
    "raymarch:scene",
    "raymarch:camera",
    "raymarch:render",
    "raymarch:version",
    "raymarch:command",
)


class OutputError(OSError):
    """An output path that cannot be written; ``option`` names the CLI option."""

    def __init__(self, option: str, message: str) -> None:
        super().__init__(f"{option}: {message}")
        self.option = option


def check_writable(path: Path, option: str = "-o") -> Path:
    """Fail early, before any work, when ``path`` cannot be written."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(option, f"folder {folder} does not exist")
    if path.is_dir():
        raise OutputError(option, f"{path} is a folder, not a file")
    try:  # probe by writing: permission bits say nothing for root or read-only mounts
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        raise OutputError(option, f"folder {folder} is not writable ({error.strerror or error})") from None
    return path


@contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """A temporary name beside ``path``; renamed onto it only once the block succeeds."""
    path = Path(path)
    try:
        handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    except OSError as error:
        raise OutputError("-o", f"cannot write {path} ({error.strerror or error})") from None
    os.close(handle)
    try:
        yield Path(temporary)
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes 0600; outputs get the usual mode
        os.replace(temporary, path)
    except OSError as error:
        _remove(temporary)
        raise OutputError("-o", f"cannot write {path} ({error.strerror or error})") from None
    except BaseException:
        _remove(temporary)
        raise


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _remove(temporary: str) -> None:
    try:
        os.unlink(temporary)
    except FileNotFoundError:
        pass


def png_metadata(scene: Scene, camera: Camera, render: Mapping[str, Any], version: str, command: str) -> dict[str, str]:
    return {
        KEY_SCENE: json.dumps(scene.to_dict(), sort_keys=True),
        KEY_CAMERA: json.dumps(camera.to_dict(), sort_keys=True),
        KEY_RENDER: json.dumps(dict(render), sort_keys=True),
        KEY_VERSION: version,
        KEY_COMMAND: command,
        "Software": f"raymarch {version}",
    }


def reproduce_command(scene: Scene, camera: Camera, size: tuple[int, int], aov: str = "color", ssaa: int = 1) -> str:
    """A ``raymarch render`` command line that draws the same picture again."""
    parts = ["raymarch", "render", f"--surface {scene.surface}"]
    parts += [f"--{name} {getattr(scene, name)!r}" for name in scene.family.parameters]
    bounds = scene.bounds
    parts.append(f"--bounds {'none' if bounds is None else bounds}")
    if scene.fog:
        parts.append(f"--fog {scene.fog!r}")
    if not scene.shadows:
        parts.append("--no-shadows")
    if scene.texture is not None:
        parts += [f"--texture {shlex.quote(scene.texture)}", f"--texture-kind {scene.texture_kind}",
                  f"--texture-mode {scene.texture_mode}"]
    if scene.colors:
        parts.append(f"--colors {scene.colors}")
    vec = lambda v: ",".join(repr(float(x)) for x in v)  # noqa: E731
    parts += [f"--eye={vec(camera.eye)}", f"--target={vec(camera.target)}", f"--up={vec(camera.up)}",
              f"--fov {camera.fov!r}", f"--far {camera.far!r}", f"--size {size[0]}x{size[1]}"]
    if aov != "color":
        parts.append(f"--aov {aov}")
    if ssaa != 1:
        parts.append(f"--ssaa {ssaa}")
    return " ".join(parts)


def write_picture(
    path: Path,
    rgb: np.ndarray,
    scene: Scene,
    camera: Camera,
    *,
    ssaa: int = 1,
    tracing: Tracing | None = None,
    renderer_name: str = "",
    extra: Mapping[str, Any] | None = None,
    command: str | None = None,
    compress_level: int = 6,
) -> Path:
    """Write a rendered picture as a PNG that says how to make it again (atomically).
    ``command`` replaces the ``raymarch render`` line for pictures that command cannot draw."""
    from ..version import __version__

    tracing = tracing or Tracing()
    size = (int(rgb.shape[1]), int(rgb.shape[0]))
    settings = {"size": list(size), "aov": "color", "ssaa": ssaa, "tracer": tracing.tracer,
                "max_steps": tracing.max_steps, "tolerance": tracing.tolerance, "renderer": renderer_name, **(extra or {})}
    command = command or reproduce_command(scene, camera, size, "color", ssaa)
    text = png_metadata(scene, camera, settings, __version__, command)
    return write_png(path, rgb, text, compress_level=compress_level)


def _chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))


def _text_chunk(key: str, value: str) -> bytes:
    try:
        return _chunk(b"tEXt", key.encode("latin-1") + b"\0" + value.encode("latin-1"))
    except UnicodeEncodeError:  # iTXt: uncompressed UTF-8, no language tag
        return _chunk(b"iTXt", key.encode("latin-1") + b"\0\0\0\0\0" + value.encode("utf-8"))


def encode_png(rgb: np.ndarray, text: Mapping[str, str], compress_level: int = 6) -> bytes:
    """An 8-bit RGB PNG with text chunks. Rendered pictures compress well with the Sub filter
    (each byte less the one a pixel to its left) and zlib's run-length strategy; this takes about
    half of Pillow's time for its fastest level, which matters when frames stream out."""
    height, width, channels = rgb.shape
    if channels != 3 or rgb.dtype != np.uint8:
        raise ValueError("encode_png takes (H, W, 3) uint8 arrays")
    rows = np.ascontiguousarray(rgb).reshape(height, width * 3)
    scanlines = np.empty((height, width * 3 + 1), dtype=np.uint8)
    scanlines[:, 0] = 1  # filter type Sub
    scanlines[:, 1:4] = rows[:, :3]
    scanlines[:, 4:] = rows[:, 3:] - rows[:, :-3]  # uint8 arithmetic wraps, as PNG wants
    compressor = zlib.compressobj(max(0, min(9, compress_level)), zlib.DEFLATED, 15, 9, zlib.Z_RLE)
    data = compressor.compress(scanlines.tobytes()) + compressor.flush()
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    parts = [b"\x89PNG\r\n\x1a\n", _chunk(b"IHDR", header)]
    parts += [_text_chunk(key, value) for key, value in text.items()]
    parts += [_chunk(b"IDAT", data), _chunk(b"IEND", b"")]
    return b"".join(parts)


def write_png(path: Path, rgb: np.ndarray, text: Mapping[str, str], compress_level: int = 6) -> Path:
    payload = encode_png(np.asarray(rgb), text, compress_level)
    with atomic_path(path) as temporary:
        with open(temporary, "wb") as handle:
            handle.write(payload)
    return Path(path)


def write_npy(path: Path, array: np.ndarray) -> Path:
    with atomic_path(path) as temporary:
        with open(temporary, "wb") as handle:
            np.save(handle, np.asarray(array, dtype=np.float32))
    return Path(path)


def read_png_metadata(path: Path) -> tuple[Scene, Camera, dict[str, Any]]:
    """The scene, camera and render settings stored in a raymarch PNG."""
    with Image.open(path) as image:
        text = dict(getattr(image, "text", {}))
    if KEY_SCENE not in text or KEY_CAMERA not in text:
        raise ValueError(f"{path} carries no raymarch scene")
    return (
        Scene.from_dict(json.loads(text[KEY_SCENE])),
        Camera.from_dict(json.loads(text[KEY_CAMERA])),
        json.loads(text.get(KEY_RENDER, "{}")),
    )
