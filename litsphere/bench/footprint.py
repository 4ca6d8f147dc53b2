"""A footprint-aware source filter for the bench: trilinear mip sampling by the mapping's Jacobian.

The core samples the source bilinearly at one point per (sub-)sample, which aliases where a
piece shrinks the source a lot. Here each sample's footprint -- the longer side of the source
parallelogram that one sample spacing of the sphere map covers (finite differences of the
piece's homography) -- picks a level of a box-filtered mip pyramid of the premultiplied source,
and the sample blends the two nearest levels (isotropic, like GL's LINEAR_MIPMAP_LINEAR).

``footprint_bake`` is ``core.bake.bake_sphere`` with that filter as its sampler
(``core.raster_sample.Sampler``): the core's texels, inside tests, pieces, homographies, source
points, compositing, fill and blur, so only the sampling differs.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping

import numpy as np

from litsphere.core.baking.bake import BakeResult, BakeSettings, bake_sphere
from litsphere.core.baking.raster_sample import Samples
from litsphere.core.files.images import SourceImage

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


def footprints(s: Samples) -> np.ndarray:
    """Source pixels one sample step covers, (m,) float64: the longer side of the parallelogram
    that the piece's homography makes of a step along x and along y (central differences, z
    from the moved point, clamped to the disk); 1 where that is not finite."""
    hom = s.homographies[s.piece]  # (m, 3, 3)

    def project(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        z = np.sqrt(1.0 - np.minimum(x * x + y * y, 1.0))
        hh = np.einsum("ni,nij->nj", np.stack([x, y, z], axis=1), hom)
        return hh[:, :2] / np.where(hh[:, 2:] > 0, hh[:, 2:], np.nan)

    half = 0.5 * s.spacing
    jx = project(s.disk_x + half, s.disk_y) - project(s.disk_x - half, s.disk_y)
    jy = project(s.disk_x, s.disk_y + half) - project(s.disk_x, s.disk_y - half)
    foot = np.maximum(np.hypot(jx[:, 0], jx[:, 1]), np.hypot(jy[:, 0], jy[:, 1]))
    return np.where(np.isfinite(foot), foot, 1.0)


class FootprintSampler:
    """A ``core.raster_sample.Sampler``: each sample reads the mip pyramid of its source at the
    level its footprint picks. One pyramid per source image, built on first use (under a lock:
    the raster calls from several threads)."""

    def __init__(self) -> None:
        self._pyramids: dict[int, tuple[SourceImage, list[np.ndarray]]] = {}
        self._lock = threading.Lock()

    def levels(self, image: SourceImage) -> list[np.ndarray]:
        with self._lock:
            hit = self._pyramids.get(id(image))
            if hit is None:  # the image is kept with it, so its id stays its own
                hit = self._pyramids[id(image)] = (image, mip_pyramid(image.premultiplied()))
            return hit[1]

    def __call__(self, image: SourceImage, s: Samples) -> np.ndarray:
        points = np.stack([s.x, s.y], axis=1)
        return sample_footprint(self.levels(image), points, footprints(s)).T


def footprint_bake(
    sphere, images: Mapping[str, SourceImage], settings: BakeSettings | None = None
) -> BakeResult:
    """Bake like ``core.bake.bake_sphere`` (settings.filter is ignored) with footprint sampling."""
    return bake_sphere(sphere, images, settings, sampler=FootprintSampler())
