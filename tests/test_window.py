"""``raymarch view``: the window shows what ``raymarch render`` writes, and its input works.

The window tests need an X display. Without DISPLAY they start their own Xvfb (Debian package
xvfb) and stop it afterwards; where Xvfb is missing they skip, which conftest.py turns into a
failure in CI. Input is driven through the very functions the viewer hands to GLFW.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
import os
import select
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from raymarch import SURFACES, Camera, Scene, cli
from raymarch.gl.overlay import FontAtlas, layout
from raymarch.gl.sections import SectionRenderer
from raymarch.gl.uniforms import OUTPUT_COLOR, frame_uniforms
from raymarch.io.files import OutputError
from raymarch.io.metadata import read_png_metadata
from raymarch.model import navigation as nav
from raymarch.model.framing import default_camera
from raymarch.model.planes import Plane, matching_curve
from raymarch.model.scene import CELL
from raymarch.model.text import ascii_text, fit, wrap
from raymarch.window import controller as controls
from raymarch.window import scheduler
from raymarch.window import settings as stepping
from raymarch.window import viewer as window
from raymarch.window.controller import Controller
from raymarch.window.hud import window_title
from raymarch.window.viewer import SCREENSHOT_SSAA as SHOT  # screenshots are stills at 2 x 2

glfw = pytest.importorskip("glfw")

SIZE = (160, 120)
ROOT = Path(__file__).resolve().parent.parent


# -- a display ---------------------------------------------------------------------------------
def _x_connection(name: str):
    """Hold a connection to the X server ``name`` open (libX11 through ctypes), or None."""
    try:
        x11 = ctypes.CDLL(ctypes.util.find_library("X11") or "libX11.so.6")
    except OSError:
        return None
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    handle = x11.XOpenDisplay(name.encode())
    return (x11, handle) if handle else None


@pytest.fixture(scope="module")
def display():
    """The DISPLAY to open windows on: the one set, or a private Xvfb for this module.

    The private server runs with -terminate and this fixture holds a connection to it, so it
    ends with the last client even if the test process dies without its teardown."""
    previous = os.environ.get("DISPLAY")
    if previous:
        yield previous
        return
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        pytest.skip("Xvfb is not installed (Debian package xvfb) and DISPLAY is not set: no display for the window")
    read_end, write_end = os.pipe()
    server = subprocess.Popen([xvfb, "-displayfd", str(write_end), "-screen", "0", "1280x1024x24", "-nolisten", "tcp",
                               "-terminate"], pass_fds=(write_end,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write_end)
    number = b""
    deadline = time.monotonic() + 20
    while not number.endswith(b"\n") and time.monotonic() < deadline and server.poll() is None:
        ready, _, _ = select.select([read_end], [], [], 0.5)
        if ready:
            chunk = os.read(read_end, 16)
            if not chunk:
                break
            number += chunk
    os.close(read_end)
    name = f":{number.decode().strip()}"
    connection = _x_connection(name) if number.strip().isdigit() else None
    try:
        if connection is None:
            pytest.fail(f"Xvfb did not start or cannot be reached (said {number!r}, status {server.poll()})")
        os.environ["DISPLAY"] = name
        yield name
    finally:
        if previous is None:
            os.environ.pop("DISPLAY", None)
        else:
            os.environ["DISPLAY"] = previous
        if connection is not None:
            connection[0].XCloseDisplay(connection[1])
        server.terminate()
        try:
            server.wait(10)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()


@pytest.fixture
def open_viewer(display):
    """Open viewers (160x120, no vsync, hidden prints); all are released after the test."""
    made = []

    def make(scene=None, camera=None, size=SIZE, **options):
        options.setdefault("vsync", False)
        printed = options.pop("printed", [])
        viewer = window.Viewer(scene or Scene(), camera or Camera(), size, out=printed.append, **options)
        made.append(viewer)
        return viewer

    yield make
    for viewer in reversed(made):  # GLFW ends with the viewer that started it: that one last
        viewer.release()


@pytest.fixture(scope="module")
def sections(renderer):
    """SectionRenderer on the headless (EGL) renderer's context: what the window's section frames must equal."""
    with SectionRenderer(renderer.ctx) as pass_:
        yield pass_


def mean_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    assert a.shape == b.shape
    return np.abs(a.astype(np.float64) - b.astype(np.float64)).mean(axis=(0, 1))


def assert_same_picture(a: np.ndarray, b: np.ndarray) -> None:
    difference = mean_difference(a, b)
    assert np.all(difference < 1.0), f"mean absolute difference per channel {difference} (in 1/255)"


def press(viewer, key, mods=0):
    viewer.callbacks["key"](viewer.window, key, 0, glfw.PRESS, mods)
    viewer.callbacks["key"](viewer.window, key, 0, glfw.RELEASE, mods)


def drag(viewer, button, start, end, mods=0, steps=4):
    cb = viewer.callbacks
    cb["cursor_pos"](viewer.window, *start)
    cb["mouse_button"](viewer.window, button, glfw.PRESS, mods)
    for i in range(1, steps + 1):
        t = i / steps
        cb["cursor_pos"](viewer.window, start[0] + t * (end[0] - start[0]), start[1] + t * (end[1] - start[1]))
    cb["mouse_button"](viewer.window, button, glfw.RELEASE, mods)


def expected_uniform(viewer, name):
    """What the uniforms module makes of the controller's scene and camera."""
    c = viewer.controller
    return frame_uniforms(c.scene, c.camera, viewer.fb_size, viewer.renderer.tracing, OUTPUT_COLOR)[name]


def uniform(viewer, name):
    """A uniform of the program that drew the last frame (read with the window's context current)."""
    with viewer.renderer.current():
        return viewer.renderer.program[name].value


