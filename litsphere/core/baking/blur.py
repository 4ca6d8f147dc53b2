"""Gaussian blur of a lit sphere that respects the disk, its incremental re-blur, and an angular
Gaussian for the bench.

The blur is a normalized convolution over the disk, G * (x·m) / G * m with m the disk mask, so
the rim does not darken; texels outside the disk are then re-extended by pull-push from the disk.
With a :class:`BlurCache` a later call re-blurs only where its input changed: the Gaussian
(scipy, truncated at 4σ) can change its output only within ``gaussian_radius(σ)`` texels of a
changed input texel, so the rectangle that holds every changed texel, dilated by that radius, is
blurred again on a window one more radius wide; the result is bit for bit the full blur. A wide
kernel (radius over ``blur_fft.WIDE_RADIUS``) runs through FFTs instead of the direct sum, whose
cost grows with the radius, and is always blurred from scratch (every texel depends on nearly
all of them).
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np

from litsphere.core.baking import parallel
from litsphere.core.baking.blur_fft import TRUNCATE, gaussian_fft, gaussian_radius, is_wide
from litsphere.core.baking.current_backend import current
from litsphere.core.baking.fill import PullPushCache, deliver, pull_push, pull_push_planes, to_hwc
from litsphere.core.geometry.spheremap import disk_mask, texel_normals
from litsphere.core.native import compiled

Box = tuple[slice, slice]
class BlurCache:
    """What the previous blur call saw and made, for :func:`disk_blur_planes` and
    :func:`gaussian_planes`: its input (C, H, W), its blurred planes (C, H, W) before the outward
    extension, and the extension's pull-push pyramid. ``last_box``: the rectangle the last call
    re-blurred (None: all of it), for tests and the bench."""

    def __init__(self) -> None:
        self.key: tuple | None = None
        self.source: np.ndarray | None = None
        self.blurred: np.ndarray | None = None
        self.extend = PullPushCache()
        self.last_box: Box | None = None


def changed_box(new: np.ndarray, old: np.ndarray, where: np.ndarray | None = None) -> Box | None:
    """The smallest rectangle holding every texel where (C, H, W) ``new`` and ``old`` differ in any
    channel (bit for bit), only counting texels where the (H, W) bool ``where`` is set; None when
    none differ."""
    diff = np.not_equal(new, old).any(axis=0)
    if where is not None:
        diff &= where
    rows = np.flatnonzero(diff.any(axis=1))
    if len(rows) == 0:
        return None
    cols = np.flatnonzero(diff[rows[0] : rows[-1] + 1].any(axis=0))
    return slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1)


def _dilate(box: Box, radius: int, shape: tuple[int, int]) -> Box:
    rows, cols = box
    return (
        slice(max(rows.start - radius, 0), min(rows.stop + radius, shape[0])),
        slice(max(cols.start - radius, 0), min(cols.stop + radius, shape[1])),
    )


#: Samples (planes × rows × columns) from which a Gaussian is split into row bands on threads.
PARALLEL_GAUSSIAN = 100_000


def _gaussian(planes: np.ndarray, sigma: float, backend=None) -> np.ndarray:
    """(C, H, W) -> (C, H, W) float32: one Gaussian over the stacked planes (zeros beyond the
    edges), equal bit for bit to one scipy call per plane: through FFTs for a wide kernel
    (``blur_fft``), else on the ``backend`` (None: the CPU one chosen now)."""
    img = np.asarray(planes, dtype=np.float32)
    radius = gaussian_radius(sigma)
    if is_wide(radius):  # a wide kernel: the FFT's cost does not grow with it (blur_fft)
        return gaussian_fft(img, sigma, radius)
    return current(backend).gaussian(img, sigma, radius)


def scipy_gaussian(img: np.ndarray, sigma: float, radius: int) -> np.ndarray:
    """The numpy reference of :func:`_gaussian` for a kernel of ``radius`` (not wide): (C, H, W)
    float32 -> new (C, H, W) float32, scipy's Gaussian.

    Large inputs are cut into row bands, one per thread. A band runs the vertical pass on its
    rows plus ``gaussian_radius(σ)`` rows of margin each side (the rows its output reads) and the
    horizontal pass on its own rows straight into the output: every row is that of the
    whole-image call bit for bit (same kernel, same sums per line, same float32 intermediate).
    """
    from scipy import ndimage

    img = np.asarray(img, dtype=np.float32)
    h = img.shape[1]
    k = parallel.parts(h, img.size, PARALLEL_GAUSSIAN)
    if k == 1 or (h < 4 * radius * k and not parallel.always()):  # margins: twice the work
        return ndimage.gaussian_filter(img, (0.0, sigma, sigma), mode="constant", truncate=TRUNCATE)
    out = np.empty_like(img)

    def band(lo: int, hi: int) -> None:
        a, b = max(lo - radius, 0), min(hi + radius, h)
        kw = dict(mode="constant", truncate=TRUNCATE)
        tmp = ndimage.gaussian_filter1d(img[:, a:b], sigma, axis=1, **kw)
        ndimage.gaussian_filter1d(
            tmp[:, lo - a : hi - a], sigma, axis=2, output=out[:, lo:hi], **kw
        )

    parallel.run_all([lambda lo=lo, hi=hi: band(lo, hi) for lo, hi in parallel.bands(h, k)])
    return out


def _reblur(
    img: np.ndarray,
    cache: BlurCache,
    sigma: float,
    weight: np.ndarray | None,
    where: np.ndarray | None = None,
    spans: np.ndarray | None = None,
    backend=None,
) -> Box:
    """Update ``cache.blurred`` (G * (img · weight), (C, H, W)) where img (C, H, W) changed since
    ``cache.source`` (only texels where the (H, W) bool ``where`` is set count); returns the
    updated rectangle (an empty one when nothing changed). ``spans``: (H, 2) per row the columns
    whose result is kept by the caller (``disk_spans``; the kernels compute only those, 0
    elsewhere)."""
    backend = current(backend)
    box = changed_box(img, cache.source, where)
    if box is None:
        return slice(0, 0), slice(0, 0)
    shape = img.shape[1:]
    radius = gaussian_radius(sigma)
    out_box = _dilate(box, radius, shape)
    win = _dilate(out_box, radius, shape)
    inner = tuple(
        slice(o.start - w.start, o.stop - w.start) for o, w in zip(out_box, win, strict=True)
    )
    src = img[:, win[0], win[1]]
    mult = None if weight is None else weight[win]
    if spans is not None:
        spans = spans[win[0]] - win[1].start
    # img · weight folded in; the kernels compute only the rows (and spans) kept
    part = backend.gaussian(src, sigma, radius, mult=mult, rows=(inner[0].start, inner[0].stop),
                            spans=spans)
    cache.blurred[:, out_box[0], out_box[1]] = part[:, inner[0], inner[1]]
    cache.source[:, box[0], box[1]] = img[:, box[0], box[1]]
    return out_box


def gaussian_planes(
    planes: np.ndarray, sigma: float, *, cache: BlurCache | None = None, backend=None
) -> np.ndarray:
    """Plain Gaussian of (C, H, W) planes (zeros beyond the edges) -> new (C, H, W) float32; with
    a cache, only the part that can have changed since the last call is recomputed. backend:
    the ``core.backend`` that computes it (None: the CPU one chosen now)."""
    backend = current(backend)
    img = np.asarray(planes, dtype=np.float32)
    key = ("plain", img.shape, float(sigma))
    if is_wide(gaussian_radius(sigma)):  # every texel depends on (nearly) all: no re-blur
        key = None
    if cache is None or key is None or cache.key != key:
        out = _gaussian(img, sigma, backend)
        if cache is not None and key is None:
            cache.key = cache.source = cache.blurred = cache.last_box = None
        elif cache is not None:
            cache.key, cache.source, cache.blurred, cache.last_box = key, img.copy(), out, None
            return out.copy()
        return out
    cache.last_box = _reblur(img, cache, sigma, None, backend=backend)
    return cache.blurred.copy()


def disk_blur_planes(
    planes: np.ndarray,
    sigma: float,
    *,
    cache: BlurCache | None = None,
    out: np.ndarray | None = None,
    clip: bool = False,
    backend=None,
) -> np.ndarray:
    """:func:`disk_blur` on channel-first data: (C, R, R) filled colour -> new (C, R, R) float32
    (or channel-last into ``out``, clamped to [0, 1] when ``clip``: ``fill.pull_push_planes``).

    cache : with the BlurCache of the previous call, the normalized convolution is recomputed only
    around the texels inside the disk whose input changed, and the outward extension re-pulls
    only there; the result is bit for bit that of a call without the cache.
    backend : the ``core.backend`` that computes it (None: the CPU one chosen now).
    """
    backend = current(backend)
    img = np.asarray(planes, dtype=np.float32)
    if sigma <= 0.0:
        return deliver(img.copy(), out, clip)
    r = img.shape[1]
    m, inv_den, inside = _disk_weights(r, float(sigma))
    key = ("disk", img.shape, float(sigma))
    wide = is_wide(gaussian_radius(sigma))
    if wide:  # every texel depends on (nearly) all: blurred from scratch, no re-blur cache
        key = None
    dirty: Box | None = None
    if cache is None or key is None or cache.key != key:
        if wide:
            blurred = _gaussian(img * m, sigma)
            blurred *= inv_den  # normalized convolution, zero outside the disk
        else:  # the same products, folded into the kernels' passes
            blurred = backend.gaussian(img, sigma, gaussian_radius(sigma), m, inv_den,
                                       spans=disk_spans(r))
        if cache is not None and wide:
            cache.key = cache.source = cache.blurred = cache.last_box = None
            cache = None  # nothing kept: the extension from scratch too
        elif cache is not None:
            cache.key, cache.source, cache.blurred, cache.last_box = key, img.copy(), blurred, None
    else:
        dirty = cache.last_box = _reblur(img, cache, sigma, m, inside, disk_spans(r), backend)
        rows, cols = dirty
        cache.blurred[:, rows, cols] *= inv_den[rows, cols]
        blurred = cache.blurred
    if cache is None:
        return backend.extend_disk(blurred, m, out, clip)
    return pull_push_planes(blurred, m, cache=cache.extend, dirty=dirty, out=out, clip=clip,
                            backend=backend)


class _Extension(NamedTuple):
    """What the outward extension of an (R, R) disk blur depends on besides the colour: the
    pull-push pyramid of the disk mask, the same for every call with that R (disk_extension)."""

    mask: np.ndarray  # (R, R) float32 disk mask: the level-0 weight
    spans: np.ndarray  # (R, 2) int64: per row the disk's columns (disk_spans)
    factors: list[np.ndarray]  # per level 1 .. top (h, w) float32: min(w, 1) / w, the clamp
    weights: list[np.ndarray]  # per level 1 .. top (h, w) float32: the clamped weight
    full: list[np.ndarray]  # per level 1 .. top (h, 2) int64: row_spans of weight == 1


@lru_cache(maxsize=4)
def disk_extension(lib, r: int) -> _Extension:
    """The disk mask's pyramid (``fill.PullPushCache.pull`` on the kernels): each level's
    weight reduced from the clamped one below, its clamp factor min(w, 1) / w computed as
    ``ls_clamp`` does (float32), and the clamped weight w · factor. Cached, read-only."""
    m = disk_region(r).astype(np.float32)
    factors, weights = [], []
    w = m
    while w.shape != (1, 1):
        d = compiled.reduce2(lib, w[None])[0]
        f = np.minimum(d, np.float32(1.0)) / np.where(d > 0.0, d, np.float32(1.0))
        w = d * f
        factors.append(f)
        weights.append(w)
    full = [row_spans(w == 1.0) for w in weights]
    for a in (*factors, *weights, *full):
        a.setflags(write=False)
    return _Extension(m, disk_spans(r), factors, weights, full)


def extend_compiled(
    lib, blurred: np.ndarray, ext: _Extension, out: np.ndarray | None, clip: bool
) -> np.ndarray:
    """``fill.pull_push_planes(blurred, ext.mask, out=out, clip=clip)`` bit for bit, on the
    kernels, for (C, R, R) float32 ``blurred`` (contiguous; overwritten with the result) and the
    disk's cached pyramid: the pull reduces only the colour (each level times its cached clamp
    factor); the push p + (1 − w)·up(coarser) is computed, in place on each level's colour, only
    where w < 1, found from each row's span of weight 1 (where w = 1 it is p, bit for bit), down
    to level 0, the texels outside the disk (into ``out``: the fused ``push_final`` over every
    texel, which also interleaves and clamps)."""
    colours: list[np.ndarray] = []
    q = blurred
    for i, f in enumerate(ext.factors):
        if q.size < compiled.REDUCE_SPLIT:  # no thread would share these: one call
            colours += compiled.pull_scaled(lib, q, ext.factors[i:])
            break
        q = compiled.reduce2(lib, q)
        q *= f
        colours.append(q)
    # The top's x and the push into the small levels (below PARALLEL_WORK: serial) in one call,
    # then the big ones one by one (ls_up2_blend's bits where w < 1).
    m = len(colours) - 1
    while m > 0 and colours[m - 1].size < compiled.PARALLEL_WORK:
        m -= 1
    x = compiled.push_disk_levels(lib, colours[m:], ext.weights[m:], ext.full[m:])
    for q, w, full in zip(*(reversed(a[:m]) for a in (colours, ext.weights, ext.full)),
                          strict=True):
        compiled.push_disk(lib, x, full, w, q)
        x = q
    if out is not None:  # every texel, channel-last and clamped in one pass
        compiled.push_final(lib, x, blurred, ext.mask, None, out, clip)
        return out
    compiled.push_disk(lib, x, ext.spans, ext.mask, blurred)
    return deliver(blurred, None, clip)


def disk_blur(rgb: np.ndarray, sigma: float, *, backend=None) -> np.ndarray:
    """Blur a lit sphere inside its disk.

    rgb : (R, R, C) float -- filled lit sphere (straight colour).
    sigma : Gaussian sigma in texels; 0 returns the input unchanged (as float32).
    Returns (R, R, C) float32, outside the disk extended outwards by pull-push.
    """
    img = np.asarray(rgb, dtype=np.float32)
    if sigma <= 0.0:
        return img
    return to_hwc(disk_blur_planes(np.moveaxis(img, 2, 0), sigma, backend=backend))


@lru_cache(maxsize=8)
def disk_region(r: int) -> np.ndarray:
    """The texels the disk blur reads: ``spheremap.disk_mask(r)``, (R, R) bool, cached, read-only."""
    return disk_mask(r)


@lru_cache(maxsize=8)
def disk_spans(r: int) -> np.ndarray:
    """Per row of the (R, R) disk the columns [start, stop) from its first to its last inside
    texel: (R, 2) int64, cached, read-only (a row with none: an empty span)."""
    spans = row_spans(disk_region(r))
    spans.setflags(write=False)
    return spans


def row_spans(full: np.ndarray) -> np.ndarray:
    """Per row of the (H, W) bool ``full`` the columns [start, stop) of its set texels when they
    are one run, else an empty span (0, 0): (H, 2) int64."""
    w = full.shape[1]
    any_in = full.any(axis=1)
    start = np.where(any_in, full.argmax(axis=1), 0)
    stop = np.where(any_in, w - full[:, ::-1].argmax(axis=1), 0)
    one_run = full.sum(axis=1) == stop - start
    return np.stack([np.where(one_run, start, 0), np.where(one_run, stop, 0)], axis=1).astype(
        np.int64
    )


@lru_cache(maxsize=8)
def _disk_weights(r: int, sigma: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The disk mask (R, R) float32, m / (G * m) (1 / blurred mask inside, 0 outside) and the
    mask as bool."""
    from scipy import ndimage

    inside = disk_region(r)
    m = inside.astype(np.float32)
    radius = gaussian_radius(sigma)
    if is_wide(radius):
        den = gaussian_fft(m[None], sigma, radius)[0]
    else:
        den = ndimage.gaussian_filter(m, sigma, mode="constant", truncate=TRUNCATE)
    inv = np.where(m > 0, 1.0 / np.where(den > 1e-12, den, 1.0), 0.0).astype(np.float32)
    for a in (m, inv):
        a.setflags(write=False)
    return m, inv, inside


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
