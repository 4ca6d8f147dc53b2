"""Circle capture: map a round region of a source image onto the hemisphere in one gesture.

The paper's Figure 8 was made "by forming a circle of triangles which mapped directly onto the
hemisphere". A :class:`Circle` (or ellipse) in source pixels is read as the orthographic picture
of a ball: the normal n = (nx, ny, nz) shows at the pixel

    P(n) = c + r·nx·a + ry·ny·b,   a = (cos α, −sin α),  b = (−sin α, −cos α)

(pixel coordinates, y down; α = ``angle`` in degrees, counter-clockwise on screen). So the centre
maps to (0, 0, 1), the top (smaller y, for α = 0) to (0, 1, 0) and the right to (1, 0, 0).
:func:`circle_capture` builds ordinary planar/spherical triangle pairs (conventions §3) for a fan
around the pole and rings out to the silhouette; every pair stays editable.

Finding the circle by itself is :func:`find_circle` (the methods: :mod:`litsphere.core.geometry.circle_fit`);
the inscribed disk of a MatCap is :func:`matcap_circle`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from litsphere.core.files.images import SourceImage
from litsphere.core.geometry import circle_fit
from litsphere.core.geometry.capture import PlanarTriangle, SphericalTriangle
from litsphere.core.geometry.circle_density import (
    DEFAULT_RINGS,
    DEFAULT_SECTORS,
    RINGS_RANGE,
    SECTORS_RANGE,
)
from litsphere.core.projectfile.model import Sphere
from litsphere.core.projectfile.options import DEFAULT_FILL
from litsphere.tolerances import TOL

MIDPOINTS = ("arc", "half")


@dataclass(frozen=True)
class Circle:
    """A circle (or ellipse) in source pixels: origin top-left, x right, y down (conventions §2).

    cx, cy : centre. r : radius along the (rotated) x axis. ry : radius along the up axis (None:
    a circle, ry = r). angle : degrees, counter-clockwise on screen, the ellipse's rotation.
    """

    cx: float
    cy: float
    r: float
    ry: float | None = None
    angle: float = 0.0

    @property
    def radius_y(self) -> float:
        return self.r if self.ry is None else float(self.ry)

    def axes(self) -> np.ndarray:
        """(2, 2) float64: rows a (where +nx points, times r) and b (where +ny points, times ry)."""
        t = math.radians(self.angle)
        a = np.array([math.cos(t), -math.sin(t)])
        b = np.array([-math.sin(t), -math.cos(t)])
        return np.stack([self.r * a, self.radius_y * b])

    def project(self, normals: np.ndarray) -> np.ndarray:
        """Orthographic projection into the image: normals (..., 3) -> pixels (..., 2) float64."""
        n = np.asarray(normals, dtype=np.float64)
        return np.array([self.cx, self.cy]) + n[..., :2] @ self.axes()

    def problem(self, width: int | None = None, height: int | None = None) -> str | None:
        """Why this circle cannot be captured from a width x height image, or None.

        Non-finite numbers, a radius <= 0, an absurd radius (more than 4 image diagonals) or a
        centre outside the image are problems; a circle partly outside the image is fine (those
        samples are holes, filled like any other).
        """
        values = {
            "cx": self.cx,
            "cy": self.cy,
            "r": self.r,
            "ry": self.r if self.ry is None else self.ry,
            "angle": self.angle,
        }
        for key, v in values.items():
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                return f"circle {key} must be a number, got {v!r}"
            if not math.isfinite(float(v)):
                return f"circle {key} must be finite, got {v!r}"
        if self.r <= 0 or self.radius_y <= 0:
            return f"circle radius must be > 0, got {self.r:g}" + (
                "" if self.ry is None else f" x {self.radius_y:g}"
            )
        if width is not None and height is not None:
            if not (0.0 <= self.cx <= width and 0.0 <= self.cy <= height):
                return (
                    f"circle centre ({self.cx:g}, {self.cy:g}) is outside the "
                    f"{width}x{height} image"
                )
            if max(self.r, self.radius_y) > 4.0 * math.hypot(width, height):
                return f"circle radius {max(self.r, self.radius_y):g} is absurd for a {width}x{height} image"
        return None


def collinear_count(circle: Circle, rings: int, sectors: int) -> int:
    """How many planar triangles of a rings x sectors capture of ``circle`` would be collinear
    (twice their area in pixels² below ``TOL.planar_area``, what ``capture.planar_problem``
    warns about): a circle a few pixels wide, or an ellipse as thin as a line, bakes only lines
    of the art. 0 for any circle the capture can use."""
    p = circle.project(disk_triangles(rings, sectors))  # (n, 3, 2)
    d1, d2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    area2 = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    return int(np.count_nonzero(~(area2 >= TOL.planar_area)))


def matcap_circle(width: int, height: int) -> Circle:
    """The disk inscribed in a width x height image, centred (a MatCap: texel centres of the
    sphere map land exactly on pixel centres when the image is square)."""
    return Circle(width / 2.0, height / 2.0, min(width, height) / 2.0)


def find_circle(source: SourceImage) -> Circle:
    """The round region of an artwork, found by itself (see :mod:`litsphere.core.geometry.circle_fit`):
    from the alpha mask when the image has transparency, otherwise from its edges.

    Raises ValueError (:class:`circle_fit.NoCircle`) when there is nothing round to find.
    """
    if not source.opaque:
        cx, cy, r = circle_fit.circle_from_alpha(source.alpha)
    else:
        cx, cy, r = circle_fit.circle_from_edges(source.rgb)
    return Circle(cx, cy, r)


def ring_angles(rings: int) -> np.ndarray:
    """Polar angles θ_k (radians, from the view axis) of the rings: uniform, 0 .. π/2.

    rings -> (rings + 1,) float64; θ_0 = 0 is the pole, θ_rings = π/2 the silhouette.
    """
    return np.linspace(0.0, math.pi / 2.0, rings + 1)


def disk_triangles(rings: int, sectors: int) -> np.ndarray:
    """Spherical triangles tiling the front hemisphere: a fan, then two per ring quad.

    Azimuth 0 is +x (the circle's right); sector j spans azimuths j..j+1 of 360°/sectors,
    counter-clockwise seen from the viewer. The outermost ring lies exactly on the silhouette
    (z = 0): its triangles are well shaped on the sphere (each has a vertex on the inner ring),
    only thin in the image, where the projection flattens (width r·(1 − cos(90°/rings))).

    Returns (sectors·(2·rings − 1), 3, 3) float64 unit normals, fan first, then ring by ring.
    """
    _check_density(rings, sectors)
    theta = ring_angles(rings)
    phi = 2.0 * math.pi * np.arange(sectors) / sectors
    st, ct = np.sin(theta), np.cos(theta)
    ct[-1] = 0.0  # exactly on the silhouette
    ring = np.stack(
        [
            st[:, None] * np.cos(phi)[None, :],
            st[:, None] * np.sin(phi)[None, :],
            np.repeat(ct[:, None], sectors, axis=1),
        ],
        axis=-1,
    )  # (rings + 1, sectors, 3); ring[0] is the pole, repeated
    ring[0] = (0.0, 0.0, 1.0)
    j = np.arange(sectors)
    j1 = (j + 1) % sectors
    tris = [np.stack([ring[0, j], ring[1, j], ring[1, j1]], axis=1)]
    for k in range(1, rings):
        lower = np.stack([ring[k, j], ring[k + 1, j], ring[k + 1, j1]], axis=1)
        upper = np.stack([ring[k, j], ring[k + 1, j1], ring[k, j1]], axis=1)
        tris.append(np.stack([lower, upper], axis=1).reshape(-1, 3, 3))
    return np.concatenate(tris)


def arc_midpoints(triangles: np.ndarray) -> np.ndarray:
    """Midpoint parameters that put each planar edge midpoint at the orthographic projection of
    the spherical arc midpoint, as near as the straight edge allows.

    triangles : (n, 3, 3) unit normals -> (n, 3) float64 t01, t12, t20 in [0, 1]. Computed in the
    unit disk (the projection drops z): the circle's map to pixels is affine, which keeps a point's
    parameter along an edge, so the same t serve every circle and ellipse. On a radial edge the
    projected arc midpoint lies on the edge (t > 0.5, towards the rim where the projection
    flattens); on a ring edge it lies on the perpendicular bisector (t = 0.5 exactly).
    """
    tri = np.asarray(triangles, dtype=np.float64)
    a = tri[:, [0, 1, 2]]
    b = tri[:, [1, 2, 0]]
    q = a + b
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    d = b[..., :2] - a[..., :2]
    dd = np.einsum("...i,...i->...", d, d)
    num = np.einsum("...i,...i->...", q[..., :2] - a[..., :2], d)
    t = np.where(dd > 0.0, num / np.where(dd > 0.0, dd, 1.0), 0.5)
    return np.clip(t, 0.0, 1.0)


def circle_capture(
    image: str,
    circle: Circle,
    rings: int = DEFAULT_RINGS,
    sectors: int = DEFAULT_SECTORS,
    *,
    midpoints: str = "arc",
    id_prefix: str = "c",
) -> tuple[list[PlanarTriangle], list[SphericalTriangle]]:
    """The triangles of a circle capture, in drawing order (fan first, then ring by ring).

    image : key of the source image in the project. circle : where the ball is (pixels).
    rings : 1..64 rings from the pole to the silhouette (uniform in polar angle).
    sectors : 3..256 sectors around. midpoints : "arc" (:func:`arc_midpoints`, the most faithful
    for a painted ball) or "half" (t = 0.5, the file format's default).
    id_prefix : planar ids are ``f"{id_prefix}{i}"``, i = 0 .. sectors·(2·rings − 1) − 1.

    Returns (planar, spherical): one planar triangle per spherical one, Si ↔ Pi, planar vertices
    the exact projections P(Si). Raises ValueError on a bad circle, density or midpoints.
    """
    why = circle.problem()
    if why is not None:
        raise ValueError(why)
    if midpoints not in MIDPOINTS:
        raise ValueError(f"midpoints must be one of {MIDPOINTS}, got {midpoints!r}")
    tris = disk_triangles(rings, sectors)
    points = circle.project(tris)  # (n, 3, 2)
    t = arc_midpoints(tris) if midpoints == "arc" else np.full((len(tris), 3), 0.5)
    planar, spherical = [], []
    for i in range(len(tris)):
        pid = f"{id_prefix}{i}"
        planar.append(PlanarTriangle(pid, image, points[i], t[i]))
        spherical.append(SphericalTriangle(pid, tris[i]))
    return planar, spherical


def circle_sphere(
    image: str,
    circle: Circle,
    rings: int = DEFAULT_RINGS,
    sectors: int = DEFAULT_SECTORS,
    *,
    resolution: int = 512,
    name: str = "",
    midpoints: str = "arc",
) -> Sphere:
    """A new Sphere (pull-push fill, no blur) holding :func:`circle_capture` of ``circle``."""
    planar, spherical = circle_capture(image, circle, rings, sectors, midpoints=midpoints)
    return Sphere(resolution, 0.0, DEFAULT_FILL, planar, spherical, name=name)


def _check_density(rings: int, sectors: int) -> None:
    for name, v, (lo, hi) in (("rings", rings, RINGS_RANGE), ("sectors", sectors, SECTORS_RANGE)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
            raise ValueError(f"{name} must be an integer from {lo} to {hi}, got {v!r}")
