"""PNGs that say how they were made (scene, camera, settings, command), and float AOVs as .npy."""

from __future__ import annotations

import io
import json
import math
import struct
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..model import schema
from ..model.camera import Camera
from ..model.declare import stored_options
from ..model.errors import ParameterError
from ..model.pathtracing import MAX_PATH_SAMPLES, MAX_SEED, PathTracing
from ..model.scene import Scene
from ..model.tracing import Tracing
from ..version import __version__
from .files import InputError, atomic_path, open_input
from .png import read_text_chunks, write_png

#: Text chunk keys in every PNG.
KEY_SCENE, KEY_CAMERA, KEY_RENDER, KEY_VERSION, KEY_COMMAND = (
    "raymarch:scene",
    "raymarch:camera",
    "raymarch:render",
    "raymarch:version",
    "raymarch:command",
)


def png_metadata(scene: Scene, camera: Camera, render: Mapping[str, Any], version: str, command: str) -> dict[str, str]:
    """The text chunks of a raymarch PNG: scene, camera and settings as JSON, version, command."""
    return {
        KEY_SCENE: json.dumps(scene.to_dict(), sort_keys=True),
        KEY_CAMERA: json.dumps(camera.to_dict(), sort_keys=True),
        KEY_RENDER: json.dumps(dict(render), sort_keys=True),
        KEY_VERSION: version,
        KEY_COMMAND: command,
        "Software": f"raymarch {version}",
    }


def reproduce_command(scene: Scene, camera: Camera, size: tuple[int, int], aov: str = "color", ssaa: int | None = 1,
                      tracing: Tracing | None = None, colorbar: str | None = None,
                      paths: PathTracing | None = None) -> str:
    """A ``raymarch render`` command line that draws the same picture again: every setting of
    the scene, camera and tracing that differs from what ``render`` would take by default, and
    the size and supersampling always (``ssaa`` None: no supersampling option, for commands
    that have none). ``colorbar`` is where the picture's colour bar is ("none", "right" or
    "bottom"; None: nothing said, for commands that draw none), said where it is not what
    ``render`` does by itself (right with --color-by). ``paths``: a path-traced picture, drawn
    again with its samples and seed instead of supersampling."""
    parts = ["raymarch", "render", *stored_options(scene)]
    if scene.color_by != "side" and colorbar is not None and colorbar != "right" and aov == "color":
        parts.append(f"--colorbar {colorbar}")
    parts += [*stored_options(camera), f"--size {size[0]}x{size[1]}"]
    if tracing is not None and tracing != Tracing():
        parts += [f"--tracer {tracing.tracer}", f"--max-steps {tracing.max_steps}"]
        if tracing.refine_steps != Tracing.refine_steps:
            parts.append(f"--refine-steps {tracing.refine_steps}")
        if tracing.tolerance is not None:
            parts.append(f"--tolerance {tracing.tolerance!r}")
    if aov != "color":
        parts.append(f"--aov {aov}")
    elif paths is not None:
        parts.append(f"--path-samples {paths.samples} --seed {paths.seed}")
    elif ssaa is not None:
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
    size: tuple[int, int] | None = None,
    colorbar: str | None = None,
) -> Path:
    """Write a rendered picture as a PNG that says how to make it again (atomically).
    ``command`` replaces the ``raymarch render`` line for pictures that command cannot draw.
    ``size`` is the picture's where ``rgb`` holds more: a colour bar at ``colorbar`` ("right" or
    "bottom"), appended to it."""
    size = (int(rgb.shape[1]), int(rgb.shape[0])) if size is None else (int(size[0]), int(size[1]))
    text = picture_metadata(size, scene, camera, ssaa=ssaa, tracing=tracing, renderer_name=renderer_name, extra=extra,
                            command=command, colorbar=colorbar)
    return write_png(path, rgb, text, compress_level=compress_level)


