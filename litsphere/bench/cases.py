"""Bench inputs with known answers: an analytic lit sphere, its painting, and grid captures of it.

Built on ``litsphere.core.geometry.synthetic`` (the painted sphere, the rings x sectors grid, the exact
capture whose planar vertices are the projections of the normals), with a shading that has fine
bands (so filters and supersampling have something to do) and two additions of the bench:

- ``truth_map``: the analytic answer averaged over each texel (what an ideal bake stores);
- ``exact_painting``: the sphere painted *through the capture's own mapping*, so that baking is
  exact up to sampling and filtering -- the model's error (gnomonic pieces against an
  orthographic painting) is then measured separately, by the density knob.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from litsphere.core.files.images import SourceImage
from litsphere.core.geometry.capture import piece_homographies, planar_pieces, spherical_pieces
from litsphere.core.geometry.spheremap import texel_axes, texel_centres, xy_to_normal
from litsphere.core.geometry.synthetic import exact_capture, painted_sphere, rings_sectors
from litsphere.core.projectfile.model import Sphere

_LIGHT = np.array([-0.45, 0.6, 0.66]) / np.linalg.norm([-0.45, 0.6, 0.66])
_STRIPE_AXIS = np.array([0.6, 0.8, 0.0])
_FINE_AXIS = np.array([-0.8, 0.0, 0.6])


def shade(normals: np.ndarray, stripes: float = 24.0) -> np.ndarray:
    """Analytic lit sphere: normals (..., 3) unit -> linear rgb (..., 3) float64 in [0, 1].

    A warm key light, a cool rim light ((1 - z)^4) and bands equally spaced in *angle* around an
    in-plane axis (``stripes`` radians⁻¹) and finer ones (3.3x) around a tilted axis, so their
    disk-space frequency grows without bound towards the rim, where sphere maps are hardest.
    """
    n = np.asarray(normals, dtype=np.float64)
    d = np.clip(n @ _LIGHT, 0.0, 1.0)[..., None]
    rim = ((1.0 - np.clip(n[..., 2], 0.0, 1.0)) ** 4)[..., None]
    base = np.array([0.04, 0.03, 0.06]) + d * np.array([0.85, 0.55, 0.32]) + rim * np.array([0.1, 0.3, 0.55])
    ang = np.arccos(np.clip(n @ _STRIPE_AXIS, -1.0, 1.0))
    fine = np.arccos(np.clip(n @ _FINE_AXIS, -1.0, 1.0))
    band = (0.8 + 0.14 * np.sin(stripes * ang) + 0.06 * np.sin(3.3 * stripes * fine))[..., None]
    return np.clip(base * band, 0.0, 1.0)


def truth_map(resolution: int, sub: int = 4, stripes: float = 24.0) -> np.ndarray:
    """The analytic lit sphere averaged over each texel's part of the disk: (R, R, 3) float32.

    ``sub`` x ``sub`` analytic samples per texel; texels with no sample in the disk get the rim.
    """
    r = int(resolution)
    out = np.zeros((r, r, 3), dtype=np.float64)
    cnt = np.zeros((r, r, 1), dtype=np.float64)
    xs, ys = (axis.reshape(r, sub) for axis in texel_axes(r, sub))
    for a in range(sub):
        for b in range(sub):
            x, y = xs[:, a], ys[:, b]
            xy = np.stack(np.broadcast_arrays(x[None, :], y[:, None]), axis=-1)
            n, inside = xy_to_normal(xy)
            out += np.where(inside[..., None], shade(n, stripes), 0.0)
            cnt += inside[..., None]
    rim = shade(xy_to_normal(texel_centres(r))[0], stripes)
    return np.where(cnt > 0, out / np.maximum(cnt, 1), rim).astype(np.float32)


def painting(size: int, stripes: float = 24.0) -> SourceImage:
    """The analytic sphere painted (orthographic, filling the size x size image, alpha the
    anti-aliased silhouette) by ``core.synthetic.painted_sphere``."""
    sub = 2 if size <= 1024 else 1  # the painter evaluates (size·sub)² normals at once
    return painted_sphere(int(size), size / 2.0, (size / 2.0, size / 2.0), lambda n: shade(n, stripes),
                          supersample=sub, name="painting")


@dataclass
class Case:
    """A sphere to bake, its images, and the analytic answer's parameters."""

    sphere: Sphere
    images: dict[str, SourceImage]
    stripes: float


