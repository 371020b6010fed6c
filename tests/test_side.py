"""Which side of a sheet or solid a hit is seen from, against an independent float64 reference.

The rule (docs/surfaces.md): the `side` AOV is the sign of f − c on the eye's side of the hit,
for the bare surface, a sheet and a solid alike. A sheet |f − c| < T is then +1 on the face that
bounds f > c + T and −1 on the face that bounds f < c − T; a solid f > c seen from outside is
−1 and f < c is +1, as the bare surface seen from those regions. Caps are 2.

For every hit pixel the reference places the hit from the renderer's depth, steps BACK towards
the eye along the float64 ray and evaluates the hand-written field of tests/reference_nodal.py
there; caps are where the ray enters the clip box inside the solid. The two colours follow the
same rule: with pure red and blue for the two sides, each pixel's dominant channel is its side.
"""

from __future__ import annotations

import numpy as np
import pytest
from raymarch import Camera, Renderer, Scene
from raymarch.gl.context import create_context
from raymarch.gl.sections import SectionRenderer
from raymarch.model.planes import Plane, SectionStyle

import reference as ref
import reference_nodal as nodal_ref

SIZE = (64, 48)
BACK = 1e-2  # world units in front of the hit, towards the eye, where f − c is read


def drawn(h: np.ndarray, scene: Scene) -> np.ndarray:
    """The field positive inside the sheet or solid, from h = f − c."""
    if scene.thickness > 0.0:
        return scene.thickness - np.abs(h)
    return -h if scene.solid == "negative" else h


def expected_side(scene: Scene, camera: Camera, depth: np.ndarray) -> np.ndarray:
    """Per pixel: the sign of f − c just in front of the hit (±1), 2 on a cap, 0 on a miss."""
    fn = nodal_ref.BUILTINS[scene.surface]
    origin, dirs = ref.rays(camera.eye, camera.target, camera.up, camera.fov, *SIZE)
    eye = np.asarray(origin, dtype=np.float64)
    hit = np.isfinite(depth)
    t = depth.astype(np.float64)
    front = eye + (t[hit] - BACK)[:, None] * dirs[hit]
    side = np.zeros(depth.shape)
    side[hit] = np.where(nodal_ref.evaluate(fn, front) - scene.c >= 0.0, 1.0, -1.0)
    bounds = scene.clip_half_size()
    if bounds is not None and (scene.thickness > 0.0 or scene.solid is not None):
        with np.errstate(divide="ignore", invalid="ignore"):
            a, b = (-bounds - eye) / dirs, (bounds - eye) / dirs
        entry = np.max(np.minimum(a, b), axis=-1)
        inside = drawn(nodal_ref.evaluate(fn, eye + np.maximum(entry, 0.0)[..., None] * dirs) - scene.c, scene) > 0.0
        side[hit & (entry > 0.0) & inside] = 2.0
    return side


def check(renderer: Renderer, scene: Scene, camera: Camera) -> np.ndarray:
    """The side AOV of the view, checked against the reference on the hit pixels; returned."""
    depth = renderer.render(scene, camera, SIZE, "depth")
    side = renderer.render(scene, camera, SIZE, "side")
    hit = np.isfinite(depth)
    assert hit.mean() > 0.2, "the view should show the surface"
    np.testing.assert_array_equal(side[~hit], 0.0)
    assert set(np.unique(side[hit])) <= {-1.0, 1.0, 2.0}
    expected = expected_side(scene, camera, depth)
    agree = np.mean(side[hit] == expected[hit])
    assert agree > 0.99, f"side agrees with the reference on {agree:.4f} of hit pixels"
    return side


EYE = Camera(eye=(7.0, 5.5, 4.5))
INSIDE_SHEET = Camera(eye=(0.05, 0.03, 0.02), target=(-6.0, 1.0, 2.0), fov=90.0, far=9.0)


@pytest.mark.parametrize("scene, camera", [
    (Scene(surface="gyroid", thickness=0.3), EYE),
    (Scene(surface="schwarz-d", thickness=0.15, c=0.2), Camera(eye=(-6.0, 5.0, -6.5), fov=40.0)),
    (Scene(surface="gyroid", thickness=0.4, bounds=None), INSIDE_SHEET),
], ids=["gyroid-sheet", "d-sheet-offset", "gyroid-sheet-from-inside"])
def test_the_two_faces_of_a_sheet_are_told_apart(renderer, scene: Scene, camera: Camera) -> None:
    side = check(renderer, scene, camera)
    for face in (-1.0, 1.0):
        assert np.mean(side == face) > 0.05, f"the face {face:+.0f} should show"


@pytest.mark.parametrize("solid, seen", [("positive", -1.0), ("negative", 1.0)])
def test_a_solid_seen_from_outside_is_the_bare_surface_seen_from_there(renderer, solid: str, seen: float) -> None:
    scene = Scene(surface="gyroid", solid=solid, c=0.3)
    side = check(renderer, scene, EYE)
    surface = side[(side == 1.0) | (side == -1.0)]
    assert surface.size > 0.05 * side.size and np.all(surface == seen)
    assert np.any(side == 2.0), "the caps should show"
    # Off the caps the solid's boundary is the bare surface's first crossing, seen alike.
    bare = renderer.render(scene.replace(solid=None), EYE, SIZE, "side")
    faces = side == seen
    assert np.mean(bare[faces] == seen) > 0.99


