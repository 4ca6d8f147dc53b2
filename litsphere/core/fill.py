"""Hole filling: pull-push (Gortler et al. 1996, "The Lumigraph", §3.3) and a nearest-texel fill.

Pull-push over the whole square, so texels outside the disk get colour too. Weights are clamped
at 1; the pull uses a tent filter (taps 1, 3, 3, 1 over 4 per axis on the cell-centred pyramid,
so a coarse texel is fully known once a quarter of its footprint is); the push composites
w·x + (1 − w)·coarse with the coarse level interpolated bilinearly. Texels with weight 1 are
returned bit-exact.
"""

from __future__ import annotations

import numpy as np


def _down(a: np.ndarray, axis: int) -> np.ndarray:
    """Tent-filtered 2:1 reduction along ``axis`` (zeros beyond the edges): taps (1, 3, 3, 1) / 4."""
    n = a.shape[axis]
    m = (n + 1) // 2
    pad = [(0, 0)] * a.ndim
    pad[axis] = (1, 2 * m - n + 1)
    p = np.pad(a, pad)

    def s(start: int) -> np.ndarray:
        idx = [slice(None)] * a.ndim
        idx[axis] = slice(start, start + 2 * m, 2)
        return p[tuple(idx)]

    return (s(0) + s(3)) * 0.25 + (s(1) + s(2)) * 0.75


def _up(a: np.ndarray, axis: int, n: int) -> np.ndarray:
    """Bilinear 1:2 expansion along ``axis`` to length n (edge values clamped)."""
    m = a.shape[axis]
    idx_prev = np.maximum(np.arange(m) - 1, 0)
    idx_next = np.minimum(np.arange(m) + 1, m - 1)
    prev = np.take(a, idx_prev, axis=axis)
    nxt = np.take(a, idx_next, axis=axis)
    even = 0.75 * a + 0.25 * prev
    odd = 0.75 * a + 0.25 * nxt
    out = np.stack([even, odd], axis=axis + 1)
    shape = list(a.shape)
    shape[axis] = 2 * m
    out = out.reshape(shape)
    idx = [slice(None)] * a.ndim
    idx[axis] = slice(0, n)
    return out[tuple(idx)]


def pull_push(premultiplied: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Fill holes.

    Parameters
    ----------
    premultiplied : (H, W, C) float -- colour times weight (C channels, e.g. rgb·coverage).
    weight : (H, W) float in [0, 1] -- coverage; 0 is a hole.

    Returns
    -------
    filled : (H, W, C) float32 -- colour everywhere (straight, not premultiplied): equal bit for
    bit to ``premultiplied`` where the weight is 1, blended with the coarser levels where it is
    fractional, and all zeros only if nothing at all is covered.
    """
    p0 = np.asarray(premultiplied, dtype=np.float32)
    w0 = np.clip(np.asarray(weight, dtype=np.float32), 0.0, 1.0)
    # Pull: build the pyramid of (clamped weight, premultiplied colour).
    levels: list[tuple[np.ndarray, np.ndarray]] = [(w0, p0)]
    w, p = w0, p0
    while w.shape[0] > 1 or w.shape[1] > 1:
        den = w
        num = p
        for axis in (0, 1):
            if den.shape[axis] > 1:
                den = _down(den, axis)
                num = _down(num, axis)
        x = num / np.where(den > 0.0, den, 1.0)[..., None]
        w = np.minimum(den, 1.0)
        p = x * w[..., None]
        levels.append((w, p))
    # Push: from the coarsest level down.
    w_top, p_top = levels[-1]
    x = p_top / np.where(w_top > 0.0, w_top, 1.0)[..., None]
    for w, p in reversed(levels[:-1]):
        up = x
        for axis in (0, 1):
            if up.shape[axis] != w.shape[axis]:
                up = _up(up, axis, w.shape[axis])
        x = p + (1.0 - w)[..., None] * up
    return x.astype(np.float32, copy=False)


def nearest_fill(premultiplied: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Fill holes with the colour of the nearest texel of positive weight (straight colour).

    premultiplied : (H, W, C), weight : (H, W) -> (H, W, C) float32; zeros if nothing is covered.
    """
    from scipy import ndimage

    p = np.asarray(premultiplied, dtype=np.float32)
    w = np.asarray(weight, dtype=np.float32)
    known = w > 0.0
    if not known.any():
        return np.zeros_like(p)
    x = p / np.where(known, w, 1.0)[..., None]
    _, (jj, ii) = ndimage.distance_transform_edt(~known, return_indices=True)
    return x[jj, ii]
