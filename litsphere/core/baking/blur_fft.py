"""The Gaussian of a wide blur by FFT, line by line: its cost grows as R² log R whatever sigma.

The direct sum (scipy's ``gaussian_filter``, the compiled ``ls_gaussian``) costs R² times the
kernel's width, 8σ + 1 taps a pass: a blur as wide as the sphere, which a project file may ask
for, took 15 s at 1024² and over an hour at 8192². Above :data:`WIDE_RADIUS` the blur convolves
each line with the same taps through float64 transforms of the zero-padded line, rounded to
float32 after each pass as scipy's is: within ``TOL.wide_blur`` (tolerances.py) of the direct sum, not bit for
bit, and the same bits on the numpy and the compiled path (both call this). Taps that cannot
reach the image (offsets of n or more on a line of n) are left out: they only ever add zeros.
"""

from __future__ import annotations

import numpy as np

from litsphere.core.baking import parallel

#: scipy.ndimage.gaussian_filter's default truncation, in sigmas.
TRUNCATE = 4.0


def gaussian_radius(sigma: float) -> int:
    """Half-width in texels of scipy's truncated Gaussian kernel: int(4σ + 0.5)."""
    return int(TRUNCATE * float(sigma) + 0.5)


#: Kernel radius (texels; int(4σ + 0.5)) above which the blur runs through FFTs. Measured on
#: the 2-core box (3 planes, one pass pair, best of 3): at radius 128 the compiled direct sum
#: against the FFT is 17 / 24 ms at 512², 85 / 125 at 1024², 541 / 467 at 2048²; at radius 256
#: 47 / 27, 284 / 159, 1116 / 468 ms; the direct sum's cost then grows with the radius.
WIDE_RADIUS = 160
#: Working memory of one batch of lines (their float64 spectra and products): a bound on what
#: a wide blur allocates besides its input and output, whatever the resolution.
BATCH_BYTES = 32 * 1024 * 1024


def taps(sigma: float, radius: int) -> np.ndarray:
    """scipy's normalised Gaussian taps for offsets −radius .. radius, (2 radius + 1,) float64."""
    x = np.arange(-radius, radius + 1, dtype=np.float64)
    phi = np.exp(-0.5 / (float(sigma) * float(sigma)) * x * x)
    return phi / phi.sum()


def is_wide(radius: int) -> bool:
    return int(radius) > WIDE_RADIUS


def gaussian_fft(planes: np.ndarray, sigma: float, radius: int) -> np.ndarray:
    """(C, H, W) -> (C, H, W) float32: the Gaussian of scipy's ``gaussian_filter(planes,
    (0, σ, σ), mode="constant", truncate=4)`` (``radius`` = its int(4σ + 0.5)), zeros beyond the
    edges, along the rows then the columns."""
    out = np.asarray(planes, dtype=np.float32)
    for axis in (1, 2):
        out = _along(out, sigma, radius, axis)
    return out


def _along(a: np.ndarray, sigma: float, radius: int, axis: int) -> np.ndarray:
    """One pass of the separable Gaussian along ``axis`` of (C, H, W) float32 ``a``."""
    from scipy import fft

    n = a.shape[axis]
    r = min(int(radius), n - 1)  # the taps that can reach a texel of the line
    kernel = taps(sigma, radius)[radius - r : radius + r + 1]
    size = fft.next_fast_len(n + 2 * r, real=True)  # a linear convolution: no wrap-around
    spectrum = fft.rfft(kernel, size)
    lines = np.moveaxis(a, axis, -1)
    flat = lines.reshape(-1, n)  # a copy when the axis is not the last
    result = np.empty(flat.shape, dtype=np.float32)
    batch = max(1, BATCH_BYTES // (size * 8 * 3))
    workers = parallel.threads()
    for lo in range(0, flat.shape[0], batch):
        hi = min(lo + batch, flat.shape[0])
        f = fft.rfft(flat[lo:hi].astype(np.float64), size, axis=1, workers=workers)
        f *= spectrum
        conv = fft.irfft(f, size, axis=1, workers=workers)
        result[lo:hi] = conv[:, r : r + n]  # output j is the full convolution's j + r
    return np.moveaxis(result.reshape(lines.shape), -1, axis)