def test_a_solid_seen_from_inside_is_its_own_sign(renderer) -> None:
    scene = Scene(surface="gyroid", solid="positive", c=-0.5, bounds=None)
    camera = Camera(eye=(0.05, 0.03, 0.02), target=(6.0, 2.0, 1.0), fov=70.0, far=9.0)
    side = check(renderer, scene, camera)
    assert np.all(side[side != 0.0] == 1.0)  # f(eye) ≈ 0.1 > c: inside, f > c on the eye's side


RED, BLUE, GREEN = (1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, 1.0, 0.0)


def colour_side(picture: np.ndarray) -> np.ndarray:
    """+1 where red dominates, −1 where blue does, 0 where neither clearly does."""
    rgb = picture[..., :3].astype(np.int32)
    red_minus_blue = rgb[..., 0] - rgb[..., 2]
    return np.where(red_minus_blue > 8, 1.0, np.where(red_minus_blue < -8, -1.0, 0.0))


def test_the_two_colours_follow_the_side(renderer) -> None:
    scene = Scene(surface="gyroid", thickness=0.3, color_positive=RED, color_negative=BLUE, cap_color=GREEN)
    depth = renderer.render(scene, EYE, SIZE, "depth")
    expected = expected_side(scene, EYE, depth)
    coloured = colour_side(renderer.render(scene, EYE, SIZE, "color"))
    faces = (expected == 1.0) | (expected == -1.0)
    clear = faces & (coloured != 0.0)
    assert clear.sum() > 0.9 * faces.sum()
    assert np.mean(coloured[clear] == expected[clear]) > 0.99
    assert set(np.unique(coloured[clear])) == {-1.0, 1.0}


def cut_side(scene: Scene, camera: Camera, z0: float, step: float = 0.01) -> np.ndarray:
    """Per pixel of the cut z <= z0 (no caps): the sign of f − c just in front of the first
    crossing of the drawn field, from float64 sampling every ``step`` and bisection; 0 on a miss."""
    fn = nodal_ref.BUILTINS[scene.surface]
    origin, dirs = ref.rays(camera.eye, camera.target, camera.up, camera.fov, *SIZE)
    eye, d = np.asarray(origin, dtype=np.float64), dirs.reshape(-1, 3)
    bounds = scene.clip_half_size()
    assert bounds is not None
    with np.errstate(divide="ignore", invalid="ignore"):
        a, b = (-bounds - eye) / d, (bounds - eye) / d
        plane = (z0 - eye[2]) / d[:, 2]
    t0, t1 = np.max(np.minimum(a, b), axis=1), np.min(np.maximum(a, b), axis=1)
    t0 = np.where(d[:, 2] < 0.0, np.maximum(t0, plane), t0)
    t1 = np.where(d[:, 2] > 0.0, np.minimum(t1, plane), t1)
    g = lambda t, i: drawn(nodal_ref.evaluate(fn, eye + t[..., None] * d[i, None, :]) - scene.c, scene)  # noqa: E731
    side = np.zeros(len(d))
    for i in np.nonzero(t0 < t1)[0]:
        ts = np.append(np.arange(t0[i], t1[i], step), t1[i])
        values = g(ts, i)
        change = np.nonzero(np.sign(values[1:]) != np.sign(values[0]))[0]
        if not len(change):
            continue
        lo, hi = ts[change[0]], ts[change[0] + 1]
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if np.sign(g(np.array(mid), i)) == np.sign(values[0]) else (lo, mid)
        front = eye + max(lo - BACK, ts[0]) * d[i]
        side[i] = 1.0 if nodal_ref.evaluate(fn, front) - scene.c >= 0.0 else -1.0
    return side.reshape(SIZE[1], SIZE[0])


def test_a_cut_colours_a_sheet_by_the_same_rule() -> None:
    grey = (0.5, 0.5, 0.5)  # neither red nor blue: the sky tells nothing
    scene = Scene(surface="gyroid", thickness=0.3, color_positive=RED, color_negative=BLUE, sky_top=grey, sky_bottom=grey)
    ctx = create_context()
    try:
        with SectionRenderer(ctx) as sections:
            picture = sections.cut(scene, EYE, Plane.axis_aligned("z", 1.0), SIZE, style=SectionStyle(sheet_alpha=0.0), ssaa=1)
    finally:
        ctx.release()
    coloured, expected = colour_side(picture), cut_side(scene, EYE, 1.0)
    clear = (expected != 0.0) & (coloured != 0.0)
    assert clear.sum() > 0.8 * np.sum(expected != 0.0) and clear.mean() > 0.2
    assert np.mean(coloured[clear] == expected[clear]) > 0.99
    assert set(np.unique(coloured[clear])) == {-1.0, 1.0}
