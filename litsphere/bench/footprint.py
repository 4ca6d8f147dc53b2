"""A footprint-aware source filter for the bench: trilinear mip sampling by the mapping's Jacobian.

The core samples the source bilinearly at one point per (sub-)sample, which aliases where a
piece shrinks the source a lot. Here each sample's footprint -- the longer side of the source
parallelogram that one sample spacing of the sphere map covers (finite differences of the
piece's homography) -- picks a level of a box-filtered mip pyramid of the premultiplied source,
and the sample blends the two nearest levels (isotropic, like GL's LINEAR_MIPMAP_LINEAR).

``footprint_bake`` is ``core.bake.bake_sphere`` with that filter; it reuses the core's piece
classification, homographies, compositing, fill and blur, so only the sampling differs.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from litsphere.core import capture
from litsphere.core.bake import BakeResult, BakeSettings, composite, finish, usable_triangles
from litsphere.core.colour import linear_to_srgb
from litsphere.core.images import SourceImage
from litsphere.core.raster import Layer
from litsphere.core.raster_setup import prepare_normals, projected_bounds
from litsphere.core.spheremap import texel_axes
from litsphere.tolerances import TOL

#: Added to log2(footprint) when picking the mip level. A box level of side 2^λ blended with the
#: next (trilinear) is about twice as wide as the footprint; -1 gives the best texel averages on the
#: bench's painting (measured: see docs/bench.md).
LOD_BIAS = -1.0


def mip_pyramid(premultiplied: np.ndarray) -> list[np.ndarray]:
    """Box-filtered levels of a premultiplied (H, W, 4) image, down to 1 x 1 (edge-padded halves)."""
    levels = [np.asarray(premultiplied, dtype=np.float32)]
    while max(levels[-1].shape[:2]) > 1:
        a = levels[-1]
        if a.shape[0] % 2:
            a = np.concatenate([a, a[-1:]], axis=0)
        if a.shape[1] % 2:
            a = np.concatenate([a, a[:, -1:]], axis=1)
        levels.append(0.25 * (a[0::2, 0::2] + a[1::2, 0::2] + a[0::2, 1::2] + a[1::2, 1::2]))
    return levels


def _bilinear(pm: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Premultiplied bilinear taps (clamped to the edge) at pixel positions of one level: (N, 4)."""
    h, w = pm.shape[:2]
    fx, fy = x - 0.5, y - 0.5
    x0, y0 = np.floor(fx), np.floor(fy)
    ax, ay = (fx - x0)[:, None], (fy - y0)[:, None]
    i0 = np.clip(x0.astype(np.intp), 0, w - 1)
    j0 = np.clip(y0.astype(np.intp), 0, h - 1)
    i1 = np.clip(x0.astype(np.intp) + 1, 0, w - 1)
    j1 = np.clip(y0.astype(np.intp) + 1, 0, h - 1)
    top = pm[j0, i0] * (1 - ax) + pm[j0, i1] * ax
    bot = pm[j1, i0] * (1 - ax) + pm[j1, i1] * ax
    return top * (1 - ay) + bot * ay


def sample_footprint(levels: list[np.ndarray], points: np.ndarray, footprint: np.ndarray) -> np.ndarray:
    """Trilinear sample of a mip pyramid.

    points : (N, 2) level-0 pixels (x right, y down); footprint : (N,) source pixels per sample.
    Returns (N, 4) float32 premultiplied; points outside the image or not finite sample nothing.
    """
    h, w = levels[0].shape[:2]
    x, y = points[:, 0], points[:, 1]
    ok = (x >= 0) & (x <= w) & (y >= 0) & (y <= h) & np.isfinite(footprint)
    x, y = np.where(ok, x, 0.5), np.where(ok, y, 0.5)
    lam = np.clip(np.log2(np.maximum(np.where(ok, footprint, 1.0), 1.0)) + LOD_BIAS, 0.0, len(levels) - 1)
    lo = np.floor(lam).astype(np.intp)
    t = (lam - lo)[:, None]
    out = np.zeros((len(x), 4), dtype=np.float64)
    for lev in np.unique(lo):
        m = lo == lev
        s = 2.0**lev
        a = _bilinear(levels[lev], x[m] / s, y[m] / s)
        nxt = min(lev + 1, len(levels) - 1)
        b = _bilinear(levels[nxt], x[m] / 2.0**nxt, y[m] / 2.0**nxt)
        out[m] = (1 - t[m]) * a + t[m] * b
    return np.where(ok[:, None], out, 0.0).astype(np.float32)


