"""Options that other options make irrelevant: one table of "option X needs Y", checked in one place.

An option is read only when something else holds: ``--colormap`` only when hits are coloured by
a scalar (``--color-by``), ``--quality`` only for a WebP output. Given without it, it would be
silently ignored; :func:`check_requirements` refuses it instead, in one line naming what it
needs. Only options *given on the command line* count (:func:`raymarch.cli.options.given`): a
setting restored from a ``--from-png`` picture or read from a keyframe file is not one of them,
while what it needs may come from anywhere (the texture of a ``--from-png`` picture lets
``--texture-kind`` through).

Each command calls :func:`check_requirements` once it knows the facts the rows ask about: the
scene (:func:`raymarch.cli.options.scene_and_camera` does it for every command that draws), the
kind of an animation's output, or none (a row whose fact is not known there does not apply).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Callable, Mapping

from ..io.encoders import APNG, FOLDER, MP4, WEBP
from ..model.declare import When, holds, read_rules
from ..model.errors import UsageError
from ..model.scene import Scene

__all__ = ["BENCH", "GIVEN", "given", "Facts", "Requirement", "REQUIREMENTS", "check_requirements"]

#: The namespace attribute where :class:`raymarch.cli.options.Parser` keeps the options the
#: command line gave: their dests, each with the option string that names it.
GIVEN = "given_options"

#: The "output" of ``animate --bench``: it times PNG frames, a GIF and an MP4, and keeps none.
BENCH = "bench"


@dataclass(frozen=True)
class Facts:
    """What the rows ask about: the options, the scene drawn (None where the command has none or
    does not know it yet), and an animation's output kind (FOLDER, GIF, WEBP, APNG, MP4, BENCH)."""

    args: argparse.Namespace
    scene: Scene | None = None
    output: str | None = None

    def option(self, dest: str) -> object:
        """The value of an option, None where the command has no such option."""
        return getattr(self.args, dest, None)


#: A row's test: True when the option is read, False when it would be ignored, None when the
#: fact it depends on is not known at this call (the row is checked at another).
Test = Callable[[Facts], "bool | None"]


@dataclass(frozen=True)
class Requirement:
    """``option`` (argparse dest ``dest``), when given, is read only where ``met`` holds; the
    message says what it ``does`` and what it ``needs``."""

    option: str
    dest: str
    met: Test
    does: str
    needs: str


def given(args: argparse.Namespace) -> Mapping[str, str]:
    """The options given on the command line, dest to option string (none for a namespace made
    in code, and never a value a command filled in afterwards)."""
    return dict(getattr(args, GIVEN, None) or {})


def _scene_holds(when: When) -> Test:
    """A scene option's own rule (its declaration's ``read_when``), known once the scene is."""
    return lambda facts: None if facts.scene is None else holds(when, facts.scene)


def _output_in(*kinds: str) -> Test:
    return lambda facts: None if facts.output is None else facts.output in kinds


def _benched(facts: Facts) -> bool | None:
    return None if facts.output is None else facts.output == BENCH


def _not_benched(facts: Facts) -> bool | None:
    return None if facts.output is None else facts.output != BENCH


def _path_traced(facts: Facts) -> bool:
    return facts.option("path_samples") is not None


def _rastered(facts: Facts) -> bool:
    return facts.option("path_samples") is None


def _figure_still(facts: Facts) -> bool | None:
    animated = facts.option("animate")
    return None if animated is None else not animated


_WRITTEN = "an animation that is written, not --bench (the benchmark times frames of its own and keeps none)"
_STILL = "the still figure, not --animate (the animated figure 9 is the animator's fixed sweep h = 0..3)"
_RASTER = "the raster renderer, not --path-samples (a path-traced picture samples its pixels and the sky's light itself)"

REQUIREMENTS: tuple[Requirement, ...] = (
    *(Requirement(option, dest, _scene_holds(when), does, needs) for option, dest, when, does, needs in read_rules(Scene)),
    Requirement("--quality", "quality", _output_in(WEBP), "is the WebP quality", "a WebP output: -o FILE.webp"),
    Requirement("--crf", "crf", _output_in(MP4, BENCH), "is the MP4 rate factor", "an MP4 output: -o FILE.mp4"),
    Requirement("--compress-level", "compress_level", _output_in(FOLDER, APNG, BENCH), "is the zlib level of PNGs",
                "PNG frames or an APNG: -o FOLDER or -o FILE.png"),
    Requirement("--overwrite", "overwrite", _output_in(FOLDER), "re-renders the frames already in a folder",
                "a folder of PNG frames: -o FOLDER"),
    Requirement("--repeat", "repeat", _benched, "is the number of benchmark rounds", "--bench"),
    Requirement("--seed", "seed", _path_traced, "seeds the paths of a path-traced picture", "--path-samples N"),
    Requirement("--ssaa", "ssaa", _rastered, "is the raster's N x N supersampling", _RASTER),
    Requirement("--ao-radius", "ao_radius", _rastered, "is the reach of the raster's ambient occlusion", _RASTER),
    Requirement("--ground", "ground", _rastered, "is the raster's shadow-catching plane", _RASTER),
    Requirement("--outline", "outline", _rastered, "draws lines over the raster's picture", _RASTER),
    Requirement("--output", "output", _not_benched, "names what is written", _WRITTEN),
    Requirement("--range", "range", _not_benched, "picks the frames written", _WRITTEN),
    Requirement("--chunk-index", "chunk_index", _not_benched, "picks the chunk of frames written", _WRITTEN),
    Requirement("--chunk-count", "chunk_count", _not_benched, "splits the frames written", _WRITTEN),
    *(Requirement(option, dest, _figure_still, "is an option of the still figure", _STILL)
      for option, dest in (("--p", "p"), ("--s", "s"), ("--h", "h"), ("--r", "r"), ("--z", "z"), ("--plane", "plane"),
                           ("--extent", "extent"), ("--no-squircle", "squircle"), ("--texture", "texture"),
                           ("--texture-kind", "texture_kind"), ("--texture-mode", "texture_mode"))),
)


def check_requirements(args: argparse.Namespace, scene: Scene | None = None, output: str | None = None) -> None:
    """Refuse the first option given on the command line whose row in :data:`REQUIREMENTS` is
    not met by these facts (rows that need a fact not given here are left for another call)."""
    typed = given(args)
    facts = Facts(args, scene, output)
    for row in REQUIREMENTS:
        if row.dest in typed and row.met(facts) is False:
            raise UsageError(f"{row.option} {row.does}, so it is read only with {row.needs}")