def grid_capture(rings: int, sectors: int, image: SourceImage, resolution: int = 512,
                 drop_every: int = 0, stripes: float = 24.0) -> Case:
    """Capture the painting with ``core.synthetic.rings_sectors`` and ``exact_capture``;
    ``drop_every`` > 0 leaves every n-th triangle out (holes for the fill to close)."""
    size = image.rgb.shape[0]
    planar, spherical = exact_capture(rings_sectors(rings, sectors), size / 2.0, (size / 2.0, size / 2.0),
                                      "painting")
    if drop_every:
        keep = [k for k in range(len(planar)) if k % drop_every != drop_every - 1]
        planar, spherical = [planar[k] for k in keep], [spherical[k] for k in keep]
    sphere = Sphere(resolution=resolution, planar=planar, spherical=spherical, name="grid")
    return Case(sphere, {"painting": image}, stripes)


def exact_painting(case: Case, size: int) -> SourceImage:
    """Paint the analytic sphere *through the capture's own mapping*: every source pixel inside a
    planar piece shows the shading of the normal that the piece's gnomonic map sends there
    (the inverse homography), so baking ``case`` with it is exact up to sampling and filtering.
    Pixels in no piece show the orthographic painting (alpha 1 inside the disk, 0 outside).
    """
    base = painting(size, case.stripes)
    rgb = base.rgb.astype(np.float64)
    done = np.zeros(rgb.shape[:2], dtype=bool)
    s = size
    for tri in case.sphere.spherical:
        planar = case.sphere.planar_by_id(tri.planar)
        pp = planar_pieces(planar.points, planar.midpoints)
        sp = spherical_pieces(tri.normals / np.linalg.norm(tri.normals, axis=1, keepdims=True))
        hom = piece_homographies(sp, pp)
        for k in range(4):
            a, b, c = pp[k]
            x0, y0 = np.floor(pp[k].min(axis=0)).astype(int)
            x1, y1 = np.ceil(pp[k].max(axis=0)).astype(int)
            x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, s), min(y1, s)
            if x1 <= x0 or y1 <= y0:
                continue
            px, py = np.meshgrid(np.arange(x0, x1) + 0.5, np.arange(y0, y1) + 0.5)
            q = np.stack([px, py], -1)

            def side(u, v, q=q):
                return (v[0] - u[0]) * (q[..., 1] - u[1]) - (v[1] - u[1]) * (q[..., 0] - u[0])

            d = np.stack([side(a, b), side(b, c), side(c, a)])
            inside = (np.all(d >= 0, axis=0) | np.all(d <= 0, axis=0)) & ~done[y0:y1, x0:x1]
            if not inside.any():
                continue
            hp = np.concatenate([q[inside], np.ones((int(inside.sum()), 1))], axis=1)
            n = hp @ np.linalg.inv(hom[k])  # (hx, hy, hw) = n @ H  =>  n ∝ (p, 1) @ H^-1
            n /= np.linalg.norm(n, axis=1, keepdims=True)
            n *= np.where(n @ sp[k].sum(axis=0) < 0, -1.0, 1.0)[:, None]
            n[:, 2] = np.maximum(n[:, 2], 0.0)
            n /= np.linalg.norm(n, axis=1, keepdims=True)
            block = rgb[y0:y1, x0:x1]
            block[inside] = shade(n, case.stripes)
            done[y0:y1, x0:x1] |= inside
    alpha = np.where(done, 1.0, base.alpha)
    return SourceImage(rgb.astype(np.float32), alpha.astype(np.float32), None, "painting")
