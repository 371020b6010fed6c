"""The explorer page (raymarch export-html) in a real browser: Chromium from Debian on SwiftShader,
driven by Playwright. Without Chromium or Playwright the browser tests skip (fail in CI)."""

from __future__ import annotations

import base64
import io
import json
import math
import os
import random
import re
import shlex
import shutil

import numpy as np
import pytest
from PIL import Image
from raymarch import Camera, Scene, Tracing
from raymarch.cli.main import main
from raymarch.gl.ids import OUTPUT_COLOR, OUTPUT_LINEAR
from raymarch.gl.shaders import load_source, with_defines
from raymarch.gl.uniforms import shader_surface
from raymarch.io.metadata import png_metadata, read_png_metadata, reproduce_command
from raymarch.model.polys import default_color_range
from raymarch.model.surfaces import SOLID_SURFACES, SURFACES, TEXTURED_SURFACES
from raymarch.web.page import model_tables, page_scene, plain_uniforms, render_html, tracing_dict, webgl_source

IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")
SIZE = (64, 48)
CHROMIUM_ARGS = ["--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                 "--disable-gpu-sandbox", "--disable-background-networking", "--disable-component-update", "--no-first-run"]
READY_MS = 120_000


def missing(reason: str):
    """No browser here: a failure in CI, a skip elsewhere."""
    if IN_CI:
        pytest.fail(f"{reason} (CI must run the browser tests)")
    pytest.skip(reason)


def launch(tmp_path_factory):
    """A fresh Chromium (its own profile) driven by Playwright, or a skip (a failure in CI)."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        missing("Playwright is not installed: .venv/bin/pip install playwright")
    executable = shutil.which("chromium")
    if executable is None:
        missing("Chromium is not installed: apt-get install -y chromium")
    manager = sync_playwright().start()
    try:
        context = manager.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")), executable_path=executable, args=CHROMIUM_ARGS,
            headless=True, accept_downloads=True, viewport={"width": 1100, "height": 800}, device_scale_factor=1)
    except Exception:
        manager.stop()
        raise
    context.playwright = manager  # for a browser of other settings (device scale factors)
    return manager, context


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    manager, context = launch(tmp_path_factory)
    yield context
    context.close()
    manager.stop()


def write_page(folder, name="page.html", scene=None, camera=None, size=SIZE, ssaa=1, tracing=None, patterns=None):
    path = folder / name
    path.write_text(render_html(scene, camera, size, ssaa, tracing, patterns), encoding="utf-8")
    return path


def wait_ready(page, timeout=READY_MS):
    page.wait_for_function("document.querySelector('.raymarch-explorer').dataset.raymarch !== 'drawing'", timeout=timeout)
    status = page.evaluate("document.querySelector('.raymarch-explorer').dataset.raymarch")
    assert status == "ready", page.evaluate("document.querySelector('.rm-message').textContent")


def open_page(browser, path, fragment=""):
    page = browser.new_page()
    page.problems = []  # uncaught errors, console errors and requests for anything outside the file
    page.on("pageerror", lambda error: page.problems.append(f"error: {error}"))
    page.on("console", lambda message: page.problems.append(f"console: {message.text}") if message.type == "error" else None)
    page.on("request", lambda request: None if request.url.split(":")[0] in ("file", "data", "blob")
            else page.problems.append(f"request: {request.url}"))
    page.goto(path.as_uri() + fragment)
    wait_ready(page)
    return page


def set_view(page, **changes):
    page.evaluate("changes => raymarch.set(changes)", changes)
    wait_ready(page)
    return page.evaluate("raymarch.state()")


def canvas_pixels(page) -> np.ndarray:
    data = base64.b64decode(page.evaluate("raymarch.screenshot()"))
    return np.asarray(Image.open(io.BytesIO(data)))


def mean_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    assert a.shape == b.shape, (a.shape, b.shape)
    return np.abs(a.astype(np.float64) - b.astype(np.float64)).mean(axis=(0, 1))


def scene_of(state) -> Scene:
    return Scene.from_dict(state["scene"])


def camera_of(state) -> Camera:
    return Camera.from_dict(state["camera"])


@pytest.fixture(scope="module")
def page_path(tmp_path_factory):
    return write_page(tmp_path_factory.mktemp("web"))


@pytest.fixture(scope="module")
def page(browser, page_path):
    page = open_page(browser, page_path)
    yield page
    assert not page.problems, page.problems
    page.close()


# -- the file ------------------------------------------------------------------------------------

def test_export_html_writes_one_self_contained_file(tmp_path, capsys):
    out = tmp_path / "page.html"
    assert main(["export-html", "-o", str(out), "--size", "64x48", "--ssaa", "2", "--surface", "triple-cos",
                 "--h", "1.5", "--eye=7,6,5", "--texture", "pinwheel", "--light=1,2,3"]) == 0
    assert "wrote" in capsys.readouterr().out
    text = out.read_text(encoding="utf-8")
    assert "http://" not in text and "https://" not in text
    assert not re.search(r"""(src|href)\s*=\s*["'](?!data:)""", text), "every resource is inline"
    config = json.loads(re.search(r'<script type="application/json" id="raymarch-config">(.*?)</script>', text, re.S).group(1))
    assert config["size"] == [64, 48] and config["ssaa"] == 2
    assert config["scene"]["surface"] == "triple-cos" and config["scene"]["texture"] == "pinwheel"
    assert config["camera"]["eye"] == [7.0, 6.0, 5.0]
    assert config["shaders"]["fragment"] == webgl_source(load_source("raymarch.frag", "es"))
    assert all(p["url"].startswith("data:image/png;base64,") for p in config["patterns"].values())


def test_export_html_refuses_what_it_cannot_write(tmp_path, capsys):
    assert main(["export-html", "-o", str(tmp_path / "page.png")]) == 2
    assert ".html" in capsys.readouterr().err
    assert main(["export-html", "-o", str(tmp_path / "page.html"), "--ssaa", "9"]) == 2
    assert main(["export-html", "-o", str(tmp_path / "page.html"), "--c", "7"]) == 2


def test_a_users_image_is_embedded(tmp_path):
    image = np.zeros((32, 32, 3), np.uint8)
    image[:16] = (200, 30, 40)
    Image.fromarray(image).save(tmp_path / "tile.png")
    path = write_page(tmp_path, scene=Scene(texture=str(tmp_path / "tile.png")))
    text = path.read_text(encoding="utf-8")
    config = json.loads(re.search(r'id="raymarch-config">(.*?)</script>', text, re.S).group(1))
    assert config["patterns"][str(tmp_path / "tile.png")]["label"] == "tile.png"


def test_webgl_source_rewrites_only_struct_ternaries():
    source = "\n".join([
        "struct S { float a; };",
        "S pick(bool c) {",
        "    return c ? S(1.0) : (c ? S(2.0) : S(3.0)); // both",
        "}",
        "float f(bool c) {",
        "    return c ? 1.0 : 2.0;",
        "}",
        "void g(bool c) { S x = c ? S(1.0) : S(f(c ? true : false)); }",
    ])
    out = webgl_source(source).split("\n")
    assert len(out) == 8
    assert out[2] == "    if (c) return S(1.0); return (c ? S(2.0) : S(3.0));"
    assert out[5] == "    return c ? 1.0 : 2.0;"
    assert webgl_source("float f(bool c) { return c ? 1.0 : 2.0; }") == "float f(bool c) { return c ? 1.0 : 2.0; }"


# -- the port of the uniforms and metadata ----------------------------------------------------------

def random_scene(rng: random.Random) -> Scene:
    name = rng.choice([n for n in SURFACES if n != "formula"])
    level = SURFACES[name].level()
    fields: dict = {"surface": name, "c": rng.uniform(level.low, level.high), "s": rng.choice([1.0, rng.uniform(0.0, 1.0)]),
                    "r": rng.uniform(0.5, 6.0), "h": rng.uniform(0.0, 4.0), "p": rng.choice([math.inf, rng.uniform(1.0, 9.0)]),
                    "bounds": rng.choice(["cell", None, rng.uniform(0.5, 9.0)]), "fog": rng.choice([0.0, rng.uniform(0, 0.2)]),
                    "shadows": rng.random() < 0.7, "light": rng.choice([None, tuple(rng.uniform(-1, 1) for _ in range(3))]),
                    "colors": rng.choice([0, 3, 5]), "texture_mode": rng.choice(["chiral", "kaleidoscope"]),
                    "texture_kind": rng.choice(["tile", "disk"]), "transparent": rng.random() < 0.2,
                    "color_positive": tuple(rng.random() for _ in range(3)), "sky_top": tuple(rng.random() for _ in range(3)),
                    "sky_bottom": rng.choice([Scene.sky_bottom, tuple(rng.random() for _ in range(3))])}
    if name in SOLID_SURFACES and rng.random() < 0.4:
        if rng.random() < 0.5:
            fields["thickness"] = rng.uniform(0.01, 0.5)
        else:
            fields["solid"] = rng.choice(["positive", "negative"])
        fields["cap_color"] = tuple(rng.random() for _ in range(3))
    if rng.random() < 0.3:
        fields["color_by"], fields["color_range"] = rng.choice(["x", "z"]), (-1.5, 2.5)
    if rng.random() < 0.25:  # any axis-aligned clip box instead of the cube (--box needs the default bounds)
        low = [rng.uniform(-6.0, 3.0) for _ in range(3)]
        fields["box"] = (*low, *(x + rng.choice([0.25, rng.uniform(0.1, 8.0)]) for x in low))
        fields["bounds"] = "cell"
    if name in TEXTURED_SURFACES and "thickness" not in fields and "solid" not in fields and rng.random() < 0.5:
        if name == "triple-cos":
            fields.update(s=1.0, h=rng.uniform(0.1, 1.9))
        if name == "schwarz":
            fields["c"] = rng.uniform(-0.9, 0.9)
        fields["texture"] = rng.choice(["tiling46", "pinwheel"])
    return Scene(**fields)


def random_camera(rng: random.Random) -> Camera:
    spread = rng.choice([8.0, 60.0])
    eye = tuple(rng.uniform(-spread, spread) for _ in range(3))
    return Camera(eye=eye, target=tuple(e + rng.uniform(-3, 3) for e in eye) if rng.random() < 0.5 else (0.0, 0.0, 0.0),
                  up=rng.choice([(0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (0.3, 0.2, 1.0)]), fov=rng.uniform(10, 100),
                  far=rng.uniform(20, 200))


def assert_same_uniforms(python: dict, script: dict, where: str):
    assert set(python) == set(script), f"{where}: keys differ: {set(python) ^ set(script)}"
    for key, value in python.items():
        a, b = np.ravel(np.asarray(value, dtype=float)), np.ravel(np.asarray(script[key], dtype=float))
        assert a.shape == b.shape, (where, key, value, script[key])
        if isinstance(value, bool) or isinstance(value, int):
            assert np.array_equal(a, b), (where, key, value, script[key])
        else:
            assert np.allclose(a, b, rtol=1e-12, atol=1e-12), (where, key, value, script[key])


def test_the_page_computes_the_uniforms_python_does(page):
    check = page.evaluate("raymarch.selfCheck()")
    assert check["missing"] == [] and check["worst"] < 1e-12, check
    rng = random.Random(7)
    cases = []
    for index in range(60):
        scene, camera = random_scene(rng), random_camera(rng)
        tracing = Tracing(tracer=rng.choice(["quartic", "hart", "cubic"]), max_steps=rng.randint(16, 400),
                          tolerance=rng.choice([None, 1e-4]))
        size = (rng.randint(1, 900), rng.randint(1, 700))
        output = OUTPUT_LINEAR if index % 2 else OUTPUT_COLOR
        cases.append((scene, camera, tracing, size, output))
    # The page's tables cover one formula: check it too.
    formula = Scene(surface="formula", formula="sin x cos 2y + cos z", c=0.3, bounds=None)
    cases.append((formula, Camera(eye=(20.0, -31.0, 7.0)), Tracing(), (64, 48), OUTPUT_COLOR))
    model = model_tables(formula)
    script = page.evaluate("""([model, cases]) => cases.map(([scene, camera, tracing, size, output]) =>
        [raymarch.lib.frameUniforms(model, scene, camera, size, tracing, output),
         raymarch.lib.variant(model, scene, tracing, output)])""",
                           [model, [[scene_dict(s), c.to_dict(), tracing_dict(t), list(size), o] for s, c, t, size, o in cases]])
    for (scene, camera, tracing, size, output), (uniforms, defines) in zip(cases, script):
        where = f"{scene} {camera} {size}"
        assert_same_uniforms(plain_uniforms(scene, camera, size, tracing, output), uniforms, where)
        assert defines == {"SURFACE_FIXED": shader_surface(scene), "OUTPUT_FIXED": output,
                           "TRACER_FIXED": tracing.shader_id, "TEXTURE_FIXED": int(scene.texture is not None)}, where


def scene_dict(scene: Scene) -> dict:
    return json.loads(json.dumps(scene.to_dict()))


def test_the_page_specialises_programs_as_the_renderer_does(page):
    from raymarch.gl.nodal import nodal_prelude
    from raymarch.model.nodal import BUILTINS

    source = load_source("raymarch.frag", "es")
    defines = {"SURFACE_FIXED": 4, "OUTPUT_FIXED": 4, "TRACER_FIXED": 4, "TEXTURE_FIXED": 0}
    prelude = nodal_prelude(BUILTINS["gyroid"].poly())
    script = page.evaluate("([s, d, p]) => raymarch.withDefines(s, d, p)", [source, defines, prelude])
    assert script == with_defines(source, defines, prelude)


def test_the_page_writes_floats_json_and_commands_as_python_does(page):
    rng = random.Random(3)
    numbers = [0.0, -0.0, 1.0, -2.5, 1e16, 1e-5, 123456789.0, 1e22, 5e-324, 0.1, 2 / 3, math.pi * 1e-7, 9.999999999999999e15]
    numbers += [rng.uniform(-1e3, 1e3) * 10 ** rng.randint(-12, 20) for _ in range(200)]
    assert page.evaluate("xs => xs.map(raymarch.pyRepr)", numbers) == [repr(x) for x in numbers]
    for _ in range(20):
        scene, camera = random_scene(rng), random_camera(rng)
        tracing = rng.choice([Tracing(), Tracing(tracer="hart", max_steps=99, refine_steps=3, tolerance=1e-4)])
        size, ssaa = (rng.randint(1, 999), rng.randint(1, 999)), rng.randint(1, 8)
        text = page.evaluate("([s, c, size, ssaa, t]) => raymarch.pngMetadata(s, c, size, ssaa, t, 'WebGL2 test')",
                             [scene_dict(scene), camera.to_dict(), list(size), ssaa, tracing_dict(tracing)])
        settings = {"size": list(size), "aov": "color", "ssaa": ssaa, "tracer": tracing.tracer, "max_steps": tracing.max_steps,
                    "refine_steps": tracing.refine_steps,
                    "tolerance": tracing.tolerance, "renderer": "WebGL2 test"}
        command = reproduce_command(scene, camera, size, "color", ssaa, tracing)
        expected = png_metadata(scene, camera, settings, "VERSION", command)
        got = dict(text)
        assert list(got) == list(expected)
        for key in expected:
            if key not in ("raymarch:version", "Software"):
                assert got[key] == expected[key], key


# -- pictures -------------------------------------------------------------------------------------

VIEWS = {
    "default": (Scene(), Camera(), 1),
    "supersampled": (Scene(), Camera(eye=(-7.0, 5.0, 3.0)), 2),
    "triple-cos": (Scene(surface="triple-cos", h=1.4, c=0.0), Camera(eye=(7.0, 6.0, 5.0)), 2),
    "pattern": (Scene(texture="tiling46", c=0.3), Camera(eye=(6.0, 4.0, 5.0)), 2),
    "gyroid-sheet": (Scene(surface="gyroid", thickness=0.3, light=(0.2, 0.5, 1.0)), Camera(eye=(8.0, -6.0, 5.0)), 1),
    "lattice": (Scene(bounds=None, fog=0.02), Camera(eye=(30.3, 12.1, 2.2), target=(20.0, 0.5, 1.0), fov=70.0), 1),
    "transparent": (Scene(transparent=True, c=-0.4), Camera(eye=(-6.0, 7.0, 5.0)), 2),
    "curvature": (page_scene(Scene(surface="schwarz-d", color_by="mean-curvature")), Camera(eye=(6.0, 7.0, 5.0)), 1),
    "box": (Scene(surface="gyroid", solid="positive", box=(-1.0, 0.5, -2.0, 2.5, 4.0, 1.25)),
            Camera(eye=(5.5, -3.0, 3.5), target=(0.75, 2.25, -0.375)), 1),
}


@pytest.mark.parametrize("name", list(VIEWS))
def test_still_frames_match_the_desktop_renderer(page, renderer, name):
    scene, camera, ssaa = VIEWS[name]
    state = set_view(page, scene=scene_dict(scene), camera=camera.to_dict(), texture=scene.texture or "none", ssaa=ssaa)
    assert scene_of(state) == scene and camera_of(state) == camera
    shown = canvas_pixels(page)
    expected = renderer.render(scene, camera, SIZE, "color", ssaa)
    difference = mean_difference(shown, expected)
    assert (difference <= 2.0).all(), f"{name}: mean |page - renderer| = {difference} / 255"


def test_the_canvas_is_the_size_asked_for(page):
    box = page.evaluate("""(() => { const c = document.querySelector('canvas#raymarch');
        return [c.width, c.height, c.getBoundingClientRect().width, c.getBoundingClientRect().height,
                c.getContext('webgl2').getContextAttributes().preserveDrawingBuffer]; })()""")
    assert box == [64, 48, 64, 48, True]


CANVAS_BOX = """(() => { const c = document.querySelector('canvas#raymarch'), r = c.getBoundingClientRect();
    return { buffer: [c.width, c.height], css: [r.width, r.height], ratio: devicePixelRatio, inner: [innerWidth, innerHeight],
             scroll: [document.scrollingElement.scrollWidth, document.scrollingElement.scrollHeight] }; })()"""
FITTED = "(() => { const c = document.querySelector('canvas#raymarch'), r = c.getBoundingClientRect(); " \
         "return c.width === Math.round(r.width * devicePixelRatio) && c.height === Math.round(r.height * devicePixelRatio); })()"


def test_a_page_without_size_fills_the_window(browser, tmp_path):
    out = tmp_path / "fit.html"
    assert main(["export-html", "-q", "-o", str(out), "--ssaa", "1"]) == 0
    config = json.loads(re.search(r'id="raymarch-config">(.*?)</script>', out.read_text(encoding="utf-8"), re.S).group(1))
    assert config["fit"] is True
    chromium = browser.playwright.chromium.launch(executable_path=shutil.which("chromium"), args=CHROMIUM_ARGS)
    try:
        page = chromium.new_page(viewport={"width": 760, "height": 300}, device_scale_factor=2)
        problems = []
        page.on("pageerror", lambda error: problems.append(str(error)))
        page.goto(out.as_uri())
        page.wait_for_function(FITTED, timeout=READY_MS)
        box = page.evaluate(CANVAS_BOX)
        # The window less the page's 16 px margins, the 300 px panel and the 12 px gap; twice that in pixels.
        assert box["css"] == [760 - 32 - 312, 300 - 32] and box["buffer"] == [832, 536] and box["ratio"] == 2, box
        assert box["scroll"] == box["inner"], box  # nothing to scroll
        page.set_viewport_size({"width": 560, "height": 360})  # narrow: the panel goes below the canvas
        page.wait_for_function(f"{FITTED} && document.querySelector('canvas#raymarch').width === 2 * (560 - 32)", timeout=READY_MS)
        box = page.evaluate(CANVAS_BOX)
        assert box["scroll"][0] == 560 and 50 < box["css"][1] < 360 - 32, box
        assert page.evaluate("raymarch.settings()")["fit"] and "size=" not in page.evaluate("raymarch.fragment()")
        wait_ready(page)
        # Within the sample budget: a 3000 x 2000 CSS box at ratio 2 with 8 x 8 samples is scaled down, its aspect kept.
        limit = config["model"]["limits"]["samples"]
        width, height = page.evaluate(f"raymarch.lib.fitSize([3000, 2000], 2, 8, {limit}, 8192)")
        assert width * height * 64 <= limit and width * height * 64 > 0.999 * limit and abs(width / height - 1.5) < 1e-3
        assert not problems, problems
    finally:
        chromium.close()


def test_a_fixed_size_is_shown_smaller_in_a_narrow_window(browser, tmp_path):
    page = browser.new_page()
    page.set_viewport_size({"width": 300, "height": 500})
    page.goto(write_page(tmp_path, size=(480, 360)).as_uri())
    box = page.evaluate(CANVAS_BOX)
    assert box["buffer"] == [480, 360] and box["css"] == [300 - 32, (300 - 32) * 0.75], box
    assert box["scroll"][0] == 300, box  # scaled down, not scrolled
    page.close()


# -- interaction ----------------------------------------------------------------------------------

def reset(page):
    return set_view(page, scene=scene_dict(Scene()), camera=Camera().to_dict(), texture="none", ssaa=1)


def canvas_centre(page):
    box = page.locator("canvas#raymarch").bounding_box()
    return box["x"] + box["width"] / 2, box["y"] + box["height"] / 2


def test_drag_orbits_right_drag_pans_and_the_wheel_zooms(page):
    before = camera_of(reset(page))
    x, y = canvas_centre(page)
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 15, y + 6, steps=3)
    page.mouse.up()
    wait_ready(page)
    orbited = camera_of(page.evaluate("raymarch.state()"))
    assert orbited.eye != before.eye and orbited.target == before.target
    assert math.isclose(orbited.distance(), before.distance(), rel_tol=1e-9)

    page.mouse.move(x, y)
    page.mouse.down(button="right")
    page.mouse.move(x - 10, y + 4, steps=2)
    page.mouse.up(button="right")
    wait_ready(page)
    panned = camera_of(page.evaluate("raymarch.state()"))
    assert panned.target != orbited.target
    assert np.allclose(np.subtract(panned.target, panned.eye), np.subtract(orbited.target, orbited.eye))

    page.mouse.move(x + 10, y - 5)
    page.mouse.wheel(0, -240)
    wait_ready(page)
    zoomed = camera_of(page.evaluate("raymarch.state()"))
    assert zoomed.distance() < 0.8 * panned.distance()
    assert np.allclose(zoomed.basis()[0], panned.basis()[0])  # towards the cursor: the view turns not


def fly(page, ms, shift=False):
    """Hold W (with Shift) for about ms; the seconds the page saw it held (its own clock, read as
    its key handlers read it) and the camera before and after."""
    before = camera_of(reset(page))
    page.evaluate("""() => { window.held = []; if (window.heldListening) return; window.heldListening = true;
        for (const type of ["keydown", "keyup"]) window.addEventListener(type, (e) => {
            if (e.key.toLowerCase() === "w" && !e.repeat) window.held.push(performance.now()); }, true); }""")  # capture: before the page's own handlers
    page.locator("canvas#raymarch").focus()
    if shift:
        page.keyboard.down("Shift")
    page.keyboard.down("w")
    page.wait_for_timeout(ms)
    page.keyboard.up("w")
    if shift:
        page.keyboard.up("Shift")
    wait_ready(page)
    down, up = page.evaluate("window.held")
    return (up - down) / 1000.0, before, camera_of(page.evaluate("raymarch.state()"))


def test_a_pinch_zooms_and_two_fingers_pan(page):
    before = camera_of(reset(page))
    x, y = canvas_centre(page)
    cdp = page.context.new_cdp_session(page)
    touch = lambda kind, points: cdp.send("Input.dispatchTouchEvent", {"type": kind, "touchPoints": [  # noqa: E731
        {"x": px, "y": py, "id": i} for i, (px, py) in enumerate(points)]})
    touch("touchStart", [(x - 8, y), (x + 8, y)])
    for spread in range(10, 25, 2):  # apart, about the same midpoint
        touch("touchMove", [(x - spread, y), (x + spread, y)])
    touch("touchEnd", [])
    wait_ready(page)
    pinched = camera_of(page.evaluate("raymarch.state()"))
    assert pinched.distance() < 0.5 * before.distance()
    assert np.allclose(pinched.basis()[0], before.basis()[0])  # closer, not turned: the old pinch orbited
    touch("touchStart", [(x - 8, y), (x + 8, y)])
    touch("touchMove", [(x - 8, y + 6), (x + 8, y + 6)])  # both fingers down: a pan
    touch("touchEnd", [])
    wait_ready(page)
    panned = camera_of(page.evaluate("raymarch.state()"))
    assert panned.target != pinched.target and math.isclose(panned.distance(), pinched.distance(), rel_tol=1e-9)
    assert np.allclose(panned.basis()[0], pinched.basis()[0])
    cdp.detach()


def test_f_and_the_button_toggle_fullscreen(page):
    reset(page)
    page.locator("canvas#raymarch").focus()
    page.keyboard.press("f")
    page.wait_for_function("document.fullscreenElement === document.getElementById('raymarch-root') && raymarch.settings().fit")
    page.wait_for_function(FITTED)
    assert page.evaluate("raymarch.settings().size") != list(SIZE)
    assert page.locator("button[name=fullscreen]").text_content() == "leave fullscreen"
    page.click("button[name=fullscreen]")
    page.wait_for_function("document.fullscreenElement === null && !raymarch.settings().fit")
    assert page.evaluate("raymarch.settings().size") == list(SIZE)
    wait_ready(page)


def test_keys_fly(page):
    seconds, before, flown = fly(page, 300)
    step = np.subtract(flown.eye, before.eye)
    assert np.linalg.norm(step) > 0.05
    assert np.allclose(step / np.linalg.norm(step), before.basis()[0])
    assert np.allclose(np.subtract(flown.target, flown.eye), np.subtract(before.target, before.eye))
    # Two feature sizes (a quarter period) a second of the time held, however slow the frames are
    # (SwiftShader draws a few a second); Shift exactly four times that.
    # The page's handlers run a moment after the test's listener saw the key: 15 ms of slack.
    feature = Scene().period() / 4.0
    assert np.linalg.norm(step) / (2.0 * feature) == pytest.approx(seconds, abs=0.015)
    seconds, before, flown = fly(page, 300, shift=True)
    assert np.linalg.norm(np.subtract(flown.eye, before.eye)) / (8.0 * feature) == pytest.approx(seconds, abs=0.015)


def test_the_pass_time_is_measured_on_whole_passes_only(page):
    reset(page)
    set_view(page, ssaa=2)
    x, y = canvas_centre(page)
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 12, y + 3, steps=6)  # previews: small draws whose fixed costs must not count
    page.mouse.up()
    wait_ready(page)
    frame = page.evaluate("raymarch.settings().last_frame")
    shown = re.search(r"(\d+) ms a pass", page.locator(".rm-progress").text_content())
    assert frame["pass_ms"] is not None and shown and int(shown.group(1)) == round(frame["pass_ms"])
    assert frame["pass_ms"] <= 2.0 * frame["ms"] / frame["samples"], frame  # not 10 times the frame's own
    assert frame["bands"] <= 4 * frame["samples"], frame  # not the 12 bands a pass that tiny previews' costs made
    set_view(page, ssaa=1)


