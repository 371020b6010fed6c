"""Framing (raymarch.model.framing) and the window's pointing: F frames all, B reframes a growing
box, the wheel zooms towards the point under the cursor, a double-click sets the orbit centre,
F11 goes fullscreen, the title follows the scene, the overlay starts hidden behind a fading hint."""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pytest
from raymarch import Camera, Scene
from raymarch.cli.main import build_parser as raymarch_parser
from raymarch.cli.main import main as raymarch
from raymarch.model import animation, extent, fields, framing, navigation
from raymarch.model.planes import Plane
from raymarch.window import controller as controls
from raymarch.window import keys, pointer
from raymarch.window.controller import Controller
from raymarch.window.hud import window_title

from test_window import display, open_viewer  # noqa: F401  (fixtures)

SIZE = (160, 120)


def project(camera: Camera, point, aspect: float) -> tuple[float, float, float]:
    """(x, y) in [-1, 1] across the view and the depth of ``point`` along the view."""
    forward, right, up = camera.basis()
    d = np.subtract(point, camera.eye)
    depth = float(np.dot(d, forward))
    tan = camera.tan_half_fov()
    return float(np.dot(d, right)) / (depth * tan * aspect), float(np.dot(d, up)) / (depth * tan), depth


def corners(half: float):
    return [np.array(c) for c in itertools.product((-half, half), repeat=3)]


DIRECTIONS = [(-8.2, -6.4, -5.4), (1.0, 0.0, 0.0), (0.3, -1.0, -0.2), (-1.0, -1.0, -1.0), (0.0, 0.2, -1.0)]


@pytest.mark.parametrize("direction", DIRECTIONS)
@pytest.mark.parametrize("aspect", [4.0 / 3.0, 0.5, 2.5])
def test_frame_box_fits_every_corner_tightly(direction, aspect):
    half = math.pi
    camera = framing.frame_box(half, direction, (0.0, 0.0, 1.0), 45.0, aspect)
    assert np.allclose(camera.target, 0.0)
    assert np.allclose(camera.basis()[0], np.asarray(direction) / np.linalg.norm(direction))
    assert not framing.inside_box(camera.eye, half) and camera.far > camera.distance() + math.sqrt(3) * half
    spans = [project(camera, c, aspect) for c in corners(half)]
    reach = max(max(abs(x), abs(y)) for x, y, depth in spans)
    assert all(depth > 0 for _, _, depth in spans)
    # Inside the view, with the margin left over, and touching it: not further than needed.
    assert reach == pytest.approx(1.0 / (1.0 + framing.MARGIN), rel=1e-9)


def test_frame_box_refuses_bad_input():
    with pytest.raises(framing.ParameterError):
        framing.frame_box(0.0, (1, 0, 0))
    with pytest.raises(framing.ParameterError):
        framing.frame_box(1.0, (0, 0, 0))
    with pytest.raises(framing.ParameterError):
        framing.frame_box(1.0, (0, 0, 1), up=(0, 0, 1))
    with pytest.raises(framing.ParameterError):
        framing.frame_box(1.0, (1, 0, 0), aspect=0.0)


def view_span(camera: Camera, points, aspect: float) -> tuple[float, float, float, float]:
    """The least and greatest x and y of ``points`` in the view, in [-1, 1] across it."""
    forward, right, up = camera.basis()
    d = np.asarray(points, dtype=np.float64) - camera.eye
    depth, tan = d @ forward, camera.tan_half_fov()
    x, y = d @ right / (depth * tan * aspect), d @ up / (depth * tan)
    return float(x.min()), float(x.max()), float(y.min()), float(y.max())


@pytest.mark.parametrize("direction", DIRECTIONS)
@pytest.mark.parametrize("aspect", [4.0 / 3.0, 0.75, 10.0 / 3.0])
def test_frame_points_centres_the_points_and_fills_the_limiting_axis(direction, aspect):
    rng = np.random.default_rng(7)
    points = rng.normal(size=(300, 3)) * (1.0, 2.5, 0.4) + (3.0, -1.0, 2.0)
    camera = framing.frame_points(points, direction, (0.0, 0.0, 1.0), 45.0, aspect)
    assert np.allclose(camera.basis()[0], np.asarray(direction) / np.linalg.norm(direction))
    assert camera.fov == 45.0 and camera.up == (0.0, 0.0, 1.0)
    x0, x1, y0, y1 = view_span(camera, points, aspect)
    assert x0 == pytest.approx(-x1, abs=1e-9) and y0 == pytest.approx(-y1, abs=1e-9)  # centred on both axes
    reach = 1.0 - 2.0 * framing.FRAME_MARGIN  # 5 % of the picture free on each side of the limiting axis
    assert max(x1, y1) == pytest.approx(reach, rel=1e-9) and min(x1, y1) <= reach + 1e-9
    assert all(project(camera, p, aspect)[2] > 0 for p in points)
    assert camera.far > max(np.linalg.norm(points - camera.eye, axis=1))
    assert framing.frame_points(points[:1], direction) is None  # one point has no size to fit


