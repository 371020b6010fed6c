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

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

from ..model.camera import Camera
from ..model.errors import ParameterError
from ..model.scene import Scene
from ..model.surfaces import PARAMETERS


def _linear(t: float) -> float:
    return t


def _smooth(t: float) -> float:
    return t * t * (3.0 - 2.0 * t)


#: Easing curves, each mapping [0, 1] onto [0, 1] with both ends fixed.
EASINGS: Mapping[str, Callable[[float], float]] = {"linear": _linear, "smooth": _smooth}

SCENE_NUMBERS = (*PARAMETERS, "fog")
CAMERA_NUMBERS = ("fov", "far")
VECTORS = ("eye", "target", "up")
HELD = ("surface", "bounds", "shadows")
ORBIT = "orbit"
ANIMATABLE = (*SCENE_NUMBERS, *CAMERA_NUMBERS, *VECTORS, ORBIT, *HELD)
SCENE_NAMES = (*SCENE_NUMBERS, "surface", "bounds", "shadows")
CAMERA_NAMES = (*CAMERA_NUMBERS, *VECTORS)

TOP_LEVEL = ("frames", "fps", "ease", "scene", "camera", "keys")


def ease(name: str, t: float) -> float:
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
    frame: int
    value: Any
    ease: str | None  # None: the file's (or --ease's) default


@dataclass(frozen=True)
class KeyTrack:
    """The keys of one animated name, in frame order."""

    name: str
    keys: tuple[Key, ...]

    def value(self, time: float, default_ease: str = "linear") -> Any:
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
    path: Path
    frames: int | None
    fps: float | None
    ease: str | None
    scene: dict[str, Any]
    camera: dict[str, Any]
    tracks: tuple[KeyTrack, ...]

    @property
    def last_frame(self) -> int:
        return max((key.frame for track in self.tracks for key in track.keys), default=0)


def _fail(path: Path, message: str) -> ParameterError:
    return ParameterError("keyframes", f"{path}: {message}")


def _number(path: Path, where: str, value: Any, *, finite: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(path, f"{where} must be a number, not {value!r}")
    if finite and not math.isfinite(value):
        raise _fail(path, f"{where} must be finite to be interpolated, not {value!r}")
    return float(value)


def _value(path: Path, where: str, name: str, value: Any) -> Any:
    if name in VECTORS:
        if not isinstance(value, list) or len(value) != 3:
            raise _fail(path, f"{where} must be three numbers [x, y, z], not {value!r}")
        return tuple(_number(path, where, v) for v in value)
    if name == "surface":
        if not isinstance(value, str):
            raise _fail(path, f"{where} must be a surface name, not {value!r}")
        return value
    if name == "bounds":
        if isinstance(value, bool) or not isinstance(value, (str, int, float)):
            raise _fail(path, f"{where} must be a number, 'cell' or 'none', not {value!r}")
        return value
    if name == "shadows":
        if not isinstance(value, bool):
            raise _fail(path, f"{where} must be true or false, not {value!r}")
        return value
    return _number(path, where, value)


def _ease_name(path: Path, where: str, value: Any) -> str:
    if value not in EASINGS:
        raise _fail(path, f"{where} must be one of {', '.join(EASINGS)}, not {value!r}")
    return value


def _table(path: Path, name: str, value: Any, allowed: tuple[str, ...]) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise _fail(path, f"[{name}] must be a table")
    unknown = sorted(set(value) - set(allowed))
    if unknown:
        raise _fail(path, f"unknown field(s) {', '.join(unknown)} in [{name}]; allowed: {', '.join(allowed)}")
    return {k: tuple(v) if isinstance(v, list) else v for k, v in value.items()}


def load(path: Path) -> Keyframes:
    """Read and check a keyframe file; a ParameterError names the file and the bad entry."""
    path = Path(path)
    try:
        with open(path, "rb") as handle:
            data = tomllib.load(handle)
    except OSError as error:
        raise _fail(path, f"cannot read it ({error.strerror or error})") from None
    except tomllib.TOMLDecodeError as error:
        raise _fail(path, f"not valid TOML ({error})") from None
    unknown = sorted(set(data) - set(TOP_LEVEL))
    if unknown:
        raise _fail(path, f"unknown field(s) {', '.join(unknown)}; allowed: {', '.join(TOP_LEVEL)}")

    frames = data.get("frames")
    if frames is not None and (isinstance(frames, bool) or not isinstance(frames, int) or frames < 1):
        raise _fail(path, f"frames must be a whole number at least 1, not {frames!r}")
    fps = data.get("fps")
    if fps is not None:
        fps = _number(path, "fps", fps)
    default_ease = _ease_name(path, "ease", data["ease"]) if "ease" in data else None
    scene = _table(path, "scene", data.get("scene", {}), tuple(f.name for f in dataclasses.fields(Scene)))
    camera = _table(path, "camera", data.get("camera", {}), tuple(f.name for f in dataclasses.fields(Camera)))

    keys = data.get("keys", [])
    if not isinstance(keys, list) or not all(isinstance(k, dict) for k in keys):
        raise _fail(path, "keys must be an array of tables, written [[keys]]")
    by_name: dict[str, list[Key]] = {}
    previous = -1
    for number, entry in enumerate(keys, 1):
        where = f"key {number}"
        frame = entry.get("frame")
        if isinstance(frame, bool) or not isinstance(frame, int) or frame < 0:
            raise _fail(path, f"{where} needs frame = a whole number at least 0, not {frame!r}")
        if frame <= previous:
            raise _fail(path, f"{where}: frame {frame} must come after frame {previous} of the key before")
        previous = frame
        unknown = sorted(set(entry) - {"frame", "ease", *ANIMATABLE})
        if unknown:
            raise _fail(path, f"{where}: unknown field(s) {', '.join(unknown)}; allowed: frame, ease, {', '.join(ANIMATABLE)}")
        key_ease = _ease_name(path, f"{where}: ease", entry["ease"]) if "ease" in entry else None
        names = [n for n in entry if n in ANIMATABLE]
        if not names:
            raise _fail(path, f"{where} sets nothing; give one of {', '.join(ANIMATABLE)}")
        for name in names:
            value = _value(path, f"{where}: {name}", name, entry[name])
            by_name.setdefault(name, []).append(Key(frame, value, key_ease))
    tracks = tuple(KeyTrack(name, tuple(keys_)) for name, keys_ in by_name.items())
    return Keyframes(path, frames, fps, default_ease, scene, camera, tracks)
