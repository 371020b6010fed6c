"""Options shared by the subcommands that draw, and the parsers of their values.

Every parser raises ``argparse.ArgumentTypeError`` (reported by argparse as one line) or
:class:`~raymarch.model.errors.UsageError`; :func:`raymarch.cli.main.main` turns them into one
line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import math
import re
import shlex
from pathlib import Path
from typing import Any, Callable, NoReturn, Sequence

from ..gl.context import BACKENDS
from ..io.files import InputError, file_inside
from ..io.metadata import KEY_SCENE, read_png_metadata
from ..io.textures import BUILTIN, MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE
from ..model.camera import Camera
from ..model.declare import Param, declarations, option_of, value_kind
from ..model.errors import ParameterError, UsageError
from ..model.framing import default_camera
from ..model.planes import Plane
from ..model.scene import Scene
from ..model.specs import Optional
from ..model.surfaces import PARAMETERS
from ..model.tracing import TRACERS, Tracing
from ..model.trigpoly import MAX_TERMS
from ..model.values import parse_number
from .rules import GIVEN, check_requirements, given

__all__ = ["UsageError", "Parser", "EXIT_USAGE", "EXIT_ENVIRONMENT", "parse_vector", "parse_size", "parse_real",
           "join_negative_vectors", "add_scene_options", "scene_and_camera", "tracing_from", "check_parameters_read",
           "inputs_of", "parse_name", "parse_path", "SCENE_PARTS"]

EXIT_USAGE = 2
EXIT_ENVIRONMENT = 1
VECTOR_OPTIONS = ("--eye", "--target", "--up", "--light")
#: A value that starts with a minus sign: a number, a vector or a pi form (-1e-3, -3,2,1, -pi/2).
_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|pi\b|inf\b)")


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (raised as UsageError), not a usage dump, and
    which records which options the command line gave (:func:`given`): a value a command fills
    in later (restored from a ``--from-png`` picture, a keyframe file's) is not one of them."""

    def error(self, message: str) -> NoReturn:
        """Raise the message as one line (a UsageError), with no usage dump."""
        if message.startswith("unrecognized arguments"):  # options of other commands among them
            message += " (not options of this command: its --help lists those it reads)"
        raise UsageError(" ".join(message.split())[:2000])

    def parse_known_args(self, args: Any = None, namespace: Any = None) -> Any:
        """Parse as argparse does, and keep the options given (dest to option string) in the
        namespace, where :func:`raymarch.cli.rules.given` reads them."""
        self._taken: dict[str, str] = {}
        parsed, rest = super().parse_known_args(args, namespace)
        setattr(parsed, GIVEN, {**given(parsed), **self._taken})
        return parsed, rest

    def _get_values(self, action: argparse.Action, arg_strings: Any) -> Any:
        # argparse calls this once for every option (and positional) it takes from the line
        if action.option_strings:
            name = next((s for s in action.option_strings if s.startswith("--")), action.option_strings[0])
            getattr(self, "_taken", {})[action.dest] = name
        return super()._get_values(action, arg_strings)


# -- value parsers ------------------------------------------------------------------------------
def parse_vector(text: str) -> tuple[float, float, float]:
    """``X,Y,Z`` as three finite numbers, each written as any number option is (``pi,0,-pi/2``)."""
    parts = text.split(",")
    try:
        values = tuple(parse_number(p) for p in parts)
    except ValueError:
        if any(part.strip().lower() in ("nan", "inf", "-inf", "+inf") for part in parts):
            raise argparse.ArgumentTypeError(f"{text!r} must be finite numbers") from None
        raise argparse.ArgumentTypeError(f"{text!r} is not X,Y,Z (numbers, which may use pi: 2pi,0,pi/2)") from None
    if len(values) != 3:
        raise argparse.ArgumentTypeError(f"{text!r} must have three components X,Y,Z")
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"{text!r} must be finite numbers")
    return values  # type: ignore[return-value]


