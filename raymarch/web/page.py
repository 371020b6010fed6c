"""The explorer page: one self-contained HTML file that draws raymarch's shaders with WebGL2.

Everything the page needs is inside it: the GLSL of ``shaders/`` in the ``es`` dialect
(:func:`raymarch.gl.shaders.load_source`), the script (``explorer.js`` beside this module, as a
``data:`` URL), the pattern images (PNG ``data:`` URLs) and the tables of :mod:`raymarch.model`
that the panel and the uniforms read. The same :func:`page_config` feeds the notebook widget
(:mod:`raymarch.web.widget`).

The uniforms are those of :func:`raymarch.gl.uniforms.frame_uniforms`: the script ports it
(``frameUniforms``), and the config carries Python's values for the first frame so the page
checks its port on start-up (``window.raymarch.selfCheck()``).
"""

from __future__ import annotations

import base64
import html
import json
import math
import re
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from ..gl.glpass import check_size
from ..gl.ids import OUTPUT_COLOR, OUTPUT_LINEAR
from ..gl.nodal import scene_prelude
from ..gl.renderer import MAX_SSAA, check_ssaa
from ..gl.shaders import load_source
from ..gl.uniforms import frame_uniforms
from ..io import textures
from ..io.files import atomic_path
from ..io.png import encode_png
from ..model.budget import MAX_SAMPLES
from ..model.camera import MAX_COORDINATE, Camera
from ..model.color import COLORMAPS
from ..model.declare import page_declarations
from ..model.errors import ParameterError
from ..model.framing import default_camera
from ..model.lighting import AO_SAMPLES_LEAST, AO_SAMPLES_MOVING, AO_SAMPLES_STILL
from ..model.minimal import MINIMAL
from ..model.nodal import COLOR_BY, CURVATURE_COLORS, NODAL_SHADER_ID
from ..model.polys import default_color_range
from ..model.scene import CELL, MAX_BOUNDS, TEXTURE_KINDS, TEXTURE_MODES, Scene
from ..model.surfaces import PARAMETERS, SOLID_SURFACES, SURFACES, TEXTURED_SURFACES, TRUE_DISTANCE_SURFACES, Parameter
from ..model.tracing import FLOOR_TRACER, TRACERS, Tracing
from ..version import __version__

__all__ = ["asset", "explorer_module", "stylesheet", "model_tables", "shader_sources", "pattern_data_url", "plain_uniforms",
           "page_scene", "webgl_source", "page_config", "render_html", "write_html", "DEFAULT_SIZE", "DEFAULT_SSAA",
           "MAX_PAGE_SIDE"]

DEFAULT_SIZE = (800, 600)
#: Largest canvas side: what WebGL2 implementations (SwiftShader among them) take at least.
MAX_PAGE_SIDE = 8192
#: Supersampling the page refines to when still (render's default for stills).
DEFAULT_SSAA = 3


def asset(name: str) -> str:
    """The text of one of the web assets shipped beside this module (explorer.js and its modules, explorer.css)."""
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")


#: ``import {...} from "./NAME.js";`` or ``export {...} from "./NAME.js";``: a module beside
#: explorer.js, inlined before the module that names it. Inlined, every module shares one scope,
#: so these lines go: the names they bring in are already there, those they pass on already exported.
_LINK = re.compile(r'^(?:import|export) \{[^}]*\} from "\./([A-Za-z0-9_-]+\.js)";[ \t]*\n', re.MULTILINE)
#: Any other import or re-export would load a module at run time, which the page cannot.
_LOADS = re.compile(r"^\s*(?:import\b|export\s*(?:\*|\{[^}]*\}\s*from\b))", re.MULTILINE)


def module_order(main: str = "explorer.js") -> list[str]:
    """``main`` and the modules beside it that it imports, directly or through others: each once,
    every one after those it imports. An import cycle is refused: inlined in no order would
    each module find the others' names defined."""
    order: list[str] = []

    def visit(name: str, path: tuple[str, ...]) -> None:
        if name in path:
            raise ValueError(f"web modules import each other in a cycle: {' -> '.join(path + (name,))}")
        if name in order:
            return
        for linked in _LINK.findall(asset(name)):
            visit(linked, path + (name,))
        order.append(name)

    visit(main, ())
    return order


