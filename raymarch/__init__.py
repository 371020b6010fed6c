"""raymarch: sphere-traced pictures of the sham Schwarz surface and its relatives."""



from .gl.renderer import AOVS, Buffers, Renderer, render
from .gl.uniforms import Tracing
from .model.camera import Camera
from .model.scene import Scene
from .model.surfaces import SURFACES, ParameterError
from .version import __version__
from .web.pictures import register_if_interactive

register_if_interactive()  # in a notebook, a Scene or Camera shows its picture

__all__ = ["AOVS", "Buffers", "Camera", "ParameterError", "Renderer", "SURFACES", "Scene", "Tracing", "render", "__version__"]
