"""The interactive window: a controller with no window library, the preview/refine scheduler, the GLFW viewer."""