def explorer_module() -> str:
    """The explorer's ES module: explorer.js with the modules it imports from beside it (and
    those they import) inlined before it, so that it is one module that loads nothing: the page
    inlines it, anywidget runs it as the widget's ``_esm``."""
    parts = []
    for name in module_order():
        text = _LINK.sub("", asset(name))
        if _LOADS.search(text):
            raise ValueError(f"{name} may import only {{...}} from \"./NAME.js\" beside it: the page loads no module")
        parts.append(text)
    return "\n".join(parts)


def stylesheet() -> str:
    """The explorer's CSS."""
    return asset("explorer.css")


def _slider(parameter: Parameter, default: float) -> dict[str, Any]:
    """A parameter's range for the panel: the model's interval (an infinite end cut at four
    times the default, and a level range wider than 100 cut to [-3, 3]; the box beside the
    slider takes any allowed value, and the slider's last step past an infinite end is
    infinity where that is allowed), in steps of about a thousandth of the range."""
    low, high = parameter.low, parameter.high
    if not math.isfinite(high):
        high = 4.0 * default
    if high - low > 100.0:
        low, high = -3.0, 3.0
    step = 10.0 ** math.floor(math.log10((high - low) / 1000.0))
    return {"ui_low": low + step if parameter.low_open else low, "ui_high": high, "step": step}


def _parameter(parameter: Parameter, default: float) -> dict[str, Any]:
    return {"name": parameter.name, "meaning": parameter.meaning, "low": parameter.low,
            "high": parameter.high if math.isfinite(parameter.high) else None, "low_open": parameter.low_open,
            "allow_infinity": parameter.allow_infinity, **_slider(parameter, default)}


#: Two parameter sets that tell a fixed period from one that follows s and r.
_PROBES: tuple[dict[str, Any], ...] = ({"s": 1.0, "r": math.pi}, {"s": 0.5, "r": 2.0})


def _period(name: str, formula: str | None) -> float | str | None:
    """A surface's period as the page computes it: a number (or None) that no parameter changes,
    or "ratio" for 2 r / s (the triple cos family). Anything else is refused, so that a new
    kind of period is ported to the page's script before it is drawn wrong."""
    level = SURFACES[name].level(formula)
    c = min(max(0.0, level.low), level.high)
    periods = [Scene(surface=name, formula=formula, c=c, **probe).period() for probe in _PROBES]
    if periods[0] == periods[1]:
        return periods[0]
    if all(p is not None and math.isclose(p, 2.0 * probe["r"] / probe["s"]) for p, probe in zip(periods, _PROBES)):
        return "ratio"
    raise _Unported(f"the page cannot compute the period of {name}: port Surface.period to explorer.js")


class _Unported(ParameterError):
    """A surface the page's script does not know how to draw yet (reported as ``--surface: ...``)."""

    def __init__(self, detail: str) -> None:
        super().__init__("surface", detail)


def webgl_source(source: str, structs: Iterable[str] = ()) -> str:
    """GLSL ES that WebGL also takes: WebGL forbids ``?:`` on structures, which GLSL ES 3.00
    allows, so ``return c ? A : B;`` in a function returning a struct becomes ``if (c) return
    A; return B;`` and ``S x = c ? A : B;`` becomes ``S x; if (c) x = A; else x = B;``, each on
    its one line (the ``#line`` numbers stay right). Other text is unchanged."""
    names = set(_STRUCT.findall(source)) | set(structs)
    if not names:
        return source
    lines, current = [], ""
    for line in source.split("\n"):
        header = _FUNCTION.match(line)
        if header:
            current = header.group(1)
        if "?" in line:
            line = _rewrite_ternary(line, current in names, names)
        lines.append(line)
    return "\n".join(lines)