def test_a_refused_value_is_said_until_a_change_succeeds(page):
    reset(page)
    box = page.locator("input[name=c-value]")
    box.fill("9")
    box.press("Enter")
    error = page.locator(".rm-error")
    assert error.text_content().startswith("--c:") and box.input_value() == "9"
    x, y = canvas_centre(page)
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 10, y, steps=2)  # a change that succeeds, made elsewhere
    page.mouse.up()
    wait_ready(page)
    assert error.text_content() == "" and box.input_value() == "0.0"


def test_copy_link_writes_the_view_to_the_clipboard(page):
    state = set_view(page, surface="gyroid", c=0.25)
    page.evaluate("""() => { window.copied = []; Object.defineProperty(navigator, "clipboard", { configurable: true,
        value: { writeText: async (text) => { window.copied.push(text); } } }); }""")
    page.click("button[name=copy-link]")
    page.wait_for_function("window.copied.length === 1")
    link = page.evaluate("window.copied[0]")
    assert link == page.url and "surface=gyroid" in link and "c=0.25" in link
    assert page.locator("input[name=link]").is_hidden() and page.locator("button[name=copy-link]").text_content() == "link copied"
    # No clipboard (an insecure page, no permission): the link is shown, selected, to copy by hand.
    page.evaluate("Object.defineProperty(navigator, 'clipboard', { configurable: true, value: undefined })")
    page.click("button[name=copy-link]")
    box = page.locator("input[name=link]")
    box.wait_for(state="visible")
    assert box.input_value() == link and page.evaluate("document.activeElement.name") == "link"
    assert scene_of(page.evaluate("raymarch.state()")) == scene_of(state)
    page.evaluate("delete navigator.clipboard")
    page.evaluate("document.querySelector('input[name=link]').hidden = true")


