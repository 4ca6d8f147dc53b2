"""Known answers for tests and the bench: an analytic shading painted onto a sphere in a
synthetic artwork, and exact rings x sectors captures of it.

The artwork is the orthographic picture of a sphere (centre ``c``, radius ``r`` pixels) whose
pixel at a normal n shows ``shading(n)``, anti-aliased at the silhouette, transparent outside.
A capture whose planar vertices are the exact projections P = c + r·(nx, −ny) of the spherical
vertices should bake back to ``analytic_sphere`` -- up to the error of the paper's piecewise
mapping, which falls as the triangles shrink.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from litsphere.core.files.colour import linear_to_srgb
from litsphere.core.files.images import SourceImage
from litsphere.core.geometry.capture import PlanarTriangle, SphericalTriangle
from litsphere.core.geometry.circle import arc_midpoints, disk_triangles
from litsphere.core.geometry.spheremap import texel_centres, texel_normals
from litsphere.core.projectfile.model import Sphere

Shading = Callable[[np.ndarray], np.ndarray]

LIGHT = np.array([-0.45, 0.6, 0.66]) / np.linalg.norm([-0.45, 0.6, 0.66])
BASE = np.array([0.75, 0.22, 0.08])
SKY = np.array([0.12, 0.16, 0.30])


def shade(normals: np.ndarray) -> np.ndarray:
    """A smooth painterly shading: half-Lambert key light, cool fill, soft highlight.

    normals : (..., 3) unit -> (..., 3) float64 linear rgb in [0, 1]. Smooth (C-infinity) in n.
    """
    n = np.asarray(normals, dtype=np.float64)
    lam = 0.5 * (n @ LIGHT) + 0.5
    half = LIGHT + np.array([0.0, 0.0, 1.0])
    half /= np.linalg.norm(half)
    spec = np.exp(-np.sum((n - half) ** 2, axis=-1) / 0.02)
    fill = 0.5 * (1.0 - n[..., 1])
    rgb = BASE * lam[..., None] ** 2 + SKY * fill[..., None] * 0.5 + 0.6 * spec[..., None]
    return np.clip(rgb, 0.0, 1.0)


def analytic_sphere(resolution: int, shading: Shading = shade) -> tuple[np.ndarray, np.ndarray]:
    """The exact lit sphere: (rgb (R, R, 3) float32 linear, inside (R, R) bool)."""
    n, inside = texel_normals(resolution)
    return shading(n).astype(np.float32), inside


def textured_sphere(
    resolution: int, feature: float = 1.0, amplitude: float = 0.04, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A lit sphere with a known lighting / detail split (core.detail's measurement): the
    lighting is :func:`shade`, the detail band-limited noise (white noise under a Gaussian of
    ``feature`` texels, RMS ``amplitude`` in linear light), added to it.

    Returns (lighting, detail, inside): (R, R, 3) float32 twice and (R, R) bool; the sphere is
    ``clip(lighting + detail, 0, 1)``.
    """
    from scipy import ndimage

    lighting, inside = analytic_sphere(resolution)
    noise = np.random.default_rng(seed).standard_normal((resolution, resolution, 3))
    noise = ndimage.gaussian_filter(noise, (feature, feature, 0))
    detail = (amplitude * noise / noise.std()).astype(np.float32)
    return lighting, detail, inside


def painted_sphere(
    size: int = 512,
    radius: float | None = None,
    centre: tuple[float, float] | None = None,
    shading: Shading = shade,
    supersample: int = 4,
    name: str = "art",
) -> SourceImage:
    """A size x size artwork of a sphere painted with ``shading``; alpha is the silhouette's
    anti-aliased coverage (k x k sub-samples), transparent outside.

    radius : pixels (default 0.45·size); centre : (cx, cy) pixels (default the image centre).
    """
    r = 0.45 * size if radius is None else float(radius)
    cx, cy = (size / 2.0, size / 2.0) if centre is None else centre
    k = supersample
    sub = (np.arange(size * k) + 0.5) / k
    x = (sub[None, :] - cx) / r
    y = -(sub[:, None] - cy) / r
    r2 = x * x + y * y
    inside = r2 <= 1.0
    n = np.zeros((size * k, size * k, 3))
    n[..., 0], n[..., 1] = x, y
    n[..., 2] = np.sqrt(np.clip(1.0 - r2, 0.0, 1.0))
    rgb = shading(n) * inside[..., None]
    acc = rgb.reshape(size, k, size, k, 3).sum(axis=(1, 3))
    cnt = inside.reshape(size, k, size, k).sum(axis=(1, 3)).astype(np.float64)
    straight = acc / np.maximum(cnt, 1.0)[..., None]
    return SourceImage(straight.astype(np.float32), (cnt / (k * k)).astype(np.float32), None, name)


