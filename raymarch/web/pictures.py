"""Scenes and cameras as pictures in a notebook: the last expression of a cell that is a
``Scene`` or a ``Camera`` shows what it draws (rendered headless, small)."""

from __future__ import annotations

from typing import Any

from ..gl.renderer import Renderer
from ..io.metadata import picture_metadata
from ..io.png import encode_png
from ..model.camera import Camera
from ..model.scene import Scene

#: The size of a notebook's picture of a scene or camera, and its supersampling.
PICTURE_SIZE = (320, 240)
PICTURE_SSAA = 2


def scene_png(scene: Scene, camera: Camera | None = None) -> bytes:
    """PNG bytes of ``scene`` from ``camera`` (the default camera) at :data:`PICTURE_SIZE`, with the
    metadata ``raymarch render`` writes (so ``raymarch render --from-png`` draws it again)."""
    camera = camera or Camera()
    with Renderer() as renderer:
        rgb = renderer.render(scene, camera, PICTURE_SIZE, "color", PICTURE_SSAA)
        name = renderer.renderer_name
    text = picture_metadata(PICTURE_SIZE, scene, camera, ssaa=PICTURE_SSAA, tracing=renderer.tracing, renderer_name=name)
    return encode_png(rgb, text)


def camera_png(camera: Camera) -> bytes:
    """PNG bytes of the default scene from ``camera``."""
    return scene_png(Scene(), camera)


def register(shell: Any) -> bool:
    """Show scenes and cameras as pictures in the IPython ``shell`` (True once registered)."""
    formatters = getattr(getattr(shell, "display_formatter", None), "formatters", None)
    if not formatters or "image/png" not in formatters:
        return False
    formatters["image/png"].for_type(Scene, scene_png)
    formatters["image/png"].for_type(Camera, camera_png)
    return True


def register_if_interactive() -> None:
    """Register with the running IPython kernel or shell, if there is one."""
    try:
        from IPython import get_ipython  # an optional, outside package: only notebooks have it
    except ImportError:
        return
    shell = get_ipython()
    if shell is not None:
        register(shell)
