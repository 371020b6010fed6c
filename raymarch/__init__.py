"""raymarch: sphere-traced pictures of the sham Schwarz surface and its relatives."""



from .model.camera import Camera
from .gl.renderer import AOVS, Buffers, Renderer, render
from .model.scene import Scene
from .model.surfaces import SURFACES, ParameterError
from .gl.uniforms import Tracing
from .version import __version__


__all__ = ["AOVS", "Buffers", "Camera", "ParameterError", "Renderer", "SURFACES", "Scene", "Tracing", "render", "__version__"]
