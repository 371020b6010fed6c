"""Figures written to files: one figure as a PNG, or a gallery of them with an index.html."""

from __future__ import annotations

import html
import time
from pathlib import Path
from typing import Sequence

from ..io.files import OutputError, atomic_path, check_writable
from ..version import __version__
from .base import FigureContext, FigureOptions, FigureResult, check_options, draw, figure_name, write
from .paper import FIGURES, get_figure


def write_figure(number: int | str, out: Path, options: FigureOptions, backend: str = "auto",
                 quiet: bool = False) -> FigureResult:
    """Draw figure ``number`` and write it to the PNG ``out``; says where unless ``quiet``."""
    spec = get_figure(number)
    check_options(spec, options)
    if out.suffix.lower() != ".png":
        raise OutputError("-o", f"{out}: a figure is written as a .png file")
    check_writable(out)
    started = time.perf_counter()
    with FigureContext(backend) as fc:
        result = draw(fc, spec, options)
        name = fc.renderer_name
    write(result, out, name)
    if not quiet:
        height, width = result.image.shape[:2]
        print(f"wrote {out.resolve()} (figure {spec.number}, {width}x{height}, "
              f"{time.perf_counter() - started:.2f} s on {name})")
    return result


def write_gallery(folder: Path, numbers: Sequence[int] | None, options: FigureOptions, backend: str = "auto",
                  quiet: bool = False) -> Path:
    """Write ``figure_N.png`` for figures ``numbers`` (all by default) and an index.html into
    ``folder`` (made if missing); returns the index's path."""
    numbers = list(numbers) if numbers else sorted(FIGURES)
    if folder.exists() and not folder.is_dir():
        raise OutputError("FOLDER", f"{folder} is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError("FOLDER", f"cannot make {folder} ({error.strerror or error})") from None
    for number in numbers:  # refuse bad options before drawing anything
        check_options(FIGURES[number], options)
    entries = []
    with FigureContext(backend) as fc:
        name = fc.renderer_name
        for number in numbers:
            result = draw(fc, FIGURES[number], options)
            path = folder / f"figure_{figure_name(number)}.png"
            write(result, path, name)
            entries.append((result, path.name))
            if not quiet:
                print(f"wrote {path.resolve()} ({result.seconds:.2f} s)")
    index = folder / "index.html"
    with atomic_path(index) as temporary:
        temporary.write_text(gallery_html(entries, name), encoding="utf-8")
    if not quiet:
        print(f"wrote {index.resolve()} ({len(entries)} figures on {name})")
    return index


def gallery_html(entries: Sequence[tuple[FigureResult, str]], renderer_name: str = "") -> str:
    """The gallery's index.html: each figure with its caption and the command that makes it."""
    items = []
    for result, filename in entries:
        height, width = result.image.shape[:2]
        items.append(
            f'<figure id="figure-{figure_name(result.number)}">\n'
            f'  <img src="{html.escape(filename)}" width="{width}" height="{height}" alt="{html.escape(result.title)}">\n'
            f'  <figcaption><strong>{html.escape(result.title)}</strong> {html.escape(result.caption)}\n'
            f'  <pre><code>{html.escape(result.command)}</code></pre>'
            f'<small>{result.seconds:.2f} s</small></figcaption>\n</figure>')
    contents = "\n".join(f'<li><a href="#figure-{figure_name(r.number)}">{html.escape(r.title)}</a></li>' for r, _ in entries)
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>raymarch: the figures of "A Sham Schwarz Surface Based on a Squircle"</title>
<style>
body {{ font-family: sans-serif; max-width: 1400px; margin: 2em auto; padding: 0 1em; color: #222; }}
figure {{ margin: 2.5em 0; }}
img {{ max-width: 100%; height: auto; border: 1px solid #ddd; }}
figcaption {{ max-width: 60em; line-height: 1.4; }}
pre {{ background: #f4f4f6; padding: 0.5em 0.8em; overflow-x: auto; }}
small {{ color: #777; }}
</style>
</head>
<body>
<h1>The figures of “A Sham Schwarz Surface Based on a Squircle”</h1>
<p>Made by raymarch {html.escape(__version__)} on {html.escape(renderer_name or "OpenGL")}: every surface is
sphere-traced from its implicit equation and every curve drawn from its equation in a fragment shader.
Each figure says the command that makes it again.</p>
<ul>
{contents}
</ul>
{chr(10).join(items)}
</body>
</html>
"""