_STRUCT = re.compile(r"\bstruct\s+([A-Za-z_]\w*)")
_FUNCTION = re.compile(r"^([A-Za-z_]\w*)\s+[A-Za-z_]\w*\s*\([^;]*$")
_RETURN = re.compile(r"^(\s*)return\s+(.*);\s*(//.*)?$")
_DECLARE = re.compile(r"^(\s*)([A-Za-z_]\w*)\s+([A-Za-z_]\w*)\s*=\s*(.*);\s*(//.*)?$")


def _split_ternary(expression: str) -> tuple[str, str, str] | None:
    """``c ? a : b`` split at its top-level ``?`` and the ``:`` that matches it, or None."""
    depth, question, pending = 0, -1, 0
    for index, char in enumerate(expression):
        if char in "([":
            depth += 1
        elif char in ")]":
            depth -= 1
        elif depth == 0 and char == "?":
            if question < 0:
                question = index
            pending += 1
        elif depth == 0 and char == ":" and question >= 0:
            pending -= 1
            if pending == 0:
                return expression[:question].strip(), expression[question + 1 : index].strip(), expression[index + 1 :].strip()
    return None


def _rewrite_ternary(line: str, returns_struct: bool, structs: set[str]) -> str:
    match = _RETURN.match(line)
    if match and returns_struct:
        parts = _split_ternary(match.group(2))
        if parts:
            rest = _rewrite_ternary(f"return {parts[2]};", True, structs).strip()
            return f"{match.group(1)}if ({parts[0]}) return {parts[1]}; {rest}"
        return line
    match = _DECLARE.match(line)
    if match and match.group(2) in structs:
        parts = _split_ternary(match.group(4))
        if parts:
            indent, kind, name = match.group(1), match.group(2), match.group(3)
            return f"{indent}{kind} {name}; if ({parts[0]}) {name} = {parts[1]}; else {name} = {parts[2]};"
    return line


def _like(name: str, scene: Scene, as_solid: bool = False, **changes: Any) -> Scene:
    """A scene of surface ``name`` with ``scene``'s formula (for the formula surface) and
    parameters, its level moved into the surface's range, as a sheet-less solid if asked."""
    level = SURFACES[name].level(scene.formula if name == "formula" else None)
    fields: dict[str, Any] = {key: getattr(scene, key) for key in PARAMETERS}
    fields.update(surface=name, formula=scene.formula if name == "formula" else None,
                  c=min(max(scene.c, level.low), level.high), solid="positive" if as_solid else None)
    fields.update(changes)
    return Scene(**fields)


def _baked(name: str, scene: Scene) -> list[str]:
    """The parameters of a surface that its generated GLSL is written with (not uniforms): the
    page draws them at the scene's values only."""
    baked = []
    for key in SURFACES[name].parameters:
        parameter = SURFACES[name].level(scene.formula if name == "formula" else None) if key == "c" else PARAMETERS[key]
        high = parameter.high if math.isfinite(parameter.high) else parameter.low + 2.0
        values: list[dict[str, Any]] = [{key: parameter.low + f * (high - parameter.low)} for f in (0.3, 0.7)]
        probes = [scene_prelude(_like(name, scene, False, **value)) for value in values]
        if probes[0] != probes[1]:
            baked.append(key)
    return baked


def _surface(name: str, scene: Scene, structs: Iterable[str]) -> dict[str, Any]:
    """What the page needs of one surface: ids, parameters and level, period, generated GLSL."""
    surface = SURFACES[name]
    formula = scene.formula if name == "formula" else None
    facts: dict[str, Any] = {"id": surface.shader_id, "parameters": list(surface.parameters), "title": surface.title,
                             "textured": name in TEXTURED_SURFACES, "solids": name in SOLID_SURFACES,
                             "curvatures": name in SOLID_SURFACES, "true_distance": name in TRUE_DISTANCE_SURFACES,
                             "formula": formula,
                             "level": _parameter(surface.level(formula), 0.0), "period": _period(name, formula),
                             "baked": _baked(name, scene), "shader": {}, "prelude": {}}
    # One program for each way the scene can be drawn: bare or as a solid, coloured by the distance
    # to the true surface or not (the page's programKind picks it).
    for kind, as_solid in (("bare", False), ("solid", True)):
        for suffix, color_by in (("", "side"), ("_true", "true-distance")):
            if suffix and name not in TRUE_DISTANCE_SURFACES:
                continue
            prelude = scene_prelude(_like(name, scene, as_solid and name in SOLID_SURFACES, color_by=color_by))
            facts["shader"][kind + suffix] = NODAL_SHADER_ID if prelude else surface.shader_id
            facts["prelude"][kind + suffix] = webgl_source(prelude, structs) if prelude else ""
    return facts


