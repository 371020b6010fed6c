"""Make every picture in docs/images from the commands in docs/images.toml (``make docs-images``).

Run with the project's Python: ``python docs/make_images.py [FILE ...]`` remakes all pictures, or
only the named ones.
"""

from __future__ import annotations

import shlex
import sys
import tomllib
from pathlib import Path

import numpy as np
from PIL import Image
from raymarch.cli.main import main as raymarch
from raymarch.io.textures import builtin

DOCS = Path(__file__).resolve().parent
IMAGES = DOCS / "images"


def entries() -> list[dict[str, object]]:
    """The pictures listed in docs/images.toml."""
    with open(DOCS / "images.toml", "rb") as handle:
        return list(tomllib.load(handle)["image"])


def make(entry: dict[str, object]) -> None:
    """Write one picture of the list into docs/images."""
    out = IMAGES / str(entry["file"])
    if "pattern" in entry:
        tile = builtin(str(entry["pattern"]), int(entry.get("size", 200)))  # type: ignore[call-overload]
        Image.fromarray(np.asarray(tile)).save(out)
        return
    code = raymarch([*shlex.split(str(entry["command"])), "-o", str(out), "--quiet"])
    if code != 0:
        raise SystemExit(f"docs/images.toml: {entry['file']}: the command exited with status {code}")


def main(names: list[str]) -> int:
    """Remake the named pictures (all without names)."""
    chosen = [e for e in entries() if not names or e["file"] in names]
    for entry in chosen:
        make(entry)
        print(f"made docs/images/{entry['file']}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