def picture_metadata(
    size: tuple[int, int],
    scene: Scene,
    camera: Camera,
    *,
    ssaa: int = 1,
    tracing: Tracing | None = None,
    renderer_name: str = "",
    extra: Mapping[str, Any] | None = None,
    command: str | None = None,
    colorbar: str | None = None,
) -> dict[str, str]:
    """The text chunks :func:`write_picture` stores for a colour picture of ``size`` (width,
    height): what ``raymarch render`` writes, for any PNG encoder (notebook pictures too). A
    picture coloured by a scalar says where its colour bar is (``colorbar``; "none" for None)."""
    tracing = tracing or Tracing()
    settings = {"size": list(size), "aov": "color", "ssaa": ssaa, "tracer": tracing.tracer,
                "max_steps": tracing.max_steps, "refine_steps": tracing.refine_steps, "tolerance": tracing.tolerance,
                "renderer": renderer_name, **(extra or {})}
    if scene.color_by != "side":
        settings["colorbar"] = colorbar or "none"
    poly = scene.poly() if scene.formula is not None else None
    if poly is not None:  # the normal form the formula expands to, as it was drawn
        settings["formula_expanded"] = poly.describe()
    command = command or reproduce_command(scene, camera, size, "color", ssaa, tracing, colorbar or "none")
    return png_metadata(scene, camera, settings, __version__, command)


def write_npy(path: Path, array: np.ndarray) -> Path:
    """Write ``array`` as float32 .npy, atomically."""
    with atomic_path(path) as temporary:
        with open(temporary, "wb") as handle:
            np.save(handle, np.asarray(array, dtype=np.float32))
    return Path(path)


#: Largest JSON text chunk read back (characters), and the deepest nesting it may have: a
#: raymarch PNG's JSON takes a few hundred characters and two levels.
MAX_JSON_TEXT = 64 * 1024
MAX_JSON_DEPTH = 8
#: The frames an animation's PNG may say it belongs to.
MAX_STORED_FRAMES = 10**9
#: The supersampling cap of :mod:`raymarch.gl.renderer` (kept equal by a test; this layer does
#: not import the GL one, so AOV names are only checked to be short names).
MAX_STORED_SSAA = 8

_SIZE = schema.Vector(2, schema.Integer(1, 1 << 16), "[width, height], whole numbers")
#: The ``raymarch:render`` chunk: what ``write_picture`` stores, with what the animator and
#: the window add (frame numbers, the animation record, a section's plane).
RENDER_FIELDS: Mapping[str, schema.Spec] = {
    "size": _SIZE,
    "aov": schema.Word(),
    "ssaa": schema.Integer(1, MAX_STORED_SSAA),
    **schema.TRACING_FIELDS,
    "renderer": schema.Text(256),
    "seconds": schema.Number(0.0, math.inf),
    "frame": schema.Integer(0, MAX_STORED_FRAMES - 1),
    "frames": schema.Integer(1, MAX_STORED_FRAMES),
    "fps": schema.Number(0.0, 1000.0, low_open=True),
    "animation": schema.Record({
        "frame": schema.Integer(0, MAX_STORED_FRAMES - 1),
        "frames": schema.Integer(1, MAX_STORED_FRAMES),
        "size": _SIZE,
        "ssaa": schema.Integer(1, MAX_STORED_SSAA),
        "tracing": schema.Optional(schema.TRACING),
        "id": schema.Word(),  # the animation's identity: frames of one animation share it
        "pixels": schema.Word(),  # a hash of the frame's pixels (raymarch.io.png.pixel_digest)
    }),
    "section": schema.Optional(schema.Text(256)),
    "formula_expanded": schema.Optional(schema.Text(60_000)),
    "section_curve": schema.Optional(schema.Text(256)),
    "path_samples": schema.Integer(1, MAX_PATH_SAMPLES),  # a path-traced picture (docs/math.md §8)
    "seed": schema.Integer(0, MAX_SEED),
    "colorbar": schema.Choice(("none", "right", "bottom")),
}
RENDER = schema.Record(RENDER_FIELDS)


class MetadataError(ValueError):
    """A PNG whose raymarch metadata cannot be used; the message starts with the path."""


def _depth(text: str) -> int:
    """How deeply ``text`` nests JSON arrays and objects (brackets inside strings not counted)."""
    depth = deepest = 0
    inside = escaped = False
    for char in text:
        if inside:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                inside = False
        elif char == '"':
            inside = True
        elif char in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif char in "]}":
            depth -= 1
    return deepest


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


