"""Figures written to files: one figure as a PNG or as vector graphics (SVG, PDF), or a gallery of
them with an index.html."""

from __future__ import annotations

import html
import os
import time
from pathlib import Path
from typing import Sequence

from ..io.files import Input, OutputError, atomic_path, check_folder_output, check_writable, open_input
from ..io.png import read_text_chunks
from ..io.textures import BUILTIN
from ..model.errors import UsageError
from ..version import __version__
from .base import FigureContext, FigureOptions, FigureResult, check_options, draw, figure_name, format_number, write
from .paper import FIGURES, get_figure
from .pdf import figure_pdf
from .vector import figure_svg

#: The text chunk that marks a figure PNG as a gallery's own: ``--overwrite`` replaces only those.
GALLERY_KEY = "raymarch:gallery"
#: What marks an index.html as a gallery's own (in its head).
INDEX_MARKER = '<meta name="generator" content="raymarch gallery'
#: What marks a figure SVG as a gallery's own (an attribute of its metadata, near its start).
SVG_MARKER = 'gallery="1"'
#: The files a figure is written as: a picture, or vector graphics (the gallery's are SVG).
PICTURE, VECTOR = ".png", ".svg"


def figure_metadata(result: FigureResult) -> dict[str, str]:
    """What a figure's vector file says about it: its number, the command that makes it and raymarch's version."""
    return {"number": figure_name(result.number), "command": result.command, "version": __version__,
            "dpi": format_number(result.dpi)}


#: The vector files a figure is written as, by suffix.
VECTOR_SUFFIXES = (".svg", ".pdf")


def write_vector(result: FigureResult, path: Path, extra: dict[str, str] | None = None) -> Path:
    """Write a drawn figure as SVG (:mod:`.vector`) or, for a ``.pdf`` path, PDF (:mod:`.pdf`):
    its 2D curve panels as paths, its 3D panels as embedded pictures, its words as text, sized on
    paper by its dpi (and the ``extra`` entries in its metadata, such as the gallery's mark)."""
    if result.sheet is None:
        raise ValueError("this figure was drawn without its layout")
    metadata = {**figure_metadata(result), **(extra or {})}
    if Path(path).suffix.lower() == ".pdf":
        data = figure_pdf(result.sheet, result.dpi, result.title, result.caption, metadata)
    else:
        data = figure_svg(result.sheet, result.dpi, result.title, result.caption, metadata).encode("utf-8")
    with atomic_path(path) as temporary:
        Path(temporary).write_bytes(data)
    return Path(path)


def figure_inputs(options: FigureOptions) -> list[Input]:
    """The files drawing a figure with ``options`` reads: the image of ``--texture``, if any."""
    texture = options.texture
    if texture is None or texture.lower() == "none" or texture in BUILTIN:
        return []
    return [("--texture", texture)]


def _gallery_figure(path: Path) -> bool:
    """Whether ``path`` is a figure PNG that a gallery wrote (it carries :data:`GALLERY_KEY`)."""
    try:
        with open_input(path, "FOLDER") as handle:
            return GALLERY_KEY in read_text_chunks(handle, lambda key: key == GALLERY_KEY)
    except (OSError, ValueError, UsageError):
        return False


def _gallery_svg(path: Path) -> bool:
    """Whether ``path`` is a figure SVG that a gallery wrote (its metadata carries :data:`SVG_MARKER`)."""
    try:
        with open_input(path, "FOLDER") as handle:
            head = handle.read(4096)
    except (OSError, ValueError, UsageError):
        return False
    return b"<raymarch:figure" in head and SVG_MARKER.encode() in head


def _gallery_index(path: Path) -> bool:
    """Whether ``path`` is an index.html that a gallery wrote (its head carries :data:`INDEX_MARKER`)."""
    try:
        with open_input(path, "FOLDER") as handle:
            return INDEX_MARKER.encode() in handle.read(4096)
    except (OSError, ValueError, UsageError):
        return False