def test_frame_points_with_a_pivot_puts_the_target_on_its_vertical_line():
    rng = np.random.default_rng(3)
    points = rng.uniform(-1.0, 1.0, size=(200, 3)) + (0.5, 0.2, -0.3)
    pivot = np.array([0.5, 0.2, -0.3])
    camera = framing.frame_points(points, (-8.2, -6.4, -5.4), (0.0, 0.0, 1.0), 45.0, 1.0, pivot=pivot)
    assert np.allclose(np.asarray(camera.target)[:2], pivot[:2], atol=1e-9)
    x0, x1, y0, y1 = view_span(camera, points, 1.0)
    assert max(abs(x0), x1, abs(y0), y1) <= 1.0 - 2.0 * framing.FRAME_MARGIN + 1e-9


def test_frame_points_refuses_bad_input():
    with pytest.raises(framing.ParameterError):
        framing.frame_points(np.zeros((0, 3)), (1, 0, 0))
    with pytest.raises(framing.ParameterError):
        framing.frame_points(np.array([[0.0, 0.0, np.nan], [1.0, 1.0, 1.0]]), (1, 0, 0))
    with pytest.raises(framing.ParameterError):
        framing.frame_points(np.eye(3), (1, 0, 0), aspect=0.0)
    with pytest.raises(framing.ParameterError):
        framing.frame_points(np.eye(3), (0, 0, 1), up=(0, 0, 1))


def test_drawn_points_bound_what_is_drawn():
    def box(scene):
        points = extent.drawn_points(scene)
        return points.min(axis=0), points.max(axis=0)

    for scene in (Scene(), Scene(surface="gyroid"), Scene(surface="iwp", solid="positive", c=-1.0),
                  Scene(surface="schwarz-d", thickness=0.02), Scene(surface="mucube"), Scene(surface="minimal-p")):
        low, high = box(scene)  # they fill their cell
        assert np.allclose(low, -math.pi) and np.allclose(high, math.pi), scene.surface
    low, high = box(Scene(c=2.5))  # the blob around the origin: cos x = 0.5 on the axes
    assert np.allclose(low, -math.pi / 3, atol=2e-3) and np.allclose(high, math.pi / 3, atol=2e-3)
    low, high = box(Scene(surface="lame", r=0.5, bounds=0.6))
    assert np.allclose(low, -0.5, atol=1e-3) and np.allclose(high, 0.5, atol=1e-3)
    low, high = box(Scene(surface="lame", r=2.0, p=math.inf))  # no box: the cube [-r, r]^3 itself
    assert np.allclose(low, -2.0, atol=1e-6) and np.allclose(high, 2.0, atol=1e-6)
    low, high = box(Scene(c=2.9, bounds=30.0))  # many periods: the corner cubes bound the blobs at 2 pi k
    blob = math.acos(0.9)
    assert np.allclose(high, 8 * math.pi + blob, atol=3e-3) and np.allclose(low, -high)
    # A blob far smaller than a grid step, off the grid: found where the Lipschitz bound says it may be.
    low, high = box(Scene(surface="formula", formula="cos(x - 0.05) + cos(y) + cos(z)", c=2.9999))
    assert np.allclose((low + high) / 2, (0.05, 0.0, 0.0), atol=1e-3) and np.all(high - low < 0.05)
    assert extent.drawn_points(Scene(bounds=0.05)) is None  # f > 0 all over the box: nothing drawn
    assert extent.drawn_points(Scene(bounds=None)) is None  # the unbounded lattice


@pytest.mark.parametrize("scene", [Scene(surface="gyroid", thickness=0.3), Scene(surface="iwp", solid="negative"),
                                   Scene(surface="minimal-g", c=0.2), Scene(surface="mucube"),
                                   Scene(surface="triple-cos", h=2.0), Scene(surface="lame", p=1.5)])