def test_the_panel_sets_surface_and_parameters(page):
    reset(page)
    page.select_option("select[name=surface]", "triple-cos")
    wait_ready(page)
    assert page.evaluate("raymarch.state().scene.surface") == "triple-cos"
    assert page.locator("input[name=c]").is_hidden() and page.locator("input[name=s]").is_visible()
    page.locator("input[name=s]").focus()
    page.keyboard.press("ArrowLeft")
    wait_ready(page)
    assert page.evaluate("raymarch.state().scene.s") == pytest.approx(0.999)
    page.fill("input[name=h-value]", "1.25")
    page.press("input[name=h-value]", "Enter")
    wait_ready(page)
    assert page.evaluate("raymarch.state().scene.h") == 1.25
    page.select_option("select[name=bounds]", "none")
    page.select_option("select[name=texture]", "pinwheel")
    wait_ready(page)
    scene = scene_of(page.evaluate("raymarch.state()"))
    assert scene.bounds is None and scene.texture is None  # s < 1: the fold draws no {4,6} tiling
    page.fill("input[name=s-value]", "1")
    page.press("input[name=s-value]", "Enter")
    wait_ready(page)
    assert page.evaluate("raymarch.state().scene.texture") == "pinwheel"
    page.select_option("select[name=light]", "fixed")
    wait_ready(page)
    assert page.evaluate("raymarch.state().scene.light") is not None


