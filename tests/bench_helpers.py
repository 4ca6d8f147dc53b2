"""Helpers for the bench, GPU-bake and stability tests (the hypothesis strategies are shared, in
tests/strategies.py)."""

from __future__ import annotations

import numpy as np


def unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def point_in_triangles(p: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Which points (n, 2) lie in (inclusive) any of the 2D triangles (m, 3, 2): (n,) bool."""
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]

    def cross(o, u, q):
        return (u[None, :, 0] - o[None, :, 0]) * (q[:, None, 1] - o[None, :, 1]) - (
            u[None, :, 1] - o[None, :, 1]
        ) * (q[:, None, 0] - o[None, :, 0])

    d0, d1, d2 = cross(a, b, p), cross(b, c, p), cross(c, a, p)
    neg = (d0 < 0) | (d1 < 0) | (d2 < 0)
    pos = (d0 > 0) | (d1 > 0) | (d2 > 0)
    return np.any(~(neg & pos), axis=1)


def rgba_image(h: int, w: int, seed: int = 0, alpha: bool = False) -> np.ndarray:
    """A random test image (h, w, 4) float32 with smooth-ish structure, alpha 1 unless asked."""
    rng = np.random.default_rng(seed)
    img = np.empty((h, w, 4), dtype=np.float32)
    img[..., :3] = rng.random((h, w, 3))
    img[..., 3] = rng.random((h, w)) if alpha else 1.0
    return img


def const_image(h: int, w: int, colour):
    """A SourceImage of one colour (alpha 1)."""
    from litsphere.core.files.images import SourceImage

    rgb = np.empty((h, w, 3), np.float32)
    rgb[...] = np.asarray(colour, np.float32)
    return SourceImage(rgb, np.ones((h, w), np.float32), None, "a")


def textured_rgb(h: int, w: int, seed: int = 0, dtype=np.float32) -> np.ndarray:
    """(h, w, 3) smooth random texture in [0.1, 0.9] (a few sinusoids per channel, a period of
    4-12 pixels): every sample position shows in the bake, unlike a constant colour."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:h, 0:w].astype(np.float64) + 0.5
    rgb = np.empty((h, w, 3), np.float64)
    for c in range(3):
        fx, fy = 2 * np.pi / rng.uniform(4, 12, 2)
        phase = rng.uniform(0, 2 * np.pi, 2)
        rgb[..., c] = 0.5 + 0.2 * np.sin(fx * x + phase[0]) + 0.2 * np.cos(fy * y + phase[1])
    return rgb.astype(dtype)


def textured_image(h: int, w: int, seed: int = 0):
    """A SourceImage of :func:`textured_rgb` (alpha 1)."""
    from litsphere.core.files.images import SourceImage

    return SourceImage(textured_rgb(h, w, seed), np.ones((h, w), np.float32), None, "a")


def sphere_of(items, resolution: int = 32, image: str = "a"):
    """A Sphere with one planar + spherical triangle per (normals (3, 3), points (3, 2),
    midpoints (3,) or None) item, all on ``image``."""
    from litsphere.core.geometry.capture import PlanarTriangle, SphericalTriangle
    from litsphere.core.projectfile.model import Sphere

    planar, spherical = [], []
    for k, (normals, points, mids) in enumerate(items):
        mids = np.full(3, 0.5) if mids is None else np.asarray(mids, dtype=np.float64)
        planar.append(PlanarTriangle(f"t{k}", image, np.asarray(points), mids))
        spherical.append(SphericalTriangle(f"t{k}", np.asarray(normals)))
    return Sphere(resolution=resolution, planar=planar, spherical=spherical, name="s")


#: Background of stability renders (a colour the test maps never produce).
MAGENTA = (1.0, 0.0, 1.0)


def render_mesh(ctx, mesh, rgb_map: np.ndarray, lookup: str = "plain", size: int = 128, msaa: int = 1):
    """Render ``mesh`` ("sphere" for a unit icosphere) orthographically with one lit sphere.

    Returns (image (size, size, 3) uint8, object mask (size, size) bool: not background).
    """
    from litsphere.render.camera import OrbitCamera
    from litsphere.render.renderer import SceneRenderer

    if isinstance(mesh, str):
        from litsphere.bench.render_knobs import sphere_mesh

        mesh = sphere_mesh(4)
    r = SceneRenderer(ctx)
    try:
        r.set_meshes([mesh])
        r.set_sphere("m", np.ascontiguousarray(rgb_map, dtype=np.float32))
        r.assign(None, "*", "m")
        cam = OrbitCamera(ortho=True).fit(*r.bounds())
        r.render(cam, (size, size), lookup=lookup, msaa=msaa, background=MAGENTA)
        img = r.read()
    finally:
        r.release()
    obj = np.any(img != np.array([255, 0, 255], np.uint8), axis=-1)
    return img, obj