def model_tables(scene: Scene | None = None) -> dict[str, Any]:
    """What the page knows of :mod:`raymarch.model`: surfaces (the formula surface only with the
    scene's formula), parameters, tracers, pattern and colouring modes."""
    scene = Scene() if scene is None else scene
    defaults = Scene()
    structs = _STRUCT.findall(load_source("raymarch.frag", "es"))
    surfaces = {}
    for name in SURFACES:
        if name == "formula" and scene.formula is None:
            continue
        try:
            surfaces[name] = _surface(name, scene, structs)
        except _Unported:  # left out of the selector (tests/test_web.py names it)
            if name == scene.surface:
                raise
    baked = sorted({key for facts in surfaces.values() for key in facts["baked"]})
    return {
        "surfaces": surfaces,
        "fixed": {key: _plain(scene.to_dict()[key]) for key in baked},
        "parameters": {name: _parameter(p, getattr(defaults, name)) for name, p in PARAMETERS.items()},
        "tracers": {**TRACERS, "floor": FLOOR_TRACER},
        "texture_kinds": list(TEXTURE_KINDS),
        "texture_modes": list(TEXTURE_MODES),
        "color_by": list(COLOR_BY),
        "colormaps": list(COLORMAPS),
        "blend_scales": {name: [m.sham_gradient_scale, m.gradient_scale] for name, m in MINIMAL.items()},
        "curvature_colors": list(CURVATURE_COLORS),
        "outputs": {"color": OUTPUT_COLOR, "linear": OUTPUT_LINEAR},
        "max_ssaa": MAX_SSAA,
        # Directions of ambient occlusion: moving frames, a still's over all its passes, and the
        # fewest a pass of a still takes (raymarch.model.lighting.ao_samples).
        "ao_samples": {"moving": AO_SAMPLES_MOVING, "still": AO_SAMPLES_STILL, "least": AO_SAMPLES_LEAST},
        # What Python refuses, the page refuses with the same words (raymarch.model.camera, scene, budget).
        "limits": {"coordinate": MAX_COORDINATE, "coordinate_text": f"{MAX_COORDINATE:g}", "bounds": MAX_BOUNDS,
                   "bounds_text": f"{MAX_BOUNDS:g}", "samples": MAX_SAMPLES},
        "cell": CELL,
        # Every scene and camera field as declared (raymarch.model.declare): the page's checks,
        # fragment keys, uniforms, stored command and sweeps are read from these.
        "declarations": {"scene": page_declarations(Scene), "camera": page_declarations(Camera)},
    }


def resolve_source() -> str:
    """The supersampling resolve, shaders/resolve.frag in the ``es`` dialect: the page's only."""
    return load_source("resolve.frag", "es")


def shader_sources() -> dict[str, str]:
    """The WebGL2 programs' sources: raymarch.frag and fullscreen.vert exactly as
    :func:`load_source` gives them in the ``es`` dialect (the page adds the variant's defines
    as :func:`~raymarch.gl.shaders.with_defines` does), blit.frag for previews, and the resolve."""
    return {"fragment": webgl_source(load_source("raymarch.frag", "es")), "vertex": load_source("fullscreen.vert", "es"),
            "blit": load_source("blit.frag", "es"), "resolve": resolve_source()}


