"""Keyframe files: read as a regular file of bounded size, then checked by the model's schema."""

from __future__ import annotations

from pathlib import Path

from ..model.errors import ParameterError
from ..model.keyframes import MAX_FPS, MAX_FRAMES, MAX_KEYFRAME_BYTES, Keyframes, parse_keyframes
from .files import InputError, read_input

__all__ = ["MAX_FPS", "MAX_FRAMES", "MAX_KEYFRAME_BYTES", "load"]


def load(path: Path) -> Keyframes:
    """Read and check a keyframe file: a regular file (never a FIFO or a device) of at most
    :data:`MAX_KEYFRAME_BYTES` bytes; a ParameterError names the file and the bad entry."""
    try:
        raw = read_input(path, "keyframes", MAX_KEYFRAME_BYTES)
    except InputError as error:
        raise ParameterError("keyframes", error.detail) from None
    return parse_keyframes(raw, Path(path))
