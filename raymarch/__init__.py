"""raymarch: sphere-traced pictures of the sham Schwarz surface and its relatives."""

from importlib.metadata import PackageNotFoundError, version as _version

from .camera import Camera
from .renderer import AOVS, Buffers, Renderer, render
from .scene import Scene
from .surfaces import SURFACES, ParameterError
from .uniforms import Tracing

try:
    __version__ = _version("raymarch")
except PackageNotFoundError:  # running from a checkout that is not installed
    __version__ = "0.1.0"

__all__ = ["AOVS", "Buffers", "Camera", "ParameterError", "Renderer", "SURFACES", "Scene", "Tracing", "render", "__version__"]
