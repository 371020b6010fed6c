"""How much work a command line may ask for: every count option has a documented range, refused
when the options are parsed (before anything is built or drawn), in one line naming the option
and the range (``argument --frames: 1000000000 is outside 1..100000``).

=========================================  ==================================================
option                                     range
=========================================  ==================================================
``animate --frames``, ``view --frames``    1 .. :data:`MAX_FRAMES` (keyframe files: the same)
``bench --sweep-frames``                   2 .. :data:`MAX_FRAMES`
``animate --chunk-count`` (or the batch    1 .. :data:`MAX_FRAMES` (a chunk holds a frame at
system's count)                            the least; :func:`raymarch.cli.cluster.chunk_from`)
``animate --repeat``                       1 .. :data:`MAX_BENCH_ROUNDS`
``bench --repeats``                        1 .. :data:`MAX_REPEATS`
``bench --grid``                           the meshing grid of ``export-mesh --resolution``
``render --path-samples``                  1 .. :data:`MAX_PATH_SAMPLES` (paths per pixel)
``render --seed``                          0 .. :data:`MAX_SEED` (2^32 - 1)
=========================================  ==================================================
"""

from __future__ import annotations

import argparse
from typing import Callable

from ..model.keyframes import MAX_FRAMES
from ..model.meshing import MAX_RESOLUTION, MIN_RESOLUTION
from ..model.pathtracing import MAX_PATH_SAMPLES, MAX_SEED

__all__ = ["MAX_FRAMES", "MAX_BENCH_ROUNDS", "MAX_REPEATS", "MIN_RESOLUTION", "MAX_RESOLUTION", "MAX_PATH_SAMPLES",
           "MAX_SEED", "whole"]

#: Rounds of each mode of ``animate --bench``.
MAX_BENCH_ROUNDS = 100
#: Timed frames per measurement of ``raymarch bench``.
MAX_REPEATS = 1000


def whole(low: int, high: int, unit: str = "") -> Callable[[str], int]:
    """An argparse ``type``: a whole number in ``low..high`` (``unit`` is said after the range)."""
    def parse(text: str) -> int:
        try:
            value = int(text.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a whole number") from None
        if not low <= value <= high:
            shown = text.strip() if len(text.strip()) <= 40 else f"{text.strip()[:20]}...({len(str(abs(value)))} digits)"
            raise argparse.ArgumentTypeError(f"{shown} is outside {low}..{high}{f' {unit}' if unit else ''}")
        return value

    parse.__name__ = "whole number"
    return parse
