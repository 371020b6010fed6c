"""Animations: parameter sweeps, camera orbits and keyframe tracks, as pure functions of the frame.

Frame k of an animation of N frames is a pure function of k and N (:meth:`Animation.frame`),
so any piece of a sweep (``--range START:STOP``) renders the same pixels as the whole run, a
folder of frames can be filled by several processes or machines, and an interrupted run can be
finished by running it again.
"""

from __future__ import annotations

import math
import numbers
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from .camera import Camera
from .declare import sweepable
from .errors import ParameterError, UsageError
from .keyframes import CAMERA_NAMES, MAX_FRAMES, ORBIT, SCENE_NAMES, KeyTrack, ease, lerp
from .navigation import rotate
from .planes import Plane
from .scene import Scene

#: The paper's Figure 9: the overshoot h of the triple cos surface (s = 1, r = pi) from 0 to 3. Its
#: surface, cos x + cos y + cos z = 1 - h, shrinks to the cell's corners and vanishes at h = 4, so
#: the sweep stops at 3, where the blobs around the corners are still of radius sqrt 2: every frame
#: shows the surface (at h = 4 nothing is left to draw).
DEFAULT_SWEEP = ("h", 0.0, 3.0)
DEFAULT_SURFACE = "triple-cos"
DEFAULT_FRAMES = 76            # h in steps of 0.04; frame 25 is h = 1, the sham Schwarz surface
DEFAULT_FPS = 25.0             # 3 s; GIF delays are whole 1/100 s, so 25 fps is exact there
DEFAULT_SIZE = (512, 512)
MAX_FPS = 1000.0
#: Slowest frame rate: a GIF delay is at most 65535/100 s, an APNG one 65535 s; below 0.01 frames
#: per second (100 s a frame) no animation is meant.
MIN_FPS = 0.01

#: The swept name that moves an animation's section plane along its normal (its offset n . p).
SECTION = "section"
#: Names ``--param`` can sweep: the declared sweepable fields of the scene and camera, and the
#: section plane's offset.
SWEEPABLE = (*sweepable(Scene), *sweepable(Camera), SECTION)


@dataclass(frozen=True)
class Frame:
    """Frame ``index`` of a run: its scene and camera (None for frames read back from files),
    and the plane that cuts it (None: the whole scene)."""

    index: int
    scene: Scene | None
    camera: Camera | None
    section: Plane | None = None


@dataclass(frozen=True)
class Sweep:
    """``--param NAME --from START --to STOP``."""

    name: str
    start: float
    stop: float

    def value(self, t: float) -> float:
        """The swept value at eased time ``t`` in [0, 1]."""
        return lerp(self.start, self.stop, t)


def orbit_camera(camera: Camera, degrees: float) -> Camera:
    """The camera turned by ``degrees`` around its target, about its up direction (right-handed:
    positive is anticlockwise seen from above)."""
    if degrees == 0.0:
        return camera
    target = np.asarray(camera.target, dtype=np.float64)
    offset = np.asarray(camera.eye, dtype=np.float64) - target
    turned = rotate(offset, np.asarray(camera.up, dtype=np.float64), math.radians(degrees))
    return camera.replace(eye=tuple(float(x) for x in target + turned))


