"""litsphere: capture artistic shading from 2D art as a lit sphere (MatCap), shade meshes with it.

Layers: ``litsphere.core`` (numpy only) -> ``litsphere.render`` (moderngl) -> ``litsphere.editor``
(imgui-bundle). Importing this package loads the core only.
"""

from __future__ import annotations

__version__ = "0.1.0"
__all__ = ["Project", "__version__"]


def __getattr__(name: str):
    if name == "Project":
        from litsphere.core.projectfile.project import Project  # lazy: numpy, scipy: +350 ms

        return Project
    raise AttributeError(f"module 'litsphere' has no attribute {name!r}")
