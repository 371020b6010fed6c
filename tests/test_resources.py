"""Contexts and framebuffers are released; parameter changes reuse the one program."""

from __future__ import annotations

import gc
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from raymarch import Camera, Renderer, Scene, render
from raymarch.gl.renderer import TILE


def rss_mib() -> float:
    with open("/proc/self/statm") as handle:
        pages = int(handle.read().split()[1])
    import resource

    return pages * resource.getpagesize() / 2**20


@pytest.mark.parametrize("backend", ["egl", "osmesa"])
def test_contexts_do_not_leak(backend, any_renderer):
    for _ in range(3):  # warm up allocators and driver caches
        render(Scene(), Camera(), (64, 64), backend=backend)
    gc.collect()
    before = rss_mib()
    for _ in range(25):
        render(Scene(), Camera(), (64, 64), backend=backend)
    gc.collect()
    grown = rss_mib() - before
    assert grown < 25, f"25 contexts grew the process by {grown:.1f} MiB"


def test_framebuffers_do_not_leak(renderer):
    sizes = [(64 + 8 * i, 48 + 4 * i) for i in range(12)]
    for size in sizes:
        renderer.buffers(Scene(), Camera(), size)
    gc.collect()
    before = rss_mib()
    for _ in range(10):
        for size in sizes:  # every size is a new framebuffer in the renderer's small cache
            renderer.buffers(Scene(), Camera(), size)
    grown = rss_mib() - before
    assert grown < 20, f"framebuffers grew the process by {grown:.1f} MiB"
    assert len(renderer._targets) <= 4


def test_parameter_changes_are_uniform_updates(renderer):
    first = renderer.render(Scene(surface="triple-cos", h=0.0), Camera(), (32, 24))
    program, compiled = renderer.program.glo, len(renderer._programs)
    pictures = [renderer.render(Scene(surface="triple-cos", s=s, r=r, h=h), Camera(), (32, 24))
                for s, r, h in ((1.0, 3.0, 1.0), (0.5, 2.0, 0.0), (1.0, 3.1, 2.5))]
    assert renderer.program.glo == program and len(renderer._programs) == compiled
    assert not np.array_equal(first, pictures[-1])
    # Switching families reuses each family's program once it exists.
    renderer.render(Scene(surface="schwarz"), Camera(), (32, 24))
    renderer.render(Scene(surface="triple-cos", h=3.0), Camera(), (32, 24))
    assert renderer.program.glo == program


def test_tiled_picture_equals_untiled(renderer, monkeypatch):
    scene, camera = Scene(), Camera()
    whole = renderer.buffers(scene, camera, (70, 50))
    monkeypatch.setattr("raymarch.gl.renderer.TILE", 16)
    tiled = renderer.buffers(scene, camera, (70, 50))
    assert np.array_equal(whole.hit, tiled.hit)
    assert np.allclose(whole.depth[whole.hit], tiled.depth[tiled.hit], rtol=1e-6)
    assert np.array_equal(renderer.render(scene, camera, (70, 50)), renderer.render(scene, camera, (70, 50)))
    assert TILE >= 512


def test_renderer_release_is_idempotent():
    r = Renderer()
    r.release()
    r.release()


def test_row_zero_is_the_top(renderer):
    # Looking along -y with z up at a surface that only exists at z > 0 (a clipped Lame cube
    # raised above the eye): the top rows see it, the bottom rows do not.
    scene = Scene(surface="lame", p=float("inf"), r=1.0)
    camera = Camera(eye=(0.0, 6.0, -1.5), target=(0.0, 0.0, -1.5), fov=60.0)
    depth = renderer.render(scene, camera, (32, 32), aov="depth")
    hit = np.isfinite(depth)
    assert hit[:8].any() and not hit[-6:].any()


def test_wheel_ships_the_shaders(tmp_path: Path):
    root = Path(__file__).resolve().parent.parent
    result = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-w", str(tmp_path), str(root)],
                            capture_output=True, text=True, timeout=300)
    if result.returncode != 0 and "hatchling" in result.stderr:
        result = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", str(tmp_path), str(root)],
                                capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    wheel = next(tmp_path.glob("raymarch-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    for shader in ("raymarch/shaders/raymarch.frag", "raymarch/shaders/fullscreen.vert", "raymarch/shaders/lib/surfaces.glsl",
                   "raymarch/shaders/lib/trace.glsl", "raymarch/shaders/lib/shade.glsl"):
        assert shader in names
    # Installed from the wheel (not from this checkout), the package finds its own shaders.
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target), str(wheel)],
                   check=True, capture_output=True, timeout=300)
    probe = ("import sys; sys.path.insert(0, sys.argv[1]); import raymarch; from raymarch.gl.shaders import shader_dir; "
             "print(shader_dir()); print(raymarch.render(size=(8, 6)).shape)")
    shown = subprocess.run([sys.executable, "-c", probe, str(target)], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert shown.returncode == 0, shown.stderr
    located, shape = shown.stdout.split("\n")[:2]
    assert Path(located).is_relative_to(target) and shape == "(6, 8, 3)"