def rings_sectors(rings: int, sectors: int) -> np.ndarray:
    """Spherical triangles that tile the front hemisphere exactly: the circle capture's
    (:func:`litsphere.core.geometry.circle.disk_triangles`), polar angles k/rings·90°, azimuths
    j/sectors·360°, a fan around the pole then two triangles per quad.

    Returns (sectors·(2·rings − 1), 3, 3) float64 unit normals, every triangle counter-clockwise
    seen from the viewer.
    """
    return disk_triangles(rings, sectors)


def project_to_art(normals: np.ndarray, radius: float, centre: tuple[float, float]) -> np.ndarray:
    """Orthographic projection into the artwork: (..., 3) -> (..., 2) pixels, P = c + r·(nx, −ny)."""
    n = np.asarray(normals, dtype=np.float64)
    return np.stack([centre[0] + radius * n[..., 0], centre[1] - radius * n[..., 1]], axis=-1)


def exact_capture(
    triangles: np.ndarray,
    radius: float,
    centre: tuple[float, float],
    image: str = "art",
    midpoints: str = "half",
) -> tuple[list[PlanarTriangle], list[SphericalTriangle]]:
    """One planar triangle per spherical one, its vertices the exact projections of the normals.

    triangles : (n, 3, 3) unit normals. midpoints : "half" (t = 0.5, the default of the file
    format) or "projected" (t places each planar midpoint at the projection of the arc midpoint,
    as near as the edge allows -- what a careful user does with the sliders; the circle
    capture's ``midpoints="arc"``, :func:`litsphere.core.geometry.circle.arc_midpoints`).
    """
    tris = np.asarray(triangles, dtype=np.float64)
    t_all = arc_midpoints(tris) if midpoints == "projected" else np.full((len(tris), 3), 0.5)
    planar, spherical = [], []
    for i, tri in enumerate(tris):
        pid = f"t{i}"
        planar.append(PlanarTriangle(pid, image, project_to_art(tri, radius, centre), t_all[i]))
        spherical.append(SphericalTriangle(pid, tri))
    return planar, spherical


def synthetic_sphere(
    rings: int,
    sectors: int,
    resolution: int = 256,
    art_size: int = 512,
    midpoints: str = "half",
    blur: float = 0.0,
    fill: str = "pull-push",
):
    """A Sphere capturing :func:`painted_sphere` (default size and placement) and its images dict.

    Returns (sphere, {"art": SourceImage}).
    """
    radius, centre = 0.45 * art_size, (art_size / 2.0, art_size / 2.0)
    planar, spherical = exact_capture(
        rings_sectors(rings, sectors), radius, centre, "art", midpoints
    )
    sphere = Sphere(resolution, blur, fill, planar, spherical, name=f"rings{rings}x{sectors}")
    return sphere, {"art": painted_sphere(art_size, radius, centre)}


def disk_error(
    rgb: np.ndarray, truth: np.ndarray, inside: np.ndarray, rim: float = 1.0
) -> tuple[float, float]:
    """(RMS, max) of |rgb − truth| over texels with |xy| <= rim, in 8-bit sRGB steps (0..255)."""
    r = rgb.shape[0]
    xy = texel_centres(r)
    sel = inside & (np.hypot(xy[..., 0], xy[..., 1]) <= rim)
    d = (linear_to_srgb(rgb) - linear_to_srgb(truth))[sel] * 255.0
    return float(np.sqrt(np.mean(d**2))), float(np.abs(d).max())