def write_figure(number: int | str, out: Path, options: FigureOptions, backend: str = "auto",
                 quiet: bool = False, vector: Path | None = None) -> FigureResult:
    """Draw figure ``number`` and write it to ``out``, a PNG or vector graphics only (``.svg``,
    ``.pdf``), and with ``vector`` its vector graphics there too; says where unless ``quiet``."""
    spec = get_figure(number)
    check_options(spec, options)
    if out.suffix.lower() not in (PICTURE, *VECTOR_SUFFIXES):
        raise OutputError("-o", f"{out}: a figure is written as a .png file (or as vector graphics, .svg or .pdf)")
    if vector is not None and vector.suffix.lower() not in VECTOR_SUFFIXES:
        raise OutputError("--vector", f"{vector}: the vector figure is written as a .svg or .pdf file")
    outputs = [("-o", out)] + ([("--vector", vector)] if vector is not None else [])
    if vector is not None and (out.suffix.lower() != PICTURE or os.path.abspath(out) == os.path.abspath(vector)):
        raise OutputError("--vector", f"{vector}: -o {out} is already the vector figure; give -o a .png file")
    for option, path in outputs:
        check_writable(path, option, inputs=figure_inputs(options))  # never over the texture it reads
    started = time.perf_counter()
    with FigureContext(backend) as fc:
        result = draw(fc, spec, options)
        name = fc.renderer_name
    for _, path in outputs:
        if path.suffix.lower() in VECTOR_SUFFIXES:
            write_vector(result, path)
        else:
            write(result, path, name)
        if not quiet:
            height, width = result.image.shape[:2]
            what = "vector" if path.suffix.lower() in VECTOR_SUFFIXES else f"{width}x{height}"
            print(f"wrote {path.resolve()} (figure {spec.number}, {what}, {result.dpi:g} dpi, "
                  f"{time.perf_counter() - started:.2f} s on {name})")
    return result


def write_gallery(folder: Path, numbers: Sequence[int] | None, options: FigureOptions, backend: str = "auto",
                  quiet: bool = False, overwrite: bool = False, svg: bool = False) -> Path:
    """Write ``figure_N.png`` for figures ``numbers`` (all by default) and an index.html into
    ``folder`` (made if missing); returns the index's path. Only those names are written, each
    through :func:`~raymarch.io.files.check_folder_output`: anything in their place is refused
    before any drawing, except, with ``overwrite``, the files an earlier gallery wrote (figure
    PNGs carrying :data:`GALLERY_KEY`, an index.html carrying :data:`INDEX_MARKER`). With ``svg``
    each figure is written as ``figure_N.svg`` too (marked by :data:`SVG_MARKER`)."""
    numbers = list(dict.fromkeys(numbers)) if numbers else sorted(FIGURES)
    for number in numbers:  # refuse bad options before drawing anything
        check_options(FIGURES[number], options)
    folder = Path(folder)
    if os.path.lexists(folder) and not folder.is_dir():
        raise OutputError("FOLDER", f"{folder} is not a folder")
    if folder.is_dir():
        inputs = figure_inputs(options)
        for number in numbers:
            check_folder_output(folder, f"figure_{figure_name(number)}.png", _gallery_figure, overwrite, inputs=inputs)
            if svg:
                check_folder_output(folder, f"figure_{figure_name(number)}.svg", _gallery_svg, overwrite, inputs=inputs)
        check_folder_output(folder, "index.html", _gallery_index, overwrite, inputs=inputs)
    else:
        parent = folder.parent if str(folder.parent) else Path(".")
        if parent.is_dir():
            check_writable(folder, "FOLDER")  # a folder it may make there
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError("FOLDER", f"cannot make {folder} ({error.strerror or error})") from None
    entries = []
    with FigureContext(backend) as fc:
        name = fc.renderer_name
        for number in numbers:
            result = draw(fc, FIGURES[number], options)
            path = folder / f"figure_{figure_name(number)}.png"
            write(result, path, name, {GALLERY_KEY: "1"})
            entries.append((result, path.name))
            if svg:
                write_vector(result, path.with_suffix(VECTOR), {"gallery": "1"})
            if not quiet:
                print(f"wrote {path.resolve()} ({result.seconds:.2f} s)" + (" and its .svg" if svg else ""))
    index = folder / "index.html"
    with atomic_path(index) as temporary:
        temporary.write_text(gallery_html(entries, name, svg), encoding="utf-8")
    if not quiet:
        print(f"wrote {index.resolve()} ({len(entries)} figures on {name})")
    return index


def gallery_html(entries: Sequence[tuple[FigureResult, str]], renderer_name: str = "", svg: bool = False) -> str:
    """The gallery's index.html: each figure with its caption and the command that makes it (and
    a link to its SVG with ``svg``), shown at its size on paper (its pixels at its dpi)."""
    items = []
    for result, filename in entries:
        height, width = (round(n * 96.0 / result.dpi) for n in result.image.shape[:2])
        vector = Path(filename).with_suffix(VECTOR).name
        link = f' <a href="{html.escape(vector)}">SVG</a>' if svg else ""
        items.append(
            f'<figure id="figure-{figure_name(result.number)}">\n'
            f'  <img src="{html.escape(filename)}" width="{width}" height="{height}" alt="{html.escape(result.title)}">\n'
            f'  <figcaption><strong>{html.escape(result.title)}</strong> {html.escape(result.caption)}\n'
            f'  <pre><code>{html.escape(result.command)}</code></pre>'
            f'<small>{result.seconds:.2f} s</small>{link}</figcaption>\n</figure>')
    contents = "\n".join(f'<li><a href="#figure-{figure_name(r.number)}">{html.escape(r.title)}</a></li>' for r, _ in entries)
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
{INDEX_MARKER} {html.escape(__version__)}">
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
