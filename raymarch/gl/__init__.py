"""GL passes: the context, shader sources, uniforms, and the renderer, curve, section and overlay passes."""