def pattern_data_url(image: np.ndarray) -> str:
    """A pattern image as the GPU gets it (:func:`raymarch.io.textures.for_gpu`: reduced, rows
    flipped so the first is t = 0) in a PNG ``data:`` URL; RGB when it is opaque."""
    data = textures.for_gpu(np.asarray(image, dtype=np.uint8))
    if bool(np.all(data[..., 3] == 255)):
        data = np.ascontiguousarray(data[..., :3])
    return "data:image/png;base64," + base64.b64encode(encode_png(data, {}, compress_level=9)).decode("ascii")


@lru_cache(maxsize=8)
def _builtin_url(name: str) -> str:
    return pattern_data_url(textures.builtin(name))


def _patterns(scene: Scene, names: Iterable[str] | None) -> dict[str, dict[str, Any]]:
    """The built-in patterns (all, or ``names``) and the scene's own image, by the name the scene gives it."""
    if isinstance(names, str):
        names = [names]  # one pattern, not its letters
    try:
        wanted = list(textures.BUILTIN) if names is None else list(names)
    except TypeError:
        raise ParameterError("patterns", f"{type(names).__name__} is not a list of pattern names") from None
    for name in wanted:
        if not isinstance(name, str) or name not in textures.BUILTIN:
            raise ParameterError("texture", f"unknown pattern {name!r}; built-in patterns are {', '.join(textures.BUILTIN)}")
    if scene.texture is not None and scene.texture in textures.BUILTIN and scene.texture not in wanted:
        wanted.append(scene.texture)
    out = {name: {"url": _builtin_url(name), "label": name} for name in wanted}
    if scene.texture is not None and scene.texture not in textures.BUILTIN:
        image, _ = textures.resolve(scene.texture, scene.texture_kind)
        out[scene.texture] = {"url": pattern_data_url(image), "label": Path(scene.texture).name}
    return out


def _plain(value: Any) -> Any:
    """numpy scalars, arrays and tuples as JSON's numbers and lists."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, (tuple, list, np.ndarray)):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def plain_uniforms(scene: Scene, camera: Camera, size: tuple[int, int], tracing: Tracing,
                   output: int = OUTPUT_COLOR) -> dict[str, Any]:
    """:func:`frame_uniforms` as JSON values: what the page's ``frameUniforms`` must give."""
    return _plain(frame_uniforms(scene, camera, size, tracing, output))


def tracing_dict(tracing: Tracing) -> dict[str, Any]:
    """The tracing settings as the page reads them."""
    return {"tracer": tracing.tracer, "max_steps": tracing.max_steps, "refine_steps": tracing.refine_steps,
            "tolerance": tracing.tolerance}


def page_scene(scene: Scene) -> Scene:
    """The scene as the page draws it: a colouring by a scalar gets the range the renderer would
    find (:func:`~raymarch.model.polys.default_color_range`, which the page cannot compute), so
    the page, its screenshots and ``raymarch render --from-png`` all use the same range."""
    if scene.color_by != "side" and scene.color_range is None:
        return scene.replace(color_range=default_color_range(scene))
    return scene


def view_aspect(size: Any) -> float | None:
    """Width / height of ``size``, or None when it is not two positive finite numbers (its own
    check says what is wrong)."""
    try:
        width, height = (float(size[0]), float(size[1]))
    except (TypeError, ValueError, IndexError, KeyError):
        return None
    if not (math.isfinite(width) and math.isfinite(height) and width > 0.0 and height > 0.0):
        return None
    return width / height


def checked_view(scene: Scene | None, camera: Camera | None, aspect: float | None = None) -> tuple[Scene, Camera]:
    """``scene`` and ``camera`` (the defaults for None; with ``aspect``, width / height, no camera
    is the default direction framed to what the scene draws, as ``raymarch render`` without
    ``--eye``: :func:`raymarch.model.framing.default_camera`), or a ParameterError naming the wrong one."""
    scene = Scene() if scene is None else scene
    if camera is None and aspect is not None and isinstance(scene, Scene):
        camera = default_camera(scene, aspect)
    camera = Camera() if camera is None else camera
    if not isinstance(scene, Scene):
        raise ParameterError("scene", f"{type(scene).__name__} is not a raymarch.Scene")
    if not isinstance(camera, Camera):
        raise ParameterError("camera", f"{type(camera).__name__} is not a raymarch.Camera")
    return scene, camera