def test_the_grid_field_is_the_drawn_field(scene):
    axes = tuple(np.linspace(-1.0 - k, 1.3 + k, 6 + k) for k in range(3))
    values, _ = extent.field_on_grid(scene, fields.drawn_field(scene), axes)
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    assert np.allclose(values, fields.drawn_field(scene).value(points), atol=1e-12)


def test_frame_scene_keeps_the_direction_and_frames_what_is_drawn_or_the_origin():
    camera = Camera(eye=(3.0, -9.0, 2.0), target=(1.0, 1.0, 0.5), fov=40.0)
    for scene in (Scene(bounds=2.5), Scene(), Scene(surface="lame", r=2.0), Scene(c=2.5, bounds=2.0)):
        framed = framing.frame_scene(scene, camera, 1.5)
        assert np.allclose(framed.basis()[0], camera.basis()[0]) and framed.fov == 40.0 and framed.up == camera.up
        x0, x1, y0, y1 = view_span(framed, extent.drawn_points(scene), 1.5)
        assert x0 == pytest.approx(-x1, abs=1e-6) and y0 == pytest.approx(-y1, abs=1e-6)
        assert max(x1, y1) == pytest.approx(1.0 - 2.0 * framing.FRAME_MARGIN, rel=1e-6)
    unbounded = framing.frame_scene(Scene(bounds=None), camera, 1.5)
    assert unbounded.distance() == pytest.approx(framing.UNBOUNDED_DISTANCE) == pytest.approx(Camera().distance())
    # Nothing drawn in the box: the whole box is framed, as before.
    empty = framing.frame_scene(Scene(bounds=0.05), camera, 1.5)
    assert empty == camera.replace(eye=empty.eye, target=(0.0, 0.0, 0.0), far=empty.far)
    assert empty.distance() == pytest.approx(framing.fit_distance(0.05, camera.basis()[0], camera.up, 40.0, 1.5))
    # The default camera: the default direction, framed; the lattice keeps it.
    default = framing.default_camera(Scene(surface="gyroid"), 4.0 / 3.0)
    assert np.allclose(default.basis()[0], Camera().basis()[0]) and default != Camera()
    assert framing.default_camera(Scene(bounds=None), 4.0 / 3.0) == Camera()


def test_frame_motion_keeps_every_frame_of_a_sweep_and_an_orbit_in_view():
    scenes = [Scene(c=c) for c in (2.9, 1.5, 0.0)]
    camera = framing.frame_motion(scenes, Camera(), 1.0)
    points = np.concatenate([extent.drawn_points(s) for s in scenes])
    x0, x1, y0, y1 = view_span(camera, points, 1.0)
    assert max(abs(x0), x1, abs(y0), y1) == pytest.approx(1.0 - 2.0 * framing.FRAME_MARGIN, abs=2e-3)
    turns = [0.0, 45.0, 90.0, 180.0, 270.0]
    orbiting = framing.frame_motion([Scene(surface="gyroid")], Camera(), 4.0 / 3.0, turns)
    points = extent.drawn_points(Scene(surface="gyroid"))
    for turn in turns:
        turned = animation.orbit_camera(orbiting, turn)
        x0, x1, y0, y1 = view_span(turned, points, 4.0 / 3.0)
        assert max(abs(x0), x1, abs(y0), y1) <= 1.0 - 2.0 * framing.FRAME_MARGIN + 2e-3, turn


def test_the_page_and_the_animator_start_from_the_same_framing():
    from raymarch.cli.animate import build_animation
    from raymarch.web.page import page_config

    scene = Scene(surface="gyroid")
    config = page_config(scene, None, SIZE)  # the page's "reset view" goes back to this camera
    assert Camera.from_dict(config["camera"]) == framing.default_camera(scene, SIZE[0] / SIZE[1])
    assert Camera.from_dict(page_config(scene, Camera(eye=(7.0, 6.0, 5.0)), SIZE)["camera"]) == Camera(eye=(7.0, 6.0, 5.0))
    # A sweep whose surface grows: the camera shows its last frame whole, not only its first.
    parsed = raymarch_parser().parse_args(["animate", "--surface", "schwarz", "--c", "2.9", "--param", "c",
                                           "--from", "2.9", "--to", "0", "--frames", "5", "--size", "160x120"])
    sweep, _ = build_animation(parsed)
    last = extent.drawn_points(sweep.frame(4).scene)
    x0, x1, y0, y1 = view_span(sweep.frame(4).camera, last, 4.0 / 3.0)
    assert max(abs(x0), x1, abs(y0), y1) == pytest.approx(1.0 - 2.0 * framing.FRAME_MARGIN, abs=3e-3)


