"""Scenes and cameras used by the tests, with their reference pictures cached per session."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

from raymarch import Camera, Scene

import reference


@dataclass(frozen=True)
class View:
    name: str
    scene: Scene
    camera: Camera
    size: tuple[int, int] = (64, 48)


PI = math.pi
VIEWS = [
    View("schwarz-cell", Scene(), Camera()),
    View("schwarz-level", Scene(c=0.6), Camera(eye=(-7.0, 5.0, 3.0))),
    View("schwarz-c-negative", Scene(c=-0.85), Camera(eye=(6.0, -7.0, -4.0), up=(0.0, 1.0, 0.0))),
    View("schwarz-2x2x2", Scene(bounds=2 * PI), Camera(eye=(15.0, 11.0, 9.0), fov=50.0)),
    View("schwarz-tunnel", Scene(bounds=None), Camera(eye=(0.1, 0.05, 0.02), target=(10.0, 0.6, 0.3), fov=70.0, far=60.0)),
    View("schwarz-lattice-outside", Scene(bounds=None), Camera(eye=(2.9, 3.3, 3.0), target=(-3.0, -2.0, -1.0), far=40.0)),
    View("triple-cos-overshoot", Scene(surface="triple-cos", h=2.5), Camera(eye=(7.0, 6.0, 5.0))),
    View("triple-cos-half", Scene(surface="triple-cos", s=0.5, r=2.0, h=0.0), Camera(eye=(-6.0, 7.0, 6.0))),
    View("triple-cos-octahedron", Scene(surface="triple-cos", s=1.0, r=2.0, h=0.0, bounds=2.0), Camera(eye=(5.0, 3.5, 2.5))),
    View("triple-cos-lattice", Scene(surface="triple-cos", s=0.3, r=1.5, h=0.0, bounds=None), Camera(eye=(3.0, 2.5, 2.0), far=50.0)),
    View("lame-octahedron", Scene(surface="lame", p=1.0, r=2.0), Camera(eye=(5.0, 4.0, 3.0))),
    View("lame-cube", Scene(surface="lame", p=math.inf, r=1.5), Camera(eye=(4.0, -3.0, 2.5))),
    View("lame-p8", Scene(surface="lame", p=8.0, r=2.0), Camera(eye=(-4.0, 5.0, 3.0))),
    View("lame-clipped", Scene(surface="lame", p=1.5, r=2.2, bounds=1.6), Camera(eye=(4.5, 4.0, 3.5))),
]


def params(scene: Scene) -> dict[str, float]:
    return dict(scene.parameters)


@lru_cache(maxsize=None)
def reference_for(view: View) -> "reference.Reference":
    c = view.camera
    return reference.trace(view.scene.surface, params(view.scene), view.scene.clip_half_size(),
                           c.eye, c.target, c.up, c.fov, *view.size, far=c.far)