def test_set_refuses_bad_values(page):
    reset(page)
    for changes, option in (({"c": 9}, "--c"), ({"surface": "nope"}, "--surface"), ({"fov": 200}, "--fov"),
                            ({"eye": [0, 0, 0], "target": [0, 0, 0]}, "--eye"), ({"colour": 1}, "--colour")):
        with pytest.raises(Exception, match=option):
            page.evaluate("changes => raymarch.set(changes)", changes)
    assert scene_of(page.evaluate("raymarch.state()")) == Scene()


def test_the_url_fragment_reopens_the_view(browser, page, page_path):
    reset(page)
    state = set_view(page, surface="triple-cos", s=0.75, r=2.5, h=0.5, bounds=3.25, eye=[5.5, -4.25, 3.0], target=[0.5, 0, 0],
                     fov=52.5, light=[0.0, 0.6, 0.8], fog=0.01, shadows=False)
    page.wait_for_function("location.hash.includes('s=0.75')")
    copied = page.url
    other = open_page(browser, page_path, "#" + copied.split("#", 1)[1])
    assert other.evaluate("raymarch.state()") == state
    other.evaluate("location.hash = '#surface=lame&p=inf&eye=4,4,4'")
    other.wait_for_function("raymarch.state().scene.surface === 'lame'")
    wait_ready(other)
    assert other.evaluate("raymarch.state().scene.p") == "inf"
    assert not other.problems, other.problems
    other.close()


