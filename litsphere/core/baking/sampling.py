"""Sampling a SourceImage at continuous pixel positions, in linear light, premultiplied by alpha.

Pixel coordinates follow conventions §2: origin at the image's top-left corner, x right, y down,
the centre of pixel (0, 0) at (0.5, 0.5). A position outside [0, W] x [0, H] samples nothing
(alpha 0): out-of-image is a hole, not black.
"""

from __future__ import annotations

import numpy as np

from litsphere.core.files.images import SourceImage
from litsphere.core.projectfile.options import FILTERS


def sample(image: SourceImage, points: np.ndarray, filter: str = "bilinear") -> np.ndarray:
    """Premultiplied rgba at pixel positions.

    Parameters
    ----------
    image : SourceImage
    points : (N, 2) float -- (x, y) in pixels; non-finite points sample nothing.
    filter : "bilinear" (default) or "nearest".

    Returns
    -------
    rgba : (N, 4) float32 -- rgb·alpha and alpha.
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return sample_planes(image, pts[:, 0], pts[:, 1], filter).T


def sample_planes(
    image: SourceImage, x: np.ndarray, y: np.ndarray, filter: str = "bilinear"
) -> np.ndarray:
    """Like :func:`sample` with x, y : (N,) float64, returning channel-first (4, N) float32."""
    planes = image.premultiplied_planes()
    w, h = image.size
    ok = (x >= 0.0) & (x <= w) & (y >= 0.0) & (y <= h)  # NaN compares False
    inside = bool(ok.all())
    if not inside:
        x = np.where(ok, x, 0.5)
        y = np.where(ok, y, 0.5)
    if filter == "nearest":
        i = np.minimum(x.astype(np.intp), w - 1)
        j = np.minimum(y.astype(np.intp), h - 1)
        out = planes.take(j * w + i, axis=1)
    elif filter == "bilinear":
        # Pixel centres at +0.5; below the first centre the edge pixel is clamped (fx = 0).
        fx = np.maximum(x - 0.5, 0.0)
        fy = np.maximum(y - 0.5, 0.0)
        i0 = fx.astype(np.intp)  # floor, as fx >= 0
        j0 = fy.astype(np.intp)
        ax = (fx - i0).astype(np.float32)
        ay = (fy - j0).astype(np.float32)
        # Step to the right / lower neighbour; 0 at the far edges, where the edge pixel is clamped.
        di = (i0 < w - 1).astype(np.intp)
        dj = np.where(j0 < h - 1, w, 0)
        base = j0 * w + i0
        idx = (base, base + di, base + dj, base + dj + di)
        out = np.empty((4, len(x)), dtype=np.float32)
        channels = 4
        if image.opaque:  # alpha is 1 wherever the sample lands in the image
            out[3] = 1.0
            channels = 3
        # Lerps, so that equal neighbours (alpha 1) give exactly that value.
        for c in range(channels):
            plane = planes[c]
            top = plane.take(idx[0])
            top += ax * (plane.take(idx[1]) - top)
            bot = plane.take(idx[2])
            bot += ax * (plane.take(idx[3]) - bot)
            bot -= top
            bot *= ay
            bot += top
            out[c] = bot
    else:
        raise ValueError(f"filter must be one of {FILTERS}, got {filter!r}")
    if not inside:
        out[:, ~ok] = 0.0
    return out
