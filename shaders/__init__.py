"""GLSL programs of the renderer, shipped inside the wheel (see litsphere.render.shaders)."""
