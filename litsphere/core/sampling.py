"""Sampling a SourceImage at continuous pixel positions, in linear light, premultiplied by alpha.

Pixel coordinates follow conventions §2: origin at the image's top-left corner, x right, y down,
the centre of pixel (0, 0) at (0.5, 0.5). A position outside [0, W] x [0, H] samples nothing
(alpha 0): out-of-image is a hole, not black.
"""

from __future__ import annotations

import numpy as np

from litsphere.core.images import SourceImage

FILTERS = ("bilinear", "nearest")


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
    pm = image.premultiplied()
    h, w = pm.shape[:2]
    pts = np.asarray(points, dtype=np.float64)
    x, y = pts[:, 0], pts[:, 1]
    ok = (x >= 0.0) & (x <= w) & (y >= 0.0) & (y <= h)  # NaN compares False
    x = np.where(ok, x, 0.5)
    y = np.where(ok, y, 0.5)
    flat = pm.reshape(-1, 4)
    if filter == "nearest":
        i = np.minimum(x.astype(np.intp), w - 1)
        j = np.minimum(y.astype(np.intp), h - 1)
        out = flat[j * w + i]
    elif filter == "bilinear":
        fx = x - 0.5
        fy = y - 0.5
        x0 = np.floor(fx)
        y0 = np.floor(fy)
        ax = (fx - x0).astype(np.float32)[:, None]
        ay = (fy - y0).astype(np.float32)[:, None]
        i0 = x0.astype(np.intp)
        j0 = y0.astype(np.intp)
        i1 = np.minimum(i0 + 1, w - 1)
        j1 = np.minimum(j0 + 1, h - 1)
        np.maximum(i0, 0, out=i0)
        np.maximum(j0, 0, out=j0)
        r0 = j0 * w
        r1 = j1 * w
        top = flat[r0 + i0] * (1.0 - ax) + flat[r0 + i1] * ax
        bot = flat[r1 + i0] * (1.0 - ax) + flat[r1 + i1] * ax
        out = top * (1.0 - ay) + bot * ay
    else:
        raise ValueError(f"filter must be one of {FILTERS}, got {filter!r}")
    return np.where(ok[:, None], out, np.float32(0.0)).astype(np.float32, copy=False)
