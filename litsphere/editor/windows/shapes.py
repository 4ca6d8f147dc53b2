"""What the Preview shows when the project has no mesh: the edited sphere on a default shape,
a sphere or the bunny bundled with the demo (so that capturing a MatCap needs no mesh)."""

from __future__ import annotations

from pathlib import Path

from litsphere.bench.render_knobs import sphere_mesh
from litsphere.demo import bunny_path
from litsphere.render.meshio.meshes import Mesh, load_mesh

SHAPES = ("sphere", "bunny")
_SPHERE = Path("<default sphere>")  # not a file: the icosphere is made, not read


def shape_path(name: str) -> Path:
    """The key the preview's mesh cache knows default shape ``name`` by."""
    if name == "bunny":
        return bunny_path().resolve()
    return _SPHERE


def load_shape(name: str) -> Mesh:
    """The Mesh of default shape ``name`` ("sphere": an icosphere of 5k faces, "bunny")."""
    if name == "bunny":
        return load_mesh(shape_path(name))
    return sphere_mesh(subdivisions=4)
