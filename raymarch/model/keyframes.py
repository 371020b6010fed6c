"""Keyframes from a TOML file: values set at given frames, eased in between.

::

    frames = 240            # optional: the number of frames (--frames wins)
    fps = 30                # optional (--fps wins)
    ease = "smooth"         # optional: the default easing between keys (--ease wins)

    [scene]                 # optional: the starting scene, any field of raymarch.Scene
    surface = "triple-cos"

    [camera]                # optional: the starting camera, any field of raymarch.Camera
    eye = [8.2, 6.4, 5.4]

    [[keys]]
    frame = 0
    h = 0.0
    [[keys]]
    frame = 120
    h = 4.0
    orbit = 90              # degrees around the target, about the camera's up
    ease = "linear"         # easing of the segment that starts here

Each animated name has its own list of keys, made of the keys that mention it. Before its first
key it holds the first value, after its last key the last value. Numbers and vectors are
interpolated; ``surface``, ``bounds`` and ``shadows`` hold until the next key that sets them.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

from ..model.camera import Camera
from ..model.declare import sweepable
from ..model.errors import ParameterError
from ..model.scene import CELL, Scene
from ..model.surfaces import PARAMETERS, SURFACES
from .schema import CAMERA, CAMERA_FIELDS, SCENE, SCENE_FIELDS, Choice, Integer, Number, Record, SchemaError, Spec, show
from .values import is_integer


def _linear(t: float) -> float:
    return t


def _smooth(t: float) -> float:
    return t * t * (3.0 - 2.0 * t)


#: Easing curves, each mapping [0, 1] onto [0, 1] with both ends fixed.
EASINGS: Mapping[str, Callable[[float], float]] = {"linear": _linear, "smooth": _smooth}

#: The numbers keyframes may key: the declared sweepable fields (:func:`raymarch.model.declare.sweepable`).
SCENE_NUMBERS = sweepable(Scene)
CAMERA_NUMBERS = sweepable(Camera)
VECTORS = ("eye", "target", "up")
HELD = ("surface", "bounds", "shadows")
ORBIT = "orbit"
ANIMATABLE = (*SCENE_NUMBERS, *CAMERA_NUMBERS, *VECTORS, ORBIT, *HELD)
SCENE_NAMES = (*SCENE_NUMBERS, "surface", "bounds", "shadows")
CAMERA_NAMES = (*CAMERA_NUMBERS, *VECTORS)

TOP_LEVEL = ("frames", "fps", "ease", "scene", "camera", "keys")


def ease(name: str, t: float) -> float:
    """The easing curve ``name`` at ``t``, clamped to [0, 1]."""
    return EASINGS[name](min(max(t, 0.0), 1.0))


def lerp(a: Any, b: Any, w: float) -> Any:
    """a + (b - a) w, exactly a at w = 0 and exactly b at w = 1; vectors componentwise."""
    if isinstance(a, tuple):
        return tuple(lerp(x, y, w) for x, y in zip(a, b))
    if w >= 1.0:
        return b
    value = a + (b - a) * w
    low, high = min(a, b), max(a, b)
    return min(max(value, low), high)


@dataclass(frozen=True)
class Key:
    """One key of a track: its frame, its value and the easing of the segment it starts."""

    frame: int
    value: Any
    ease: str | None  # None: the file's (or --ease's) default


@dataclass(frozen=True)
class KeyTrack:
    """The keys of one animated name, in frame order."""

    name: str
    keys: tuple[Key, ...]

    def value(self, time: float, default_ease: str = "linear") -> Any:
        """The track's value at ``time`` (a frame, possibly fractional)."""
        keys = self.keys
        if time <= keys[0].frame or len(keys) == 1:
            return keys[0].value
        if time >= keys[-1].frame:
            return keys[-1].value
        for before, after in zip(keys, keys[1:]):
            if before.frame <= time < after.frame:
                if self.name in HELD:
                    return before.value
                u = (time - before.frame) / (after.frame - before.frame)
                return lerp(before.value, after.value, ease(before.ease or default_ease, u))
        return keys[-1].value  # not reached


