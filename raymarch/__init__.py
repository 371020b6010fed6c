"""raymarch: sphere-traced pictures of the sham Schwarz surface and its relatives."""



from .gl.pathtracer import PathTracer, path_trace
from .gl.renderer import AOVS, Buffers, Renderer, render
from .gl.uniforms import Tracing
from .model.camera import Camera
from .model.pathtracing import PathTracing
from .model.scene import Scene
from .model.surfaces import SURFACES, ParameterError
from .version import __version__
from .web.pictures import register_if_interactive

register_if_interactive()  # in a notebook, a Scene or Camera shows its picture

__all__ = ["AOVS", "Buffers", "Camera", "ParameterError", "PathTracer", "PathTracing", "Renderer", "SURFACES", "Scene",
           "Tracing", "path_trace", "render", "__version__"]
