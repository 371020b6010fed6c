"""The explorer in a notebook: an anywidget widget running the page's own script, with the scene
and camera as traits synced both ways, and a headless rendering of what it shows.

Needs the ``notebook`` extra (from a clone, ``.venv/bin/pip install -e '.[notebook]'``, which brings anywidget)::

    from raymarch import Scene, Camera
    from raymarch.web.widget import Explorer, show
    explorer = Explorer(Scene(surface="gyroid"), Camera())
    explorer                      # drag, zoom, fly; explorer.scene and explorer.camera follow
    explorer.camera = Camera(eye=(6, 5, 4))
    picture = explorer.render((1200, 900))   # numpy array from raymarch.Renderer
    show(Scene(), Camera())       # a PNG (with raymarch's metadata) shown inline
"""

from __future__ import annotations

import base64
import json
import struct
import uuid
import warnings
from pathlib import Path
from typing import Any

import anywidget
import numpy as np
import traitlets

from ..gl.renderer import Renderer, check_ssaa
from ..io.encoders import frame_record
from ..io.files import check_writable
from ..io.metadata import MetadataError, picture_metadata, png_bytes_metadata, write_picture
from ..io.png import encode_png, pixel_digest
from ..io.textures import BUILTIN
from ..model.animation import DEFAULT_FPS, SECTION, SWEEPABLE, Animation, Sweep
from ..model.camera import Camera
from ..model.errors import ParameterError
from ..model.keyframes import EASINGS
from ..model.scene import Scene
from ..model.surfaces import PARAMETERS
from ..model.tracing import Tracing
from .page import checked_view, explorer_module, page_config, page_scene, view_aspect

__all__ = ["Explorer", "Picture", "show"]

_HERE = Path(__file__).resolve().parent
#: The largest view (pixels) whose picture goes into the notebook's output beside the widget.
PICTURE_PIXELS = 2048 * 2048
#: The largest PNG of the view a front end may send (bytes).
MAX_PICTURE_BYTES = 64 << 20


class _Record(traitlets.TraitType):  # type: ignore[type-arg]
    """A Scene or Camera kept as its ``to_dict()``: assign the dataclass or a dict of its fields
    (the fields a dict leaves out keep their current values); a value the model refuses is a
    TraitError that says why."""

    def __init__(self, kind: type, **kwargs: Any) -> None:
        self._kind = kind
        super().__init__(default_value=_plain(kind().to_dict()), **kwargs)
        self.info_text = f"a raymarch.{kind.__name__} or a dict of its fields"

    def validate(self, obj: Any, value: Any) -> Any:
        """The value as ``to_dict()`` of a checked Scene or Camera."""
        if isinstance(value, self._kind):
            return _plain(value.to_dict())  # type: ignore[attr-defined]
        if isinstance(value, dict):
            current = obj._trait_values.get(self.name) if obj is not None else None
            fields = {**(current if isinstance(current, dict) else {}), **value}  # a partial dict changes what it names
            try:
                return _plain(self._kind.from_dict(fields).to_dict())  # type: ignore[attr-defined]
            except ParameterError as error:
                raise traitlets.TraitError(f"{self.name}: --{error.option}: {error.detail}") from None
            except (TypeError, ValueError) as error:
                raise traitlets.TraitError(f"{self.name}: {error}") from None
        self.error(obj, value)


def _plain(value: Any) -> Any:
    """Tuples as lists, as JSON (and so the front end) gives them back."""
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