def test_a_screenshot_carries_the_metadata_render_reads(page, tmp_path, renderer):
    reset(page)
    state = set_view(page, c=0.4, eye=[7.0, -5.5, 4.0], texture="triangles246", ssaa=2)
    with page.expect_download() as download:
        page.click("#screenshot")
    shot = tmp_path / "shot.png"
    download.value.save_as(shot)
    assert download.value.suggested_filename == "raymarch.png"
    scene, camera, render = read_png_metadata(shot)
    assert scene == scene_of(state) and camera == camera_of(state)
    assert render["size"] == list(SIZE) and render["ssaa"] == 2 and render["renderer"].startswith("WebGL2")
    pixels = np.asarray(Image.open(shot))
    assert pixels.shape == (48, 64, 3) and np.array_equal(pixels, canvas_pixels(page))
    # raymarch render --from-png draws it again, and so does the command the picture stores.
    again = tmp_path / "again.png"
    assert main(["render", "--from-png", str(shot), "--size", "64x48", "--ssaa", "2", "-o", str(again), "-q"]) == 0
    assert (mean_difference(np.asarray(Image.open(again)), pixels) <= 2.0).all()
    command = Image.open(shot).text["raymarch:command"]
    stored = tmp_path / "stored.png"
    assert main([*shlex.split(command)[1:], "-o", str(stored), "-q"]) == 0
    assert (mean_difference(np.asarray(Image.open(stored)), pixels) <= 2.0).all()


