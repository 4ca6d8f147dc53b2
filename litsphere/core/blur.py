"""Gaussian blur of a lit sphere that respects the disk, and an angular Gaussian for the bench.

The blur is a normalized convolution over the disk, G * (x·m) / G * m with m the disk mask, so
the rim does not darken; texels outside the disk are then re-extended by pull-push from the disk.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from litsphere.core.fill import pull_push, pull_push_planes, to_hwc
from litsphere.core.spheremap import disk_mask, texel_normals


def disk_blur(rgb: np.ndarray, sigma: float) -> np.ndarray:
    """Blur a lit sphere inside its disk.

    rgb : (R, R, C) float -- filled lit sphere (straight colour).
    sigma : Gaussian sigma in texels; 0 returns the input unchanged (as float32).
    Returns (R, R, C) float32, outside the disk extended outwards by pull-push.
    """
    from scipy import ndimage

    img = np.asarray(rgb, dtype=np.float32)
    if sigma <= 0.0:
        return img
    r = img.shape[0]
    m, inv_den = _disk_weights(r, float(sigma))
    planes = np.empty((img.shape[2], r, r), dtype=np.float32)
    for c in range(img.shape[2]):
        ndimage.gaussian_filter(img[..., c] * m, sigma, output=planes[c], mode="constant")
    planes *= inv_den  # normalized convolution, zero outside the disk
    return to_hwc(pull_push_planes(planes, m))


@lru_cache(maxsize=8)
def _disk_weights(r: int, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """The disk mask (R, R) float32 and m / (G * m): 1 / blurred mask inside, 0 outside."""
    from scipy import ndimage

    m = disk_mask(r).astype(np.float32)
    den = ndimage.gaussian_filter(m, sigma, mode="constant")
    inv = np.where(m > 0, 1.0 / np.where(den > 1e-12, den, 1.0), 0.0).astype(np.float32)
    m.setflags(write=False)
    inv.setflags(write=False)
    return m, inv


def angular_blur(rgb: np.ndarray, sigma_rad: float, *, samples: int = 4096) -> np.ndarray:
    """Reference blur on the sphere: each texel averages the disk with weights
    exp(-θ² / 2σ²), θ the angle between normals (brute force over a random subset of texels).

    rgb : (R, R, C) -> (R, R, C) float32 (inside the disk; outside extended by pull-push).
    Slow (O(R² · samples)); for the bench's accuracy study at small R only.
    """
    img = np.asarray(rgb, dtype=np.float32)
    r = img.shape[0]
    n, inside = texel_normals(r)
    src_n = n[inside]
    src_c = img[inside]
    if samples and len(src_n) > samples:
        pick = np.random.default_rng(0).choice(len(src_n), samples, replace=False)
        src_n, src_c = src_n[pick], src_c[pick]
    area = 1.0 / np.maximum(src_n[:, 2], 1e-3)  # a texel's solid angle is dA / z
    dst = n[inside]
    out = np.zeros((len(dst), img.shape[2]), np.float64)
    for start in range(0, len(dst), 2048):
        d = dst[start : start + 2048]
        theta = np.arccos(np.clip(d @ src_n.T, -1.0, 1.0))
        wgt = np.exp(-0.5 * (theta / sigma_rad) ** 2) * area
        out[start : start + 2048] = (wgt @ src_c) / wgt.sum(axis=1, keepdims=True)
    full = np.zeros_like(img)
    full[inside] = out
    m = inside.astype(np.float32)
    return pull_push(full * m[..., None], m)