def page_config(
    scene: Scene | None = None,
    camera: Camera | None = None,
    size: tuple[int, int] = DEFAULT_SIZE,
    ssaa: int = DEFAULT_SSAA,
    tracing: Tracing | None = None,
    patterns: Iterable[str] | None = None,
) -> dict[str, Any]:
    """Everything the explorer script reads: shaders, model tables, patterns, the first view
    and Python's uniforms for it."""
    width, height = check_size(size, MAX_PAGE_SIDE)
    scene, camera = checked_view(scene, camera, width / height)
    tracing = Tracing() if tracing is None else tracing
    if not isinstance(tracing, Tracing):
        raise ParameterError("tracing", f"{type(tracing).__name__} is not a raymarch.Tracing")
    scene = page_scene(scene)
    return {
        "version": __version__,
        "size": [width, height],
        "ssaa": check_ssaa(ssaa),
        "tracing": tracing_dict(tracing),
        "scene": _plain(scene.to_dict()),
        "camera": _plain(camera.to_dict()),
        "model": model_tables(scene),
        "shaders": shader_sources(),
        "patterns": _patterns(scene, patterns),
        "uniforms": plain_uniforms(scene, camera, (width, height), tracing),
        "defaults": {"scene": _plain(Scene().to_dict()), "tracing": tracing_dict(Tracing())},
    }


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="raymarch {version}">
<title>{title}</title>
<style>
html {{ height: 100%; color-scheme: light dark; }}
body {{ margin: 0; padding: 16px; box-sizing: border-box; height: 100%; background: #eef0f3; }}
@media (prefers-color-scheme: dark) {{ body {{ background: #16191f; }} }}
{css}
</style>
</head>
<body>
<div id="raymarch-root" class="raymarch-explorer" data-raymarch="drawing"></div>
<noscript>This explorer needs JavaScript and WebGL2; <code>raymarch render</code> draws the same picture.</noscript>
<script type="application/json" id="raymarch-config">{config}</script>
<script nomodule>
document.getElementById("raymarch-root").textContent = "This explorer needs a browser with JavaScript modules and WebGL2.";
</script>
<script type="module">
{module}
// ---- this page --------------------------------------------------------------------------------
createExplorer(document.getElementById("raymarch-root"), JSON.parse(document.getElementById("raymarch-config").textContent),
               {{ standalone: true }});
</script>
</body>
</html>
"""


def render_html(
    scene: Scene | None = None,
    camera: Camera | None = None,
    size: tuple[int, int] = DEFAULT_SIZE,
    ssaa: int = DEFAULT_SSAA,
    tracing: Tracing | None = None,
    patterns: Iterable[str] | None = None,
    fit: bool = False,
) -> str:
    """The explorer page for the view, as text: no external URL anywhere. With ``fit`` the canvas
    fills the window's free area and its drawing buffer follows it (``size`` is the first frame's
    only); otherwise the buffer is ``size``, shown smaller in a narrower window."""
    config = page_config(scene, camera, size, ssaa, tracing, patterns)
    config["fit"] = bool(fit)
    # Inside <script> only "</script" and "<!--" matter; JSON strings may spell every "<" as \u003c.
    text = json.dumps(config, separators=(",", ":"), allow_nan=False).replace("<", "\\u003c")
    module = explorer_module()
    if re.search(r"</script|<!--", module, re.IGNORECASE):
        raise ValueError("explorer.js may not contain '</script' or '<!--': the page inlines it")
    title = f"raymarch: {SURFACES[config['scene']['surface']].title}"
    return _PAGE.format(version=html.escape(__version__), title=html.escape(title), css=stylesheet(), config=text, module=module)


def write_html(path: Path, text: str) -> Path:
    """Write a page atomically."""
    with atomic_path(Path(path)) as temporary:
        temporary.write_text(text, encoding="utf-8")
    return Path(path)
