"""The plane curves and the cross sections say what the paper says.

Curve points come from the shaders (the field each pixel evaluates, or the depth of traced rays)
and are checked against the equations written out here in float64, independently of the GLSL.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from raymarch import Camera, Renderer, Scene, Tracing
from raymarch.gl.context import ContextError, create_context
from raymarch.gl.curves import CurveRenderer
from raymarch.gl.sections import SectionRenderer
from raymarch.model.curves import Curve, Style, View2D
from raymarch.model.planes import Plane, matching_curve, parse_angle
from raymarch.model.surfaces import ParameterError

PI = math.pi
GRID = (257, 257)


@pytest.fixture(scope="module")
def ctx():
    try:
        context = create_context("egl")
    except ContextError as error:
        pytest.skip(f"egl backend unavailable here: {error}")
    yield context
    context.release()


@pytest.fixture(scope="module")
def curves(ctx):
    with CurveRenderer(ctx) as renderer:
        yield renderer


@pytest.fixture(scope="module")
def sections(ctx):
    with SectionRenderer(ctx) as renderer:
        yield renderer


def crossings(values: np.ndarray, view: View2D, size) -> np.ndarray:
    """Points (N, 2) where the sampled field changes sign between neighbouring pixel centres,
    placed by linear interpolation, in world coordinates."""
    rows, cols = np.mgrid[0 : size[1], 0 : size[0]].astype(np.float64)
    x, y = view.to_world(cols, rows, size)
    points = []
    for axis in (0, 1):
        a = values
        b = np.roll(values, -1, axis=axis)
        xa, ya = x, y
        xb, yb = np.roll(x, -1, axis=axis), np.roll(y, -1, axis=axis)
        valid = np.ones_like(a, dtype=bool)
        if axis == 0:
            valid[-1, :] = False
        else:
            valid[:, -1] = False
        change = valid & (np.sign(a) != np.sign(b)) & (a != 0) & (b != 0)
        w = a[change] / (a[change] - b[change])
        points.append(np.stack([xa[change] + w * (xb[change] - xa[change]), ya[change] + w * (yb[change] - ya[change])], -1))
    return np.concatenate(points)


def curve_points(curves, curve: Curve, view: View2D, size=GRID) -> np.ndarray:
    data = curves.data(curve, view, size)
    return crossings(data[..., 0].astype(np.float64), view, size)


def oblique_equation(points, s, r, h):
    """cos(kx) + cos(ky) - (1 + cos(s pi) - floor(s) h), k = s pi / r, in float64."""
    k = s * PI / r
    return np.cos(k * points[:, 0]) + np.cos(k * points[:, 1]) - (1.0 + math.cos(s * PI) - math.floor(s) * h)


# -- Lamé ---------------------------------------------------------------------------------------
def test_lame_p1_is_the_tilted_square(curves):
    view = View2D.square(1.3)
    points = curve_points(curves, Curve.lame(1.0, r=1.0), view)
    assert len(points) > 400
    assert np.max(np.abs(np.abs(points).sum(axis=1) - 1.0)) < 1e-4
    # The field is r - (|x| + |y|) exactly; its distance estimate is the distance to the sides.
    data = curves.data(Curve.lame(1.0, r=1.0), view, (64, 64))
    rows, cols = np.mgrid[0:64, 0:64]
    x, y = view.to_world(cols, rows, (64, 64))
    assert np.allclose(data[..., 0], 1.0 - (np.abs(x) + np.abs(y)), atol=2e-6)
    near = np.abs(data[..., 0]) < 0.2
    distance = np.abs(1.0 - np.abs(x) - np.abs(y)) / math.sqrt(2.0) / view.pixel_size((64, 64))
    assert np.allclose(data[..., 2][near], distance[near], rtol=1e-4, atol=1e-3)


@pytest.mark.parametrize("p", [1.5, 2.0, 3.0, 8.0, math.inf])
def test_lame_curves_satisfy_their_equation(curves, p):
    points = curve_points(curves, Curve.lame(p, r=1.5), View2D.square(1.8))
    assert len(points) > 400
    if math.isinf(p):
        residual = np.abs(points).max(axis=1) - 1.5
    else:
        residual = (np.abs(points) ** p).sum(axis=1) ** (1.0 / p) - 1.5
    assert np.max(np.abs(residual)) < 1e-3


# -- the oblique squircle -----------------------------------------------------------------------
@pytest.mark.parametrize("s,h", [(0.25, 0.0), (0.5, 0.0), (0.8, 0.0), (1.0, 0.0), (1.0, 0.7), (1.0, 1.6)])
def test_oblique_squircle_satisfies_its_equation(curves, s, h):
    r = 1.2
    view = View2D.square(2.5)  # several periods for s = 1
    points = curve_points(curves, Curve.oblique(s, r, h), view)
    assert len(points) > 200
    # Linear interpolation between pixel centres 0.02 apart leaves residuals of a few 1e-4.
    assert np.max(np.abs(oblique_equation(points, s, r, h))) < 1e-3
    # The shader evaluates the cancellation-free form, (2/k^2) times the equation's two sides.
    data = curves.data(Curve.oblique(s, r, h), view, (48, 48))
    rows, cols = np.mgrid[0:48, 0:48]
    x, y = view.to_world(cols, rows, (48, 48))
    k = s * PI / r
    expected = 2.0 / k**2 * oblique_equation(np.stack([x.ravel(), y.ravel()], -1), s, r, h).reshape(48, 48)
    assert np.allclose(data[..., 0], expected, atol=2e-5 * r * r)


def test_oblique_squircle_tends_to_the_circle(curves):
    r = 1.0
    view = View2D.square(1.2)
    deviation = []
    for s in (0.5, 0.2, 0.05, 0.01, 0.0):
        points = curve_points(curves, Curve.oblique(s, r), view)
        deviation.append(np.max(np.abs(np.hypot(points[:, 0], points[:, 1]) - r)))
    assert all(a > b for a, b in zip(deviation[:3], deviation[1:4])), deviation
    assert deviation[3] < 2e-4 and deviation[4] < 1e-4, deviation  # s = 0 is the limit circle itself
    assert deviation[0] > 0.05  # s = 1/2 is clearly not a circle


def test_oblique_squircle_at_s1_is_the_tilted_square(curves):
    view = View2D.square(0.98)
    points = curve_points(curves, Curve.oblique(1.0, 1.0), view)
    inside = np.abs(points).max(axis=1) < 0.97
    assert inside.sum() > 300
    assert np.max(np.abs(np.abs(points[inside]).sum(axis=1) - 1.0)) < 5e-4  # interpolation near corners


def test_oblique_squircle_recedes_to_nothing_at_h2(curves):
    r = 1.0
    view = View2D.square(2.0)
    radii = []
    for h in (1.0, 1.5, 1.8, 1.95):
        points = curve_points(curves, Curve.oblique(1.0, r, h), view)
        # Loops around the points (r, r) + 2r Z^2: distance from the nearest one.
        centre = np.round((points - r) / (2 * r)) * 2 * r + r
        rho = np.hypot(*(points - centre).T)
        expected = math.acos(h - 1.0) / PI * r if h <= 2 else 0.0  # on the axis through the centre
        assert rho.max() < 1.5 * expected + 0.01
        radii.append(rho.max())
    assert all(a > b for a, b in zip(radii, radii[1:])), radii
    assert radii[-1] < 0.12 * r
    data = curves.data(Curve.oblique(1.0, r, 2.0), view, GRID)
    assert data[..., 0].min() >= -1e-5, "at h = 2 the field never goes negative: no curve is left"
    assert len(crossings(data[..., 0].astype(np.float64), view, GRID)) == 0
    # Drawn, only pixels at the isolated points (r, r) + 2r Z^2 carry any ink.
    image = curves.render([Curve.oblique(1.0, r, 2.0, color=(1.0, 0.0, 0.0))], view, (128, 128),
                          Style(axes=False), ssaa=1).astype(int)
    ink = np.argwhere(image[..., 1] < 200)
    x, y = view.to_world(ink[:, 1], ink[:, 0], (128, 128))
    lattice = np.hypot(x - (np.round((x - r) / 2) * 2 + r), y - (np.round((y - r) / 2) * 2 + r))
    assert len(ink) <= 4 * 9 and np.all(lattice < 3 * view.pixel_size((128, 128)))


def test_lines_have_constant_pixel_width(curves):
    """The distance estimate near the circle (s = 0) and near an oblique squircle is the
    distance to the curve, so lines come out the same width everywhere."""
    view = View2D.square(1.3)
    size = (128, 128)
    data = curves.data(Curve.oblique(0.0, 1.0), view, size)
    rows, cols = np.mgrid[0:128, 0:128]
    x, y = view.to_world(cols, rows, size)
    true = np.abs(np.hypot(x, y) - 1.0) / view.pixel_size(size)
    near = true < 3.0
    assert np.allclose(data[..., 2][near], true[near], rtol=0.03, atol=0.02)
    # For s = 0.6 compare with a brute-force distance to dense points of the curve.
    points = curve_points(curves, Curve.oblique(0.6, 1.0), view, (513, 513))
    data = curves.data(Curve.oblique(0.6, 1.0), view, size)
    sample = np.argwhere(data[..., 2] < 2.5)[::7]
    sx, sy = view.to_world(sample[:, 1], sample[:, 0], size)
    brute = np.min(np.hypot(sx[:, None] - points[None, :, 0], sy[:, None] - points[None, :, 1]), axis=1)
    brute /= view.pixel_size(size)
    assert np.allclose(data[..., 2][sample[:, 0], sample[:, 1]], brute, atol=0.12)


def test_drawn_panels_have_ink_where_curves_pass(curves):
    view = View2D.square(1.25)
    size = (200, 200)
    style = Style(axes=False)
    image = curves.render([Curve.lame(1.0, color=(0.0, 0.0, 1.0)), Curve.lame(2.0, color=(1.0, 0.0, 0.0))],
                          view, size, style, ssaa=2).astype(int)

    def at(x, y):
        c, r = view.to_pixel(x, y, size)
        return image[int(round(float(r))), int(round(float(c)))]

    assert at(0.5, 0.5)[2] > 150 and at(0.5, 0.5)[0] < 120           # on the tilted square: blue
    assert at(math.sqrt(0.5), math.sqrt(0.5))[0] > 150               # on the circle: red
    assert np.all(at(0.0, 0.0) == 255) and np.all(at(0.6, 0.6) == 255) and np.all(at(1.1, 1.1) == 255)


def test_curve_parameters_are_checked():
    with pytest.raises(ParameterError, match=r"outside \[0, 2\]") as error:
        Curve.oblique(1.0, 1.0, 2.5)
    assert error.value.option == "h"
    with pytest.raises(ParameterError) as error:
        Curve.oblique(1.5)
    assert error.value.option == "s"
    with pytest.raises(ParameterError) as error:
        Curve.lame(0.5)
    assert error.value.option == "p"
    with pytest.raises(ParameterError) as error:
        Curve.lame(2.0, r=0.0)
    assert error.value.option == "r"
    with pytest.raises(ParameterError):
        Curve.oblique(float("nan"))
    with pytest.raises(ParameterError):
        View2D.square(0.0)


def test_too_many_curves_in_one_panel(curves):
    with pytest.raises(ParameterError, match="at most 8"):
        curves.render([Curve.lame(1.0 + i) for i in range(9)], View2D.square(1.0), (16, 16))


# -- cross sections -----------------------------------------------------------------------------
def paper_squircle(z0: float) -> tuple[float, float, float]:
    """docs/math.md §1: the oblique squircle (s, r, h) of the section z = z0 of
    cos x + cos y + cos z = 0."""
    rhs = -math.cos(z0)
    if rhs >= 0.0:
        s = math.acos(rhs - 1.0) / PI
        return s, s * PI, 0.0
    return 1.0, PI, math.cos(z0)


HEIGHTS = [PI, -PI, 2 * PI / 3, PI / 2, PI / 3, 0.0, 0.4, 2.5, 1.9]


@pytest.mark.parametrize("z0", HEIGHTS)
def test_axis_aligned_sections_are_the_papers_squircles(sections, z0):
    scene = Scene()
    s, r, h = paper_squircle(z0)
    for axis in ("z", "x"):
        plane = Plane.axis_aligned(axis, z0)
        match = matching_curve(scene, plane)
        assert match.kind == "oblique"
        assert match.s == pytest.approx(s, abs=1e-12) and match.r == pytest.approx(r, abs=1e-12)
        assert match.h == pytest.approx(h, abs=1e-12)
        view = View2D.square(PI)
        data = sections.data(scene, plane, view, GRID)
        # The section's field on the plane is cos x + cos y + cos z0 at the plane's points.
        rows, cols = np.mgrid[0 : GRID[1], 0 : GRID[0]]
        x, y = view.to_world(cols, rows, GRID)
        assert np.allclose(data[..., 0], np.cos(x) + np.cos(y) + math.cos(z0), atol=2e-6)
        points = crossings(data[..., 0].astype(np.float64), view, GRID)
        assert len(points) > 150
        assert np.max(np.abs(oblique_equation(points, s, r, h))) < 1e-3


def test_triple_cos_sections_match_too():
    plane = Plane.axis_aligned("y", 1.0)
    a = matching_curve(Scene(surface="triple-cos", s=1.0, r=PI, h=1.0), plane)
    b = matching_curve(Scene(), plane)
    assert (a.s, a.r, a.h) == pytest.approx((b.s, b.r, b.h))
    # A Lamé surface's section is a Lamé curve of radius (r^p - |z0|^p)^(1/p).
    lame = matching_curve(Scene(surface="lame", p=3.0, r=2.0), Plane.axis_aligned("z", 1.0))
    assert lame.kind == "lame" and lame.p == 3.0 and lame.r == pytest.approx(7 ** (1 / 3))
    assert matching_curve(Scene(), Plane.parse("1,1,1@0.5")) is None  # no squircle for oblique planes
    assert matching_curve(Scene(surface="mucube"), Plane.axis_aligned("z", 0.3)) is None


def traced_section(renderer, scene: Scene, eye, forward, up, width=129, far=20.0) -> np.ndarray:
    """Points where rays from ``eye`` that stay in the plane through it spanned by ``forward``
    and forward x up hit the surface: a one-row picture whose rays all lie in that plane."""
    fov = math.degrees(2.0 * math.atan(1.0 / width))  # the row spans +-45 degrees
    eye = np.asarray(eye, dtype=np.float64)
    camera = Camera(eye=tuple(eye), target=tuple(eye + np.asarray(forward, dtype=np.float64)), up=up, fov=fov, far=far)
    buffers = renderer.buffers(scene, camera, (width, 1))
    f, right, _ = camera.basis()
    offsets = (2.0 * (np.arange(width) + 0.5) / width - 1.0)  # tan of the angle from forward
    directions = f[None, :] + offsets[:, None] * right[None, :]
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    depth = buffers.depth[0].astype(np.float64)
    hit = np.isfinite(depth)
    return eye[None, :] + depth[hit, None] * directions[hit]


@pytest.fixture(scope="module")
def precise_renderer(ctx):
    renderer = Renderer(ctx=ctx, tracing=Tracing(tolerance=1e-5))
    yield renderer
    renderer.release()


def test_orifice_found_by_tracing_is_the_squircle(precise_renderer):
    """From the centre of the orifice at z = pi, rays in that plane hit the surface on the
    oblique squircle s = 1/2, r = pi/2: cos x + cos y = 1."""
    scene = Scene(bounds=None)
    points = np.concatenate([traced_section(precise_renderer, scene, (0.0, 0.0, PI), d, (0.0, 0.0, 1.0))
                             for d in ((1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0))])
    assert len(points) == 4 * 129, "every ray in the plane meets the orifice's rim"
    assert np.allclose(points[:, 2], PI)
    xy = points[:, :2]
    assert np.max(np.abs(oblique_equation(xy, 0.5, PI / 2, 0.0))) < 2e-4
    # Independently: the squircle's radius along each ray by float64 bisection.
    theta = np.arctan2(xy[:, 1], xy[:, 0])
    lo, hi = np.zeros_like(theta), np.full_like(theta, PI)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        inside = np.cos(mid * np.cos(theta)) + np.cos(mid * np.sin(theta)) > 1.0
        lo, hi = np.where(inside, mid, lo), np.where(inside, hi, mid)
    assert np.allclose(np.hypot(xy[:, 0], xy[:, 1]), lo, atol=2e-4)
    rho = np.hypot(xy[:, 0], xy[:, 1])
    assert rho.max() == pytest.approx(PI / 2, abs=1e-3)  # r, on the axes
    assert rho.min() == pytest.approx(math.sqrt(2) * PI / 3, abs=1e-3)  # on the diagonals


@pytest.mark.parametrize("z0", [2 * PI / 3, PI / 2, PI / 3, 0.0, 2.5])
def test_traced_axis_aligned_sections_are_squircles(precise_renderer, z0):
    scene = Scene(bounds=None)
    s, r, h = paper_squircle(z0)
    # In the plane z = z0, from the plane's point on the z axis, and in the plane x = z0.
    in_z = np.concatenate([traced_section(precise_renderer, scene, (0.0, 0.0, z0), d, (0.0, 0.0, 1.0))
                           for d in ((1, 1, 0), (-1, 1, 0), (0, -1, 0))])
    in_x = np.concatenate([traced_section(precise_renderer, scene, (z0, 0.0, 0.0), d, (1.0, 0.0, 0.0))
                           for d in ((0, 1, 1), (0, -1, 1), (0, 0, -1))])
    assert np.allclose(in_z[:, 2], z0) and np.allclose(in_x[:, 0], z0)
    assert len(in_z) > 100 and len(in_x) > 100
    assert np.max(np.abs(oblique_equation(in_z[:, :2], s, r, h))) < 2e-4
    assert np.max(np.abs(oblique_equation(in_x[:, 1:], s, r, h))) < 2e-4


def test_plane_parsing():
    assert Plane.parse("z=pi/2").origin == pytest.approx((0.0, 0.0, PI / 2))
    assert Plane.parse("x = -2pi/3").axis == "x"
    plane = Plane.parse("1,1,1@0.5")
    assert np.linalg.norm(plane.normal) == pytest.approx(1.0) and plane.offset == pytest.approx(0.5)
    assert np.dot(plane.u, plane.v) == pytest.approx(0.0, abs=1e-12)
    assert Plane.parse("0,0,-2@1").normal == pytest.approx((0.0, 0.0, -1.0))
    assert parse_angle("3*pi/4", "z") == pytest.approx(0.75 * PI)
    for bad in ("w=1", "z=pie", "1,2@3", "0,0,0@1", "nothing"):
        with pytest.raises(ParameterError):
            Plane.parse(bad)
