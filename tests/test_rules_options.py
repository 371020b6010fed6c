"""Options are never silently ignored, formulas are checked as surfaces are, and valid extremes
work (issues 21 and 22).

* Each subcommand registers only the options it reads: every accepted option is read on the
  command's path, every scene option changes what the command hands its work (or the pixels,
  or the mesh), and options of other commands are refused (one line, exit 2, nothing written).
* An option that another option makes irrelevant is refused naming what it needs
  (raymarch.cli.rules.REQUIREMENTS); a setting restored from a --from-png picture is not one
  given by the user.
* A formula's level outside the values its field can take, and a period cell past the box
  limit, are refused; export-mesh never samples a field coarser than its frequencies allow.
* --bounds 1e9 draws (the framing stays within the coordinate limits), and so does a light of
  1e-200,0,0.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image
from raymarch.cli import animate as animate_cli
from raymarch.cli import bench as bench_cli
from raymarch.cli import export_html as export_html_cli
from raymarch.cli import figure as figure_cli
from raymarch.cli import view as view_cli
from raymarch.cli.cluster import chunk_from
from raymarch.cli.main import build_parser
from raymarch.cli.main import main as raymarch
from raymarch.cli.options import SCENE_PARTS, Parser, add_scene_options
from raymarch.cli.rules import REQUIREMENTS, given
from raymarch.io.metadata import read_png_metadata
from raymarch.model.camera import MAX_COORDINATE, Camera
from raymarch.model.errors import UsageError
from raymarch.model.formula import parse
from raymarch.model.framing import frame_box, frame_scene
from raymarch.model.scene import Scene

SMALL = ["--size", "16x12", "--ssaa", "1", "-q"]


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0] and "Warning" not in err[0], err
    return err[0]


def nothing_written(folder: Path, *keep: Path) -> bool:
    return sorted(p for p in folder.rglob("*") if p not in keep) == []


def commands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    return dict(next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices)


def accepted(name: str) -> set[str]:
    """The dests of everything subcommand ``name`` takes (options and positionals)."""
    return {a.dest for a in commands()[name]._actions if not isinstance(a, argparse._HelpAction)}


def part_dests(*parts: str) -> set[str]:
    parser = Parser(prog="x")
    add_scene_options(parser, parts)
    return {a.dest for a in parser._actions if not isinstance(a, argparse._HelpAction)}


@pytest.fixture(scope="module")
def pictures(tmp_path_factory) -> dict[str, Path]:
    """PNGs to start from: a plain one at c = 0.6, one with a pattern, one coloured by x."""
    folder = tmp_path_factory.mktemp("pictures")
    made = {}
    for name, options in (("plain", ["--c", "0.6", "--eye=7,6,5"]), ("patterned", ["--texture", "tiling46", "--texture-kind", "disk"]),
                          ("scalar", ["--color-by", "x", "--colormap", "magma"])):
        made[name] = folder / f"{name}.png"
        assert raymarch(["render", *SMALL, *options, "-o", str(made[name])]) == 0
    return made


# -- A: each command takes exactly the options it reads -------------------------------------------
def test_each_command_registers_the_parts_it_reads() -> None:
    every = part_dests(*SCENE_PARTS)
    assert accepted("export-mesh") & every == part_dests("shape", "from-png", "backend")
    assert accepted("export-html") & every == every - {"backend"}
    assert accepted("view") & every == every - {"backend"}
    assert accepted("render") & every == every and accepted("animate") & every == every
    with pytest.raises(ValueError):
        add_scene_options(Parser(prog="x"), ["colour"])


class FakeViewer:
    """Stands in for the window: records what ``raymarch view`` hands it."""

    calls: list[Any] = []

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        FakeViewer.calls.append((args, kwargs))
        self.renderer, self.fb_size = None, (1, 1)

    def __enter__(self) -> "FakeViewer":
        return self

    def __exit__(self, *exc: Any) -> None:
        return None

    def run(self, frames: Any = None, screenshot: Any = None) -> int:
        FakeViewer.calls.append(("run", frames, screenshot))
        return 1


def capture(monkeypatch, calls: list[Any]) -> None:
    """Replace the work of view, animate, export-html, figure, gallery and bench by recorders."""
    def recorder(result: Any):
        def record(*args: Any, **kwargs: Any) -> Any:
            calls.append((args, kwargs))
            return result
        return record

    FakeViewer.calls = calls
    monkeypatch.setattr(view_cli, "Viewer", FakeViewer)
    monkeypatch.setattr(animate_cli, "render_animation", recorder(0))
    monkeypatch.setattr(animate_cli, "run_bench", recorder(0))
    monkeypatch.setattr(animate_cli, "stitch", recorder(0))
    monkeypatch.setattr(animate_cli, "run_default_sweep", recorder(0))
    monkeypatch.setattr(export_html_cli, "render_html", recorder("<html>"))
    monkeypatch.setattr(export_html_cli, "write_html", recorder(None))
    monkeypatch.setattr(figure_cli, "write_figure", recorder(None))
    monkeypatch.setattr(figure_cli, "write_gallery", recorder(None))
    for name in ("bench_tracers", "bench_shading", "bench_nodal", "bench_sweep", "check_mesh_support", "report",
                 "report_shading"):
        monkeypatch.setattr(bench_cli, name, recorder(([], {}) if name == "bench_tracers" else ""))


def test_every_option_a_command_accepts_is_read(tmp_path: Path, monkeypatch, capsys) -> None:
    """Run each command's paths with every attribute read of its options recorded; the work that
    needs a window, minutes or ffmpeg is replaced by recorders, the rest runs small."""
    calls: list[Any] = []
    capture(monkeypatch, calls)
    seen: set[str] = set()

    def record(self: Any, name: str) -> Any:
        seen.add(name)
        return object.__getattribute__(self, name)

    frames = tmp_path / "frames"
    frames.mkdir()
    runs = {
        "render": [["render", *SMALL, "-o", str(tmp_path / "r.png")]],
        "view": [["view", "--frames", "1", "-q"]],
        "animate": [["animate", "--frames", "2", "--size", "8x6", "-q", "-o", str(tmp_path / "a.gif")],
                    ["animate", "--bench"], ["animate", "--stitch", str(frames), "-o", str(tmp_path / "s.gif")]],
        "export-html": [["export-html", "-q", "-o", str(tmp_path / "p.html")]],
        "export-mesh": [["export-mesh", "--resolution", "8", "-o", str(tmp_path / "m.stl")]],
        "figure": [["figure", "1", "-q"], ["figure", "9", "--animate", "-q"]],
        "gallery": [["gallery", str(tmp_path / "gallery")]],
        "bench": [["bench"]],
        "formula": [["formula", "cos x + cos y + cos z"]],
        "info": [["info"]],
        "sham": [["sham", "p"]],
    }
    assert set(runs) == set(commands())  # a new subcommand needs its runs here
    for name, argvs in runs.items():
        seen.clear()
        with monkeypatch.context() as patch:
            patch.setattr(argparse.Namespace, "__getattribute__", record, raising=False)
            for argv in argvs:
                assert raymarch(argv) == 0, (argv, capsys.readouterr().err)
        unread = accepted(name) - seen
        assert not unread, f"{name} accepts options it never reads: {sorted(unread)}"


#: dest: (options it needs beside it, the option given); the two command lines must differ in
#: what the command does.
CHANGES: dict[str, tuple[list[str], list[str]]] = {
    "surface": ([], ["--surface", "gyroid"]),
    "formula": ([], ["--formula", "cos x + cos y + cos 2z"]),
    "thickness": (["--surface", "schwarz"], ["--thickness", "0.3"]),
    "solid": (["--surface", "schwarz"], ["--solid", "positive"]),
    "c": (["--surface", "schwarz"], ["--c", "0.5"]),
    "s": (["--surface", "triple-cos"], ["--s", "0.9"]),
    "r": (["--surface", "triple-cos"], ["--r", "3"]),
    "h": (["--surface", "triple-cos"], ["--h", "1.5"]),
    "p": (["--surface", "lame", "--bounds", "3"], ["--p", "3"]),
    "blend": (["--surface", "minimal-p"], ["--blend", "0.5"]),
    "bounds": ([], ["--bounds", "2"]),
    "box": ([], ["--box=-1,-2,-1.5,2,1,1.5"]),
    "color_by": ([], ["--color-by", "x"]),
    "colormap": (["--color-by", "x"], ["--colormap", "magma"]),
    "color_range": (["--color-by", "x"], ["--color-range", "0,1"]),
    "fog": ([], ["--fog", "0.5"]),
    "shadows": ([], ["--no-shadows"]),
    "ao_radius": ([], ["--ao-radius", "3"]),
    "ground": ([], ["--ground"]),
    "outline": ([], ["--outline", "1"]),
    "light": ([], ["--light", "0,0,1"]),
    "color_positive": ([], ["--color-positive", "#ff0000"]),
    "color_negative": ([], ["--color-negative", "#ff0000"]),
    "background": ([], ["--background", "#00ff00"]),
    "texture": ([], ["--texture", "tiling46"]),
    "texture_kind": (["--texture", "tiling46"], ["--texture-kind", "disk"]),
    "texture_mode": (["--texture", "pinwheel"], ["--texture-mode", "kaleidoscope"]),
    "colors": (["--texture", "tiling46"], ["--colors", "3"]),
    "eye": ([], ["--eye=9,3,2"]),
    "target": ([], ["--target=0.5,0.3,0"]),
    "up": ([], ["--up=0,1,1"]),
    "fov": ([], ["--fov", "30"]),
    "far": ([], ["--far", "5"]),
    "size": ([], ["--size", "12x12"]),
    "from_png": ([], ["--from-png", "{plain}"]),
    "tracer": ([], ["--tracer", "hart"]),
    "max_steps": ([], ["--max-steps", "2"]),
    "tolerance": ([], ["--tolerance", "0.05"]),
    "refine_steps": ([], ["--refine-steps", "20"]),
    "cap_color": (["--surface", "schwarz", "--thickness", "0.3"], ["--cap-color", "#ff0000"]),
}
#: Read (the test above) but invisible in the result by design: the GL implementation picked.
SAME_RESULT = {"backend"}
TRACING = {"tracer", "max_steps", "tolerance", "refine_steps"}


def scene_dests(name: str) -> list[str]:
    return sorted((accepted(name) & part_dests(*SCENE_PARTS)) - SAME_RESULT)


def test_every_scene_option_is_in_the_table() -> None:
    for name in ("render", "view", "animate", "export-html", "export-mesh"):
        assert set(scene_dests(name)) <= set(CHANGES), name


def filled(argv: list[str], pictures: dict[str, Path]) -> list[str]:
    return [a.format(**{k: str(v) for k, v in pictures.items()}) for a in argv]


@pytest.mark.parametrize("command", ["view", "animate", "export-html"])
def test_every_scene_option_changes_what_the_command_draws(command: str, monkeypatch, capsys, pictures) -> None:
    """view, animate and export-html hand the window, the animator and the page what render
    draws (test_render_reads_every_scene_option): each option must change what they hand on."""
    calls: list[Any] = []
    capture(monkeypatch, calls)
    common = {"view": ["--frames", "1", "-q"], "animate": ["--orbit", "30", "--frames", "2", "-q"],
              "export-html": ["-q"]}[command]

    def handed(argv: list[str]) -> Any:
        calls.clear()
        assert raymarch([command, *common, *filled(argv, pictures)]) == 0, (argv, capsys.readouterr().err)
        return [call for call in calls if call[0] != "run"]

    for dest in scene_dests(command):
        base, option = CHANGES[dest]
        assert handed(base) != handed([*base, *option]), f"{command} ignores {option}"


def pixels(path: Path) -> np.ndarray:
    return np.load(path) if path.suffix == ".npy" else np.asarray(Image.open(path))


def test_render_reads_every_scene_option(tmp_path: Path, pictures, capsys) -> None:
    for dest in scene_dests("render"):
        base, option = CHANGES[dest]
        base = ["--eye=8.2,6.4,5.4", *base]  # a fixed eye: the default framing follows the size r
        aov = ["--aov", "steps"] if dest in TRACING else []  # the tracer changes the steps, barely the colours
        suffix = ".npy" if aov else ".png"
        a, b = tmp_path / f"{dest}-a{suffix}", tmp_path / f"{dest}-b{suffix}"
        assert raymarch(["render", *SMALL, *aov, *filled(base, pictures), "-o", str(a)]) == 0, capsys.readouterr().err
        assert raymarch(["render", *SMALL, *aov, *filled([*base, *option], pictures), "-o", str(b)]) == 0
        first, second = pixels(a), pixels(b)
        assert first.shape != second.shape or not np.array_equal(first, second), f"render ignores {option}"


def test_export_mesh_reads_every_option_it_takes(tmp_path: Path, pictures, capsys) -> None:
    trimesh = pytest.importorskip("trimesh")

    def vertices(argv: list[str], name: str) -> np.ndarray:
        out = tmp_path / f"{name}.stl"
        assert raymarch(["export-mesh", "--resolution", "8", *filled(argv, pictures), "-o", str(out)]) == 0, \
            capsys.readouterr().err
        return np.asarray(trimesh.load(out, force="mesh").vertices)

    for dest in scene_dests("export-mesh"):
        base, option = CHANGES[dest]
        first, second = vertices(base, f"{dest}-a"), vertices([*base, *option], f"{dest}-b")
        assert first.shape != second.shape or not np.array_equal(first, second), f"export-mesh ignores {option}"


@pytest.mark.parametrize("command, option", [
    ("export-mesh", ["--fog", "0.1"]), ("export-mesh", ["--light", "0,0,1"]), ("export-mesh", ["--eye=1,2,3"]),
    ("export-mesh", ["--size", "8x8"]), ("export-mesh", ["--texture", "tiling46"]), ("export-mesh", ["--tracer", "hart"]),
    ("export-mesh", ["--color-by", "x"]), ("export-mesh", ["--background", "#000000"]), ("export-mesh", ["--no-shadows"]),
    ("export-mesh", ["--fov", "30"]), ("export-mesh", ["--colors", "3"]), ("export-mesh", ["--max-steps", "9"]),
    ("export-html", ["--backend", "egl"]), ("view", ["--backend", "osmesa"]),
])
def test_options_a_command_does_not_read_are_refused(tmp_path: Path, monkeypatch, capsys, command, option) -> None:
    monkeypatch.chdir(tmp_path)
    out = {"export-mesh": ["-o", "m.stl"], "export-html": ["-o", "p.html"], "view": ["--screenshot", "v.png"]}[command]
    assert raymarch([command, *option, *out]) == 2
    line = one_line(capsys)
    assert "unrecognized arguments" in line and option[0].split("=")[0] in line and "--help" in line
    assert nothing_written(tmp_path)


@pytest.mark.parametrize("command, option", [("export-mesh", ["--h", "2"]), ("export-html", ["--p", "3"]),
                                             ("view", ["--blend", "0.5"]), ("animate", ["--c", "0.3"])])
def test_a_parameter_the_surface_does_not_read_is_refused_by_every_command(tmp_path: Path, monkeypatch, capsys,
                                                                           command, option) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(view_cli, "Viewer", FakeViewer)
    extra = {"export-mesh": ["-o", "m.stl"], "export-html": ["-o", "p.html"], "view": [], "animate": ["-o", "a.gif"]}
    assert raymarch([command, *option, *extra[command]]) == 2
    assert f"{option[0]}: the " in one_line(capsys) and nothing_written(tmp_path)


# -- B: options that other options make irrelevant ------------------------------------------------
@pytest.mark.parametrize("command", ["render", "view", "animate", "export-html"])
@pytest.mark.parametrize("options, option, needs", [
    (["--colors", "3"], "--colors", "--texture"),
    (["--texture-kind", "disk"], "--texture-kind", "--texture"),
    (["--texture", "none", "--texture-mode", "chiral"], "--texture-mode", "--texture"),
    (["--colormap", "magma"], "--colormap", "--color-by"),
    (["--color-range", "0,1"], "--color-range", "--color-by"),
    (["--surface", "schwarz", "--cap-color", "#ff0000"], "--cap-color", "--thickness"),
])
def test_an_option_without_what_it_needs_is_refused(tmp_path: Path, monkeypatch, capsys, command, options, option,
                                                    needs) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(view_cli, "Viewer", FakeViewer)
    extra = {"render": [*SMALL, "-o", "x.png"], "view": [], "animate": ["--surface", "schwarz", "--orbit", "30", "-o", "a.gif"],
             "export-html": ["-o", "p.html"]}[command]
    assert raymarch([command, *extra, *options]) == 2
    line = one_line(capsys)
    assert line.startswith(f"raymarch {command}: error: {option} ") and needs in line
    assert nothing_written(tmp_path)


def test_what_a_picture_restores_lets_an_option_through_and_is_not_given(tmp_path: Path, pictures, capsys) -> None:
    out = tmp_path / "again.png"
    assert raymarch(["render", "--from-png", str(pictures["patterned"]), "--texture-mode", "kaleidoscope", "-q",
                     "-o", str(out)]) == 0
    assert raymarch(["render", "--from-png", str(pictures["scalar"]), "--colormap", "gray", "-q", "-o", str(out)]) == 0
    # the picture's own texture kind and colormap, restored, are not options given: dropping what
    # they need is allowed
    assert raymarch(["render", "--from-png", str(pictures["patterned"]), "--texture", "none", "-q", "-o", str(out)]) == 0
    assert raymarch(["render", "--from-png", str(pictures["scalar"]), "--color-by", "side", "-q", "-o", str(out)]) == 0
    scene, _, _ = read_png_metadata(out)
    assert scene.color_by == "side" and capsys.readouterr().err == ""
    # restored settings (size, supersampling, tracing) are not in the given set either
    args = build_parser().parse_args(["render", "--from-png", str(pictures["plain"]), "--c", "0.1"])
    assert set(given(args)) == {"from_png", "c"}


def test_the_table_names_real_options() -> None:
    parsers = commands()
    known = {s for parser in parsers.values() for a in parser._actions for s in a.option_strings}
    for row in REQUIREMENTS:
        assert row.option in known, row.option
        owners = [p for p in parsers.values() if any(a.dest == row.dest for a in p._actions)]
        assert owners and all(any(row.option in a.option_strings for a in p._actions if a.dest == row.dest)
                              for p in owners), row


@pytest.mark.parametrize("options, option, needs", [
    (["--quality", "50"], "--quality", ".webp"),
    (["--crf", "20"], "--crf", ".mp4"),
    (["--compress-level", "6"], "--compress-level", "FOLDER"),
    (["--overwrite"], "--overwrite", "FOLDER"),
    (["--repeat", "3"], "--repeat", "--bench"),
    (["--quality", "50", "-o", "a.mp4"], "--quality", ".webp"),
    (["--crf", "20", "-o", "frames"], "--crf", ".mp4"),
    (["--bench", "-o", "a.gif"], "--output", "--bench"),
    (["--bench", "--range", "0:1"], "--range", "--bench"),
    (["--bench", "--quality", "50"], "--quality", ".webp"),
])
def test_encoder_options_need_their_output(tmp_path: Path, monkeypatch, capsys, options, option, needs) -> None:
    monkeypatch.chdir(tmp_path)
    assert raymarch(["animate", "--frames", "2", "--size", "8x6", *options]) == 2
    line = one_line(capsys)
    assert line.startswith(f"raymarch animate: error: {option} ") and needs in line
    assert nothing_written(tmp_path)


def test_encoder_options_with_their_output_work(tmp_path: Path, capsys) -> None:
    small = ["animate", "--frames", "2", "--size", "8x6", "-q"]
    assert raymarch([*small, "--quality", "50", "-o", str(tmp_path / "a.webp")]) == 0, capsys.readouterr().err
    assert raymarch([*small, "--compress-level", "6", "-o", str(tmp_path / "frames")]) == 0
    assert raymarch([*small, "--compress-level", "6", "--overwrite", "-o", str(tmp_path / "frames")]) == 0
    assert raymarch(["animate", "--stitch", str(tmp_path / "frames"), "--compress-level", "3", "-q",
                     "-o", str(tmp_path / "s.png")]) == 0


@pytest.mark.parametrize("options", [["--fog", "0.2"], ["--size", "8x8"], ["--ssaa", "2"], ["--texture", "tiling46"],
                                     ["--from-png", "x.png"], ["--backend", "egl"]])
def test_stitch_refuses_every_option_it_does_not_read(tmp_path: Path, monkeypatch, capsys, options) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "frames").mkdir()
    assert raymarch(["animate", "--stitch", "frames", "-o", "s.gif", *options]) == 2
    assert f"{options[0]} does not apply" in one_line(capsys)
    assert nothing_written(tmp_path, tmp_path / "frames")


@pytest.mark.parametrize("argv", [
    ["render", "-o", ""], ["render", "-o", " "], ["animate", "-o", ""], ["export-html", "-o", ""],
    ["export-mesh", "-o", ""], ["figure", "2", "-o", ""], ["gallery", ""], ["view", "--screenshot", ""],
    ["render", "--from-png", ""], ["animate", "--keyframes", ""], ["animate", "--stitch", "", "-o", "a.gif"],
])
def test_an_empty_name_is_not_the_default_name(tmp_path: Path, monkeypatch, capsys, argv) -> None:
    monkeypatch.chdir(tmp_path)
    assert raymarch(argv) == 2
    assert "empty name" in one_line(capsys) and nothing_written(tmp_path)


@pytest.mark.parametrize("text", ["", "# nothing\n", "[scene]\nsurface = \"schwarz\"\n", "frames = 4\n"])
def test_a_keyframe_file_that_animates_nothing_is_refused(tmp_path: Path, monkeypatch, capsys, text) -> None:
    monkeypatch.chdir(tmp_path)
    keys = tmp_path / "keys.toml"
    keys.write_text(text)
    assert raymarch(["animate", "--keyframes", str(keys), "--size", "8x6", "-o", "a.gif"]) == 2
    line = one_line(capsys)
    assert "--keyframes" in line and "no keys" in line and nothing_written(tmp_path, keys)


def test_a_keyframe_file_beside_an_orbit_is_the_scene(tmp_path: Path, capsys) -> None:
    keys = tmp_path / "keys.toml"
    keys.write_text("[scene]\nsurface = \"gyroid\"\n")
    out = tmp_path / "a.gif"
    assert raymarch(["animate", "--keyframes", str(keys), "--orbit", "30", "--frames", "2", "--size", "8x6", "-q",
                     "-o", str(out)]) == 0, capsys.readouterr().err
    assert out.exists()


def chunk_args(**values: Any) -> argparse.Namespace:
    return argparse.Namespace(**{"chunk_index": None, "chunk_count": None, "range": None, **values})


@pytest.mark.parametrize("step", ["0", "-2"])
def test_a_slurm_step_below_one_is_refused_not_read_as_one(step: str) -> None:
    env = {"SLURM_ARRAY_TASK_ID": "3", "SLURM_ARRAY_TASK_MIN": "0", "SLURM_ARRAY_TASK_COUNT": "4",
           "SLURM_ARRAY_TASK_STEP": step}
    with pytest.raises(UsageError, match=f"SLURM_ARRAY_TASK_STEP={step} .*outside 1..inf"):
        chunk_from(chunk_args(), env)
    assert chunk_from(chunk_args(), {**env, "SLURM_ARRAY_TASK_STEP": ""}).index == 3  # unset: Slurm's step 1


def test_a_slurm_step_of_zero_is_one_line(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    for name, value in (("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_COUNT", "2"), ("SLURM_ARRAY_TASK_STEP", "0")):
        monkeypatch.setenv(name, value)
    assert raymarch(["animate", "--frames", "4", "--size", "8x6", "-o", "frames"]) == 2
    assert "SLURM_ARRAY_TASK_STEP=0" in one_line(capsys) and nothing_written(tmp_path)


@pytest.mark.parametrize("output", ["a.gif", "a.png", "a.webp"])
def test_a_chunk_is_never_written_as_a_file_of_its_own(tmp_path: Path, monkeypatch, capsys, output) -> None:
    monkeypatch.chdir(tmp_path)
    assert raymarch(["animate", "--chunk-index", "1", "--chunk-count", "2", "--frames", "4", "--size", "8x6",
                     "-o", output]) == 2
    line = one_line(capsys)
    assert "chunk 1 of 2" in line and "-o FOLDER" in line and "--stitch" in line and nothing_written(tmp_path)
    for name, value in (("SLURM_ARRAY_TASK_ID", "0"), ("SLURM_ARRAY_TASK_COUNT", "2")):
        monkeypatch.setenv(name, value)
    assert raymarch(["animate", "--frames", "4", "--size", "8x6", "-o", output]) == 2
    assert "Slurm" in one_line(capsys) and nothing_written(tmp_path)


def test_a_chunk_into_a_folder_and_a_chunk_of_everything_work(tmp_path: Path, capsys) -> None:
    small = ["animate", "--frames", "2", "--size", "8x6", "-q"]
    assert raymarch([*small, "--chunk-index", "0", "--chunk-count", "2", "-o", str(tmp_path / "frames")]) == 0
    assert len(list((tmp_path / "frames").glob("*.png"))) == 1
    assert raymarch([*small, "--chunk-index", "0", "--chunk-count", "1", "-o", str(tmp_path / "a.gif")]) == 0
    assert (tmp_path / "a.gif").exists()


@pytest.mark.parametrize("options, option", [(["--panel-size", "0"], "--panel-size"), (["--panel-size", "8"], "--panel-size"),
                                             (["--ssaa", "0"], "--ssaa"), (["--h", "1,2"], "--h"),
                                             (["--texture", "pinwheel"], "--texture"), (["--no-squircle"], "--no-squircle")])
def test_figure_9_animated_refuses_what_it_would_ignore(tmp_path: Path, monkeypatch, capsys, options, option) -> None:
    monkeypatch.chdir(tmp_path)
    assert raymarch(["figure", "9", "--animate", *options]) == 2
    assert option in one_line(capsys) and nothing_written(tmp_path)


# -- C: formulas checked as surfaces are -----------------------------------------------------------
@pytest.mark.parametrize("command", ["render", "export-mesh", "export-html", "animate"])
@pytest.mark.parametrize("options, allowed", [
    (["--formula", "cos x + cos y + cos z + 5"], "[2, 8]"),
    (["--formula", "cos x + cos y + cos z", "--c", "3.5"], "[-3, 3]"),
    (["--formula", "2 sin x cos y - 0.5 cos(2z) - 1", "--c=-3.6"], "[-3.5, 1.5]"),
    (["--formula", "cos x + cos y + cos z", "--c=-1e6"], "[-3, 3]"),
])
def test_a_level_the_formula_cannot_reach_is_refused(tmp_path: Path, monkeypatch, capsys, command, options,
                                                     allowed) -> None:
    monkeypatch.chdir(tmp_path)
    out = {"render": "x.png", "export-mesh": "x.stl", "export-html": "x.html", "animate": "x.gif"}[command]
    extra = ["--orbit", "30", "--frames", "2"] if command == "animate" else []
    assert raymarch([command, *options, *extra, "-o", out]) == 2
    line = one_line(capsys)
    assert "--c: " in line and allowed in line and "empty" in line and nothing_written(tmp_path)


def test_a_sweep_of_the_level_past_the_formula_s_reach_is_refused(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    assert raymarch(["animate", "--formula", "cos x + cos y + cos z", "--param", "c", "--from", "0", "--to", "4",
                     "--frames", "3", "--size", "8x6", "-o", "a.gif"]) == 2
    assert "[-3, 3]" in one_line(capsys) and nothing_written(tmp_path)


def test_levels_the_formula_reaches_draw(tmp_path: Path, capsys) -> None:
    for options in (["--formula", "cos x + cos y + cos z + 5", "--c", "5.5"], ["--formula", "cos x + cos y + cos z", "--c", "3"]):
        assert raymarch(["render", *SMALL, *options, "-o", str(tmp_path / "x.png")]) == 0, capsys.readouterr().err


@pytest.mark.parametrize("formula", ["sin x cos y + sin y cos z + sin z cos x", "(cos x + 2 sin(y - z))^3 - 0.25",
                                     "3 cos(2x/3) cos(y/5) + sin(z/2) + 0.125"])
def test_the_value_range_holds_every_value_of_the_field(formula: str) -> None:
    poly = parse(formula)
    low, high = poly.value_range()
    values = poly.value(np.random.default_rng(0).uniform(-50, 50, (20000, 3)))
    assert low <= values.min() and values.max() <= high
    assert high - low == pytest.approx(2 * sum(t.amplitude for t in poly.terms))


HUGE_CELL = "cos(x/997) + cos(y/991) + cos(z/983)"  # period cell 2 pi 997 991 983, about 6.1e9


@pytest.mark.parametrize("command, out", [("render", "x.png"), ("export-mesh", "x.stl"), ("export-html", "x.html")])
def test_a_period_cell_past_the_box_limit_is_refused(tmp_path: Path, monkeypatch, capsys, command, out) -> None:
    monkeypatch.chdir(tmp_path)
    assert raymarch([command, "--formula", HUGE_CELL, "-o", out]) == 2
    line = one_line(capsys)
    assert "--formula" in line and "6.10242e+09" in line and "--bounds B" in line and nothing_written(tmp_path)


def test_a_huge_period_formula_in_a_box_of_its_own_draws(tmp_path: Path, capsys) -> None:
    out = tmp_path / "x.png"
    assert raymarch(["render", *SMALL, "--formula", HUGE_CELL, "--c", "2.99999", "--bounds", "5", "-o", str(out)]) == 0
    assert raymarch(["render", *SMALL, "--formula", HUGE_CELL, "--bounds", "none", "-o", str(out)]) == 0
    assert Scene(surface="formula", formula="cos(x/997) + cos(y) + cos(z)").period() < 2e9 * 2  # 2 pi 997: fine


@pytest.mark.parametrize("options, option, allowed", [
    (["--surface", "gyroid", "--bounds", "1e9"], "--bounds", "at most"),
    (["--formula", HUGE_CELL, "--bounds", "1e9"], "--bounds", "at most"),
    (["--surface", "minimal-d", "--resolution", "8"], "--resolution", "16..512"),
    (["--surface", "gyroid", "--bounds", "100", "--resolution", "8"], "--resolution", "65..512"),
])
def test_export_mesh_never_samples_a_field_coarser_than_its_frequencies(tmp_path: Path, monkeypatch, capsys, options,
                                                                         option, allowed) -> None:
    monkeypatch.chdir(tmp_path)
    assert raymarch(["export-mesh", *options, "-o", "m.stl"]) == 2
    line = one_line(capsys)
    assert line.startswith(f"raymarch export-mesh: error: {option}: ") and allowed in line and nothing_written(tmp_path)


# -- D: valid extremes ---------------------------------------------------------------------------
def test_the_largest_box_is_drawn_with_the_eye_within_the_limits(tmp_path: Path, capsys) -> None:
    out = tmp_path / "x.png"
    assert raymarch(["render", *SMALL, "--surface", "gyroid", "--bounds", "1e9", "-o", str(out)]) == 0, \
        capsys.readouterr().err
    _, camera, _ = read_png_metadata(out)
    assert max(abs(x) for x in camera.eye) <= MAX_COORDINATE


@pytest.mark.parametrize("scene", [Scene(bounds=1e9), Scene(surface="gyroid", bounds=1e9),
                                   Scene(surface="formula", formula=HUGE_CELL, bounds=None)])
def test_framing_stays_within_the_coordinate_limits(scene: Scene) -> None:
    for camera in (Camera(), Camera(eye=(1.0, 0.0, 0.0)), Camera(eye=(3.0, -2.0, 1.0), up=(0.0, 1.0, 1.0))):
        framed = frame_scene(scene, camera, 4 / 3)
        assert max(abs(x) for x in framed.eye) <= MAX_COORDINATE
        assert np.allclose(framed.basis()[0], camera.basis()[0])  # the same view direction
    assert max(abs(x) for x in frame_box(1e9, (1.0, 1.0, 1.0)).eye) <= MAX_COORDINATE
    assert frame_box(2.0, (1.0, 1.0, 1.0)) == frame_box(2.0, (1.0, 1.0, 1.0))  # small boxes as before


@pytest.mark.parametrize("light", ["1e-200,0,0", "1e-320,0,0", "1e300,0,0"])
def test_a_tiny_or_huge_light_is_a_direction(tmp_path: Path, capsys, light: str) -> None:
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    assert raymarch(["render", *SMALL, f"--light={light}", "-o", str(a)]) == 0, capsys.readouterr().err
    assert raymarch(["render", *SMALL, "--light=1,0,0", "-o", str(b)]) == 0
    assert np.array_equal(pixels(a), pixels(b))
    assert Scene(light=(1e-200, 0.0, 0.0)).light == (1.0, 0.0, 0.0)


def test_an_orbit_around_the_largest_box_stays_within_the_limits(tmp_path: Path, capsys) -> None:
    out = tmp_path / "a.gif"
    assert raymarch(["animate", "--surface", "gyroid", "--bounds", "1e9", "--orbit", "360", "--frames", "6",
                     "--size", "8x6", "-q", "-o", str(out)]) == 0, capsys.readouterr().err
    assert out.exists()


@pytest.mark.parametrize("surface, low, high", [("iwp", "-4.5", "2.5"), ("neovius", "-12", "12")])
def test_a_level_sweep_takes_the_surface_s_own_levels(tmp_path: Path, capsys, surface, low, high) -> None:
    out = tmp_path / "a.gif"
    assert raymarch(["animate", "--surface", surface, "--param", "c", "--from", low, "--to", high, "--frames", "2",
                     "--size", "8x6", "-q", "-o", str(out)]) == 0, capsys.readouterr().err