THEMED = """(() => { const panel = getComputedStyle(document.querySelector('.rm-panel'));
    return [panel.color, panel.backgroundColor, getComputedStyle(document.querySelector('.rm-label')).color,
            getComputedStyle(document.querySelector('.rm-section')).borderTopColor, getComputedStyle(document.body).backgroundColor]; })()"""


def test_the_panel_follows_the_colour_scheme_and_jupyterlabs_theme(page):
    page.emulate_media(color_scheme="dark")
    assert page.evaluate(THEMED) == ["rgb(227, 230, 236)", "rgb(22, 25, 31)", "rgb(179, 186, 199)", "rgb(59, 66, 80)",
                                     "rgb(22, 25, 31)"]
    page.emulate_media(color_scheme="light")
    assert page.evaluate(THEMED) == ["rgb(29, 35, 48)", "rgb(238, 240, 243)", "rgb(74, 82, 99)", "rgb(207, 212, 220)",
                                     "rgb(238, 240, 243)"]
    # Inside JupyterLab its theme's variables win over the system's scheme.
    names = {"--jp-ui-font-color0": "rgb(4, 5, 6)", "--jp-layout-color0": "rgb(7, 8, 9)", "--jp-border-color1": "rgb(1, 2, 3)"}
    page.evaluate("names => { for (const [k, v] of Object.entries(names)) document.documentElement.style.setProperty(k, v); }", names)
    page.emulate_media(color_scheme="dark")
    themed = page.evaluate(THEMED)
    assert themed[0] == "rgb(4, 5, 6)" and themed[1] == "rgb(7, 8, 9)" and themed[3] == "rgb(1, 2, 3)", themed
    page.evaluate("names => { for (const k of names) document.documentElement.style.removeProperty(k); }", list(names))
    page.emulate_media(color_scheme="light")


def test_the_page_asks_for_nothing_outside_it(page):
    assert not [p for p in page.problems if p.startswith("request")]


def test_without_webgl2_the_page_says_so(browser, page_path):
    page = browser.new_page()
    page.add_init_script("HTMLCanvasElement.prototype.getContext = function () { return null; };")
    page.goto(page_path.as_uri())
    page.wait_for_function("document.querySelector('.raymarch-explorer').dataset.raymarch === 'error'", timeout=READY_MS)
    message = page.locator(".rm-message")
    assert message.is_visible() and "WebGL2" in message.text_content()
    page.close()


def test_a_formula_page_draws_its_formula(browser, tmp_path, renderer):
    scene = Scene(surface="formula", formula="sin x cos 2y + cos z", c=0.2)
    camera = Camera(eye=(7.0, -6.0, 5.0))
    page = open_page(browser, write_page(tmp_path, scene=scene, camera=camera))
    assert scene_of(page.evaluate("raymarch.state()")) == scene
    assert (mean_difference(canvas_pixels(page), renderer.render(scene, camera, SIZE, "color", 1)) <= 2.0).all()
    with pytest.raises(Exception, match="--formula"):
        page.evaluate("raymarch.set({formula: 'cos x'})")
    set_view(page, surface="gyroid")
    assert page.evaluate("raymarch.state().scene.formula") is None
    set_view(page, surface="formula")
    assert page.evaluate("raymarch.state().scene.formula") == scene.formula
    assert not page.problems, page.problems
    page.close()


def test_an_opaque_scene_fills_the_canvas(page):
    reset(page)
    alpha = page.evaluate("""(() => { const gl = document.querySelector('canvas#raymarch').getContext('webgl2');
        const data = new Uint8Array(4 * 64 * 48); gl.readPixels(0, 0, 64, 48, gl.RGBA, gl.UNSIGNED_BYTE, data);
        return Math.min(...data.filter((_, i) => i % 4 === 3)); })()""")
    assert alpha == 255


def test_the_blend_slider_morphs_the_sham_into_the_true_surface(browser, tmp_path, renderer):
    scene = Scene(surface="minimal-g", blend=0.6, c=0.1)
    camera = Camera(eye=(6.0, 5.0, 7.0))
    page = open_page(browser, write_page(tmp_path, scene=scene, camera=camera))
    assert (mean_difference(canvas_pixels(page), renderer.render(scene, camera, SIZE, "color", 1)) <= 2.0).all()
    assert not page.locator("input[name=blend]").is_disabled()  # the blend is a uniform: any value draws
    set_view(page, scene={"blend": 0.2})
    assert (mean_difference(canvas_pixels(page), renderer.render(scene.replace(blend=0.2), camera, SIZE, "color", 1))
            <= 2.0).all()
    other = Scene(surface="minimal-d", blend=0.6)
    set_view(page, scene=scene_dict(other))
    assert (mean_difference(canvas_pixels(page), renderer.render(other, camera, SIZE, "color", 1)) <= 2.0).all()
    assert not page.problems, page.problems
    page.close()