class Picture:
    """A rendered picture that a notebook shows inline (``_repr_png_``); its PNG carries raymarch's
    metadata, so ``raymarch render --from-png`` draws it again."""

    def __init__(self, array: np.ndarray, scene: Scene, camera: Camera, ssaa: int, tracing: Tracing, renderer_name: str):
        self.array = array
        self.scene = scene
        self.camera = camera
        self.ssaa = ssaa
        self.tracing = tracing
        self.renderer_name = renderer_name

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return int(self.array.shape[1]), int(self.array.shape[0])

    def png(self) -> bytes:
        """The PNG bytes, with the text chunks ``raymarch render`` writes (scene, camera, settings, command)."""
        return encode_png(self.array, picture_metadata(self.size, self.scene, self.camera, ssaa=self.ssaa,
                                                       tracing=self.tracing, renderer_name=self.renderer_name))

    def _repr_png_(self) -> bytes:
        return self.png()

    def save(self, path: str | Path) -> Path:
        """Write the PNG (atomically), as ``raymarch render`` would: never over a device, a FIFO, a
        folder or the image file the scene's texture reads (:func:`~raymarch.io.files.check_writable`)."""
        texture = self.scene.texture
        inputs = [("texture", texture)] if texture is not None and texture not in BUILTIN else []
        check_writable(Path(path), "path", inputs=inputs)
        return write_picture(Path(path), self.array, self.scene, self.camera, ssaa=self.ssaa, tracing=self.tracing,
                             renderer_name=self.renderer_name)

    def __repr__(self) -> str:
        return f"<raymarch picture {self.size[0]}x{self.size[1]} of {self.scene.surface}>"


_RENDERERS: dict[Tracing, Renderer] = {}


def _renderer(tracing: Tracing) -> Renderer:
    """One headless renderer per tracing setting, kept for the session (programs compile once)."""
    renderer = _RENDERERS.get(tracing)
    if renderer is None or renderer.released:
        while len(_RENDERERS) >= 2:
            _RENDERERS.pop(next(iter(_RENDERERS))).release()
        renderer = _RENDERERS[tracing] = Renderer(tracing=tracing)
    return renderer


def _picture(scene: Scene, camera: Camera, size: tuple[int, int], ssaa: int, tracing: Tracing) -> Picture:
    renderer = _renderer(tracing)
    array = renderer.render(scene, camera, size, "color", check_ssaa(ssaa))
    return Picture(array, scene, camera, ssaa, tracing, renderer.renderer_name)