def parse_json(key: str, text: str) -> Any:
    """The JSON value of the text chunk ``key``, bounded: at most MAX_JSON_TEXT characters and
    MAX_JSON_DEPTH levels (checked before parsing), no NaN or Infinity. ValueError otherwise."""
    if len(text) > MAX_JSON_TEXT:
        raise ValueError(f"{key} is {len(text)} characters, more than {MAX_JSON_TEXT}")
    if _depth(text) > MAX_JSON_DEPTH:
        raise ValueError(f"{key} nests more than {MAX_JSON_DEPTH} levels deep")
    try:
        return json.loads(text, parse_constant=_refuse_constant)
    except (ValueError, RecursionError) as error:
        detail = " ".join(str(error).split())[:120]
        raise ValueError(f"{key} is not JSON ({detail})") from None


def read_png_text(path: Path) -> dict[str, str]:
    """The ``raymarch:*`` text chunks of the PNG at ``path``: only a regular file is opened, and
    only its chunks before the image data are read (no pixel is decoded)."""
    try:
        with open_input(path, "--from-png") as handle:
            return read_text_chunks(handle, lambda key: key.startswith("raymarch:"))
    except InputError as error:
        raise MetadataError(error.detail) from None
    except (OSError, ValueError, struct.error) as error:
        detail = error if isinstance(error, ValueError) else f"cannot read it ({error})"
        raise MetadataError(f"{path}: {detail}") from None


def read_png_metadata(path: Path) -> tuple[Scene, Camera, dict[str, Any]]:
    """The scene, camera and render settings stored in a raymarch PNG, checked strictly: each
    chunk must be a JSON object of known fields, each of the right type and range
    (:mod:`raymarch.model.schema`); a :class:`MetadataError` names the file and the field."""
    return checked_metadata(read_png_text(path), str(path))


def png_bytes_metadata(data: bytes, name: str = "the picture") -> tuple[Scene, Camera, dict[str, Any]]:
    """:func:`read_png_metadata` of PNG bytes in memory (``name`` starts the error's message)."""
    try:
        text = read_text_chunks(io.BytesIO(data), lambda key: key.startswith("raymarch:"))
    except (ValueError, struct.error) as error:
        raise MetadataError(f"{name}: {error}") from None
    return checked_metadata(text, name)


def checked_metadata(text: Mapping[str, str], path: str) -> tuple[Scene, Camera, dict[str, Any]]:
    """The scene, camera and render settings of a PNG's ``raymarch:*`` text chunks, checked as
    :func:`read_png_metadata` checks them (``path`` starts the error's message)."""
    if KEY_SCENE not in text or KEY_CAMERA not in text:
        raise MetadataError(f"{path} carries no raymarch scene")
    try:
        scene_data = schema.SCENE.check("scene", parse_json("scene", text[KEY_SCENE]))
        camera_data = schema.CAMERA.check("camera", parse_json("camera", text[KEY_CAMERA]))
        render = RENDER.check("render", parse_json("render", text.get(KEY_RENDER, "{}")))
    except ValueError as error:
        raise MetadataError(f"{path}: {error}") from None
    try:
        scene = Scene(**scene_data)
    except ParameterError as error:
        raise MetadataError(f"{path}: scene: {error}") from None
    try:
        camera = Camera(**camera_data)
    except ParameterError as error:
        raise MetadataError(f"{path}: camera: {error}") from None
    return scene, camera, _plain(render)


def _plain(value: Any) -> Any:
    """Tuples back to lists, as JSON gave them."""
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


def stored_settings(text: Mapping[str, str]) -> dict[str, Any]:
    """Scene, camera, render settings and animation record parsed from a PNG's text chunks
    (as JSON gave them); empty when they are missing, not JSON, or break the schema."""
    try:
        scene = parse_json("scene", text[KEY_SCENE])
        camera = parse_json("camera", text[KEY_CAMERA])
        render = parse_json("render", text.get(KEY_RENDER, "{}"))
        schema.SCENE.check("scene", scene)
        schema.CAMERA.check("camera", camera)
        RENDER.check("render", render)
    except (KeyError, ValueError, TypeError):
        return {}
    return {"scene": scene, "camera": camera, "render": render, "animation": render.get("animation", {})}
