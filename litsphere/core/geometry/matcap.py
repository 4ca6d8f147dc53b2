"""Importing an existing MatCap as an editable capture (issue 10, File › Import MatCap…).

A MatCap (Blender, ZBrush, three.js) is already a lit sphere: the disk inscribed in a square image
(conventions §1). Imported, it becomes a *source image* with a circle capture fitted to that
disk, so the user refines it with triangles, midpoints and blur like any other capture. Baked at
the MatCap's own size it comes back within a small RMS (``tools/bench_capture.py`` measures it
over the test MatCaps).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from litsphere.core.files.images import SourceImage, load_image
from litsphere.core.geometry.circle import (
    DEFAULT_RINGS,
    DEFAULT_SECTORS,
    Circle,
    circle_sphere,
    matcap_circle,
)
from litsphere.core.geometry.circle_density import RESOLUTION_RANGE
from litsphere.core.projectfile.project import ImageRef, Sphere
from litsphere.errors import InputError


@dataclass
class MatcapImport:
    """What an import adds to a project: ``project.images[key] = image``,
    ``project.spheres[sphere.name] = sphere``; ``source`` is the loaded image (linear light)."""

    key: str
    image: ImageRef
    source: SourceImage
    circle: Circle
    sphere: Sphere


def import_matcap(
    path: str | Path,
    *,
    key: str = "matcap",
    name: str | None = None,
    rings: int = DEFAULT_RINGS,
    sectors: int = DEFAULT_SECTORS,
) -> MatcapImport:
    """Load a MatCap image file and fit a circle capture to its inscribed disk.

    The sphere's resolution is the MatCap's own (its shorter side, within 16..8192), its name
    ``name`` or the file's stem. Raises InputError naming the file when it cannot be read or is
    too small to hold a disk; a non-square image is accepted (its inscribed disk is captured).
    """
    path = Path(path)
    source = load_image(path, key)
    w, h = source.size
    side = min(w, h)
    if side < RESOLUTION_RANGE[0]:
        raise InputError(
            f"a MatCap must be at least {RESOLUTION_RANGE[0]} pixels on a side, got {w}x{h}", path
        )
    circle = matcap_circle(w, h)
    resolution = min(side, RESOLUTION_RANGE[1])
    sphere = circle_sphere(
        key, circle, rings, sectors, resolution=resolution, name=name or path.stem
    )
    return MatcapImport(key, ImageRef(path=path.resolve()), source, circle, sphere)