@dataclass(frozen=True)
class Keyframes:
    """A checked keyframe file: its settings, its starting scene and camera, and its tracks."""

    path: Path
    frames: int | None
    fps: float | None
    ease: str | None
    scene: dict[str, Any]
    camera: dict[str, Any]
    tracks: tuple[KeyTrack, ...]

    @property
    def last_frame(self) -> int:
        """The last frame any key sets (0 without keys)."""
        return max((key.frame for track in self.tracks for key in track.keys), default=0)


def _fail(path: Path, message: str) -> ParameterError:
    return ParameterError("keyframes", f"{path}: {message}")


#: Largest keyframe file read (bytes), and the most frames one may describe.
MAX_KEYFRAME_BYTES = 1 << 20
MAX_FRAMES = 100_000
#: Highest frame rate a file may ask for (the animator's limit too).
MAX_FPS = 1000.0

#: What each animated name may hold in a key: the scene's and camera's schema, finite numbers
#: only (a key's value is interpolated), and the orbit in degrees.
KEY_SPECS: Mapping[str, Spec] = {
    **{name: SCENE_FIELDS[name] for name in (*SCENE_NUMBERS, "surface", "bounds", "shadows")},
    **{name: CAMERA_FIELDS[name] for name in (*CAMERA_NUMBERS, *VECTORS)},
    ORBIT: Number(),
}
TOP_SPECS: Mapping[str, Spec] = {
    "frames": Integer(1, MAX_FRAMES),
    "fps": Number(0.0, MAX_FPS, low_open=True),
    "ease": Choice(EASINGS),
}


def _check(path: Path, spec: Spec, where: str, value: Any) -> Any:
    try:
        return spec.check(where, value)
    except SchemaError as error:
        raise _fail(path, str(error)) from None


def _key_value(path: Path, where: str, name: str, value: Any) -> Any:
    checked = _check(path, KEY_SPECS[name], where, value)
    if name in (*SCENE_NUMBERS, *CAMERA_NUMBERS, ORBIT) and math.isinf(checked):
        raise _fail(path, f"{where} must be finite to be interpolated, not {show(value)}")
    if name == "bounds" and checked is None:
        return "none"
    return checked


