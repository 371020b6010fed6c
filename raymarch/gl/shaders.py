"""The GLSL sources: finding them, resolving ``#include "file"``, and making a whole program.

One set of sources serves two dialects: desktop ``#version 330 core`` and WebGL2's
``#version 300 es``. No source file has a ``#version`` line; :func:`load_source` writes the
dialect's header, the shared ids of :mod:`raymarch.gl.ids` and any specialisation as
``#define`` lines, then the sources with ``#line`` markers, so a compile error names the file
and line it comes from (:func:`explain_log` turns the source numbers back into names).
"""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path
from typing import Mapping

from ..model.camera import Camera
from ..model.declare import glsl_uniforms
from ..model.scene import Scene
from .ids import glsl_ids

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$')

#: The first lines of a program in each dialect. ES needs default precisions; highp everywhere
#: keeps the tracer's float32 arithmetic the same as on the desktop.
DIALECTS: Mapping[str, str] = {
    "core": "#version 330 core",
    "es": "#version 300 es\nprecision highp float;\nprecision highp int;\nprecision highp sampler2D;",
}

#: The entry shaders (every other file is a library under lib/).
ENTRY_SHADERS = ("raymarch.frag", "section.frag", "curves.frag", "blit.frag", "overlay.frag",
                 "fullscreen.vert", "overlay.vert", "grid.frag", "pathtrace.frag")


def shader_dir() -> Path:
    """The shaders shipped inside the package, or the repository's ``shaders/`` in a checkout."""
    package = Path(__file__).resolve().parent.parent
    for candidate in (package / "shaders", package.parent / "shaders"):
        if (candidate / "raymarch.frag").is_file():
            return candidate
    raise FileNotFoundError(f"raymarch's GLSL sources are missing (looked in {package / 'shaders'})")


def expand(path: Path, root: Path, names: list[str]) -> str:
    """``path`` with its includes pasted in once each (like ``#pragma once``), ``#line`` markers
    around every pasted file; ``names`` collects the files in source-number order."""
    return _expand(path.resolve(), root.resolve(), names, ())


def _expand(path: Path, root: Path, names: list[str], stack: tuple[Path, ...]) -> str:
    if path in stack:
        raise ValueError(f"#include cycle: {' -> '.join(p.name for p in stack + (path,))}")
    name = path.relative_to(root).as_posix()
    if name in names:
        return ""
    names.append(name)
    number = len(names) - 1
    lines = [f"#line 1 {number}"]
    for index, line in enumerate(path.read_text(encoding="utf-8").split("\n"), start=1):
        match = _INCLUDE.match(line)
        if match:
            pasted = _expand((path.parent / match.group(1)).resolve(), root, names, stack + (path,))
            lines += [pasted, f"#line {index + 1} {number}"] if pasted else [""]
        elif line.lstrip().startswith("#version"):
            raise ValueError(f"{name}:{index}: shader sources carry no #version line (the loader writes it)")
        else:
            lines.append(line)
    return "\n".join(lines)


@lru_cache(maxsize=None)
def _program_text(name: str, dialect: str) -> tuple[str, tuple[str, ...]]:
    if dialect not in DIALECTS:
        raise ValueError(f"unknown GLSL dialect {dialect!r}; choose one of {', '.join(DIALECTS)}")
    root = shader_dir()
    names: list[str] = []
    body = expand(root / name, root, names)
    return f"{DIALECTS[dialect]}\n{injected()}{body}", tuple(names)


def injected() -> str:
    """What every program gets from Python before its sources: the shared ids as ``#define``
    lines, and the uniforms that declared fields feed (:func:`raymarch.model.declare.glsl_uniforms`),
    so that each is defined once."""
    ids = "\n".join(f"#define {key} {value}" for key, value in glsl_ids().items())
    return f"{ids}\n{glsl_uniforms(Scene, Camera)}"


def load_source(name: str, dialect: str = "core") -> str:
    """The whole program text of ``shaders/<name>`` in ``dialect`` ('core' or 'es')."""
    return _program_text(name, dialect)[0]


def source_names(name: str, dialect: str = "core") -> tuple[str, ...]:
    """The files pasted into ``load_source(name)``, indexed by their ``#line`` source number."""
    return _program_text(name, dialect)[1]


def with_defines(source: str, defines: Mapping[str, object], prelude: str = "") -> str:
    """``source`` with ``#define NAME VALUE`` lines placed after its header (version and
    precisions), then ``prelude`` (generated GLSL, such as a surface's functions)."""
    lines = source.split("\n")
    index = next((i for i, line in enumerate(lines) if line.strip().startswith("#version")), -1)
    while index + 1 < len(lines) and lines[index + 1].startswith("precision "):
        index += 1
    extra = [f"#define {key} {value}" for key, value in defines.items()] + ([prelude] if prelude else [])
    return "\n".join(lines[: index + 1] + extra + lines[index + 1 :])


# Mesa and glslang write "0:12(3): error", NVIDIA "0(12) : error", ANGLE "ERROR: 0:12:".
_LOCATION = re.compile(r"\b(\d+)(:|\()(\d+)(\)?)")


def explain_log(log: str, names: tuple[str, ...]) -> str:
    """A compiler log with source numbers replaced by file names: ``lib/trace.glsl:12``."""

    def name(match: re.Match[str]) -> str:
        number = int(match.group(1))
        if number >= len(names):
            return match.group(0)
        return f"{names[number]}:{match.group(3)}"

    return "\n".join(_LOCATION.sub(name, line, count=1) if re.search(r"error|warning", line, re.I) else line
                     for line in log.split("\n"))