def footprint_layer(normals: np.ndarray, planar: capture.PlanarTriangle, levels: list[np.ndarray],
                    resolution: int, supersample: int = 1) -> Layer | None:
    """``core.bake.bake_layer`` with footprint-aware sampling (same texels, pieces, points)."""
    r, k = int(resolution), int(supersample)
    s = prepare_normals(normals)
    xmin, xmax, ymin, ymax = projected_bounds(s)
    i0 = max(int(np.floor((xmin + 1.0) * 0.5 * r)) - 1, 0)
    i1 = min(int(np.floor((xmax + 1.0) * 0.5 * r)) + 2, r)
    j0 = max(int(np.floor((1.0 - ymax) * 0.5 * r)) - 1, 0)
    j1 = min(int(np.floor((1.0 - ymin) * 0.5 * r)) + 2, r)
    if i1 <= i0 or j1 <= j0:
        return None
    h, w = j1 - j0, i1 - i0
    x, y = texel_axes(r, k, columns=(i0, i1), rows=(j0, j1))
    r2 = y[:, None] ** 2 + x[None, :] ** 2
    jj, ii = np.nonzero(r2 <= 1.0)
    if len(jj) == 0:
        return None
    xy = np.stack([x[ii], y[jj]], axis=1)
    n = np.concatenate([xy, np.sqrt(1.0 - r2[jj, ii])[:, None]], axis=1)
    planes = capture.classify_planes(s)
    e = planes[:, :3] / np.linalg.norm(planes[:, :3], axis=0)
    inside = (n @ e >= -TOL.inside_slack).all(axis=1) & (n @ s.sum(axis=0) > 0.0)
    if not inside.any():
        return None
    n, xy, jj, ii = n[inside], xy[inside], jj[inside], ii[inside]
    g = n @ planes[:, 3:]
    piece = np.full(len(n), 3, dtype=np.intp)
    for c in (2, 1, 0):
        piece[g[:, c] > 0.0] = c
    hom = capture.piece_homographies(capture.spherical_pieces(s), capture.planar_pieces(planar.points, planar.midpoints))[piece]

    def project(q: np.ndarray) -> np.ndarray:
        rr = np.minimum(q[:, 0] ** 2 + q[:, 1] ** 2, 1.0)
        m = np.concatenate([q, np.sqrt(1.0 - rr)[:, None]], axis=1)
        hh = np.einsum("ni,nij->nj", m, hom)
        return hh[:, :2] / np.where(hh[:, 2:] > 0, hh[:, 2:], np.nan)

    step = 2.0 / (r * k)  # one sample spacing in disk units
    dx = np.array([0.5 * step, 0.0])
    dy = np.array([0.0, 0.5 * step])
    pts = project(xy)
    jx = project(xy + dx) - project(xy - dx)
    jy = project(xy + dy) - project(xy - dy)
    foot = np.maximum(np.hypot(jx[:, 0], jx[:, 1]), np.hypot(jy[:, 0], jy[:, 1]))
    foot = np.where(np.isfinite(foot), foot, 1.0)
    rgba = sample_footprint(levels, pts, foot)
    acc = np.zeros((h * k, w * k, 4), dtype=np.float32)
    acc[jj, ii] = rgba
    if k > 1:
        acc = acc.reshape(h, k, w, k, 4).mean(axis=(1, 3), dtype=np.float32)
    return Layer(j0, i0, np.clip(acc, 0.0, 1.0))


def footprint_bake(sphere, images: Mapping[str, SourceImage], settings: BakeSettings | None = None) -> BakeResult:
    """Bake like ``core.bake.bake_sphere`` (settings.filter is ignored) with footprint sampling."""
    st = settings or BakeSettings.for_sphere(sphere)
    pyramids: dict[str, list[np.ndarray]] = {}
    layers = []
    usable, msgs, skipped = usable_triangles(sphere, images)
    for _, tri, planar in usable:
        if planar.image not in pyramids:
            img = images[planar.image]
            if st.colour == "srgb":
                img = SourceImage(linear_to_srgb(img.rgb), img.alpha)
            pyramids[planar.image] = mip_pyramid(img.premultiplied())
        layers.append(footprint_layer(tri.normals, planar, pyramids[planar.image], st.resolution, st.supersample))
    rgb, cov = finish(composite(layers, st.resolution), st)
    return BakeResult(rgb, cov, msgs, skipped)
