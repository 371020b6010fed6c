"""Every field of a scene, camera and tracing has a command-line spelling: a picture with every
field away from its default is remade from its PNG and from the command it stores, pixel for
pixel, and the stored command describes the same scene, camera and tracing."""

from __future__ import annotations

import dataclasses
import shlex
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from raymarch.cli.main import main as raymarch
from raymarch.gl.renderer import render
from raymarch.io.metadata import read_png_metadata, write_picture
from raymarch.model.camera import Camera
from raymarch.model.scene import Scene
from raymarch.model.tracing import Tracing

SIZE = (48, 36)

# Scenes that between them move every field (a pattern and a solid do not go together).
PATTERNED = Scene(surface="schwarz", c=0.3, bounds=2.5, color_positive=(0.9, 0.2, 0.3), color_negative=(0.1, 0.7, 0.4),
                  sky_top=(0.05, 0.1, 0.3), sky_bottom=(0.8, 0.6, 0.4), fog=0.02, shadows=False, texture="pinwheel",
                  texture_kind="disk", texture_mode="kaleidoscope", colors=3, light=(0.3, -0.4, 0.85), ao_radius=1.25,
                  ground=True)
SOLID = Scene(surface="gyroid", c=0.2, thickness=0.35, bounds=2.0, cap_color=(0.3, 0.3, 0.9), color_by="z",
              color_range=(-1.5, 1.25), colormap="magma", transparent=True, s=0.75, r=2.5, h=0.5, p=3.0, blend=0.5,
              ao_radius=0.75, outline=2)
CARVED = Scene(surface="schwarz-d", c=-0.25, solid="negative", cap_color=(0.9, 0.9, 0.1), sky_top=(0.5, 0.5, 0.5),
               sky_bottom=(0.5, 0.5, 0.5), box=(-2.5, -1.0, -1.5, 1.0, 2.0, 2.25))
CAMERA = Camera(eye=(6.5, -5.25, 4.0), target=(0.25, 0.5, -0.125), up=(0.0, 0.1, 1.0), fov=50.0, far=60.0)
TRACING = Tracing(tracer="cubic", max_steps=300, refine_steps=5, tolerance=1e-4)
CASES = {"patterned": PATTERNED, "sheet": SOLID, "solid": CARVED}


def test_the_two_scenes_move_every_field():
    moved = {f.name for scene in CASES.values() for f in dataclasses.fields(Scene)
             if getattr(scene, f.name) != getattr(Scene(), f.name)}
    # surface and formula: a formula is its own surface (tests/test_redraw.py redraws formulas)
    assert {f.name for f in dataclasses.fields(Scene)} - moved <= {"formula"}
    assert all(getattr(CAMERA, f.name) != getattr(Camera(), f.name) for f in dataclasses.fields(Camera))
    assert all(getattr(TRACING, f.name) != getattr(Tracing(), f.name) for f in dataclasses.fields(Tracing))


def pixels(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path))


@pytest.mark.parametrize("name", list(CASES))
def test_a_picture_is_remade_from_its_png_and_its_command(name, tmp_path: Path):
    scene = CASES[name]
    picture = tmp_path / "picture.png"
    write_picture(picture, render(scene, CAMERA, SIZE, tracing=TRACING), scene, CAMERA, tracing=TRACING)
    stored = Image.open(picture).text["raymarch:command"]
    words = shlex.split(stored)
    assert words[:2] == ["raymarch", "render"]

    from_png, from_command = tmp_path / "from_png.png", tmp_path / "from_command.png"
    assert raymarch(["render", "--from-png", str(picture), "-o", str(from_png), "-q"]) == 0
    assert raymarch([*words[1:], "-o", str(from_command), "-q"]) == 0
    for again in (from_png, from_command):
        assert np.array_equal(pixels(again), pixels(picture)), f"{again.name} differs from the picture"
        scene_again, camera_again, settings = read_png_metadata(again)
        if again is from_command:  # parameters the surface does not read are not part of its command
            unread = {k: getattr(scene, k) for k in ("c", "s", "r", "h", "p", "blend") if k not in scene.family.parameters}
            scene_again = dataclasses.replace(scene_again, **unread)
        assert scene_again == scene and camera_again == CAMERA
        assert settings["refine_steps"] == TRACING.refine_steps and settings["max_steps"] == TRACING.max_steps
        assert Image.open(again).text["raymarch:command"] == stored


@pytest.mark.parametrize("text,top,bottom", [
    ("#112233,#445566", (0x11 / 255, 0x22 / 255, 0x33 / 255), (0x44 / 255, 0x55 / 255, 0x66 / 255)),
    ("0.1,0.2,0.3,0.4,0.5,0.6", (0.1, 0.2, 0.3), (0.4, 0.5, 0.6)),
    ("0.25,0.5,0.75", (0.25, 0.5, 0.75), (0.25, 0.5, 0.75)),
])
def test_the_background_takes_the_sky_s_two_colours(text, top, bottom, tmp_path: Path):
    out = tmp_path / "sky.png"
    assert raymarch(["render", "--size", "8x6", "--ssaa", "1", "-q", f"--background={text}", "-o", str(out)]) == 0
    scene = read_png_metadata(out)[0]
    assert np.allclose(scene.sky_top, top) and np.allclose(scene.sky_bottom, bottom) and not scene.transparent


@pytest.mark.parametrize("option", ["--background=#112233,#44556", "--background=1,2,3,4,5,6", "--background=0.1,0.2",
                                     "--cap-color=2,0,0", "--refine-steps=41", "--refine-steps=-1"])
def test_bad_colours_and_steps_are_refused(option, tmp_path: Path, capsys):
    out = tmp_path / "x.png"
    assert raymarch(["render", "--size", "8x6", "-q", option, "-o", str(out)]) == 2 and not out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and option.split("=")[0] in err[0], err


@pytest.mark.parametrize("tiny,unit", [("--up=0,0,1e-200", "--up=0,0,1"), ("--light=1e-200,0,0", "--light=1,0,0"),
                                       ("--up=0,1e-300,1e-300", "--up=0,1,1")])
def test_a_tiny_direction_is_a_direction(tiny, unit, tmp_path: Path):
    a, b = tmp_path / "tiny.png", tmp_path / "unit.png"
    common = ["render", "--size", "16x12", "--ssaa", "1", "-q"]
    assert raymarch([*common, tiny, "-o", str(a)]) == 0 and raymarch([*common, unit, "-o", str(b)]) == 0
    assert np.array_equal(pixels(a), pixels(b))
