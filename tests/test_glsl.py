"""The GLSL sources: one set of files valid as desktop GLSL 3.30 and as WebGL2's GLSL ES 3.00,
ids injected once from Python, libraries that include what they use, and compile errors that
name the file they come from."""

from __future__ import annotations

import itertools
import os
import re
import shutil
import subprocess
from pathlib import Path

import moderngl
import pytest
from raymarch.gl.context import create_context
from raymarch.gl.ids import OUTPUT_DEPTH, OUTPUT_LINEAR, glsl_ids
from raymarch.gl.nodal import scene_prelude
from raymarch.gl.shaders import ENTRY_SHADERS, expand, explain_log, injected, load_source, shader_dir, with_defines
from raymarch.model.scene import Scene
from raymarch.model.surfaces import SURFACES
from raymarch.model.tracing import FLOOR_TRACER, TRACERS

VALIDATOR = shutil.which("glslangValidator")


def _validator() -> str:
    if VALIDATOR is None:
        if os.environ.get("CI"):
            pytest.fail("glslangValidator is missing (Debian package glslang-tools); CI must have it")
        pytest.skip("glslangValidator is not installed (apt-get install glslang-tools)")
    return VALIDATOR


def validate(source: str, stage: str, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    path = tmp_path / f"shader.{stage}"
    path.write_text(source)
    return subprocess.run([_validator(), str(path)], capture_output=True, text=True, timeout=60)


def specialisations() -> list[dict[str, int]]:
    """Every surface with every output, every tracer on two surfaces, patterns on and off."""
    variants: list[dict[str, int]] = [{}]
    for surface, output in itertools.product(SURFACES.values(), range(6)):
        variants.append({"SURFACE_FIXED": surface.shader_id, "OUTPUT_FIXED": output, "TRACER_FIXED": 4, "TEXTURE_FIXED": 1})
    for surface, tracer in itertools.product(("schwarz", "lame"), [*TRACERS.values(), FLOOR_TRACER]):
        variants.append({"SURFACE_FIXED": SURFACES[surface].shader_id, "OUTPUT_FIXED": 0, "TRACER_FIXED": tracer,
                         "TEXTURE_FIXED": 0})
    return variants


@pytest.mark.parametrize("dialect", ["core", "es"])
@pytest.mark.parametrize("name", ENTRY_SHADERS)
def test_every_entry_shader_is_valid_in_both_dialects(name: str, dialect: str, tmp_path: Path) -> None:
    stage = name.rsplit(".", 1)[1]
    result = validate(load_source(name, dialect), stage, tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr


#: The programs outside ENTRY_SHADERS, in the dialects they are drawn in: the page's supersampling
#: resolve (WebGL2) and raymarch bench's meshing route (desktop only: its "distance" output is a
#: built-in's name, which GLSL ES refuses).
OTHER_SHADERS = (("resolve.frag", "es"), ("resolve.frag", "core"), ("mesh.vert", "core"), ("mesh.frag", "core"))


@pytest.mark.parametrize(("name", "dialect"), OTHER_SHADERS)
def test_every_other_shader_is_valid(name: str, dialect: str, tmp_path: Path) -> None:
    result = validate(load_source(name, dialect), name.rsplit(".", 1)[1], tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr


def test_every_program_in_shaders_is_validated() -> None:
    programs = {path.name for path in shader_dir().iterdir() if path.suffix in (".frag", ".vert")}
    assert programs == set(ENTRY_SHADERS) | {name for name, _ in OTHER_SHADERS}


@pytest.mark.parametrize("dialect", ["core", "es"])
def test_every_specialisation_of_the_tracer_is_valid(dialect: str, tmp_path: Path) -> None:
    failures = []
    for defines in specialisations():
        result = validate(with_defines(load_source("raymarch.frag", dialect), defines), "frag", tmp_path)
        if result.returncode != 0:
            failures.append(f"{defines}: {result.stdout.strip()[:300]}")
    assert not failures, "\n".join(failures)


def path_specialisations() -> list[tuple[dict[str, int], str]]:
    """The path tracer (shaders/pathtrace.frag) for every surface id, both outputs, patterns on and
    off, every tracer on one surface, and generated nodal surfaces (one coloured by the distance
    to the true surface)."""
    variants: list[tuple[dict[str, int], str]] = [({}, "")]
    for shader_id, output, texture in itertools.product(sorted({s.shader_id for s in SURFACES.values()}),
                                                        (OUTPUT_LINEAR, OUTPUT_DEPTH), (0, 1)):
        variants.append(({"SURFACE_FIXED": shader_id, "OUTPUT_FIXED": output, "TRACER_FIXED": 4,
                          "TEXTURE_FIXED": texture}, ""))
    for tracer in TRACERS.values():
        variants.append(({"SURFACE_FIXED": 0, "OUTPUT_FIXED": OUTPUT_LINEAR, "TRACER_FIXED": tracer, "TEXTURE_FIXED": 0}, ""))
    for scene in (Scene(surface="gyroid", thickness=0.3), Scene(surface="gyroid", color_by="true-distance")):
        variants.append(({"SURFACE_FIXED": SURFACES["gyroid"].shader_id, "OUTPUT_FIXED": OUTPUT_LINEAR, "TRACER_FIXED": 4,
                          "TEXTURE_FIXED": 0}, scene_prelude(scene)))
    return variants


@pytest.mark.parametrize("dialect", ["core", "es"])
def test_every_specialisation_of_the_path_tracer_is_valid(dialect: str, tmp_path: Path) -> None:
    failures = []
    for defines, prelude in path_specialisations():
        result = validate(with_defines(load_source("pathtrace.frag", dialect), defines, prelude), "frag", tmp_path)
        if result.returncode != 0:
            failures.append(f"{defines} {bool(prelude)}: {result.stdout.strip()[:300]}")
    assert not failures, "\n".join(failures)


def test_the_dialects_differ_only_in_their_header() -> None:
    for name in ENTRY_SHADERS:
        core, es = load_source(name, "core"), load_source(name, "es")
        assert core.startswith("#version 330 core\n") and es.startswith("#version 300 es\nprecision highp float;")
        assert core.split("\n", 1)[1] == "\n".join(line for line in es.split("\n")[1:] if not line.startswith("precision "))


def test_no_source_defines_a_shared_id_and_every_id_is_injected() -> None:
    ids = glsl_ids()
    assert ids["SURFACE_SCHWARZ"] == SURFACES["schwarz"].shader_id and ids["TRACER_QUARTIC"] == TRACERS["quartic"]
    for path in shader_dir().rglob("*"):
        if path.suffix not in (".glsl", ".frag", ".vert"):
            continue
        text = path.read_text()
        assert "#version" not in text, path
        for name in ids:
            assert not re.search(rf"#define\s+{name}\b", text), f"{path.name} defines {name}"
    used = set()
    for name in ENTRY_SHADERS:
        used |= set(re.findall(r"\b(?:SURFACE|TRACER|OUTPUT|CURVES_OUTPUT|MODE|CURVE|TEXTURE)_[A-Z_]+\b", load_source(name)))
    used -= {"SURFACE_FIXED", "TRACER_FIXED", "OUTPUT_FIXED", "TEXTURE_FIXED"}
    assert used <= set(ids), used - set(ids)


def test_each_library_includes_what_it_uses(tmp_path: Path) -> None:
    """Every library compiles on its own (with a trivial main), so none leans on an earlier include."""
    library = shader_dir() / "lib"
    for path in sorted(library.glob("*.glsl")):
        names: list[str] = []
        body = expand(path, shader_dir(), names)
        header = "#version 300 es\nprecision highp float;\nprecision highp int;"
        source = f"{header}\n{injected()}{body}\nout vec4 frag;\nvoid main() {{ frag = vec4(0.0); }}\n"
        result = validate(source, "frag", tmp_path)
        assert result.returncode == 0, f"{path.name}:\n{result.stdout}"


def test_a_compile_error_names_its_file_and_line(tmp_path: Path) -> None:
    root = tmp_path / "shaders"
    (root / "lib").mkdir(parents=True)
    (root / "lib" / "good.glsl").write_text("float one() {\n    return 1.0;\n}\n")
    broken = '#include "good.glsl"\n// a comment\nfloat two() { return one() + undefined_name; }\n'
    (root / "lib" / "broken.glsl").write_text(broken)
    (root / "main.frag").write_text('#include "lib/good.glsl"\n#include "lib/broken.glsl"\nout vec4 frag;\n'
                                    "void main() { frag = vec4(two()); }\n")
    names: list[str] = []
    body = expand(root / "main.frag", root, names)
    assert names == ["main.frag", "lib/good.glsl", "lib/broken.glsl"]
    source = f"#version 330 core\n{body}"
    result = validate(source, "frag", tmp_path)
    assert result.returncode != 0
    assert "lib/broken.glsl:3" in explain_log(result.stdout, tuple(names)), result.stdout
    ctx = create_context()
    try:
        with ctx, pytest.raises(moderngl.Error) as error:
            ctx.program(vertex_shader=load_source("fullscreen.vert"), fragment_shader=source)
        assert "lib/broken.glsl:3" in explain_log(str(error.value), tuple(names)), str(error.value)
    finally:
        ctx.release()


def test_every_declared_uniform_is_declared_once_from_python() -> None:
    """The uniforms that Scene and Camera fields feed are declared by the loader from their
    declarations, in no shader file; and each is used by some program (a declaration whose
    uniform no shader reads would be a parameter that changes nothing)."""
    from raymarch import Camera, Scene
    from raymarch.model.declare import declarations

    uniforms = {p.uniform for cls in (Scene, Camera) for p in declarations(cls).values() if p.uniform}
    assert {"u_fog", "u_thickness", "u_far"} <= uniforms
    for path in shader_dir().rglob("*"):
        if path.suffix in (".glsl", ".frag", ".vert"):
            for name in uniforms:
                assert not re.search(rf"^\s*uniform\s+\w+\s+{name}\s*;", path.read_text(), re.M), f"{path.name}: {name}"
    for name in uniforms:
        assert any(re.search(rf"\b{name}\b", load_source(entry).split(injected())[-1]) for entry in ENTRY_SHADERS), name