# -- real renders: what is drawn is in frame, centred, with even margins ----------------------------
def margins(hit: np.ndarray) -> dict[str, float]:
    """The free fraction of the picture on each side of the hits, and the fraction they cover."""
    height, width = hit.shape
    rows, cols = np.nonzero(hit.any(axis=1))[0], np.nonzero(hit.any(axis=0))[0]
    return {"top": rows[0] / height, "bottom": (height - 1 - rows[-1]) / height, "left": cols[0] / width,
            "right": (width - 1 - cols[-1]) / width, "cover": float(hit.mean())}


FRAMED = [
    ("schwarz", [], "160x120"),
    ("gyroid", ["--surface", "gyroid"], "160x120"),
    ("gyroid portrait", ["--surface", "gyroid"], "120x160"),
    ("gyroid wide", ["--surface", "gyroid"], "200x60"),
    ("schwarz-d", ["--surface", "schwarz-d"], "160x120"),
    ("iwp", ["--surface", "iwp"], "160x120"),
    ("iwp wide", ["--surface", "iwp"], "200x60"),
    ("fischer-koch-s", ["--surface", "fischer-koch-s"], "160x120"),
    ("lidinoid", ["--surface", "lidinoid"], "160x120"),
    ("split-p", ["--surface", "split-p"], "120x160"),
    ("minimal-p", ["--surface", "minimal-p"], "160x120"),
    ("mucube", ["--surface", "mucube"], "160x120"),
    ("small lame", ["--surface", "lame", "--r", "0.5", "--bounds", "0.6"], "160x120"),
    ("small lame portrait", ["--surface", "lame", "--r", "0.5", "--bounds", "0.6"], "120x160"),
    ("solid", ["--surface", "gyroid", "--solid", "positive"], "160x120"),
    ("sheet", ["--surface", "schwarz-d", "--thickness", "0.2"], "120x160"),
    ("blob", ["--c", "2.5"], "160x120"),
    ("two cells", ["--bounds", "6.2832"], "200x60"),
    ("sham octahedron", ["--surface", "triple-cos", "--r", "2", "--h", "0", "--bounds", "2.2"], "160x120"),
]


@pytest.mark.parametrize("options,size", [case[1:] for case in FRAMED], ids=[case[0] for case in FRAMED])
def test_a_render_without_eye_frames_what_is_drawn(options, size, tmp_path):
    out = tmp_path / "depth.npy"
    assert raymarch(["render", *options, "--size", size, "--aov", "depth", "-o", str(out), "--quiet"]) == 0
    hit = np.isfinite(np.load(out))
    assert hit.any()
    m = margins(hit)
    assert min(m["top"], m["bottom"], m["left"], m["right"]) >= 0.02, m  # never at the border
    assert abs(m["top"] - m["bottom"]) <= 0.03 and abs(m["left"] - m["right"]) <= 0.03, m  # centred
    # The limiting axis keeps its 5 % on each side (to a pixel or two), the other at least that.
    assert min(m["top"] + m["bottom"], m["left"] + m["right"]) <= 2 * framing.FRAME_MARGIN + 0.035, m
    width, height = (int(v) for v in size.split("x"))
    assert m["cover"] >= (0.15 if width / height <= 4 / 3 else 0.08), m


# -- the controller, without a window -------------------------------------------------------------
def tap(c: Controller, key: int, mods: int = 0) -> None:
    c.on_key(None, key, 0, keys.PRESS, mods)
    c.on_key(None, key, 0, keys.RELEASE, mods)


def test_f_frames_all_and_g_flies():
    camera = Camera(eye=(1.0, 0.5, 0.3), target=(2.0, 1.0, 0.0))
    c = Controller(Scene(), camera, SIZE)
    tap(c, keys.KEY_F)
    assert c.camera == framing.frame_scene(Scene(), camera, SIZE[0] / SIZE[1])
    assert not c.fly_mode
    tap(c, keys.KEY_G)
    assert c.fly_mode


