"""Every parameter declared once, where its dataclass field is, and generated everywhere else.

A field of :class:`raymarch.Scene` or :class:`raymarch.Camera` is declared with :func:`declare`:
its default, what it may hold (a :class:`~raymarch.model.specs.Spec`), its help, which option
group carries it, its uniform and the transform that feeds it, whether it can be swept, how the
stored command spells it, and when it is read at all. From that one declaration come:

- the checks of the dataclass (:func:`check_declared`) and the schema of PNG metadata,
  keyframe files and the API (:func:`schema_fields`);
- each command's options (``raymarch.cli.options``) and the rule that refuses an option the
  scene does not read (:func:`read_rules`);
- the command line stored in a picture (:func:`stored_options`);
- the uniforms (:func:`declared_uniforms`) and their GLSL declarations (:func:`glsl_uniforms`);
- the animator's sweepable names (:func:`sweepable`);
- the browser page's model (:func:`page_declarations`), which its script reads instead of a
  hand-kept copy.

Adding a parameter is one declaration, its use in GLSL, its tests and its docs.
"""

from __future__ import annotations

import dataclasses
import math
import shlex
from dataclasses import dataclass
from typing import Any, Callable, Mapping, TypeVar

from .color import srgb_to_linear
from .errors import ParameterError
from .specs import Boolean, Choice, Integer, Number, Optional, SchemaError, Spec, Text, Vector

__all__ = ["Param", "declare", "declarations", "option_of", "check_declared", "schema_fields", "stored_options",
           "declared_uniforms", "glsl_uniforms", "sweepable", "read_rules", "page_declarations", "value_kind"]

#: The metadata key of a declared field.
PARAM = "raymarch.param"

#: How a declared value becomes its uniform: as it is (a float, int or bool), the index of a
#: choice, or an sRGB colour made linear (shading is done in linear light).
TRANSFORMS: Mapping[str, Callable[[Any], Any]] = {
    "float": float,
    "int": int,
    "bool": bool,
    "index": lambda value: value,  # replaced per field by the index in its choices (:func:`_uniform_value`)
    "linear": srgb_to_linear,
}

T = TypeVar("T")

#: When a value is read: any one of (field, operator, value) holds, with the operators ``!=``
#: and ``>``. Plain data, so that the page's script evaluates the same rule.
When = tuple[tuple[str, str, Any], ...]


def holds(when: When, owner: Any) -> bool:
    """Whether any condition of ``when`` holds for ``owner``."""
    return any(getattr(owner, name) != value if op == "!=" else getattr(owner, name) > value
               for name, op, value in when)


@dataclass(frozen=True)
class Param:
    """One parameter: what it is, what it may hold, and how each layer spells it.

    ``part`` is the option group that carries it (``raymarch.cli.options.SCENE_PARTS``; None: it
    has no option of its own). ``kind`` is how the command line reads and writes it (found from
    the spec when None: ``real``, ``int``, ``bool``, ``choice``, ``color``, ``vector``, ``pair``,
    ``text``). ``store``: ``changed`` (the stored command spells it when it is not the default),
    ``always``, or ``own`` (``spell``, given the owner, writes it: the sky's two colours are one
    ``--background``, and a surface parameter is written where the surface reads it).
    ``read_when`` (:data:`When`) says whether the value is read at all;
    ``does`` and ``needs`` explain the rule when an option is given where it is not.
    ``check`` (option, value) replaces the spec's check where a value needs more than its spec
    (a colour may be a numpy array); ``owner_checks`` leaves it to the owner, which checks it
    with its neighbours (a level's range depends on the surface).
    """

    help: str
    spec: Spec
    part: str | None = None
    flag: str | None = None
    metavar: str | None = None
    kind: str | None = None
    uniform: str | None = None
    transform: str = "float"
    sweep: bool = False
    store: str = "changed"
    read_when: When | None = None
    does: str = ""
    needs: str = ""
    check: Callable[[str, Any], Any] | None = None
    owner_checks: bool = False
    spell: Callable[[Any], list[str]] | None = None
    #: How the page's panel offers it: ("slider", section, low, high, step, label) for a number
    #: (a value typed elsewhere may go past the slider's ends, within the spec); None: the
    #: panel's own control, or none.
    control: tuple[Any, ...] | None = None


def declare(default: T, **param: Any) -> T:
    """A dataclass field with ``default``, declared by :class:`Param` (``param``)."""
    return dataclasses.field(default=default, metadata={PARAM: Param(**param)})  # type: ignore[no-any-return]


def declarations(cls: type) -> Mapping[str, Param]:
    """The declared fields of a dataclass, in its order."""
    return {f.name: f.metadata[PARAM] for f in dataclasses.fields(cls) if PARAM in f.metadata}


def defaults(cls: type) -> Mapping[str, Any]:
    """The declared fields' defaults."""
    return {f.name: f.default for f in dataclasses.fields(cls) if PARAM in f.metadata}


def option_of(name: str, param: Param) -> str:
    """The option that sets a field: its ``flag``, or ``--`` and the name with hyphens."""
    return param.flag or "--" + name.replace("_", "-")


def value_kind(param: Param) -> str:
    """How the command line reads and writes the value (see :class:`Param`)."""
    if param.kind is not None:
        return param.kind
    spec = param.spec.spec if isinstance(param.spec, Optional) else param.spec
    if isinstance(spec, Boolean):
        return "bool"
    if isinstance(spec, Integer):
        return "int"
    if isinstance(spec, Choice):
        return "choice"
    if isinstance(spec, Vector):
        return "color" if spec.length == 3 and isinstance(spec.item, Number) and spec.item.high == 1.0 else "vector"
    if isinstance(spec, Text):
        return "text"
    return "real"