# The page refuses what Python refuses: (the page's change, the render options Python is given).
REFUSED_ALIKE = [
    ({"surface": "constructor"}, ["--surface", "constructor"]),
    ({"surface": "__proto__"}, ["--surface", "__proto__"]),
    ({"texture": "toString"}, ["--texture", "toString"]),
    ({"colormap": "hasOwnProperty", "color_by": "x"}, ["--colormap", "hasOwnProperty", "--color-by", "x"]),
    ({"color_by": "valueOf"}, ["--color-by", "valueOf"]),
    ({"eye": [2e9, 0, 0]}, ["--eye=2e9,0,0"]),
    ({"target": [0, -1.5e9, 0]}, ["--target=0,-1.5e9,0"]),
    ({"bounds": 3e9}, ["--bounds", "3e9"]),
    ({"c": 9}, ["--c", "9"]),
    ({"surface": "lame", "color_by": "true-distance"}, ["--surface", "lame", "--color-by", "true-distance"]),
    ({"size": "4096x4096", "ssaa": 8}, ["--size", "4096x4096", "--ssaa", "8"]),
]


@pytest.mark.parametrize("changes,options", REFUSED_ALIKE, ids=[" ".join(o) for _, o in REFUSED_ALIKE])
def test_the_page_refuses_what_python_refuses_and_stays_usable(page, tmp_path, changes, options, capsys):
    command = "export-html" if "--ssaa" in options else "render"
    out = tmp_path / ("x.html" if command == "export-html" else "x.png")
    assert main([command, "-q", *options, "-o", str(out)]) == 2 and not out.exists()
    python_line = capsys.readouterr().err.strip()
    reset(page)
    before = page.evaluate("raymarch.state()")
    message = page.evaluate("changes => { try { raymarch.set(changes); return null; } catch (e) { return e.message; } }", changes)
    assert message is not None, f"the page took {changes} that Python refuses ({python_line})"
    option = message.split(":", 1)[0]
    assert option.startswith("--") and option in python_line, (message, python_line)
    assert page.evaluate("raymarch.state()") == before
    # Still usable: a good change after the refused one is drawn.
    assert scene_of(set_view(page, c=0.25)).c == 0.25
    assert page.evaluate("raymarch.settings().size") == list(SIZE)


# Boxes the page refuses with Python's words: (the page's change, the render options Python is given).
REFUSED_BOXES = [
    ({"box": "0,0,0,0,1,1"}, ["--box=0,0,0,0,1,1"]),
    ({"box": "1,0,0,-1,1,1"}, ["--box=1,0,0,-1,1,1"]),
    ({"box": "0,0,0,2e9,1,1"}, ["--box=0,0,0,2e9,1,1"]),
    ({"box": "0,0,0,1,1"}, ["--box=0,0,0,1,1"]),
    ({"box": "a,0,0,1,1,1"}, ["--box=a,0,0,1,1,1"]),
    ({"box": "0,0,0,1,1,nan"}, ["--box=0,0,0,1,1,nan"]),
    ({"box": "-pi,0,0,pi/2,1,-1"}, ["--box=-pi,0,0,pi/2,1,-1"]),
    ({"box": "0,0,0,1,1,1", "bounds": 3}, ["--box=0,0,0,1,1,1", "--bounds", "3"]),
    ({"box": "0,0,0,1,1,1", "bounds": "none"}, ["--box=0,0,0,1,1,1", "--bounds", "none"]),
]


@pytest.mark.parametrize("changes,options", REFUSED_BOXES, ids=[" ".join(o) for _, o in REFUSED_BOXES])
def test_the_page_refuses_bad_boxes_with_pythons_words(page, tmp_path, changes, options, capsys):
    out = tmp_path / "x.png"
    assert main(["render", "-q", *options, "-o", str(out)]) == 2 and not out.exists()
    python_line = capsys.readouterr().err.strip().splitlines()[-1]
    reset(page)
    set_view(page, box=[-1.0, 0.5, -2.0, 2.5, 4.0, 1.25])
    before = page.evaluate("raymarch.state()")
    message = page.evaluate("changes => { try { raymarch.set(changes); return null; } catch (e) { return e.message; } }", changes)
    assert python_line == "raymarch render: error: " + message.replace("--box: ", "argument --box: ", "argument" in python_line)
    assert page.evaluate("raymarch.state()") == before  # a refused box changes nothing
    assert scene_of(set_view(page, c=0.25)).c == 0.25  # and the page stays usable
    assert page.evaluate("raymarch.settings().size") == list(SIZE)


def test_a_box_and_the_cube_replace_each_other_in_the_page_and_the_link(browser, page, page_path):
    reset(page)
    box = [-1.0, 0.5, -2.0, 2.5, 4.0, 1.25]
    assert scene_of(set_view(page, bounds=3.0)).bounds == 3.0
    state = set_view(page, box=",".join(map(str, box)), color_by="y", eye=[7.0, -6.0, 5.0])  # the box replaces the cube
    scene = scene_of(state)
    assert scene == Scene(box=tuple(box), color_by="y", color_range=default_color_range(Scene(box=tuple(box), color_by="y")))
    assert scene.color_range == (0.5, 4.0)  # the box's extent on y, as Python's default colour range
    page.wait_for_function("location.hash.includes('box=-1.0,0.5,-2.0,2.5,4.0,1.25') && location.hash.includes('eye=7.0,-6.0,5.0')")
    other = open_page(browser, page_path, page.evaluate("location.hash"))  # (page.url may lag a replaced state)
    assert other.evaluate("raymarch.state()") == state
    other.close()
    # The panel: the box's entry and field, and the cube given replaces the box.
    assert page.locator("select[name=bounds]").input_value() == "corners" and page.locator("input[name=box-value]").is_visible()
    assert page.locator("input[name=bounds-value]").is_hidden()
    page.fill("input[name=box-value]", "0,0,0,1,2,pi")
    page.press("input[name=box-value]", "Enter")
    wait_ready(page)
    assert page.evaluate("raymarch.state().scene.box") == [0.0, 0.0, 0.0, 1.0, 2.0, math.pi]
    page.select_option("select[name=bounds]", "box")
    wait_ready(page)
    scene = scene_of(page.evaluate("raymarch.state()"))
    assert scene.box is None and scene.bounds == Scene().clip_half_size()  # the cube of the period cell it was in
    assert page.locator("input[name=box-value]").is_hidden()
    page.select_option("select[name=bounds]", "corners")
    wait_ready(page)
    scene = scene_of(page.evaluate("raymarch.state()"))
    half = Scene().clip_half_size()
    assert scene.box == (-half, -half, -half, half, half, half) and scene.bounds == "cell"
    assert scene_of(set_view(page, bounds="none")).box is None
    reset(page)