def test_b_reframes_when_the_box_grows_and_never_leaves_the_eye_inside():
    c = Controller(Scene(), Camera(), SIZE)
    seen = []
    for _ in range(8):
        before = c.camera
        tap(c, keys.KEY_B)
        half = c.scene.clip_half_size()
        seen.append(half)
        assert not framing.inside_box(c.camera.eye, half), (half, c.camera.eye)
        if half is not None and half > math.pi:  # it grew: the whole box is in view again
            assert c.camera == framing.frame_scene(c.scene, before, c.aspect)
    assert None in seen and 3.0 * math.pi in seen
    # Unbounded, with the eye inside the first cell: the cell's box must not swallow the camera.
    c = Controller(Scene(bounds=None), Camera(eye=(0.5, 0.2, 0.1), target=(5.0, 0.0, 0.0)), SIZE)
    tap(c, keys.KEY_B)
    assert c.scene.clip_half_size() == math.pi and not framing.inside_box(c.camera.eye, math.pi)


def test_wheel_zooms_towards_the_point_under_the_cursor():
    pivot = np.array([1.0, -0.5, 0.8])
    c = Controller(Scene(), Camera(), SIZE, picker=lambda x, y: pivot)
    aspect = c.aspect
    before = project(c.camera, pivot, aspect)[:2]
    c.on_cursor_pos(None, 30.0, 40.0)
    c.on_scroll(None, 0.0, 2.0)
    reach = np.linalg.norm(np.subtract(c.camera.eye, pivot))
    c.update(5.0)
    assert np.linalg.norm(np.subtract(c.camera.eye, pivot)) == pytest.approx(reach * controls.ZOOM_PER_NOTCH ** 2)
    assert project(c.camera, pivot, aspect)[:2] == pytest.approx(before, abs=1e-9)  # stays where it was
    assert np.allclose(c.camera.basis()[0], Camera().basis()[0])  # the view direction is kept
    # On the sky the zoom goes towards the target, as before.
    c = Controller(Scene(), Camera(), SIZE, picker=lambda x, y: None)
    c.on_cursor_pos(None, 1.0, 1.0)
    c.on_scroll(None, 0.0, -1.0)
    c.update(5.0)
    assert np.allclose(c.camera.target, 0.0) and c.camera.distance() == pytest.approx(Camera().distance() / 0.85)


def test_zoom_glide_does_not_depend_on_the_frame_rate():
    def zoomed(dts):
        c = Controller(Scene(), Camera(), SIZE, picker=lambda x, y: np.array([0.5, 0.5, 0.5]))
        c.on_cursor_pos(None, 10.0, 10.0)
        c.on_scroll(None, 0.0, 3.0)
        for dt in dts:
            c.update(dt)
        return np.array(c.camera.eye)

    assert np.allclose(zoomed([0.1]), zoomed([0.01] * 10), atol=1e-12)


def test_zoom_stops_short_of_the_point():
    c = Controller(Scene(), Camera(), SIZE, picker=lambda x, y: np.array([0.0, 0.0, 0.0]))
    c.on_cursor_pos(None, 10.0, 10.0)
    for _ in range(200):
        c.on_scroll(None, 0.0, 5.0)
    c.settle()
    assert c.camera.distance() >= 0.999 * navigation.MIN_DISTANCE


def test_double_click_sets_the_orbit_centre():
    point = np.array([0.7, -0.2, 1.1])
    c = Controller(Scene(), Camera(), SIZE, picker=lambda x, y: point)
    click = lambda: (c.on_mouse_button(None, keys.MOUSE_BUTTON_LEFT, keys.PRESS, 0),  # noqa: E731
                     c.on_mouse_button(None, keys.MOUSE_BUTTON_LEFT, keys.RELEASE, 0))
    c.on_cursor_pos(None, 50.0, 50.0)
    click()
    c.update(pointer.DOUBLE_CLICK_S + 0.1)
    click()  # too late after the first: no double-click
    assert c.camera == Camera()
    c.update(0.1)
    click()
    assert np.allclose(c.camera.target, point) and c.camera.eye == Camera().eye
    # A drag between the presses is no click; the sky has nothing to orbit about.
    c = Controller(Scene(), Camera(), SIZE, picker=lambda x, y: None)
    c.on_cursor_pos(None, 50.0, 50.0)
    click()
    click()
    assert c.camera == Camera() and "nothing under the cursor" in c.current_message


def test_cut_depth_follows_the_cut_view():
    scene = Scene()  # the box [-pi, pi]^3
    plane = Plane.parse("z=1")
    eye, ray = np.array([0.0, 0.0, 10.0]), np.array([0.0, 0.0, -1.0])
    assert pointer.cut_depth(scene, plane, eye, ray, 9.5, 100.0) == pytest.approx(9.0)  # hit cut away: the sheet
    assert pointer.cut_depth(scene, plane, eye, ray, math.inf, 100.0) == pytest.approx(9.0)
    below = np.array([0.0, 0.0, -5.0])
    assert pointer.cut_depth(scene, plane, below, -ray, 4.0, 100.0) == 4.0  # kept side, before the sheet
    outside = np.array([10.0, 0.0, 10.0])
    assert pointer.cut_depth(scene, plane, outside, ray, math.inf, 100.0) == math.inf  # the sheet ends at the box