@dataclass(frozen=True)
class Animation:
    """N frames from a base scene and camera, with sweeps, an orbit and keyframe tracks.

    The sweeps and a partial orbit follow ``ease(phase)``, where the phase of frame k is
    k/(N-1) (so the first and last frames are the ends of the sweep), or with ``pingpong``
    1 - |1 - 2k/N| (there and back, looping with no frame repeated). A whole number of turns
    of orbit is spread evenly, frame k at ``orbit * k / N``, so the loop is seamless. Keyframe
    tracks are read at the time ``phase * (N - 1)``, in frames. With a ``section`` plane every
    frame is the cut view of the scene by it; a sweep named :data:`SECTION` sets its offset.
    """

    scene: Scene
    camera: Camera
    frames: int
    sweeps: tuple[Sweep, ...] = ()
    orbit: float = 0.0
    keys: tuple[KeyTrack, ...] = ()
    ease: str = "linear"
    pingpong: bool = False
    section: Plane | None = None

    def __post_init__(self) -> None:
        frames = self.frames  # the one bound on an animation's length, whatever made it
        if isinstance(frames, bool) or not isinstance(frames, numbers.Integral) or not 1 <= frames <= MAX_FRAMES:
            raise ParameterError("frames", f"{frames!r} is outside 1..{MAX_FRAMES}")

    def phase(self, index: int) -> float:
        """Where frame ``index`` is along the animation, in [0, 1], before easing."""
        n = self.frames
        if n <= 1:
            return 0.0
        if self.pingpong:
            return 1.0 - abs(1.0 - 2.0 * index / n)
        return index / (n - 1)

    def orbit_angle(self, index: int) -> float:
        """The orbit's turn at frame ``index``, in degrees."""
        if self.orbit == 0.0:
            return 0.0
        if self.orbit % 360.0 == 0.0:
            return self.orbit * index / self.frames
        return self.orbit * ease(self.ease, self.phase(index))

    def values(self, index: int) -> dict[str, Any]:
        """What the animation sets in frame ``index``, by name (``orbit`` in degrees)."""
        if not 0 <= index < self.frames:
            raise IndexError(f"frame {index} is outside 0..{self.frames - 1}")
        phase = self.phase(index)
        time_ = phase * (self.frames - 1)
        values: dict[str, Any] = {}
        for track in self.keys:
            values[track.name] = track.value(time_, self.ease)
        t = ease(self.ease, phase)
        for sweep in self.sweeps:
            values[sweep.name] = sweep.value(t)
        if self.orbit:
            values[ORBIT] = values.get(ORBIT, 0.0) + self.orbit_angle(index)
        return values

    def frame(self, index: int) -> Frame:
        """Frame ``index``: the base scene and camera with this frame's values."""
        values = self.values(index)
        try:
            scene = self.scene.replace(**{k: v for k, v in values.items() if k in SCENE_NAMES})
            camera = self.camera.replace(**{k: v for k, v in values.items() if k in CAMERA_NAMES})
            camera = orbit_camera(camera, values.get(ORBIT, 0.0))
            section = self.section
            if section is not None and SECTION in values:
                section = section.moved(values[SECTION])
        except ParameterError as error:
            raise ParameterError(error.option, f"{error.detail} at frame {index} of {self.frames}") from None
        return Frame(index, scene, camera, section)

    def describe(self) -> str:
        """One line saying what moves: ``triple-cos: h 0 -> 4, orbit 90 deg``."""
        parts = [f"{s.name} {s.start:g} -> {s.stop:g}" for s in self.sweeps]
        if self.orbit:
            parts.append(f"orbit {self.orbit:g} deg")
        parts += [f"{t.name} keyed" for t in self.keys]
        if self.section is not None and not any(s.name == SECTION for s in self.sweeps):
            parts.append(f"cut by {self.section.spec()}")
        if self.pingpong:
            parts.append("ping-pong")
        if self.ease != "linear":
            parts.append(f"{self.ease} easing")
        return f"{self.scene.surface}: " + ", ".join(parts)


def parse_range(text: str | None, frames: int) -> tuple[int, int]:
    """``START:STOP`` (either may be left out) as 0 <= START < STOP <= frames."""
    if text is None:
        return 0, frames
    match = re.fullmatch(r"\s*(\d*)\s*:\s*(\d*)\s*", text)
    if match:
        start = int(match.group(1)) if match.group(1) else 0
        stop = int(match.group(2)) if match.group(2) else frames
        if 0 <= start < stop <= frames:
            return start, stop
    raise UsageError(f"--range: {text!r} is not START:STOP with 0 <= START < STOP <= {frames} (the number of frames)")


def chunk_span(index: int, count: int, frames: int) -> tuple[int, int]:
    """Frames START..STOP-1 of chunk ``index`` of ``count``: contiguous, non-overlapping slices
    that cover 0..frames-1 in order, their sizes differing by at most one (chunk i starts at
    floor(i * frames / count)). A chunk may be empty when there are more chunks than frames."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ParameterError("chunk-count", f"{count!r} is not a whole number of chunks, at least 1")
    if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < count:
        raise ParameterError("chunk-index", f"{index!r} is outside 0..{count - 1} (chunks count from 0)")
    return index * frames // count, (index + 1) * frames // count