def test_a_page_written_with_a_box_opens_on_it(browser, tmp_path):
    scene = Scene(surface="gyroid", box=(-1.0, 0.5, -2.0, 2.5, 4.0, 1.25), color_by="x")
    page = open_page(browser, write_page(tmp_path, scene=scene))
    check = page.evaluate("raymarch.selfCheck()")
    assert check["missing"] == [] and check["worst"] < 1e-12, check
    assert scene_of(page.evaluate("raymarch.state()")) == page_scene(scene)
    assert page.locator("select[name=bounds]").input_value() == "corners"
    assert page.locator("input[name=box-value]").input_value() == "-1.0,0.5,-2.0,2.5,4.0,1.25"
    assert page.locator("select[name=bounds] option[value=corners]").text_content() == "box -1..2.5 × 0.5..4 × -2..1.25"
    assert not page.problems, page.problems
    page.close()


def test_true_distance_is_drawn_where_python_draws_it(page, renderer):
    reset(page)
    state = set_view(page, color_by="true-distance", color_range=[-0.05, 0.05])
    scene, camera = scene_of(state), camera_of(state)
    assert scene.color_by == "true-distance"
    expected = renderer.render(scene, camera, SIZE)
    assert (mean_difference(canvas_pixels(page), expected) <= 2.0).all()


def test_the_fragment_keeps_the_colormap_and_the_size(browser, page, page_path):
    reset(page)
    state = set_view(page, color_by="z", colormap="magma", size="40x30")
    page.wait_for_function("location.hash.includes('colormap=magma')")
    other = open_page(browser, page_path, "#" + page.url.split("#", 1)[1])
    assert other.evaluate("raymarch.state()") == state
    assert other.evaluate("raymarch.settings().size") == [40, 30]
    other.close()
    set_view(page, size=f"{SIZE[0]}x{SIZE[1]}")


def test_the_page_takes_tiny_directions_as_python_does(page, renderer):
    reset(page)
    state = set_view(page, up=[0, 0, 1e-200], light=[1e-200, 0, 0])
    scene, camera = scene_of(state), camera_of(state)
    assert camera.up == (0.0, 0.0, 1e-200) and scene.light == (1.0, 0.0, 0.0)
    assert (mean_difference(canvas_pixels(page), renderer.render(scene, camera, SIZE)) <= 2.0).all()


# -- recording a sweep (issue 25) ------------------------------------------------------------------

def test_the_sweep_takes_animates_values(page):
    from raymarch.model.animation import Animation, Sweep

    for start, stop, frames in ((-0.5, 0.5, 3), (0.1, 0.7, 7), (2.95, -2.95, 11), (0.3, 0.3, 1), (-1e-3, 1.3, 29)):
        for easing in ("linear", "smooth"):
            animation = Animation(Scene(), Camera(), frames, (Sweep("c", start, stop),), ease=easing)
            expected = [animation.values(k)["c"] for k in range(frames)]
            got = page.evaluate("([a, b, n, e]) => [...Array(n).keys()].map((k) => raymarch.lib.sweepValue(a, b, k, n, e))",
                                [start, stop, frames, easing])
            assert got == expected, (start, stop, frames, easing)


def test_recorded_frames_are_the_frames_animate_draws(browser, tmp_path):
    import zipfile

    from raymarch.io.metadata import png_bytes_metadata
    from raymarch.io.png import pixel_digest

    size = (48, 36)
    path = write_page(tmp_path, scene=Scene(), camera=Camera(eye=(7.0, -5.5, 4.0)), size=size, ssaa=1)
    page = open_page(browser, path)
    before = page.evaluate("raymarch.state()")
    shots = [base64.b64decode(s) for s in page.evaluate("raymarch.recordFrames({param: 'c', from: -0.5, to: 0.5, frames: 3})")]
    wait_ready(page)
    assert page.evaluate("raymarch.state()") == before  # the view is given back
    command = Image.open(io.BytesIO(shots[0])).text["raymarch:command"]
    folder = tmp_path / "frames"
    assert main(["animate", *shlex.split(command)[2:], "--param", "c", "--from=-0.5", "--to", "0.5", "--frames", "3",
                 "-o", str(folder), "-q"]) == 0
    for k, shot in enumerate(shots):
        frame = folder / f"frame_{k:05d}.png"
        scene, camera, render = png_bytes_metadata(shot, "frame")
        desktop_scene, desktop_camera, desktop = read_png_metadata(frame)
        assert scene == desktop_scene and camera == desktop_camera and scene.c == (-0.5, 0.0, 0.5)[k]
        assert render["frame"] == desktop["frame"] == k and render["frames"] == 3 and render["fps"] == desktop["fps"]
        assert render["size"] == list(size) and render["ssaa"] == 1
        shown, drawn = np.asarray(Image.open(io.BytesIO(shot))), np.asarray(Image.open(frame))
        assert render["animation"]["pixels"] == pixel_digest(shown)
        assert {**desktop["animation"], "id": None, "pixels": None} == {**render["animation"], "id": None, "pixels": None}
        difference = mean_difference(shown, drawn)
        assert (difference <= 2.0).all(), f"frame {k}: mean |page - animate| = {difference} / 255"
    # The panel's record control downloads the frames as a stored zip (and a WebM where the browser can).
    page.fill("input[name=record-frames]", "2")
    with page.expect_download() as download:
        page.click("button[name=record]")
    assert download.value.suggested_filename == "raymarch-frames.zip"
    archive = tmp_path / "frames.zip"
    download.value.save_as(archive)
    with zipfile.ZipFile(archive) as zipped:
        assert zipped.testzip() is None and zipped.namelist() == ["frame_00000.png", "frame_00001.png"]
        assert all(info.compress_type == zipfile.ZIP_STORED for info in zipped.infolist())
        ends = [png_bytes_metadata(zipped.read(name), name)[0].c for name in zipped.namelist()]
    assert ends == [-0.5, 0.5]
    wait_ready(page)
    assert not page.problems, page.problems
    page.close()