def test_title_names_the_surface_and_its_parameters():
    assert window_title(Scene(c=0.3)) == "raymarch: schwarz c = 0.3"
    assert window_title(Scene(surface="triple-cos", h=2.5)) == "raymarch: triple-cos s = 1, r = 3.142, h = 2.5"
    assert window_title(Scene(surface="lame", p=math.inf)).endswith("p = inf, r = 3.142")
    assert window_title(Scene(surface="mucube")) == "raymarch: mucube"


# -- the window ---------------------------------------------------------------------------------
def test_window_picks_the_surface_and_zooms_towards_it(open_viewer):  # noqa: F811
    viewer = open_viewer(Scene(), Camera())
    c = viewer.controller
    viewer.step(full=True)
    x, y = 0.3 * c.view_size[0], 0.6 * c.view_size[1]
    point = viewer.pick(x, y)
    assert point is not None and np.all(np.abs(point) <= math.pi + 1e-4)
    assert abs(np.cos(point).sum()) < 1e-2 or np.max(np.abs(point)) == pytest.approx(math.pi, abs=1e-3)  # f = 0, or a cap
    assert viewer.pick(2.0, 2.0) is None  # the sky in the corner
    before = project(c.camera, point, c.aspect)[:2]
    c.on_cursor_pos(viewer.window, x, y)
    c.on_scroll(viewer.window, 0.0, 3.0)
    c.update(5.0)
    assert project(c.camera, point, c.aspect)[:2] == pytest.approx(before, abs=1e-6)
    assert np.linalg.norm(np.subtract(c.camera.eye, point)) < np.linalg.norm(np.subtract(Camera().eye, point))


def test_window_title_hint_and_fullscreen(open_viewer, monkeypatch):  # noqa: F811
    import glfw

    viewer = open_viewer(Scene(c=0.3))
    c = viewer.controller
    assert viewer.title == "raymarch: schwarz c = 0.3" and not c.overlay_visible
    frames = []
    real_swap = glfw.swap_buffers
    monkeypatch.setattr(glfw, "swap_buffers", lambda w: (frames.append(viewer.read_screen()), real_swap(w)))
    viewer.step(full=True, dt=0.0)
    with_hint = frames[-1]
    assert c.hint_alpha == 1.0
    viewer.step(dt=controls.HINT_S - 0.5 * controls.HINT_FADE_S)
    assert 0.0 < c.hint_alpha < 1.0 and viewer._shown_hint == c.hint_alpha
    viewer.step(dt=controls.HINT_FADE_S)
    assert c.hint_alpha == 0.0 and not viewer._needs_work()
    plain = frames[-1]
    assert np.abs(with_hint.astype(int) - plain.astype(int))[:30, :90].max() > 20  # the hint was there, top left
    press = lambda key: (c.on_key(viewer.window, key, 0, glfw.PRESS, 0), c.on_key(viewer.window, key, 0, glfw.RELEASE, 0))  # noqa: E731
    press(glfw.KEY_UP)
    viewer.step(dt=0.0)
    assert viewer.title == "raymarch: schwarz c = 0.4"
    if hasattr(glfw, "get_window_title"):
        try:
            assert glfw.get_window_title(viewer.window) == "raymarch: schwarz c = 0.4"
        except (NotImplementedError, AttributeError):  # a libglfw older than 3.4
            pass
    size = viewer.display.window_size
    press(glfw.KEY_F11)
    viewer.step(dt=0.0)
    assert viewer.display.fullscreen
    deadline = time.monotonic() + 10
    while viewer.fb_size == SIZE and time.monotonic() < deadline:
        viewer.step(dt=0.0)
    mode = glfw.get_video_mode(glfw.get_primary_monitor())
    assert viewer.fb_size == (mode.size.width, mode.size.height)  # the screen's video mode
    press(glfw.KEY_F11)
    viewer.step(dt=0.0)
    assert not viewer.display.fullscreen
    while viewer.display.window_size != size and time.monotonic() < deadline:
        viewer.step(dt=0.0)
    assert viewer.display.window_size == size