class Explorer(anywidget.AnyWidget):  # type: ignore[misc]
    """The surface explorer of ``raymarch export-html`` as a notebook widget.

    ``scene`` and ``camera`` are traits synced both ways: dragging in the view updates them, and
    assigning them (a Scene, a Camera, or dicts of their fields) redraws the view. ``size`` is the
    canvas in pixels and ``ssaa`` the supersampling it refines to when still.
    """

    _esm = explorer_module()  # explorer.js with the modules it imports inlined: one module, loaded from a blob
    _css = _HERE / "explorer.css"
    _config = traitlets.Dict().tag(sync=True)
    scene = _Record(Scene).tag(sync=True)
    camera = _Record(Camera).tag(sync=True)
    size = traitlets.List(traitlets.Int(min=1, max=8192), default_value=[640, 480], minlen=2, maxlen=2).tag(sync=True)
    ssaa = traitlets.Int(2, min=1, max=8).tag(sync=True)

    def __init__(self, scene: Scene | None = None, camera: Camera | None = None, size: tuple[int, int] = (640, 480),
                 ssaa: int = 2, tracing: Tracing | None = None, **kwargs: Any) -> None:
        checked_view(scene, camera)  # a str for a Scene is a ParameterError before anything reads it
        scene = page_scene(Scene() if scene is None else scene)
        self.tracing = Tracing() if tracing is None else tracing
        config = page_config(scene, camera, size, ssaa, self.tracing)  # no camera: the default, framed
        size, ssaa = tuple(config["size"]), config["ssaa"]  # as checked: whole numbers in range
        camera = Camera.from_dict(config["camera"]) if camera is None else camera
        for key in ("scene", "camera", "size", "ssaa"):  # traits of their own
            config.pop(key)
        config["picture_pixels"] = PICTURE_PIXELS  # the front end sends its settled view up to this size
        super().__init__(_config=config, scene=scene, camera=camera, size=list(size), ssaa=ssaa, **kwargs)
        self._picture: tuple[str, str] | None = None  # (view key, base64 PNG): the latest picture of the view
        self._display_id = f"raymarch-explorer-{uuid.uuid4().hex}"
        self._displayed = False
        self.on_msg(self._front_message)

    # -- the picture in the notebook's output ----------------------------------------------------

    def _view_key(self, scene: Any, camera: Any, size: Any, ssaa: Any) -> str:
        return json.dumps([scene, camera, list(size), ssaa], sort_keys=True)

    def _picture_base64(self) -> str | None:
        """The current view as a base64 PNG with raymarch's metadata: the front end's picture once
        its view has settled on it, else drawn headless (None when that cannot be done)."""
        key = self._view_key(self.scene, self.camera, self.size, self.ssaa)
        if self._picture is None or self._picture[0] != key:
            if self.size[0] * self.size[1] > PICTURE_PIXELS:
                return None
            try:
                png = self.picture().png()
            except Exception as error:  # the picture is an extra: without a headless GL the widget still shows
                warnings.warn(f"raymarch: no picture of the view in the output ({type(error).__name__}: {error})",
                              RuntimeWarning, stacklevel=3)
                return None
            self._picture = (key, base64.b64encode(png).decode("ascii"))
        return self._picture[1]

    def _bundle(self, picture: str | None) -> tuple[dict[str, Any], dict[str, Any]]:
        bundle = super()._repr_mimebundle_() if self.comm is not None else None  # a closed widget: no view
        data, metadata = bundle if bundle is not None else ({"text/plain": repr(self)}, {})
        return ({**data, "image/png": picture} if picture is not None else dict(data)), dict(metadata)

    def _repr_mimebundle_(self, **kwargs: Any) -> tuple[dict[str, Any], dict[str, Any]]:
        """anywidget's bundle (the widget view) with an ``image/png`` of the current view beside it,
        for viewers without a kernel (nbviewer, GitHub, nbconvert)."""
        return self._bundle(self._picture_base64())

    def _ipython_display_(self) -> None:
        """Show the bundle under a display id, so that the picture follows the view."""
        from IPython.display import display  # only a kernel displays

        data, metadata = self._bundle(self._picture_base64())  # close() hides _repr_mimebundle_
        display(data, metadata=metadata, raw=True, display_id=self._display_id)
        self._displayed = True

    def _update_displays(self, picture: str | None) -> None:
        if self._displayed:
            from IPython.display import update_display  # only a kernel displays

            data, metadata = self._bundle(picture)
            update_display(data, metadata=metadata, raw=True, display_id=self._display_id)

    def update_picture(self) -> None:
        """Draw the current view headless now and show it in every output of this widget (the front
        end sends its own picture whenever its view settles; this is for a notebook run without one)."""
        self._picture = None
        self._update_displays(self._picture_base64())

    def _front_message(self, _widget: Any, content: Any, buffers: Any) -> None:
        """The front end's picture of its settled view: checked, kept, and put in the outputs."""
        if not isinstance(content, dict) or content.get("type") != "picture" or not buffers:
            return
        png = bytes(buffers[0])
        try:
            key = self._picture_key(png)
        except MetadataError as error:
            self.log.warning("raymarch: a picture from the front end was refused: %s", error)
            return
        self._picture = (key, base64.b64encode(png).decode("ascii"))
        self._update_displays(self._picture[1])

    def _picture_key(self, png: bytes) -> str:
        """The view key of a PNG from the front end, or a MetadataError: a PNG of at most
        PICTURE_PIXELS pixels whose metadata Python reads as a scene and camera."""
        if len(png) > MAX_PICTURE_BYTES or len(png) < 24 or png[12:16] != b"IHDR":
            raise MetadataError("the picture is not a PNG of a size a notebook shows")
        width, height = struct.unpack(">II", png[16:24])
        if not 1 <= width * height <= PICTURE_PIXELS:
            raise MetadataError(f"the picture is {width}x{height}, more than a notebook shows")
        scene, camera, render = png_bytes_metadata(png, "the picture")
        if render.get("size") != [width, height] or "ssaa" not in render:
            raise MetadataError("the picture's metadata does not say its size and supersampling")
        return self._view_key(_plain(scene.to_dict()), _plain(camera.to_dict()), render["size"], render["ssaa"])

    def current(self) -> tuple[Scene, Camera]:
        """The scene and camera the view shows now."""
        return Scene.from_dict(dict(self.scene)), Camera.from_dict(dict(self.camera))

    def picture(self, size: tuple[int, int] | None = None, ssaa: int | None = None) -> Picture:
        """The current view drawn by the headless :class:`raymarch.Renderer`, as a :class:`Picture`."""
        scene, camera = self.current()
        width, height = size if size is not None else self.size
        return _picture(scene, camera, (int(width), int(height)), self.ssaa if ssaa is None else ssaa, self.tracing)

    def render(self, size: tuple[int, int] | None = None, ssaa: int | None = None) -> np.ndarray:
        """The current view drawn by the headless :class:`raymarch.Renderer`: (H, W, 3) uint8 sRGB
        (RGBA for a transparent background), ``size`` defaulting to the widget's."""
        return self.picture(size, ssaa).array

    def record(self, param: str, start: float, stop: float, frames: int, size: tuple[int, int] | None = None,
               ssaa: int | None = None, ease: str = "linear") -> list[bytes]:
        """The frames of ``raymarch animate --param PARAM --from START --to STOP --frames FRAMES``
        from the current view, drawn by the headless :class:`raymarch.Renderer` in the kernel (as
        animate draws them), as PNG bytes with the metadata of animate's PNG frames (``frame``,
        ``frames``, ``fps`` and the ``animation`` record in ``raymarch:render``). The view is not
        changed; ``size`` and ``ssaa`` default to the widget's."""
        names = [name for name in SWEEPABLE if name != SECTION]
        if param not in names:
            raise ParameterError("param", f"unknown parameter {param!r}; choose one of {', '.join(names)}")
        if ease not in EASINGS:
            raise ParameterError("ease", f"{ease!r} is not one of {', '.join(EASINGS)}")
        scene, camera = self.current()
        if param in PARAMETERS and param not in scene.family.parameters:
            raise ParameterError("param", f"the {scene.surface} surface does not read {param}; "
                                          f"it reads {', '.join(scene.family.parameters)}")
        animation = Animation(scene, camera, frames, (Sweep(param, float(start), float(stop)),), ease=ease)
        width, height = (int(size[0]), int(size[1])) if size is not None else (int(self.size[0]), int(self.size[1]))
        ssaa = check_ssaa(self.ssaa if ssaa is None else ssaa)
        for index in (0, frames - 1):  # both ends drawable before anything is drawn
            animation.frame(index)
        renderer = _renderer(self.tracing)
        pngs = []
        for index in range(frames):
            frame = animation.frame(index)
            assert frame.scene is not None and frame.camera is not None
            rgb = renderer.render(frame.scene, frame.camera, (width, height), "color", ssaa)
            record = frame_record(index, frames, (width, height), ssaa, self.tracing)
            extra = {"frame": index, "frames": frames, "fps": DEFAULT_FPS, "animation": {**record, "pixels": pixel_digest(rgb)}}
            text = picture_metadata((width, height), frame.scene, frame.camera, ssaa=ssaa, tracing=self.tracing,
                                    renderer_name=renderer.renderer_name, extra=extra)
            pngs.append(encode_png(rgb, text))
        return pngs


def show(scene: Scene | None = None, camera: Camera | None = None, size: tuple[int, int] = (640, 480), ssaa: int = 3,
         tracing: Tracing | None = None, interactive: bool = False) -> Picture | Explorer:
    """A notebook's picture of ``scene`` from ``camera`` (the last expression of a cell shows it):
    a :class:`Picture` drawn headless, or with ``interactive`` an :class:`Explorer`."""
    scene, camera = checked_view(scene, camera, view_aspect(size))
    tracing = Tracing() if tracing is None else tracing
    if interactive:
        return Explorer(scene, camera, size, ssaa, tracing)
    return _picture(scene, camera, size, ssaa, tracing)
