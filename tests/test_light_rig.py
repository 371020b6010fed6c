"""The default light rig (key, fill, rim, hemisphere ambient) makes differently facing faces
read differently, and the shaded colour is the rig's closed form of normal, view and lights.

The rig (shaders/lib/shade.glsl, docs/guide.md "Light"), with n the normal turned to the eye,
v = -rd, f, r, u the camera's forward, right and up, l the key (towards the light):

    key  = max((n.l + 0.10) / 1.10, 0) * visibility          (the shadow ray's; 0 facing away)
    fill = max(n.F, 0),  F = normalize(-max(|l.f|, 0.3) f - (l.r) r - 0.2 (l.u) u)
    rim  = (1 - n.v)^4 (0.06 + 0.6 max(n.R, 0)) ao sky,  R = normalize(0.75 f + 0.6 u - 0.3 sign(l.r) r)
    hemi = mix(GROUND, SKY, (1 + n.u) / 2)
    colour = base (0.9 key mix(0.6, 1, ao) + (0.12 fill + hemi) ao) + 0.25 key (n.h)^48 + rim

The reference below is written here in float64 from that formula, not taken from the shader.
Moving frames take no occlusion directions (ao = 1), so a moving frame is a closed form of the
AOVs except where (a) the key's shadow ray sees a penumbra (visibility strictly between 0 and 1:
its value is read from the shadow AOV, and the penumbra's pixels are left out in case the two
programs round it differently), and (b) a grazing pixel (1 - n.v > 0.3) traces the rim's
reflection, whose outcome (`sky`, 1 or 0) no AOV shows: there the nearer of the two closed
forms is taken. Caps are left out (none of these views has any).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from raymarch import Camera, Scene

import reference as ref

SIZE = (96, 96)
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])
MARGIN = 0.08  # relative difference of mean luminance between every two face groups

# The rig's constants, as docs/guide.md states them.
KEY_WEIGHT, KEY_WRAP, FILL_WEIGHT = 0.90, 0.10, 0.12
RIM_WEIGHT, RIM_SHEEN, RIM_GRAZING = 0.6, 0.06, 0.3
SKY_LIGHT = np.array([0.32, 0.34, 0.38])
GROUND_LIGHT = np.array([0.07, 0.065, 0.06])

# Faces that look three ways: the mucube's squares, and a rounded cube (Lame, p = 8).
VIEWS = {
    "mucube": (Scene(surface="mucube"), Camera(eye=(7.46, 5.83, 4.71))),
    "mucube-lattice": (Scene(surface="mucube", bounds=6.2832), Camera(eye=(16.0, 12.0, 10.0))),
    "rounded-cube": (Scene(surface="lame", p=8.0), Camera(eye=(8.6, 6.6, 4.9))),
}


def srgb_to_linear64(c) -> np.ndarray:
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def rays(camera: Camera, size: tuple[int, int]) -> np.ndarray:
    """Unit ray directions through the pixel centres, (H, W, 3) float64, row 0 at the top
    (tests/reference.py's pinhole camera)."""
    return ref.rays(camera.eye, camera.target, camera.up, camera.fov, *size)[1]


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def key_direction(scene: Scene, camera: Camera) -> np.ndarray:
    """The scene's light, or the camera-tied default: behind the eye, above and to the right."""
    if scene.light is not None:
        return unit(scene.light)
    f, r, u = camera.basis()
    return unit(-0.55 * f + 0.45 * r + 0.70 * u)


def rig(normal, rd, base, visibility, ao, sky, camera: Camera, key: np.ndarray) -> np.ndarray:
    """The rig's linear colour per pixel (float64), from the formula in this module's docstring."""
    f, r, u = camera.basis()

    def dot(a, b):
        return np.sum(a * b, axis=-1)

    n = np.where((dot(normal, rd) > 0.0)[..., None], -normal, normal)
    fill_dir = unit(-max(abs(key @ f), 0.3) * f - (key @ r) * r - 0.2 * (key @ u) * u)
    rim_dir = unit(0.75 * f + 0.6 * u - 0.3 * (1.0 if key @ r >= 0.0 else -1.0) * r)
    k = np.maximum((n @ key + KEY_WRAP) / (1.0 + KEY_WRAP), 0.0) * visibility
    fill = np.maximum(n @ fill_dir, 0.0)
    height = (0.5 + 0.5 * (n @ u))[..., None]
    hemi = GROUND_LIGHT * (1.0 - height) + SKY_LIGHT * height
    halfway = key - rd
    halfway /= np.linalg.norm(halfway, axis=-1, keepdims=True)
    specular = np.maximum(dot(n, halfway), 0.0) ** 48 * 0.25 * k
    grazing = 1.0 - np.maximum(dot(n, -rd), 0.0)
    rim = grazing ** 4 * (RIM_SHEEN + RIM_WEIGHT * np.maximum(n @ rim_dir, 0.0)) * ao * sky
    diffuse = KEY_WEIGHT * k * (0.6 + 0.4 * ao) + FILL_WEIGHT * fill * ao
    return base * (diffuse[..., None] + hemi * ao) + (specular + rim)[..., None]


@pytest.fixture(scope="module")
def views(renderer):
    """Per view: the AOVs and pictures the tests read."""
    out = {}
    for name, (scene, camera) in VIEWS.items():
        normal = renderer.render(scene, camera, SIZE, "normal").astype(np.float64)
        hit = np.isfinite(normal[..., 0])
        rd = rays(camera, SIZE)
        facing = np.where((np.sum(normal * rd, axis=-1) > 0.0)[..., None], -normal, normal)
        out[name] = {
            "hit": hit, "normal": np.nan_to_num(normal), "facing": np.nan_to_num(facing), "rd": rd,
            "side": renderer.render(scene, camera, SIZE, "side"),
            "visibility": np.nan_to_num(renderer.render(scene, camera, SIZE, "shadow").astype(np.float64)),
            "moving": renderer.linear_color(scene, camera, SIZE, 1, 0)[..., :3],
            "still": srgb_to_linear64(renderer.render(scene, camera, SIZE).astype(np.float64) / 255.0),
        }
    return out


def face_groups(view) -> dict[str, np.ndarray]:
    """Hit pixels by the dominant axis and sign of their normal turned to the eye (> 0.9)."""
    groups = {}
    for axis in range(3):
        for sign in (1.0, -1.0):
            mask = view["hit"] & (sign * view["facing"][..., axis] > 0.9)
            if mask.sum() >= 150:
                groups[("+" if sign > 0 else "-") + "xyz"[axis]] = mask
    return groups


def group_luminance(view, picture: np.ndarray) -> dict[str, float]:
    lum = picture @ LUMINANCE
    return {name: float(lum[mask].mean()) for name, mask in face_groups(view).items()}


@pytest.mark.parametrize("name", list(VIEWS))
@pytest.mark.parametrize("frame", ["still", "moving"])
def test_faces_that_face_different_ways_are_lit_differently(views, name: str, frame: str) -> None:
    """Three visible face groups (the eye looks from the +x +y +z octant), each two of them at
    least MARGIN apart in mean luminance, in the still (occlusion, shadows) and in a moving frame;
    the faces facing up (towards the key and the sky) are the brightest."""
    view = views[name]
    means = group_luminance(view, view[frame])
    assert set(means) == {"+x", "+y", "+z"}, means
    values = sorted(means.values())
    for low, high in zip(values, values[1:]):
        assert (high - low) / high >= MARGIN, means
    assert max(means, key=means.get) == "+z", means


@pytest.mark.parametrize("name", list(VIEWS))
def test_a_moving_frame_is_the_rigs_closed_form(renderer, views, name: str) -> None:
    scene, camera = VIEWS[name]
    view = views[name]
    compared, sky = check_closed_form(view, scene, camera)
    assert compared >= 0.5 * view["hit"].sum()
    if name == "rounded-cube":  # convex: a grazing pixel's reflection leaves the geometry
        assert sky > 0.95, sky


def check_closed_form(view, scene: Scene, camera: Camera) -> tuple[int, float]:
    """The moving frame against the float64 rig on the pixels where it is a closed form: how many,
    and the share of the traced (grazing) ones whose rim's light was not blocked."""
    side = view["side"]
    base = np.where((side > 0.0)[..., None], srgb_to_linear64(scene.color_positive), srgb_to_linear64(scene.color_negative))
    vis = view["visibility"]
    key = key_direction(scene, camera)
    # sky is 1 or 0 where the shader traces the rim's reflection: the nearer of the two is taken,
    # and where they differ by less than the tolerance the pixel counts as a closed form too.
    lit, blocked = (rig(view["normal"], view["rd"], base, vis, 1.0, sky, camera, key) for sky in (1.0, 0.0))
    grazing = 1.0 - np.maximum(np.sum(view["facing"] * -view["rd"], axis=-1), 0.0)
    closed = view["hit"] & ((vis <= 0.0) | (vis >= 1.0)) & (np.abs(side) == 1.0)
    error_lit = np.abs(view["moving"] - lit).max(axis=-1)
    error_blocked = np.abs(view["moving"] - blocked).max(axis=-1)
    traced = grazing > RIM_GRAZING - 0.01
    error = np.where(traced, np.minimum(error_lit, error_blocked), error_lit)[closed]
    assert np.quantile(error, 0.99) < 2e-3 and error.max() < 1e-2, (np.quantile(error, 0.99), error.max())
    return int(closed.sum()), float(np.mean((error_lit <= error_blocked)[closed & traced]))


def test_the_rig_follows_a_light_the_scene_sets(renderer) -> None:
    """A world-space key from another side: the fill and the rim are derived from it."""
    scene, camera = Scene(surface="lame", p=8.0, light=(0.2, -0.6, 0.8)), VIEWS["rounded-cube"][1]
    normal = renderer.render(scene, camera, SIZE, "normal").astype(np.float64)
    rd = rays(camera, SIZE)
    view = {
        "hit": np.isfinite(normal[..., 0]), "normal": np.nan_to_num(normal), "rd": rd,
        "facing": np.nan_to_num(np.where((np.sum(normal * rd, axis=-1) > 0.0)[..., None], -normal, normal)),
        "side": renderer.render(scene, camera, SIZE, "side"),
        "visibility": np.nan_to_num(renderer.render(scene, camera, SIZE, "shadow").astype(np.float64)),
        "moving": renderer.linear_color(scene, camera, SIZE, 1, 0)[..., :3],
    }
    compared, sky = check_closed_form(view, scene, camera)
    assert compared >= 0.5 * view["hit"].sum() and sky > 0.95, (compared, sky)


def test_the_fill_and_the_rim_come_from_where_a_rig_puts_them() -> None:
    """The reference's directions for the default key: the fill from the eye's side, the other
    side of the picture and below the key; the rim from behind and above."""
    camera = VIEWS["mucube"][1]
    f, r, u = camera.basis()
    key = key_direction(Scene(), camera)
    fill = unit(-max(abs(key @ f), 0.3) * f - (key @ r) * r - 0.2 * (key @ u) * u)
    rim = unit(0.75 * f + 0.6 * u - 0.3 * np.sign(key @ r) * r)
    assert fill @ f < 0.0 and (fill @ r) * (key @ r) < 0.0 and fill @ u < key @ u
    assert rim @ f > 0.0 and rim @ u > 0.0


SHADERS = Path(__file__).resolve().parent.parent / "shaders"


@pytest.mark.parametrize("word, home", [("fog", "lib/shade.glsl"), ("thickness", "lib/surfaces.glsl")])
def test_the_air_and_the_sheet_width_each_live_in_one_glsl_file(word: str, home: str) -> None:
    files = sorted(p.relative_to(SHADERS).as_posix() for p in SHADERS.rglob("*")
                   if p.suffix in (".glsl", ".frag", ".vert") and word in p.read_text(encoding="utf-8").lower())
    assert files == [home]