def _parse(path: Path, raw: bytes) -> dict[str, Any]:
    """The TOML table of a keyframe file's bytes, which must be UTF-8."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise _fail(path, f"is not UTF-8 text (byte {error.start} is {raw[error.start]:#04x})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise _fail(path, f"not valid TOML ({error})") from None
    except RecursionError:
        raise _fail(path, "not valid TOML (nested too deeply)") from None
    except ValueError as error:  # an integer with more digits than Python converts
        raise _fail(path, f"not valid TOML ({error})") from None


def _table(path: Path, name: str, value: Any, spec: Record) -> dict[str, Any]:
    """``[scene]`` or ``[camera]`` checked against the schema of PNG metadata (their fields,
    types and ranges); values as the options would give them."""
    checked = _check(path, spec, name, value)
    if checked.get("bounds", CELL) is None:
        checked["bounds"] = "none"  # None means "not given" when the file is layered under options
    return checked


def _surface_checks(path: Path, scene: Mapping[str, Any], entries: list[tuple[str, int, str]],
                    surface_keys: list[Key]) -> None:
    """Refuse parameters that no surface of the file reads: each key's at its frame, and the
    ``[scene]`` table's on every surface the file shows. Files that name no surface are left to
    the command line (``--surface``, ``--from-png``) and are not checked."""
    if "surface" not in scene and not surface_keys:
        return
    track = KeyTrack("surface", tuple(surface_keys)) if surface_keys else None

    def surface_at(frame: int) -> str:
        return str(track.value(frame)) if track is not None else str(scene["surface"])

    for where, frame, name in entries:
        surface = surface_at(frame)
        reads = SURFACES[surface].parameters
        if name not in reads:
            listed = ", ".join(reads) if reads else "no parameters"
            raise _fail(path, f"{where}: the {surface} surface (at frame {frame}) does not read {name}; it reads {listed}")
    shown = {str(scene["surface"])} if "surface" in scene and track is None else {str(k.value) for k in surface_keys}
    for name in PARAMETERS:
        if name in scene and not any(name in SURFACES[surface].parameters for surface in shown):
            raise _fail(path, f"scene.{name}: no surface of this file ({', '.join(sorted(shown))}) reads {name}")


def parse_keyframes(raw: bytes, path: Path) -> Keyframes:
    """Check the bytes of the keyframe file ``path`` (read by :func:`raymarch.io.keyframes.load`);
    a ParameterError names the file and the bad entry.

    The file must be UTF-8 TOML; every field is checked for its type and range (``[scene]`` and ``[camera]`` by the schema of
    PNG metadata), ``frames`` is at most :data:`MAX_FRAMES`, and keys may not lie beyond the
    last frame. Nothing the file names is opened here.
    """
    path = Path(path)
    data = _parse(path, raw)
    unknown = [k for k in data if k not in TOP_LEVEL]
    if unknown:
        raise _fail(path, f"unknown field(s) {', '.join(unknown)}; allowed: {', '.join(TOP_LEVEL)}")

    frames = _check(path, TOP_SPECS["frames"], "frames", data["frames"]) if "frames" in data else None
    fps = _check(path, TOP_SPECS["fps"], "fps", data["fps"]) if "fps" in data else None
    default_ease = _check(path, TOP_SPECS["ease"], "ease", data["ease"]) if "ease" in data else None
    scene = _table(path, "scene", data.get("scene", {}), SCENE)
    camera = _table(path, "camera", data.get("camera", {}), CAMERA)

    keys = data.get("keys", [])
    if not isinstance(keys, list) or not all(isinstance(k, dict) for k in keys):
        raise _fail(path, "keys must be an array of tables, written [[keys]]")
    last = (frames if frames is not None else MAX_FRAMES) - 1
    by_name: dict[str, list[Key]] = {}
    parameters: list[tuple[str, int, str]] = []
    previous = -1
    for number, entry in enumerate(keys, 1):
        where = f"key {number}"
        frame = entry.get("frame")
        if not is_integer(frame) or frame < 0:
            raise _fail(path, f"{where} needs frame = a whole number at least 0, not {show(frame)}")
        if frame > last:
            limit = f"the last of frames = {frames}" if frames is not None else f"the most a file may describe ({MAX_FRAMES})"
            raise _fail(path, f"{where}: frame {frame} lies beyond frame {last}, {limit}")
        if frame <= previous:
            raise _fail(path, f"{where}: frame {frame} must come after frame {previous} of the key before")
        previous = frame
        unknown = [str(k)[:40] for k in entry if k not in ("frame", "ease", *ANIMATABLE)]
        if unknown:
            raise _fail(path, f"{where}: unknown field(s) {', '.join(unknown)}; allowed: frame, ease, {', '.join(ANIMATABLE)}")
        key_ease = _check(path, TOP_SPECS["ease"], f"{where}: ease", entry["ease"]) if "ease" in entry else None
        names = [n for n in entry if n in ANIMATABLE]
        if not names:
            raise _fail(path, f"{where} sets nothing; give one of {', '.join(ANIMATABLE)}")
        for name in names:
            value = _key_value(path, f"{where}: {name}", name, entry[name])
            by_name.setdefault(name, []).append(Key(int(frame), value, key_ease))
            if name in PARAMETERS:
                parameters.append((where, int(frame), name))
    _surface_checks(path, scene, parameters, by_name.get("surface", []))
    tracks = tuple(KeyTrack(name, tuple(keys_)) for name, keys_ in by_name.items())
    return Keyframes(path, frames, fps, default_ease, scene, camera, tracks)