def check_declared(owner: Any) -> None:
    """Check and normalise every declared field of a frozen dataclass instance that its owner
    does not check itself: a bad value is a ParameterError naming the option, with the value
    and what is allowed."""
    for name, param in declarations(type(owner)).items():
        if not param.owner_checks:
            object.__setattr__(owner, name, check_value(name, param, getattr(owner, name)))


def check_value(name: str, param: Param, value: Any) -> Any:
    """``value`` as the field holds it, or a ParameterError naming the option."""
    option = option_of(name, param).removeprefix("--")
    if param.check is not None:
        return param.check(option, value)
    try:
        return param.spec.check(name, value)
    except SchemaError as error:
        raise ParameterError(option, error.plain) from None


def schema_fields(cls: type) -> dict[str, Spec]:
    """What a file may hold in each declared field, in the dataclass's order."""
    return {name: param.spec for name, param in declarations(cls).items()}


def _spell(option: str, kind: str, value: Any) -> str:
    if kind == "bool":
        return option if value else "--no-" + option.removeprefix("--")
    if kind in ("color", "vector", "pair", "box"):
        return f"{option}=" + ",".join(repr(float(x)) for x in value)
    if kind == "real":
        return f"{option} {float(value)!r}"
    if kind in ("text", "texture"):
        return f"{option} {shlex.quote(str(value))}"
    return f"{option} {value}"


def stored_options(owner: Any) -> list[str]:
    """The options that set the declared fields a stored command must spell: those ``always``
    stored, and the ``changed`` ones that differ from the default and are read."""
    parts: list[str] = []
    default = defaults(type(owner))
    for name, param in declarations(type(owner)).items():
        value = getattr(owner, name)
        if param.store == "own":
            parts += param.spell(owner) if param.spell is not None else []
            continue
        if param.part is None or value is None:
            continue
        if param.store == "changed" and value == default[name]:
            continue
        if param.read_when is not None and not holds(param.read_when, owner):
            continue
        parts.append(_spell(option_of(name, param), value_kind(param), value))
    return parts


def _uniform_value(param: Param, value: Any) -> Any:
    if param.transform == "index":
        spec = param.spec.spec if isinstance(param.spec, Optional) else param.spec
        assert isinstance(spec, Choice)
        return spec.words.index(value)
    return TRANSFORMS[param.transform](value)


def declared_uniforms(owner: Any) -> dict[str, Any]:
    """The uniforms the declared fields feed, each through its transform."""
    return {param.uniform: _uniform_value(param, getattr(owner, name))
            for name, param in declarations(type(owner)).items() if param.uniform is not None}


def glsl_type(param: Param) -> str:
    """The GLSL type of a declared field's uniform."""
    if param.transform in ("int", "index"):
        return "int"
    if param.transform == "bool":
        return "bool"
    if param.transform == "linear":
        return "vec3"
    return "float"


def glsl_uniforms(*classes: type) -> str:
    """The GLSL declarations of the declared fields' uniforms."""
    return "".join(f"uniform {glsl_type(param)} {param.uniform};\n" for cls in classes
                   for param in declarations(cls).values() if param.uniform is not None)


def sweepable(cls: type) -> tuple[str, ...]:
    """The declared numbers that an animation may sweep and keyframes may key."""
    return tuple(name for name, param in declarations(cls).items() if param.sweep)


def read_rules(cls: type) -> list[tuple[str, str, When, str, str]]:
    """(option, field, read_when, does, needs) for each declared option read only sometimes."""
    return [(option_of(name, param), name, param.read_when, param.does, param.needs)
            for name, param in declarations(cls).items() if param.read_when is not None and param.part is not None]


def _spec_json(spec: Spec) -> dict[str, Any]:
    if isinstance(spec, Optional):
        return {**_spec_json(spec.spec), "optional": True}
    if isinstance(spec, Number):
        return {"type": "number", "low": _finite(spec.low), "high": _finite(spec.high), "low_open": spec.low_open,
                "high_open": spec.high_open, "infinity": spec.infinity, "range": spec.range}
    if isinstance(spec, Integer):
        return {"type": "integer", "low": spec.low, "high": spec.high}
    if isinstance(spec, Boolean):
        return {"type": "boolean"}
    if isinstance(spec, Choice):
        return {"type": "choice", "words": list(spec.words)}
    if isinstance(spec, Vector):
        return {"type": "vector", "length": spec.length, "item": _spec_json(spec.item), "nonzero": spec.nonzero}
    if isinstance(spec, Text):
        return {"type": "text", "limit": spec.limit, "path": spec.path}
    return {"type": type(spec).__name__.lower()}


def _finite(x: float) -> float | str:
    return x if math.isfinite(x) else ("inf" if x > 0 else "-inf")


def page_declarations(cls: type) -> list[dict[str, Any]]:
    """The declared fields as the browser page's script reads them (JSON): name, option, spec,
    default, uniform and transform, whether it is swept, and how it is stored."""
    items = []
    for name, param in declarations(cls).items():
        default = defaults(cls)[name]
        items.append({
            "name": name, "option": option_of(name, param), "kind": value_kind(param), "spec": _spec_json(param.spec),
            "default": list(default) if isinstance(default, tuple) else _finite(default) if isinstance(default, float)
            else default, "uniform": param.uniform, "transform": param.transform, "sweep": param.sweep,
            "store": param.store if param.part is not None else "own", "help": param.help,
            "read_when": None if param.read_when is None else [list(c) for c in param.read_when],
            "control": None if param.control is None else list(param.control),
        })
    return items