# -- the window's pictures --------------------------------------------------------------------------
@pytest.mark.parametrize("scene,camera", [
    (Scene(), Camera()),
    (Scene(surface="triple-cos", h=2.5), Camera(eye=(-6.0, 5.0, 4.0), fov=50.0)),
], ids=["default", "overshoot"])
def test_screenshot_equals_headless_render(open_viewer, renderer, tmp_path, scene, camera):
    viewer = open_viewer(scene, camera, overlay=True)  # the overlay is on: it must not be in the screenshot
    out = tmp_path / "shot.png"
    assert viewer.run(frames=2, screenshot=out) == 2
    assert viewer.renderer.tracing == renderer.tracing
    shot = np.asarray(Image.open(out))
    assert shot.shape == (SIZE[1], SIZE[0], 3)
    assert_same_picture(shot, renderer.render(scene, camera, SIZE, ssaa=SHOT))
    stored_scene, stored_camera, settings = read_png_metadata(out)
    assert stored_scene == scene and stored_camera == camera and settings["size"] == list(SIZE)


def test_cli_view_screenshot_equals_render(display, renderer, tmp_path):
    out = tmp_path / "view.png"
    options = ["--surface", "lame", "--p", "1.5", "--r", "2", "--eye", "-5,4,3", "--size", "160x120"]
    result = subprocess.run([sys.executable, "-m", "raymarch.cli", "view", *options, "--frames", "3", "--screenshot", str(out)],
                            cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert str(out.resolve()) in result.stdout and "drew 3 frames" in result.stdout
    expected = renderer.render(Scene(surface="lame", p=1.5, r=2.0), Camera(eye=(-5.0, 4.0, 3.0)), SIZE, ssaa=SHOT)
    assert_same_picture(np.asarray(Image.open(out)), expected)
    assert [p.name for p in tmp_path.iterdir()] == ["view.png"]


def test_no_display_is_one_line(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    out = tmp_path / "never.png"
    result = subprocess.run([sys.executable, "-m", "raymarch.cli", "view", "--frames", "1", "--screenshot", str(out)],
                            cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "no display" in lines[0] and "raymarch render" in lines[0] and "Traceback" not in result.stderr
    assert not out.exists()


def test_view_takes_the_scene_options_of_render():
    parser = cli.build_parser()
    commands = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction").choices

    def options(name):
        return {s for action in commands[name]._actions for s in action.option_strings}

    headless = {"-o", "--output", "--aov", "--egl-device", "--backend", "--colorbar"}  # a PNG's strip, not the window's
    assert options("render") - headless - {"--seed", "--path-samples"} <= options("view")
    assert {"--frames", "--screenshot", "--ssaa", "--no-vsync", "--preview-scale"} <= options("view")


def test_bad_view_options_are_one_line(display, tmp_path, capsys):
    assert cli.main(["view", "--frames", "0"]) == 2
    assert cli.main(["view", "--screenshot", str(tmp_path / "missing" / "x.png")]) == 2
    assert cli.main(["view", "--screenshot", str(tmp_path / "x.jpg")]) == 2
    assert cli.main(["view", "--preview-scale", "3"]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert len(errors) == 4 and all(line.startswith("raymarch view: error: ") for line in errors)
    assert "--frames" in errors[0] and "--screenshot" in errors[1] and "--screenshot" in errors[2]
    assert not list(tmp_path.iterdir())


# -- input through the callbacks GLFW calls ---------------------------------------------------------
def test_callbacks_are_the_controllers(open_viewer):
    viewer = open_viewer(overlay=False)
    c = viewer.controller
    assert viewer.callbacks["key"] == c.on_key and viewer.callbacks["cursor_pos"] == c.on_cursor_pos
    assert viewer.callbacks["mouse_button"] == c.on_mouse_button and viewer.callbacks["scroll"] == c.on_scroll


def test_mouse_moves_camera_and_uniforms(open_viewer):
    start = Camera()
    viewer = open_viewer(Scene(), start, overlay=False)
    c = viewer.controller
    program = viewer.renderer.program.glo
    viewer.step(full=True)

    drag(viewer, glfw.MOUSE_BUTTON_LEFT, (80, 60), (110, 60))  # orbit: 30 of 120 rows = pi/4
    assert np.allclose(c.camera.target, start.target) and math.isclose(c.camera.distance(), start.distance())
    assert np.allclose(c.camera.eye, nav.orbit(start, -math.pi / 4, 0.0).eye)
    turned = math.atan2(c.camera.eye[1], c.camera.eye[0]) - math.atan2(start.eye[1], start.eye[0])
    assert math.isclose(turned, -math.pi / 4, abs_tol=1e-9)  # dragging right turns the eye left
    viewer.step(full=True)
    assert np.allclose(uniform(viewer, "u_eye"), expected_uniform(viewer, "u_eye"), atol=1e-5)

    before = c.camera
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, (80, 60), (80, 30))  # up: the eye goes down over the target
    assert c.camera.eye[2] < before.eye[2] and math.isclose(c.camera.distance(), start.distance())

    before = c.camera
    drag(viewer, glfw.MOUSE_BUTTON_RIGHT, (80, 60), (100, 50))  # pan: the target follows the cursor
    _, right, up = before.basis()
    unit = nav.pixel_size(before, SIZE[1])
    shift = np.subtract(c.camera.target, before.target)
    assert np.allclose(shift, -20 * unit * right + -10 * unit * up)
    assert np.allclose(np.subtract(c.camera.eye, before.eye), shift)
    before = c.camera
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, (80, 60), (90, 60), mods=glfw.MOD_SHIFT)  # shift+left pans too
    assert np.allclose(np.subtract(c.camera.eye, before.eye), np.subtract(c.camera.target, before.target))
    assert not np.allclose(c.camera.target, before.target)

    distance = c.camera.distance()
    viewer.callbacks["scroll"](viewer.window, 0.0, 2.0)  # two notches in: the zoom glides there
    c.update(0.01)
    assert distance * controls.ZOOM_PER_NOTCH ** 2 < c.camera.distance() < distance
    c.update(5.0)
    assert math.isclose(c.camera.distance(), distance * controls.ZOOM_PER_NOTCH ** 2, rel_tol=1e-9)
    viewer.step(full=True)
    assert np.allclose(uniform(viewer, "u_eye"), expected_uniform(viewer, "u_eye"), atol=1e-5)

    press(viewer, glfw.KEY_R)
    assert c.camera == start
    assert viewer.renderer.program.glo == program  # every change was a uniform update


def test_parameter_keys_change_scene_and_uniforms(open_viewer, renderer, tmp_path):
    viewer = open_viewer(Scene(), overlay=False)
    c = viewer.controller
    programs = {}

    def frame():  # one full frame; each surface family keeps the one program it was compiled to
        viewer.step(full=True)
        with viewer.renderer.current():
            glo = viewer.renderer.program.glo
        assert programs.setdefault(c.scene.surface, glo) == glo

    assert c.parameter == "c"
    press(viewer, glfw.KEY_UP)
    press(viewer, glfw.KEY_UP)
    assert c.scene.c == pytest.approx(0.2)
    viewer.callbacks["key"](viewer.window, glfw.KEY_DOWN, 0, glfw.PRESS, glfw.MOD_SHIFT)  # fine step
    assert c.scene.c == pytest.approx(0.19)
    viewer.callbacks["key"](viewer.window, glfw.KEY_DOWN, 0, glfw.REPEAT, glfw.MOD_SHIFT)  # held: repeats
    assert c.scene.c == pytest.approx(0.18)
    frame()
    assert uniform(viewer, "u_level") == pytest.approx(0.18)
    for _ in range(40):
        press(viewer, glfw.KEY_UP)
    assert c.scene.c == 2.95  # stays in its range
    frame()

    surfaces = [name for name in SURFACES if name != "formula"]  # a formula is typed, not cycled to
    press(viewer, glfw.KEY_N)  # next surface: triple-cos, its current parameter is h
    assert c.scene.surface == surfaces[1] == "triple-cos" and c.parameter == "h"
    press(viewer, glfw.KEY_UP)
    assert c.scene.h == pytest.approx(1.1)
    press(viewer, glfw.KEY_RIGHT)  # h -> s (the surface's parameters wrap around)
    assert c.parameter == "s"
    press(viewer, glfw.KEY_3)
    assert c.parameter == "r"
    press(viewer, glfw.KEY_1)  # triple-cos does not read c: stays on r, says so
    assert c.parameter == "r" and "does not read c" in c.current_message
    out = tmp_path / "triple-cos.png"
    viewer.step(capture=out)
    assert uniform(viewer, "u_overshoot") == pytest.approx(1.1)
    assert_same_picture(np.asarray(Image.open(out)), renderer.render(c.scene, c.camera, SIZE, ssaa=SHOT))

    period = c.scene.period()
    bounds = []
    for _ in range(4):
        press(viewer, glfw.KEY_B)
        frame()
        bounds.append((c.scene.bounds, uniform(viewer, "u_bounds")))
    assert bounds[0][0] == pytest.approx(period) and bounds[0][1] == pytest.approx(period)  # 2x2x2 cells
    assert bounds[1][0] == pytest.approx(1.5 * period)                                   # 3x3x3 cells
    assert bounds[2][0] is None and bounds[2][1] < 0                                    # unbounded
    assert bounds[3][0] == CELL and bounds[3][1] == pytest.approx(period / 2)          # one cell again

    for name in surfaces[2:] + surfaces[:1]:  # round the whole list, back to the first
        press(viewer, glfw.KEY_N)
        assert c.scene.surface == name and (c.parameter is None) == (not SURFACES[name].parameters)
        press(viewer, glfw.KEY_UP)  # harmless on a surface without parameters
        frame()
    viewer.callbacks["key"](viewer.window, glfw.KEY_N, 0, glfw.PRESS, glfw.MOD_SHIFT)  # back
    assert c.scene.surface == surfaces[-1]
    viewer.callbacks["key"](viewer.window, glfw.KEY_R, 0, glfw.PRESS, glfw.MOD_SHIFT)  # reset all
    assert c.scene == Scene() and c.parameter == "c"
    frame()


def test_fly_mode_moves_with_wasd(open_viewer):
    camera = Camera(eye=(0.1, 0.05, 0.02), target=(10.0, 0.6, 0.3), fov=70.0)
    viewer = open_viewer(Scene(bounds=None), camera, overlay=False)
    c = viewer.controller
    cb = viewer.callbacks
    press(viewer, glfw.KEY_G)
    assert c.fly_mode
    forward, right, _ = camera.basis()
    cb["key"](viewer.window, glfw.KEY_W, 0, glfw.PRESS, 0)
    c.update(0.5)
    assert c.animating
    cb["key"](viewer.window, glfw.KEY_W, 0, glfw.RELEASE, 0)
    c.update(2.0)
    assert not c.animating
    moved = np.subtract(c.camera.eye, camera.eye)
    assert np.allclose(moved / np.linalg.norm(moved), forward) and np.linalg.norm(moved) > 0.5 * 0.5 * c.fly_speed
    assert np.allclose(np.subtract(c.camera.target, camera.target), moved)
    before = c.camera
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, (80, 60), (110, 60))  # fly: dragging looks around the eye
    assert c.camera.eye == before.eye and c.camera.target != before.target
    assert np.dot(c.camera.basis()[0], right) > np.dot(before.basis()[0], right)  # looked right
    viewer.step(full=True)
    assert np.allclose(uniform(viewer, "u_forward"), c.camera.basis()[0], atol=1e-6)


# -- the pure camera math -------------------------------------------------------------------------
def test_orbit_keeps_distance_and_stops_at_the_poles():
    camera = Camera()
    assert np.allclose(nav.orbit(camera, 2 * math.pi, 0).eye, camera.eye)
    high = nav.orbit(camera, 0.0, 10.0)  # far past the pole: stops just short of it
    assert math.isclose(high.distance(), camera.distance())
    polar = math.degrees(math.acos(np.dot(np.subtract(high.eye, high.target) / high.distance(), (0, 0, 1))))
    assert polar == pytest.approx(math.degrees(nav.POLE_MARGIN))
    nav.orbit(high, 0.3, 0.5).basis()  # still a valid camera


def test_zoom_pan_and_fly_are_pure():
    camera = Camera()
    assert nav.zoom(camera, 0.5).distance() == pytest.approx(camera.distance() / 2)
    assert nav.zoom(camera, 1e-9).distance() == pytest.approx(nav.MIN_DISTANCE)
    moved = nav.pan(camera, 1.0, 2.0)
    _, right, up = camera.basis()
    assert np.allclose(np.subtract(moved.target, camera.target), right + 2 * up)
    flown = nav.fly(camera, 1.0, 0.0, 0.0)
    assert np.allclose(np.subtract(flown.eye, camera.eye), camera.basis()[0])
    assert flown.basis()[0] == pytest.approx(camera.basis()[0])


def test_motion_does_not_depend_on_the_frame_rate():
    def flown(dts):
        c = Controller(Scene(bounds=None), Camera(eye=(0.1, 0.0, 0.0), target=(5.0, 0.3, 0.2)))
        c.on_key(None, glfw.KEY_G, 0, glfw.PRESS, 0)
        c.on_key(None, glfw.KEY_W, 0, glfw.PRESS, 0)
        c.on_key(None, glfw.KEY_D, 0, glfw.PRESS, 0)
        for dt in dts:
            c.update(dt)
        return np.array(c.camera.eye)

    assert np.allclose(flown([0.3]), flown([0.01] * 30), atol=1e-9)
    assert np.allclose(flown([0.3]), flown([0.05, 0.2, 0.05]), atol=1e-9)

    def zoomed(dts):
        c = Controller(Scene(), Camera())
        c.on_scroll(None, 0.0, 3.0)
        for dt in dts:
            c.update(dt)
        return c.camera.distance()

    assert zoomed([0.1]) == pytest.approx(zoomed([0.01] * 10), rel=1e-9)


def test_parameter_steps_stay_in_range():
    assert stepping.step_parameter("c", 2.9, +1) == 2.95 and stepping.step_parameter("c", 2.95, +1) == 2.95
    assert stepping.step_parameter("c", 0.37, +1) == pytest.approx(0.4)  # back on the grid
    assert stepping.step_parameter("s", 0.0, -1) == 0.0
    assert stepping.step_parameter("h", 4.0, +1) == 4.0
    assert stepping.step_parameter("r", math.pi, +1) == pytest.approx(math.pi * stepping.R_FACTOR)
    ladder, p = [], 7.5
    for _ in range(7):
        p = stepping.step_parameter("p", p, +1)
        ladder.append(p)
    assert ladder == [7.75, 8.0, 16.0, 32.0, 64.0, math.inf, math.inf]
    assert stepping.step_parameter("p", math.inf, -1) == 64.0
    assert stepping.step_parameter("p", 1.0, -1) == 1.0
    assert stepping.next_bounds(Scene(surface="lame")) is None  # a surface that does not repeat
    assert stepping.next_bounds(Scene(bounds=2.2)) == CELL        # a box from the command line


# -- the frame loop -------------------------------------------------------------------------------
def test_preview_while_moving_then_refine_to_full(open_viewer, renderer, tmp_path, monkeypatch):
    monkeypatch.setattr(scheduler, "REFINE_BUDGET_S", 0.0)  # one row per step: many strips
    viewer = open_viewer(Scene(c=0.3), preview_scale=0.5, overlay=False)
    c = viewer.controller
    assert viewer.step(dt=0.0) and viewer.stats.kind == "preview" and viewer.stats.size == (80, 60)
    press(viewer, glfw.KEY_UP)  # a change right away: the next frame is a preview again
    assert viewer.step(dt=0.0) and viewer.stats.kind == "preview"
    strips = 0
    while viewer.scheduler.full_key != viewer._key():
        assert viewer.step(dt=1.0)  # input has stopped: refine
        strips += 1
        assert strips <= SIZE[1]
    assert strips == SIZE[1] and viewer.stats.kind == "full" and viewer.stats.size == SIZE
    assert not viewer._needs_work()  # nothing left to draw: the loop waits for input
    out = tmp_path / "refined.png"
    viewer.step(capture=out)  # the refined frame, traced again as a still
    assert_same_picture(np.asarray(Image.open(out)), renderer.render(c.scene, c.camera, SIZE, ssaa=SHOT))
    assert c.scene.c == pytest.approx(0.4)


def test_p_saves_a_screenshot_and_prints_its_path(open_viewer, renderer, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    printed = []
    viewer = open_viewer(Scene(surface="triple-cos"), printed=printed)
    press(viewer, glfw.KEY_UP)  # h = 1.1
    press(viewer, glfw.KEY_P)
    assert viewer.step()
    (shot,) = tmp_path.glob("raymarch-view-*.png")
    assert printed == [f"saved {shot.resolve()} (160x120)"]
    scene, camera, _ = read_png_metadata(shot)
    assert scene.h == pytest.approx(1.1) and camera == viewer.camera
    assert_same_picture(np.asarray(Image.open(shot)), renderer.render(scene, camera, SIZE, ssaa=SHOT))


def test_overlay_draws_on_the_window_only(open_viewer, renderer, tmp_path, monkeypatch):
    viewer = open_viewer(overlay=True)
    frames = []
    real_swap = glfw.swap_buffers
    monkeypatch.setattr(glfw, "swap_buffers", lambda w: (frames.append(viewer.read_screen()), real_swap(w)))
    out = tmp_path / "shot.png"
    viewer.step(full=True, capture=out)
    expected = renderer.render(Scene(), Camera(), SIZE)
    assert_same_picture(np.asarray(Image.open(out)), renderer.render(Scene(), Camera(), SIZE, ssaa=SHOT))
    corner = (slice(0, 30), slice(0, 80))
    assert mean_difference(frames[-1][corner], expected[corner]).max() > 5  # text and panel on screen
    press(viewer, glfw.KEY_H)
    assert not viewer.controller.overlay_visible and viewer._needs_work()
    viewer.step()
    assert_same_picture(frames[-1], expected)


def test_resize_follows_the_framebuffer(open_viewer, renderer, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    viewer = open_viewer(overlay=False)
    viewer.step(full=True)
    glfw.set_window_size(viewer.window, 200, 150)
    deadline = time.monotonic() + 10
    while viewer.fb_size != (200, 150) and time.monotonic() < deadline:
        viewer.step(dt=0.0)  # the framebuffer-size callback comes from GLFW's event queue
    assert viewer.fb_size == (200, 150) and viewer.controller.view_size == (200, 150)
    press(viewer, glfw.KEY_P)  # P saves what the window shows, at the window's size
    viewer.step()
    (shot,) = tmp_path.glob("raymarch-view-*.png")
    assert_same_picture(np.asarray(Image.open(shot)), renderer.render(Scene(), Camera(), (200, 150), ssaa=SHOT))
    out = tmp_path / "as-rendered.png"  # --screenshot keeps its promise: the picture at --size
    viewer.step(capture=out)
    assert_same_picture(np.asarray(Image.open(out)), renderer.render(Scene(), Camera(), SIZE, ssaa=SHOT))


def test_close_and_escape_end_the_view(open_viewer, tmp_path):
    viewer = open_viewer(overlay=False)
    glfw.set_window_should_close(viewer.window, True)
    out = tmp_path / "last.png"
    assert viewer.run(screenshot=out) == 0 and out.exists()  # closed at once: still saves the view
    viewer = open_viewer(overlay=False)
    press(viewer, glfw.KEY_ESCAPE)
    assert viewer.run() <= 1 and viewer.closed


# -- a user at the X server -----------------------------------------------------------------------
class _XInputEvent(ctypes.Structure):  # XKeyEvent and XButtonEvent share this layout
    _fields_ = [("type", ctypes.c_int), ("serial", ctypes.c_ulong), ("send_event", ctypes.c_int),
                ("display", ctypes.c_void_p), ("window", ctypes.c_ulong), ("root", ctypes.c_ulong),
                ("subwindow", ctypes.c_ulong), ("time", ctypes.c_ulong), ("x", ctypes.c_int), ("y", ctypes.c_int),
                ("x_root", ctypes.c_int), ("y_root", ctypes.c_int), ("state", ctypes.c_uint),
                ("detail", ctypes.c_uint), ("same_screen", ctypes.c_int)]  # detail: keycode or button


class _XMotionEvent(ctypes.Structure):
    _fields_ = _XInputEvent._fields_[:13] + [("is_hint", ctypes.c_char), ("same_screen", ctypes.c_int)]


class _XEvent(ctypes.Union):
    _fields_ = [("input", _XInputEvent), ("motion", _XMotionEvent), ("pad", ctypes.c_long * 24)]


class XUser:
    """Sends key and mouse events to a window by its title, as the X server would deliver them."""

    KEY_PRESS, KEY_RELEASE, BUTTON_PRESS, BUTTON_RELEASE, MOTION = 2, 3, 4, 5, 6
    MASKS = {2: 1 << 0, 3: 1 << 1, 4: 1 << 2, 5: 1 << 3, 6: 1 << 6}

    def __init__(self):
        x = self.x = ctypes.CDLL(ctypes.util.find_library("X11") or "libX11.so.6")
        x.XOpenDisplay.restype = ctypes.c_void_p
        x.XOpenDisplay.argtypes = [ctypes.c_char_p]
        x.XDefaultRootWindow.restype = ctypes.c_ulong
        x.XDefaultRootWindow.argtypes = [ctypes.c_void_p]
        x.XQueryTree.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.POINTER(ctypes.c_ulong), ctypes.POINTER(ctypes.c_ulong),
                                 ctypes.POINTER(ctypes.POINTER(ctypes.c_ulong)), ctypes.POINTER(ctypes.c_uint)]
        x.XFetchName.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.POINTER(ctypes.c_char_p)]
        x.XStringToKeysym.restype = ctypes.c_ulong
        x.XStringToKeysym.argtypes = [ctypes.c_char_p]
        x.XKeysymToKeycode.restype = ctypes.c_ubyte
        x.XKeysymToKeycode.argtypes = [ctypes.c_void_p, ctypes.c_ulong]
        x.XSendEvent.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int, ctypes.c_long, ctypes.POINTER(_XEvent)]
        x.XFlush.argtypes = [ctypes.c_void_p]
        x.XCloseDisplay.argtypes = [ctypes.c_void_p]
        x.XFree.argtypes = [ctypes.c_void_p]
        # Xlib's default error handler exits the process; errors (a window that went away) are
        # counted instead, and the test's own assertions say what went wrong.
        self.errors = 0
        handler_type = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p)
        self._handler = handler_type(self._on_error)
        x.XSetErrorHandler.restype = ctypes.c_void_p
        x.XSetErrorHandler.argtypes = [ctypes.c_void_p]
        self._previous_handler = x.XSetErrorHandler(ctypes.cast(self._handler, ctypes.c_void_p))
        self.display = x.XOpenDisplay(None)
        assert self.display, "cannot reach the X server"
        self.root = x.XDefaultRootWindow(self.display)
        self.window = 0

    def _on_error(self, display: int, event: int) -> int:
        self.errors += 1
        return 0

    def _search(self, window: int, title: bytes, depth: int) -> int:
        """The window named ``title`` at or below ``window`` (window managers reparent)."""
        name = ctypes.c_char_p()
        if self.x.XFetchName(self.display, window, ctypes.byref(name)) and name.value == title:
            return window
        if depth == 0:
            return 0
        parent, root, count = ctypes.c_ulong(), ctypes.c_ulong(), ctypes.c_uint()
        children = ctypes.POINTER(ctypes.c_ulong)()
        if not self.x.XQueryTree(self.display, window, ctypes.byref(root), ctypes.byref(parent), ctypes.byref(children),
                                 ctypes.byref(count)):
            return 0
        found = [children[i] for i in range(count.value)]
        if children:
            self.x.XFree(children)
        for child in found:
            hit = self._search(child, title, depth - 1)
            if hit:
                return hit
        return 0

    def find(self, title: bytes, timeout: float = 30.0) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.window = self._search(self.root, title, 3)
            if self.window:
                return True
            time.sleep(0.05)
        return False

    def _send(self, kind: int, detail: int = 0, at: tuple[int, int] = (0, 0), state: int = 0) -> None:
        event = _XEvent()
        fields = event.motion if kind == self.MOTION else event.input
        fields.type, fields.display, fields.window, fields.root = kind, self.display, self.window, self.root
        fields.x, fields.y, fields.state, fields.same_screen = at[0], at[1], state, 1
        if kind != self.MOTION:
            event.input.detail = detail
        self.x.XSendEvent(self.display, self.window, 1, self.MASKS[kind], ctypes.byref(event))
        self.x.XFlush(self.display)
        time.sleep(0.05)

    def key(self, name: str) -> None:
        code = self.x.XKeysymToKeycode(self.display, self.x.XStringToKeysym(name.encode()))
        self._send(self.KEY_PRESS, code)
        self._send(self.KEY_RELEASE, code)

    def drag(self, start: tuple[int, int], end: tuple[int, int], steps: int = 5) -> None:
        self._send(self.MOTION, at=start)
        self._send(self.BUTTON_PRESS, 1, at=start)
        for i in range(1, steps + 1):
            at = (start[0] + i * (end[0] - start[0]) // steps, start[1] + i * (end[1] - start[1]) // steps)
            self._send(self.MOTION, at=at, state=1 << 8)
        self._send(self.BUTTON_RELEASE, 1, at=end, state=1 << 8)

    def close(self) -> None:
        self.x.XCloseDisplay(self.display)
        self.x.XSetErrorHandler(self._previous_handler)


def test_x_events_drive_the_window_like_a_user(display, renderer, tmp_path):
    """The real path: the X server's events, GLFW's event loop, the installed callbacks."""
    view = subprocess.Popen([sys.executable, "-m", "raymarch.cli", "view", "--size", "160x120", "--c", "0.3"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    user = XUser()
    try:
        assert user.find(window_title(Scene(c=0.3)).encode()), "the window did not appear"
        time.sleep(0.3)
        user.key("Up")                      # c: 0.3 -> 0.4
        user.drag((80, 60), (110, 60))     # orbit by a quarter of half a turn
        user.key("p")
        deadline = time.monotonic() + 30
        while not list(tmp_path.glob("raymarch-view-*.png")) and time.monotonic() < deadline:
            time.sleep(0.1)
        user.key("Escape")
        out, err = view.communicate(timeout=30)
    finally:
        user.close()
        if view.poll() is None:
            view.kill()
            view.wait()
    assert view.returncode == 0, err
    (shot,) = tmp_path.glob("raymarch-view-*.png")
    assert f"saved {shot.resolve()} (160x120)" in out
    scene, camera, _ = read_png_metadata(shot)
    assert scene.c == pytest.approx(0.4)
    start = default_camera(Scene(c=0.3), SIZE[0] / SIZE[1])  # no --eye: the default direction, framed
    assert np.allclose(camera.eye, nav.orbit(start, -math.pi / 4, 0.0).eye, atol=1e-6)
    assert_same_picture(np.asarray(Image.open(shot)), renderer.render(scene, camera, SIZE, ssaa=SHOT))


# -- faults ---------------------------------------------------------------------------------------
@pytest.fixture
def released(monkeypatch):
    """Viewers that cmd_view opened, to check that they were released."""
    seen = []
    real_init = window.Viewer.__init__

    def init(self, *args, **kwargs):
        seen.append(self)
        real_init(self, *args, **kwargs)

    monkeypatch.setattr(window.Viewer, "__init__", init)
    return seen


def test_failing_screenshot_write_exits_cleanly(display, tmp_path, monkeypatch, capsys, released):
    def full_disk(*args, **kwargs):
        raise OutputError("-o", "cannot write x.png (No space left on device)")

    monkeypatch.setattr(window, "write_picture", full_disk)
    assert cli.main(["view", "--size", "64x48", "--frames", "2", "--screenshot", str(tmp_path / "x.png")]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert error == ["raymarch view: error: --screenshot: cannot write x.png (No space left on device)"]
    (viewer,) = released
    assert viewer.window is None and viewer.ctx is None and viewer.renderer is None


def test_ctrl_c_exits_cleanly(display, monkeypatch, capsys, released):
    real_step = window.Viewer.step
    calls = []

    def interrupted(self, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real_step(self, **kwargs)

    monkeypatch.setattr(window.Viewer, "step", interrupted)
    assert cli.main(["view", "--size", "64x48", "--frames", "5"]) == 130
    assert "interrupted" in capsys.readouterr().err
    (viewer,) = released
    assert viewer.window is None and viewer.ctx is None


def test_sigint_during_the_loop_is_not_lost(display, monkeypatch, capsys, released):
    # SIGINT arriving anywhere in a frame (here: while input is handled) ends the view.
    real_update = Controller.update
    calls = []

    def update(self, dt):
        calls.append(dt)
        if len(calls) == 1:  # the first frame's input: a still view may wait for events after it
            signal.raise_signal(signal.SIGINT)
        real_update(self, dt)

    monkeypatch.setattr(Controller, "update", update)
    # As at a terminal: a runner started in the background inherits SIGINT ignored, and an ignored
    # SIGINT stays ignored (the view would then wait for a Ctrl-C that never comes).
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        handler = signal.getsignal(signal.SIGINT)
        assert cli.main(["view", "--size", "64x48"]) == 130  # no --frames: only Ctrl-C ends it
    finally:
        signal.signal(signal.SIGINT, previous)
    assert signal.getsignal(signal.SIGINT) is handler  # the handler is given back
    assert "interrupted" in capsys.readouterr().err and 1 <= len(calls) <= 2
    (viewer,) = released
    assert viewer.window is None and viewer.ctx is None


# -- the overlay's text -------------------------------------------------------------------------------
def test_font_atlas_and_layout():
    atlas = FontAtlas.build(13)
    assert atlas.image.dtype == np.uint8 and atlas.image.max() == 255
    assert set(atlas.cells) >= set("cs=0.5 [h] ABCxyz")
    vertices = layout(atlas, [("c = 0.5", (1, 1, 1, 1)), ("", (1, 1, 1, 1)), ("ab", (1, 1, 1, 1))], origin=(8, 8))
    assert vertices.shape == (6 * (1 + 5 + 2), 8)  # panel + glyphs (spaces draw nothing)
    glyphs = vertices[6:]
    assert glyphs[:, 0].min() >= 8 and glyphs[:, 1].min() >= 8
    assert glyphs[-1, 1] >= 8 + 2 * atlas.line_height  # third line below the first two
    assert fit("abcdefghij", 6) == "abc..." and fit("abc", 6) == "abc"
    assert wrap(["aa", "bb", "cc"], 6, " ") == ["aa bb", "cc"]


def test_t_cycles_patterns_and_shift_t_the_mode(open_viewer, renderer, tmp_path):
    viewer = open_viewer(Scene(), overlay=False)
    c = viewer.controller
    seen = []
    for _ in range(4):
        press(viewer, glfw.KEY_T)
        seen.append(c.scene.texture)
    assert seen == ["tiling46", "triangles246", "pinwheel", None]
    press(viewer, glfw.KEY_T)
    viewer.callbacks["key"](viewer.window, glfw.KEY_T, 0, glfw.PRESS, glfw.MOD_SHIFT)
    assert c.scene.texture == "tiling46" and c.scene.texture_mode == "kaleidoscope"
    out = tmp_path / "pattern.png"
    viewer.step(capture=out)
    assert viewer.renderer._key["TEXTURE_FIXED"] == 1 and uniform(viewer, "u_texture_mode") == 0  # the pattern's program
    assert_same_picture(np.asarray(Image.open(out)), renderer.render(c.scene, c.camera, SIZE, ssaa=SHOT))
    visited = set()
    for _ in range(len(SURFACES)):  # with a pattern on, surfaces that cannot carry it are skipped
        press(viewer, glfw.KEY_N)
        visited.add(c.scene.surface)
    assert "lame" not in visited and {"schwarz", "triple-cos"} <= visited


# -- the section plane ------------------------------------------------------------------------------
def section_uniform(viewer, name):
    with viewer.renderer.current():
        return viewer.sections.program[name].value


def test_section_key_cycles_and_move_keys_step_the_plane(open_viewer):
    viewer = open_viewer(Scene(), overlay=False)
    c = viewer.controller
    key = viewer.callbacks["key"]
    viewer.step(full=True)
    scene_program = viewer.renderer.program.glo
    assert c.section is None and viewer._sections is None  # no section program until one is shown
    press(viewer, glfw.KEY_RIGHT_BRACKET)
    assert c.section is None and "X shows one" in c.current_message

    press(viewer, glfw.KEY_X)  # on: z = 0
    assert c.section.axis == "z" and c.section.offset == 0.0 and c.section.normal == (0.0, 0.0, 1.0)
    viewer.step(full=True)
    program = viewer.sections.program.glo
    assert section_uniform(viewer, "u_plane_normal") == pytest.approx((0, 0, 1))

    step = stepping.section_step(c.scene)
    assert step == pytest.approx(math.pi / 12)  # a 24th of the period
    for _ in range(5):
        press(viewer, glfw.KEY_RIGHT_BRACKET)
    key(viewer.window, glfw.KEY_RIGHT_BRACKET, 0, glfw.REPEAT, 0)  # held: repeats
    assert c.section.offset == pytest.approx(math.pi / 2, abs=1e-15) and c.section.axis == "z"
    key(viewer.window, glfw.KEY_RIGHT_BRACKET, 0, glfw.PRESS, glfw.MOD_SHIFT)  # fine: a tenth
    assert c.section.offset == pytest.approx(math.pi / 2 + step / 10)
    key(viewer.window, glfw.KEY_LEFT_BRACKET, 0, glfw.PRESS, glfw.MOD_SHIFT)
    assert c.section.offset == pytest.approx(math.pi / 2)
    viewer.step(full=True)
    assert section_uniform(viewer, "u_plane_origin") == pytest.approx((0, 0, math.pi / 2), abs=1e-6)
    match = matching_curve(c.scene, c.section)  # cos x + cos y = 0: the tilted square
    assert match is not None and match.s == 1.0 and match.r == pytest.approx(math.pi) and match.h == 0.0
    assert section_uniform(viewer, "u_match") and section_uniform(viewer, "u_match_params") == pytest.approx(
        match.uniform_params(), abs=1e-6)
    lines = c.status_lines()
    assert "section: z = π/2   (step π/12)" in lines
    assert "section curve (black) = oblique squircle s = 1, r = π (gold)" in lines

    for _ in range(20):  # the plane stops at the cell's face
        press(viewer, glfw.KEY_RIGHT_BRACKET)
    assert c.section.offset == pytest.approx(math.pi) and "edge" in c.current_message
    for _ in range(6):
        press(viewer, glfw.KEY_LEFT_BRACKET)
    assert c.section.offset == pytest.approx(math.pi / 2)

    seen = []
    for _ in range(5):  # x, y, (1,1,1), facing the camera, off; the offset n.p is kept
        press(viewer, glfw.KEY_X)
        seen.append(c.section_choice)
        if c.section is not None:
            assert c.section.offset == pytest.approx(math.pi / 2)
            viewer.step(full=True)
            assert section_uniform(viewer, "u_plane_normal") == pytest.approx(c.section.normal, abs=1e-6)
            assert (section_uniform(viewer, "u_match") == (matching_curve(c.scene, c.section) is not None))
        if c.section_choice == "(1,1,1)":
            assert np.allclose(c.section.normal, np.ones(3) / math.sqrt(3)) and c.section_match is None
            assert "no matching squircle: the plane is oblique" in c.status_lines()
        if c.section_choice == "view":  # normal towards the eye: the half in front is cut away
            assert np.allclose(c.section.normal, -c.camera.basis()[0])
    assert seen == ["x", "y", "(1,1,1)", "view", None] and c.section is None
    viewer.step(full=True)
    assert viewer.renderer.program.glo == scene_program  # off: the scene's program again
    key(viewer.window, glfw.KEY_X, 0, glfw.PRESS, glfw.MOD_SHIFT)  # shift: backwards, to the last one
    assert c.section_choice == "view"
    viewer.step(full=True)
    with viewer.renderer.current():
        assert viewer.sections.program.glo == program  # every plane was a uniform update


def test_section_frames_equal_the_cut_view(open_viewer, sections, tmp_path, monkeypatch):
    """Preview, strips, the refined frame, P and --screenshot with a section on: all are
    SectionRenderer.cut of the same scene, camera and plane."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(scheduler, "REFINE_BUDGET_S", 0.002)  # several strips
    scene, camera = Scene(surface="triple-cos", h=1.5), Camera(eye=(6.0, -5.0, 7.0))
    printed = []
    viewer = open_viewer(scene, camera, overlay=True, preview_scale=0.5, section=Plane.parse("z=pi/3"), printed=printed)
    c = viewer.controller
    assert c.section == Plane.parse("z=pi/3") and c.section_choice == "z"
    press(viewer, glfw.KEY_RIGHT_BRACKET)  # z = pi/3 + pi/12 = 5 pi/12
    assert c.section.offset == pytest.approx(5 * math.pi / 12)
    assert viewer.step(dt=0.0) and viewer.stats.kind == "preview" and viewer.stats.size == (80, 60)
    strips = 0
    while viewer.scheduler.full_key != viewer._key():
        viewer.step(dt=1.0)
        strips += 1
    assert strips > 1 and viewer.stats.kind == "full"

    def expected(size=SIZE):
        return sections.cut(c.scene, c.camera, c.section, size, c.section_match, ssaa=SHOT, tracing=viewer.renderer.tracing)

    press(viewer, glfw.KEY_P)  # what the window shows: the refined frame, without the overlay
    assert viewer.step()
    (shot,) = tmp_path.glob("raymarch-view-*.png")
    assert_same_picture(np.asarray(Image.open(shot)), expected())
    assert np.asarray(Image.open(shot)).std() > 10

    out = tmp_path / "cli.png"
    _, _, settings = read_png_metadata(shot)
    assert settings["section"] == stepping.plane_spec(c.section) and "squircle" in settings["section_curve"]
    command = Image.open(shot).text["raymarch:command"].split()  # draws it again
    assert command[:2] == ["raymarch", "view"] and f"--section={settings['section']}" in command
    assert cli.main([*command[1:command.index("--screenshot")], "-q", "--no-vsync", "--screenshot", str(out)]) == 0
    assert_same_picture(np.asarray(Image.open(out)), expected())

    press(viewer, glfw.KEY_X)  # (1,1,1) and a view facing the camera: oblique, no squircle
    press(viewer, glfw.KEY_X)
    press(viewer, glfw.KEY_X)
    assert c.section_choice == "(1,1,1)"
    out = tmp_path / "oblique.png"
    viewer.step(capture=out)
    assert_same_picture(np.asarray(Image.open(out)), expected())
    viewer.requested_size = (80, 60)  # --screenshot at another --size than the window: traced off screen
    viewer.step(capture=out)
    assert_same_picture(np.asarray(Image.open(out)), expected((80, 60)))


def test_cli_section_option(display, tmp_path, capsys):
    assert cli.main(["view", "--section", "w=1"]) == 2
    assert cli.main(["view", "--section", "0,0,0@1"]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert len(errors) == 2 and all(line.startswith("raymarch view: error: --section: ") for line in errors)
    out = tmp_path / "x.png"
    assert cli.main(["view", "--size", "64x48", "--section", "x=pi/2", "--frames", "1", "-q", "--no-vsync",
                     "--screenshot", str(out)]) == 0
    assert read_png_metadata(out)[2]["section"] == "x=1.5707963267948966"


def test_section_descriptions_fit_the_overlay_font():
    assert ascii_text("z = −2π/3, n·p = 0, Lamé p = ∞") == "z = -2pi/3, n.p = 0, Lame p = inf"
    atlas = FontAtlas.build(13)
    assert len(layout(atlas, [("π", (1, 1, 1, 1))])) == 6 * 3  # panel + "pi"
    c = Controller(Scene(surface="mucube"), Camera(), section=Plane.parse("1,2,2@0.5"))
    assert c.section_choice == "start" and "no matching curve for mucube" not in c.status_lines()
    c.on_key(None, glfw.KEY_X, 0, glfw.PRESS, 0)  # a plane from the command line joins the cycle
    assert c.section is None
    c.on_key(None, glfw.KEY_X, 0, glfw.PRESS, 0)
    assert c.section.axis == "z" and c.section.offset == pytest.approx(0.5)
    assert "no matching curve for mucube" in c.status_lines()
    c.on_key(None, glfw.KEY_R, 0, glfw.PRESS, glfw.MOD_SHIFT)  # reset all: the starting plane again
    assert c.section == Plane.parse("1,2,2@0.5") and c.section_choice == "start"
    assert stepping.plane_spec(Plane.parse("0,0,-1@0.5")) == "0.0,0.0,-1.0@0.5"
    assert Plane.parse(stepping.plane_spec(c.section)).normal == pytest.approx(c.section.normal)
