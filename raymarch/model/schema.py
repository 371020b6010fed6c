"""One schema for the scene, camera and tracing settings that files carry.

PNG metadata (JSON) and keyframe files (TOML) are read by the same checks: every field has a
type and a range, unknown fields are refused, strings are bounded, and each failure is one line
that names the field (``camera.fov must be a number in (0, 180), not "x"``). The checks only
look at plain values (numbers, strings, booleans, lists, dicts, None), so nothing a file holds
is ever called, opened or converted by a constructor before it has passed them.
"""

from __future__ import annotations

from typing import Mapping

from .camera import Camera
from .declare import schema_fields
from .scene import Scene
from .specs import (
                    CELL,
                    MAX_TEXT,
                    SHOWN,
                    Boolean,
                    Bounds,
                    Choice,
                    Integer,
                    Number,
                    Optional,
                    Record,
                    SchemaError,
                    Spec,
                    Text,
                    Vector,
                    Word,
                    describe_range,
                    show,
)
from .tracing import TRACERS

__all__ = ["CELL", "MAX_TEXT", "SHOWN", "Boolean", "Bounds", "Choice", "Integer", "Number", "Optional", "Record",
           "SchemaError", "Spec", "Text", "Vector", "Word", "describe_range", "show", "SCENE_FIELDS", "CAMERA_FIELDS",
           "TRACING_FIELDS", "SCENE", "CAMERA", "TRACING"]

#: The fields of :class:`raymarch.Scene`, from its declarations.
SCENE_FIELDS: Mapping[str, Spec] = schema_fields(Scene)

#: The fields of :class:`raymarch.Camera`, from its declarations.
CAMERA_FIELDS: Mapping[str, Spec] = schema_fields(Camera)

#: The fields of :class:`raymarch.Tracing`.
TRACING_FIELDS: Mapping[str, Spec] = {
    "tracer": Choice((*TRACERS, "floor")),
    "max_steps": Integer(1, 1_000_000),
    "refine_steps": Integer(0, 40),
    "tolerance": Optional(Number(1e-7, 0.1)),
}

SCENE = Record(SCENE_FIELDS)
CAMERA = Record(CAMERA_FIELDS)
TRACING = Record(TRACING_FIELDS)
