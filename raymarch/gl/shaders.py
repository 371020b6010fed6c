"""Finding the GLSL sources and resolving their ``#include "file"`` lines."""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.MULTILINE)


def shader_dir() -> Path:
    """The shaders shipped inside the package, or the repository's ``shaders/`` in a checkout."""
    package = Path(__file__).resolve().parent.parent
    for candidate in (package / "shaders", package.parent / "shaders"):
        if (candidate / "raymarch.frag").is_file():
            return candidate
    raise FileNotFoundError(f"raymarch's GLSL sources are missing (looked in {package / 'shaders'})")


def _expand(path: Path, stack: tuple[Path, ...], done: set[Path]) -> str:
    if path in stack:
        raise ValueError(f"#include cycle: {' -> '.join(p.name for p in stack + (path,))}")
    if path in done:
        return ""  # each library file is pasted once, like #pragma once
    done.add(path)
    text = path.read_text(encoding="utf-8")

    def include(match: re.Match[str]) -> str:
        return _expand((path.parent / match.group(1)).resolve(), stack + (path,), done)

    return _INCLUDE.sub(include, text)


@lru_cache(maxsize=None)
def load_source(name: str) -> str:
    """The text of ``shaders/<name>`` with every include expanded in place."""
    return _expand((shader_dir() / name).resolve(), (), set())


def with_defines(source: str, defines: dict[str, object]) -> str:
    """``source`` with ``#define NAME VALUE`` lines placed right after its ``#version`` line."""
    lines = source.split("\n")
    index = next((i for i, line in enumerate(lines) if line.strip().startswith("#version")), -1)
    extra = [f"#define {name} {value}" for name, value in defines.items()]
    return "\n".join(lines[: index + 1] + extra + lines[index + 1 :])