def parse_size(text: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` (or one number for a square) as two whole numbers at least 1."""
    match = re.fullmatch(r"\s*(\d{1,9})\s*(?:[xX]\s*(\d{1,9}))?\s*", text)
    if not match:
        raise argparse.ArgumentTypeError(f"{text!r} is not WIDTHxHEIGHT (e.g. 800x600)")
    width = int(match.group(1))
    height = int(match.group(2) or width)
    if width < 1 or height < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: width and height must be at least 1")
    return width, height


def parse_color(text: str) -> tuple[float, float, float]:
    """``#rrggbb`` or ``R,G,B`` with each component in 0..1, as an sRGB triple."""
    value = text.strip()
    if re.fullmatch(r"#[0-9a-fA-F]{6}", value):
        return tuple(int(value[i : i + 2], 16) / 255.0 for i in (1, 3, 5))  # type: ignore[return-value]
    parts = value.split(",")
    try:
        rgb = tuple(float(x) for x in parts)
    except ValueError:
        rgb = ()
    if len(rgb) != 3 or not all(0.0 <= x <= 1.0 for x in rgb):
        raise argparse.ArgumentTypeError(f"{text!r} is not a colour: give #rrggbb or R,G,B with each in 0..1")
    return rgb  # type: ignore[return-value]


Color = tuple[float, float, float]


def parse_background(text: str) -> Color | tuple[Color, Color] | str:
    """A flat background colour; two colours, the sky's top and bottom (``#rrggbb,#rrggbb`` or
    six numbers ``R,G,B,R,G,B``); or the word ``transparent``."""
    value = text.strip()
    if value.lower() == "transparent":
        return "transparent"
    parts = value.split(",")
    if len(parts) == 2:
        return parse_color(parts[0]), parse_color(parts[1])
    if len(parts) == 6:
        return parse_color(",".join(parts[:3])), parse_color(",".join(parts[3:]))
    return parse_color(value)


def parse_box(text: str) -> tuple[float, ...]:
    """``X0,Y0,Z0,X1,Y1,Z1``: six numbers, each written as any number option is (``-pi,0,0,pi,1,2``);
    the Scene checks that they make a box."""
    try:
        values = tuple(parse_number(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not X0,Y0,Z0,X1,Y1,Z1 (six numbers, which may use pi)") from None
    if len(values) != 6:
        raise argparse.ArgumentTypeError(f"{text!r} must have six numbers X0,Y0,Z0,X1,Y1,Z1")
    return values


def parse_range_pair(text: str) -> tuple[float, float]:
    """``LOW,HIGH`` with LOW < HIGH, both finite."""
    parts = text.split(",")
    try:
        low, high = (float(x) for x in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not LOW,HIGH") from None
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise argparse.ArgumentTypeError(f"{text!r}: LOW and HIGH must be finite with LOW < HIGH")
    return low, high


def parse_real(text: str) -> float:
    """A number: decimals, ``pi`` and their products and quotients (``2pi``, ``-3pi/4``), or
    ``inf`` and ``nan`` (read, and refused by the range checks that name what is allowed)."""
    if text.strip().lower() in ("inf", "+inf", "infinity", "nan"):
        return float(text.strip().lower())  # the range check that follows names what is allowed
    try:
        return parse_number(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def parse_name(text: str) -> str:
    """A file or folder name as given: never empty (``-o ''`` is not the default name)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is an empty name; give a file or folder name")
    return text


def parse_path(text: str) -> Path:
    """A file or folder name (:func:`parse_name`) as a Path."""
    return Path(parse_name(text))


def join_negative_vectors(argv: Sequence[str]) -> list[str]:
    """Let ``--c -1e-3`` mean ``--c=-1e-3`` and ``--eye -3,2,1`` mean ``--eye=-3,2,1``: argparse
    would take a value that starts with '-' (other than a plain negative decimal) for an option."""
    joined: list[str] = []
    items = list(argv)
    i = 0
    while i < len(items):
        item = items[i]
        if (item.startswith("--") and "=" not in item and i + 1 < len(items)
                and _NEGATIVE_VALUE.match(items[i + 1])):
            joined.append(f"{item}={items[i + 1]}")
            i += 2
            continue
        joined.append(item)
        i += 1
    return joined


# -- shared options -----------------------------------------------------------------------------
#: The parts of the scene options, each what some consumer reads: the geometry (a mesh reads only
#: it), how it looks, its pattern, the camera, the picture size, a --from-png picture to start
#: from, the tracing, and the headless GL backend.
SCENE_PARTS = ("shape", "look", "pattern", "camera", "size", "from-png", "tracing", "backend")


def add_scene_options(parser: argparse.ArgumentParser, parts: Sequence[str] = SCENE_PARTS) -> None:
    """The options that describe what is drawn, of the ``parts`` (:data:`SCENE_PARTS`) that the
    command reads: a command registers only options it uses, so argparse refuses the others."""
    unknown = [part for part in parts if part not in _PARTS]
    if unknown:
        raise ValueError(f"unknown scene option parts {unknown}; known: {', '.join(SCENE_PARTS)}")
    for part in SCENE_PARTS:
        if part in parts:
            _PARTS[part](parser)


#: The option groups of the declared parts, by part.
_GROUPS = {"shape": "scene", "look": "colour and light", "pattern": "pattern (the {4,6} tiling of schwarz, triple-cos, mucube)",
           "camera": "camera"}

#: Numbers the declarations' help names, filled in where the help is printed.
_HELP_VALUES = {"max_terms": MAX_TERMS, "builtin_patterns": ", ".join(BUILTIN), "max_image_side": MAX_IMAGE_SIDE,
                "max_image_megapixels": MAX_IMAGE_PIXELS // 2**20}


def _value_options(kind: str, param: Param) -> dict[str, Any]:
    """argparse's arguments for a value of ``kind`` (:func:`raymarch.model.declare.value_kind`)."""
    if kind == "bool":
        return {"action": argparse.BooleanOptionalAction, "default": None}
    if kind == "choice":
        spec = param.spec.spec if isinstance(param.spec, Optional) else param.spec
        return {"choices": list(spec.words)}  # type: ignore[attr-defined]
    return {"type": _PARSERS[kind]} if kind in _PARSERS else {}


def _declared_options(part: str) -> Callable[[argparse.ArgumentParser], None]:
    """Register the options of the declared fields of ``part``, each as its declaration says."""
    def add(parser: argparse.ArgumentParser) -> None:
        group = parser.add_argument_group(_GROUPS[part])
        for owner in (Scene, Camera):
            for name, param in declarations(owner).items():
                if param.part == part:
                    kind = value_kind(param)
                    group.add_argument(option_of(name, param), dest=_dest(name, param), metavar=param.metavar,
                                       help=param.help.format(**_HELP_VALUES) if "{" in param.help else param.help,
                                       **_value_options(kind, param))
    return add


def _dest(name: str, param: Param) -> str:
    """The argparse dest of a declared option (``--background`` sets the sky's colours)."""
    return option_of(name, param).removeprefix("--").replace("-", "_")


def _size_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--size", type=parse_size, default=None, metavar="WxH",
                        help="picture size (default 800x600; at most the GL limit per side, 16384 on Mesa)")


def _from_png_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--from-png", type=parse_path, metavar="PNG",
                        help="start from the scene and camera stored in a raymarch PNG (its texture is used only if "
                             "--texture names it, or it lies beside the PNG under the stored relative name)")


def _tracing_options(parser: argparse.ArgumentParser) -> None:
    tracing = parser.add_argument_group("tracing")
    tracing.add_argument("--tracer", choices=list(TRACERS), default=None, help=f"step rule (default {Tracing.tracer})")
    tracing.add_argument("--max-steps", type=int, default=None,
                         help=f"cap on field evaluations per ray (default {Tracing.max_steps})")
    tracing.add_argument("--tolerance", type=parse_real, default=None,
                         help="hit tolerance relative to distance (default: a quarter of a pixel's footprint)")
    tracing.add_argument("--refine-steps", type=int, default=None, metavar="N",
                         help=f"extra bisection steps on each hit's bracket, 0..40 (default {Tracing.refine_steps})")


def _backend_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--backend", choices=list(BACKENDS), default="auto",
                        help="headless GL: egl, osmesa, or auto (EGL, then OSMesa)")


#: How the command line reads a value of each kind that argparse does not read by itself.
_PARSERS: dict[str, Callable[[str], Any]] = {"real": parse_real, "int": int, "color": parse_color, "vector": parse_vector,
                                              "pair": parse_range_pair, "background": parse_background,
                                              "box": parse_box}

_PARTS = {"shape": _declared_options("shape"), "look": _declared_options("look"), "pattern": _declared_options("pattern"),
          "camera": _declared_options("camera"), "size": _size_option, "from-png": _from_png_option,
          "tracing": _tracing_options, "backend": _backend_option}


def stored_texture(png: Path, texture: str) -> str:
    """The texture a ``--from-png`` picture names, if it may be used without ``--texture``: a
    built-in pattern, or a regular file inside the picture's own folder, named by a relative path
    that no symbolic link leads out of (:func:`~raymarch.io.files.file_inside`, the one rule for
    files a file names). Metadata never opens any other file on its own: a UsageError names the
    metadata key and says how to pass the file instead."""
    if texture in BUILTIN:
        return texture
    try:
        return str(file_inside(png.parent, texture, "--from-png"))
    except InputError as error:
        reason = error.detail
    quoted = shlex.quote(texture) if len(texture) <= 200 else shlex.quote(texture[:197] + "...")
    raise UsageError(f"--from-png: {png} was drawn with the texture {quoted} (its metadata {KEY_SCENE}, texture), "
                     f"which {reason}; raymarch opens a file a picture names only if it is a regular file inside "
                     f"the picture's own folder: pass --texture {quoted} to use it, or --texture none")


def parse_section(text: str | None) -> Plane | None:
    """``--section``'s plane (None without the option); a bad plane is a ParameterError of --section."""
    if text is None:
        return None
    try:
        return Plane.parse(text)
    except ParameterError as error:
        raise ParameterError("section", error.detail) from None


def inputs_of(args: argparse.Namespace, scene: Scene) -> list[tuple[str, Any]]:
    """The files a command reads, as (option, path) pairs for ``check_writable``: the
    ``--from-png`` picture, a ``--keyframes`` file, and the scene's texture when it is an image
    file (not a built-in pattern)."""
    inputs: list[tuple[str, Any]] = [(option, getattr(args, name)) for option, name in
                                     (("--from-png", "from_png"), ("--keyframes", "keyframes"))
                                     if getattr(args, name, None) is not None]
    if scene.texture is not None and scene.texture not in BUILTIN:
        inputs.append(("--texture", scene.texture))
    return inputs


def check_parameters_read(args: argparse.Namespace, scene: Scene) -> None:
    """Refuse a surface parameter given on the command line that the scene's surface does not
    read (``--h 2`` on the sham Schwarz surface would be dropped without a word); every command
    that draws checks it, in :func:`scene_and_camera`."""
    typed = given(args)
    for name in PARAMETERS:
        if name in typed and name not in scene.family.parameters:
            reads = ", ".join(f"--{p}" for p in scene.family.parameters) or "no parameters"
            raise UsageError(f"--{name}: the {scene.surface} surface does not read {name} (it reads {reads})")


def restore_settings(args: argparse.Namespace, stored: dict[str, Any]) -> None:
    """Take the size, supersampling and tracing a picture was made with (its ``raymarch:render``
    metadata; an animation frame keeps them under ``animation``) for every one of those options
    not given on the command line: a picture redraws exactly, and an option beside
    ``--from-png`` changes only itself."""
    frame = stored.get("animation") or {}
    tracing = frame.get("tracing") or {}
    values = {
        "size": stored.get("size") or frame.get("size"),
        "ssaa": stored.get("ssaa") or frame.get("ssaa"),
        "tracer": stored.get("tracer") or tracing.get("tracer"),
        "max_steps": stored.get("max_steps") or tracing.get("max_steps"),
        "refine_steps": stored.get("refine_steps") if "refine_steps" in stored else tracing.get("refine_steps"),
        "tolerance": stored.get("tolerance") if "tolerance" in stored else tracing.get("tolerance"),
        "section": stored.get("section"),
        "colorbar": stored.get("colorbar"),
        "path_samples": stored.get("path_samples"),  # a path-traced picture is traced again
        "seed": stored.get("seed"),
    }
    for name, value in values.items():
        if value is not None and hasattr(args, name) and getattr(args, name) is None:
            setattr(args, name, tuple(value) if name == "size" else value)
    if getattr(args, "tracer", None) == "floor":
        args.tracer = None  # the benchmark's floor shader draws no picture worth redrawing


#: Options read into more than their field: --background sets the sky's two colours and
#: transparency, --texture none clears the pattern.
_OWN_KINDS = ("background", "texture")


def scene_and_camera(args: argparse.Namespace) -> tuple[Scene, Camera]:
    """The scene and camera the options describe, on top of ``--from-png``'s when given; the
    options that the scene makes irrelevant are refused (:func:`raymarch.cli.rules.check_requirements`).
    A command reads only the options it registered (:func:`add_scene_options`)."""
    scene, camera = Scene(), Camera()
    from_png = getattr(args, "from_png", None)
    texture = getattr(args, "texture", None)
    if from_png is not None:
        try:
            scene, camera, stored = read_png_metadata(from_png)
        except (OSError, ValueError) as error:
            raise UsageError(f"--from-png: {error}") from None
        restore_settings(args, stored)
        if scene.texture is not None and not hasattr(args, "texture"):
            scene = scene.replace(texture=None)  # a command that takes no pattern (export-mesh) draws none
        elif scene.texture is not None and texture is None:
            scene = scene.replace(texture=stored_texture(from_png, scene.texture))
    scene_changes: dict[str, Any] = {name: getattr(args, name) for name, param in declarations(Scene).items()
                                     if value_kind(param) not in _OWN_KINDS and getattr(args, name, None) is not None}
    if "box" in scene_changes:
        scene_changes.setdefault("bounds", "cell")  # the box replaces a picture's cube; --bounds with it is refused
    elif "bounds" in scene_changes:
        scene_changes["box"] = None  # and a cube given replaces a picture's box
    if "formula" in scene_changes:
        scene_changes.setdefault("surface", "formula")
    elif scene_changes.get("surface", "formula") != "formula":
        scene_changes["formula"] = None  # a picture's formula does not follow it to another surface
    background = getattr(args, "background", None)
    if background == "transparent":
        scene_changes["transparent"] = True
    elif background is not None:
        top, bottom = background if len(background) == 2 else (background, background)
        scene_changes.update(sky_top=top, sky_bottom=bottom, transparent=False)
    if texture is not None:
        scene_changes["texture"] = None if texture.lower() == "none" else texture
    camera_changes: dict[str, Any] = {name: getattr(args, name) for name in declarations(Camera)
                                      if getattr(args, name, None) is not None}
    scene, camera = scene.replace(**scene_changes), camera.replace(**camera_changes)
    check_parameters_read(args, scene)
    check_requirements(args, scene)
    if hasattr(args, "eye") and from_png is None and args.eye is None and getattr(args, "target", None) is None:
        # No viewpoint given: the default direction, framed to what is drawn (the unbounded
        # lattice keeps the default camera).
        width, height = getattr(args, "size", None) or (4, 3)
        camera = kept_far(args, default_camera(scene, width / height, camera))
    return scene, camera


def kept_far(args: argparse.Namespace, camera: Camera) -> Camera:
    """``camera`` as framing left it, with the ``--far`` given kept: framing lets rays reach past
    what it shows, but never overrides a far the command line chose."""
    far = getattr(args, "far", None)
    return camera if far is None else camera.replace(far=far)


def tracing_from(args: argparse.Namespace) -> Tracing:
    """The tracing settings the options describe."""
    max_steps, refine_steps = getattr(args, "max_steps", None), getattr(args, "refine_steps", None)
    return Tracing(tracer=getattr(args, "tracer", None) or Tracing.tracer,
                   max_steps=Tracing.max_steps if max_steps is None else max_steps,
                   refine_steps=Tracing.refine_steps if refine_steps is None else refine_steps,
                   tolerance=getattr(args, "tolerance", None))


