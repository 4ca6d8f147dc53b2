"""The per-sample step of the numpy raster: for covered samples of several triangles at once,
the antipode test, the piece (sign tests against the great circles through the arc midpoints),
the piece's homography to the planar point, and the source sample -- the core's bilinear or
nearest one, or a ``Sampler`` (the bench's footprint filter) in its place.

``raster.rasterize_many`` finds the covered samples (the inside tests) and scatters what this
returns into the layers; ``kernel.c: ls_raster`` is the compiled twin of both, bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from litsphere.core.baking.raster_setup import Prepared
from litsphere.core.baking.sampling import sample_planes
from litsphere.core.files.images import SourceImage


class Samples(NamedTuple):
    """Covered samples of one source image, handed to a ``Sampler``; arrays (m,).

    x, y : source pixels (x right, y down) that the gnomonic map gives each sample (NaN where it
        fails, as ``sampling.sample_planes`` expects).
    disk_x, disk_y : the samples' disk coordinates (z = sqrt(1 - x² - y²)).
    piece : intp indices into ``homographies`` (triangle index · 4 + piece): the piece's
        homography maps a disk point (x, y, z) to the homogeneous source point.
    homographies : (n · 4, 3, 3) float64, ``Prepared.hom`` of all the triangles.
    spacing : one sample step on the sub-sample grid, in disk units (2 / (R k)).
    """

    x: np.ndarray
    y: np.ndarray
    disk_x: np.ndarray
    disk_y: np.ndarray
    piece: np.ndarray
    homographies: np.ndarray
    spacing: float


#: A source filter in place of the core's bilinear or nearest sample (``rasterize_many``'s
#: ``sampler``): (image, samples) -> premultiplied rgba (4, m) float32. Called from several
#: threads at once.
Sampler = Callable[[SourceImage, Samples], np.ndarray]


def map_and_sample(
    prep: Prepared,
    tri: np.ndarray,
    slot: np.ndarray,
    px: np.ndarray,
    py: np.ndarray,
    images: dict,
    image_number: list[int],
    filter: str,
    sampler: Sampler | None = None,
    spacing: float = 0.0,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Premultiplied rgba (4, m) of samples at disk coordinates (px, py) inside triangles ``tri``
    (indices into prep; ``slot`` their item numbers); also the mask of the samples kept (None:
    all), when some turned out to lie in a triangle's antipode. sampler, spacing: see
    ``rasterize_many`` and ``Samples``."""
    pz = np.sqrt(np.maximum(1.0 - ((py * py) + (px * px)), 0.0))  # as _z_plane, bit for bit
    keep = None
    # The edge planes also hold the antipodal triangle, which lies in z <= 0: only samples at the
    # very rim (z within the slack) can be in it; test those against S0 + S1 + S2.
    low = np.flatnonzero(pz < 1e-3)
    if len(low):
        t4 = prep.tests[:, :, 3].take(tri[low], axis=0)  # (m, 3)
        back = np.einsum("mi,mi->m", t4, np.stack([px[low], py[low], pz[low]], axis=1)) <= 0.0
        if back.any():
            keep = np.ones(len(tri), dtype=bool)
            keep[low[back]] = False
            tri, slot, px, py, pz = tri[keep], slot[keep], px[keep], py[keep], pz[keep]
    corner = prep.corners  # (n, 3, 3): column c is g_c
    piece = np.full(len(tri), 3, dtype=np.intp)
    for c in (2, 1, 0):
        g = corner[:, :, c]
        piece[g[:, 0].take(tri) * px + g[:, 1].take(tri) * py + g[:, 2].take(tri) * pz > 0.0] = c
    hom = prep.hom.reshape(-1, 3, 3)  # (n·4, 3, 3)
    hp = tri * 4 + piece
    hx, hy, hw = (
        hom[:, 0, j].take(hp) * px + hom[:, 1, j].take(hp) * py + hom[:, 2, j].take(hp) * pz
        for j in range(3)
    )
    good = hw > 0.0
    if not good.all():
        hw = np.where(good, hw, 1.0)
        hx = np.where(good, hx, np.nan)
    sx, sy = hx / hw, hy / hw

    def draw(img: SourceImage, sel: np.ndarray | None) -> np.ndarray:
        if sampler is None:
            if sel is None:
                return sample_planes(img, sx, sy, filter)
            return sample_planes(img, sx[sel], sy[sel], filter)
        got = Samples(sx, sy, px, py, hp, hom, spacing)
        if sel is not None:
            got = got._replace(**{f: getattr(got, f)[sel] for f in _PER_SAMPLE})
        return sampler(img, got)

    if len(images) == 1:
        return draw(next(iter(images.values())), None), keep
    rgba = np.empty((4, len(tri)), dtype=np.float32)
    which = np.array(image_number, dtype=np.intp).take(slot)
    for number, img in enumerate(images.values()):
        sel = np.flatnonzero(which == number)
        rgba[:, sel] = draw(img, sel)
    return rgba, keep


_PER_SAMPLE = ("x", "y", "disk_x", "disk_y", "piece")
