"""The data model of a project (conventions §3, §4): images, lit spheres and their triangles,
meshes. Plain data; reading, validating and writing the file is ``core.project``'s job.

``PlanarTriangle`` and ``SphericalTriangle`` live with the capture maths (``core.capture``) and
are re-exported here, so that the whole model imports from one place.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from litsphere.core.geometry.capture import PlanarTriangle, SphericalTriangle
from litsphere.core.projectfile.options import BAKE_FILLS, DEFAULT_FILL, DEFAULT_RESOLUTION
from litsphere.core.projectfile.schema import BLUR, check_resolution, number_problem

__all__ = ["ImageRef", "MeshRef", "PlanarTriangle", "Sphere", "SphericalTriangle"]


@dataclass(eq=False)
class ImageRef:
    """A source image: a file (``path``, absolute or relative to the project) or a swatch spec."""

    path: Path | None = None
    swatch: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        if (self.path is None) == (self.swatch is None):
            raise ValueError("ImageRef needs exactly one of path and swatch")
        if self.path is not None:
            self.path = Path(self.path)


@dataclass(eq=False)
class Sphere:
    """One lit sphere: resolution (texels), blur (sigma, texels), fill, its triangles.

    planar : PlanarTriangle list, ids unique; spherical : SphericalTriangle list in drawing
    order, each naming a planar id. extra : unknown JSON keys, kept on save.
    """

    resolution: int = DEFAULT_RESOLUTION
    blur: float = 0.0
    fill: str = DEFAULT_FILL
    planar: list[PlanarTriangle] = field(default_factory=list)
    spherical: list[SphericalTriangle] = field(default_factory=list)
    name: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        """The constructor checks the sphere's own fields against ``core.schema`` (ValueError
        naming the argument); a field set later is checked when the project is saved."""
        check_resolution(self.resolution, "Sphere resolution")
        problem = number_problem(self.blur, BLUR.lo, float(self.resolution))
        if problem is not None:
            raise ValueError(f"Sphere blur {problem}")
        if self.fill not in BAKE_FILLS:  # the file's, or the bench's "nearest" (never saved)
            raise ValueError(f"Sphere fill must be one of {BAKE_FILLS}, got {self.fill!r}")
        for name, value, kind in (("planar", self.planar, list), ("spherical", self.spherical, list),
                                  ("name", self.name, str), ("extra", self.extra, dict)):
            if not isinstance(value, kind):
                raise TypeError(f"Sphere {name} must be a {kind.__name__}, got "
                                f"{type(value).__name__}")

    def planar_by_id(self, id: str) -> PlanarTriangle | None:
        for p in self.planar:
            if p.id == id:
                return p
        return None


@dataclass(eq=False)
class MeshRef:
    """A mesh file and which sphere each of its parts uses (``"*"``: the default)."""

    path: Path
    parts: dict[str, str] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.path = Path(self.path)
