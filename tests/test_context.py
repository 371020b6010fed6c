"""Headless contexts: EGL by default, OSMesa as the fallback, one clear line when neither works."""

from __future__ import annotations

import pytest
from raymarch import Camera, Renderer, Scene, cli
from raymarch.gl import context
from raymarch.gl.context import ContextError, create_context


def test_egl_and_osmesa_both_give_gl_330(renderer, osmesa_renderer):
    for r in (renderer, osmesa_renderer):
        assert r.ctx.version_code >= 330


def test_auto_falls_back_to_osmesa_when_egl_is_missing(monkeypatch):
    def no_egl():
        raise ContextError("EGL context failed (libEGL.so.1: cannot open); install the Debian packages libegl1 and libgl1")

    monkeypatch.setattr(context, "_create_egl", no_egl)
    ctx = create_context("auto")
    try:
        assert ctx.version_code >= 330
        with Renderer(ctx=ctx) as renderer:
            assert renderer.render(Scene(), Camera(), (16, 12)).shape == (12, 16, 3)
    finally:
        ctx.release()


def test_neither_backend_names_the_packages(monkeypatch, capsys, tmp_path):
    def no_egl():
        raise ContextError("EGL context failed")

    def no_osmesa():
        raise ContextError("OSMesa is not available (install the Debian package libosmesa6)")

    monkeypatch.setattr(context, "_create_egl", no_egl)
    monkeypatch.setattr(context, "_create_osmesa", no_osmesa)
    with pytest.raises(ContextError, match="libegl1 and libgl1.*libosmesa6"):
        create_context("auto")
    assert cli.main(["render", "--size", "8x6", "-o", str(tmp_path / "x.png")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "libegl1" in err and "libosmesa6" in err
    assert not (tmp_path / "x.png").exists()


def test_missing_osmesa_library_is_named(monkeypatch):
    import ctypes

    def refuse(*args, **kwargs):
        raise OSError("libOSMesa.so.8: cannot open shared object file")

    monkeypatch.setattr(ctypes, "CDLL", refuse)
    with pytest.raises(ContextError, match="libosmesa6"):
        create_context("osmesa")


def test_cli_osmesa_backend(tmp_path):
    out = tmp_path / "o.png"
    assert cli.main(["render", "-q", "--backend", "osmesa", "--size", "24x18", "-o", str(out)]) == 0
    assert out.stat().st_size > 100


def test_contexts_coexist_in_one_process(renderer, osmesa_renderer):
    # Two live contexts: each renderer makes its own current for its work, so neither sees the
    # other's objects.
    a = renderer.render(Scene(), Camera(), (20, 16))
    b = osmesa_renderer.render(Scene(), Camera(), (20, 16))
    c = renderer.render(Scene(), Camera(), (20, 16))
    assert (a == c).all() and abs(a.astype(int) - b.astype(int)).mean() < 1.0
