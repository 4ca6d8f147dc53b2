"""numpy arrays in, the compiled kernels (``kernel.c`` via ``kernels.get()``) out: one wrapper per
kernel, each the drop-in for a numpy step of raster.py, bake.py, fill.py or blur.py, bit for bit.

Every wrapper takes the library ``lib`` (from ``kernels.get()``, not None) first. Steps big
enough are cut into row bands or groups run on ``litsphere.core.parallel``'s threads (ctypes
releases the GIL during a call); the bands write disjoint outputs.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from litsphere.core import parallel

#: Work (texels, any step) from which a kernel call is cut into parts for the threads.
PARALLEL_WORK = 60_000
#: Samples from which a pyramid's reduction (:func:`reduce2`, its input) and its push step
#: (:func:`up2_blend`, its output) share the threads; the smaller levels run in one call
#: (:func:`pull_levels`, :func:`push_levels` and the disk extension's pair).
REDUCE_SPLIT = PARALLEL_WORK * 4
BLEND_SPLIT = PARALLEL_WORK * 2


def _p(a: np.ndarray | None) -> int | None:
    return None if a is None else a.ctypes.data


def _f32(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float32)


class RasterInputs(NamedTuple):
    """What every ls_raster call of a bake reads besides its work table: prep (a
    raster_setup.Prepared), small ((n,) bool: the triangles whose inside test runs in float64),
    axes (x, y float64 and x, y float32 sub-sample coordinates, (R k,) each), images (the
    SourceImage per image number, read as ``premultiplied_planes()`` (4, H·W), no copy), filter
    ("bilinear" or "nearest") and the inside test's tolerances (float64, float32)."""

    prep: object
    small: np.ndarray
    axes: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    images: Sequence
    filter: str
    tolerances: tuple[float, float]


class _RasterCall:
    """One bake's ls_raster arguments, made contiguous once; ``run`` calls the kernel on a part
    of the work table."""

    def __init__(self, lib: ctypes.CDLL, inputs: RasterInputs) -> None:
        prep, images = inputs.prep, inputs.images
        self.lib = lib
        self.planes = [np.ascontiguousarray(img.premultiplied_planes(), dtype=np.float32)
                       for img in images]  # kept alive while the kernel reads them
        self.arrays = [
            np.ascontiguousarray(prep.tests, dtype=np.float64),
            np.ascontiguousarray(prep.tests, dtype=np.float32),
            np.ascontiguousarray(prep.corners, dtype=np.float64),
            np.ascontiguousarray(prep.hom, dtype=np.float64),
            np.ascontiguousarray(inputs.small, dtype=np.uint8),
            *(np.ascontiguousarray(a) for a in inputs.axes),
            np.array([p.ctypes.data for p in self.planes], dtype=np.int64),
            np.array([img.size[0] for img in images], dtype=np.int64),
            np.array([img.size[1] for img in images], dtype=np.int64),
            np.array([bool(img.opaque) for img in images], dtype=np.int64),
        ]
        self.filter = 1 if inputs.filter == "nearest" else 0
        self.tolerances = inputs.tolerances

    def run(self, part: np.ndarray, out: np.ndarray, total: int, grid_n: int) -> np.ndarray:
        """ls_raster over the (m, 9) int64 rows ``part`` into ``out``; covered (m,) uint8."""
        part = np.ascontiguousarray(part, dtype=np.int64)
        covered = np.zeros(len(part), dtype=np.uint8)
        scratch = np.empty(7 * int(part[:, 7].max()) + 1, dtype=np.float64)
        self.lib.ls_raster(len(part), _p(part), *(_p(a) for a in self.arrays), self.filter,
                           self.tolerances[0], self.tolerances[1], _p(out), total, grid_n,
                           _p(covered), _p(scratch))
        return covered


def raster_over(
    lib: ctypes.CDLL, work: np.ndarray, inputs: RasterInputs, grid: np.ndarray
) -> np.ndarray:
    """``ls_raster`` in composite mode: every covered sample of the ``work`` rows (as for
    :func:`raster`, field 8 unused) goes 'over' ``grid`` (4, n, n) float32, in row order -- the
    composite of the layers (bake.composite_grid), bit for bit, with no layer buffer. With
    threads the grid is cut into row bands of about equal work, each band running every row in
    order. Returns covered (len(work),) bool."""
    if not (grid.dtype == np.float32 and grid.flags.c_contiguous and grid.ndim == 3):
        raise ValueError("raster_over: a contiguous (4, n, n) float32 grid expected")
    n = grid.shape[1]
    call = _RasterCall(lib, inputs)
    top = work[:, 3] + work[:, 5]
    bottom = work[:, 3] + work[:, 6]
    load = np.zeros(n + 1, dtype=np.float64)  # samples tested per grid row
    np.add.at(load, top, work[:, 7])
    np.add.at(load, bottom, -work[:, 7])
    cum = np.cumsum(np.cumsum(load[:n]))  # samples tested in rows 0 .. j
    k = parallel.parts(n, float(cum[-1]), PARALLEL_WORK)
    cuts = np.searchsorted(cum, cum[-1] * np.arange(1, k) / k)
    edges = [0, *(int(c) for c in cuts), n]

    def band(b0: int, b1: int) -> tuple[np.ndarray, np.ndarray]:
        lo = np.maximum(work[:, 5], b0 - work[:, 3])
        hi = np.minimum(work[:, 6], b1 - work[:, 3])
        pick = np.flatnonzero(lo < hi)
        if not len(pick):
            return pick, np.zeros(0, dtype=np.uint8)
        part = work[pick]
        part[:, 5], part[:, 6] = lo[pick], hi[pick]
        return pick, call.run(part, grid, n * n, n)

    covered = np.zeros(len(work), dtype=bool)
    bands = [(a, b) for a, b in zip(edges, edges[1:], strict=False) if b > a]
    for pick, hit in parallel.run_all([lambda a=a, b=b: band(a, b) for a, b in bands]):
        covered[pick[hit != 0]] = True
    return covered


def raster(lib: ctypes.CDLL, work: np.ndarray, inputs: RasterInputs, buffer: np.ndarray) -> np.ndarray:
    """``ls_raster`` over ``work`` (n, 9) int64 rows (see kernel.c), writing ``buffer`` (4, total)
    float32 (the layers); returns covered (n,) bool per row."""
    call = _RasterCall(lib, inputs)
    covered = np.zeros(len(work), dtype=bool)

    def span(lo: int, hi: int) -> None:
        covered[lo:hi] = call.run(work[lo:hi], buffer, buffer.shape[1], 0) != 0

    sizes = ((work[:, 6] - work[:, 5]) * work[:, 7]).tolist()
    n_par = parallel.parts(len(work), sum(sizes), PARALLEL_WORK)
    parallel.run_all([lambda a=a, b=b: span(a, b) for a, b in _spans(sizes, n_par)])
    return covered


def _spans(sizes: list[int], n: int) -> list[tuple[int, int]]:
    """[0, len(sizes)) cut, in order, into at most n contiguous spans of about equal size."""
    groups = parallel.groups(list(range(len(sizes))), sizes, n)
    return [(g[0], g[-1] + 1) for g in groups if g]


def band_rows(work: list, n_par: int, min_rows: int = 8) -> list:
    """The raster work rows (``raster.KernelRow``) with big boxes cut into up to n_par row bands,
    so that the threads get about equal parts (``lo``, ``hi``: the band's rows)."""
    if n_par <= 1:
        return work
    total = sum((t.hi - t.lo) * t.width for t in work) or 1
    out = []
    for t in work:
        area = (t.hi - t.lo) * t.width
        k = min(n_par, max(1, (t.hi - t.lo) // min_rows)) if area * n_par > total else 1
        for lo, hi in parallel.bands(t.hi - t.lo, k):
            out.append(t._replace(lo=t.lo + lo, hi=t.lo + hi))
    return out


def over(lib: ctypes.CDLL, pairs: Sequence[tuple[np.ndarray, np.ndarray]]) -> None:
    """dst = src 'over' dst in place for (dst, src) pairs of (4, h, w) float32 views."""
    n = len(pairs)
    if n == 0:
        return
    ptr = np.empty((n, 2), dtype=np.int64)
    strides = np.empty((n, 6), dtype=np.int64)
    shape = np.empty((n, 2), dtype=np.int64)
    for k, (dst, src) in enumerate(pairs):
        if dst.dtype != np.float32 or src.dtype != np.float32 or dst.shape != src.shape:
            raise ValueError("over: float32 views of one shape expected")
        ptr[k] = dst.ctypes.data, src.ctypes.data
        strides[k, :3] = [s // 4 for s in dst.strides]
        strides[k, 3:] = [s // 4 for s in src.strides]
        shape[k] = dst.shape[1:]
    lib.ls_over(n, _p(ptr), _p(strides), _p(shape))


def _rows_ok(a: np.ndarray) -> bool:
    return a.dtype == np.float32 and a.ndim == 3 and (a.shape[2] <= 1 or a.strides[2] == 4)


def reduce2(lib: ctypes.CDLL, g: np.ndarray, extra: np.ndarray | None = None) -> np.ndarray:
    """fill._reduce2: (C, h, w) float32 -> (C, ceil(h/2), ceil(w/2)) (axes of length 1 kept).
    extra: another (h, w) plane reduced as channel C of the result (the pull's weight), so the
    threads share C + 1 planes."""
    if not _rows_ok(g):
        g = _f32(g)
    c, h, w = g.shape
    planes = [(g, k) for k in range(c)]
    if extra is not None:
        e = extra[None]
        planes.append((e if _rows_ok(e) else _f32(e), 0))
    out = np.empty((len(planes), (h + 1) // 2 if h > 1 else h, (w + 1) // 2 if w > 1 else w),
                   np.float32)

    def run(lo: int, hi: int) -> None:
        line = np.empty(max(w, 1), dtype=np.float32)
        for n in range(lo, hi):
            src, k = planes[n]
            dst = out[n:]
            lib.ls_reduce2(_p(src), k, k + 1, h, w, src.strides[0] // 4, src.strides[1] // 4,
                           _p(dst) - k * dst.strides[0], dst.strides[0] // 4,
                           dst.strides[1] // 4, _p(line))

    k = parallel.parts(len(planes), g.size, REDUCE_SPLIT)
    parallel.run_all([lambda a=a, b=b: run(a, b) for a, b in parallel.bands(len(planes), k)])
    return out


def _level_shapes(h: int, w: int) -> list[tuple[int, int]]:
    """(h, w) and the shapes reduce2 makes from it, down to (1, 1)."""
    shapes = [(h, w)]
    while shapes[-1] != (1, 1):
        a, b = shapes[-1]
        shapes.append(((a + 1) // 2 if a > 1 else a, (b + 1) // 2 if b > 1 else b))
    return shapes


def _new_levels(c: int, shapes: Sequence[tuple[int, int]]) -> list[np.ndarray]:
    """Empty (c, h, w) float32 levels of ``shapes``, contiguous views of one allocation."""
    flat = np.empty(sum(c * a * b for a, b in shapes), dtype=np.float32)
    levels, at = [], 0
    for a, b in shapes:
        levels.append(flat[at : at + c * a * b].reshape(c, a, b))
        at += c * a * b
    return levels


def _table(levels: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What the level kernels take: the levels' addresses, heights and widths, (n,) int64 each
    (the caller keeps the levels, and these arrays, alive through the call)."""
    if not all(q.dtype == np.float32 and q.flags.c_contiguous and q.ndim == 3 for q in levels):
        raise ValueError("contiguous (C, h, w) float32 levels expected")
    return (np.array([q.ctypes.data for q in levels], dtype=np.int64),
            np.array([q.shape[1] for q in levels], dtype=np.int64),
            np.array([q.shape[2] for q in levels], dtype=np.int64))


def pull_levels(lib: ctypes.CDLL, q: np.ndarray) -> list[np.ndarray]:
    """fill.PullPushCache.pull's loop from ``q`` (C + 1, h, w) float32, contiguous, reduced but
    not clamped (clamped here, in place) down to (1, 1), in one ``ls_pull_levels`` call:
    [q, its reduction, ...] each (C + 1, h', w') float32, bit for bit the step-by-step ones
    (for the levels below REDUCE_SPLIT, which no thread would share)."""
    levels = [q, *_new_levels(q.shape[0], _level_shapes(*q.shape[1:])[1:])]
    ptrs, hs, ws = _table(levels)
    line = np.empty(max(q.shape[2], 1), dtype=np.float32)
    lib.ls_pull_levels(_p(ptrs), q.shape[0] - 1, len(levels), _p(hs), _p(ws), _p(line))
    return levels


def push_levels(lib: ctypes.CDLL, levels: Sequence[np.ndarray]) -> np.ndarray:
    """fill._push_compiled's steps over ``levels`` (finest first, each (C + 1, h, w) float32,
    contiguous; the last the top): x = colour / weight at the top, then p + (1 − w)·up(x)
    level after level, in one ``ls_push_levels`` call; returns x at levels[0], (C, h, w)."""
    ptrs, hs, ws = _table(levels)
    c1, h, w = levels[0].shape
    out = np.empty((c1 - 1, h, w), dtype=np.float32)
    pong = np.empty((2, max((c1 - 1) * h * w, 1)), dtype=np.float32)
    scratch = np.empty((h + 1) * w, dtype=np.float32)
    lib.ls_push_levels(_p(ptrs), c1 - 1, len(levels), _p(hs), _p(ws), _p(out), _p(pong[0]),
                       _p(pong[1]), _p(scratch))
    return out


def pull_dirty(lib: ctypes.CDLL, levels: Sequence[np.ndarray], rows: slice, cols: slice) -> None:
    """fill.PullPushCache.pull's level-by-level update after levels[0] (C + 1, h, w) changed in
    ``rows`` x ``cols``, for levels[1:] (each contiguous float32), in place, in one
    ``ls_pull_dirty`` call: the same reductions, clamps and stores, bit for bit."""
    if len(levels) < 2:
        return
    ptrs, hs, ws = _table(levels)
    c1 = levels[0].shape[0]
    box = np.array([rows.start, rows.stop, cols.start, cols.stop], dtype=np.int64)
    slab = np.empty(c1 * (int(hs[1]) + 3) * (int(ws[1]) + 3), dtype=np.float32)
    line = np.empty(int(ws[0]) + 8, dtype=np.float32)
    lib.ls_pull_dirty(_p(ptrs), c1, len(levels), _p(hs), _p(ws), _p(box), _p(slab), _p(line))


def pull_scaled(lib: ctypes.CDLL, q: np.ndarray, factors: Sequence[np.ndarray]) -> list[np.ndarray]:
    """blur._extend's pull from colour level ``q`` (C, h, w) float32, contiguous, in one
    ``ls_pull_scaled`` call: for each of ``factors`` (the next levels' (h', w') float32 clamp
    factors) the level reduced from the one above and scaled by it; returns those levels."""
    shapes = _level_shapes(*q.shape[1:])[1 : len(factors) + 1]
    facs = [np.ascontiguousarray(f, dtype=np.float32) for f in factors]
    if [f.shape for f in facs] != shapes:
        raise ValueError("pull_scaled: one factor per level, of its shape, expected")
    levels = _new_levels(q.shape[0], shapes)
    ptrs, hs, ws = _table([q, *levels])
    fptrs = np.array([0] + [f.ctypes.data for f in facs], dtype=np.int64)
    line = np.empty(max(q.shape[2], 1), dtype=np.float32)
    lib.ls_pull_scaled(_p(ptrs), _p(fptrs), q.shape[0], len(ptrs), _p(hs), _p(ws), _p(line))
    return levels


def push_disk_levels(
    lib: ctypes.CDLL, colours: Sequence[np.ndarray], weights: Sequence[np.ndarray],
    spans: Sequence[np.ndarray],
) -> np.ndarray:
    """blur._extend's push over ``colours`` (finest first, each (C, h, w) float32 contiguous;
    the last the top) in one ``ls_push_disk_levels`` call: x = top / its weight, then
    :func:`push_disk` into each finer level in place (with that level's ``weights`` (h, w) and
    ``spans`` (h, 2) of weight 1). Returns the finest x: colours[0], or the top's x alone."""
    ptrs, hs, ws = _table(colours)
    wts = [np.ascontiguousarray(w, dtype=np.float32) for w in weights]
    sps = [np.ascontiguousarray(a, dtype=np.int64) for a in spans]
    wp, sp = (np.array([a.ctypes.data for a in arrays], dtype=np.int64) for arrays in (wts, sps))
    c = colours[0].shape[0]
    xtop = np.empty((c, *colours[-1].shape[1:]), dtype=np.float32)
    lib.ls_push_disk_levels(_p(ptrs), _p(wp), _p(sp), c, len(colours), _p(hs), _p(ws), _p(xtop))
    return xtop if len(colours) == 1 else colours[0]


def clamp(lib: ctypes.CDLL, q: np.ndarray) -> None:
    """fill._clamp in place: q (C + 1, h, w) float32, contiguous per plane."""
    if not (q.dtype == np.float32 and q[0].flags.c_contiguous):
        raise ValueError("clamp: float32 planes, each contiguous, expected")
    lib.ls_clamp(_p(q), q.shape[0] - 1, q[0].size, q.strides[0] // 4)


def up2_blend(
    lib: ctypes.CDLL, x: np.ndarray, p: np.ndarray, w: np.ndarray, shape: tuple[int, int]
) -> np.ndarray:
    """fill._blend(p, w, fill._up2(x, shape)): x (C, hc, wc), p (C, h, w), w (h, w) -> new
    (C, h, w) float32."""
    x = _f32(x)
    if not _rows_ok(p):
        p = _f32(p)
    if not (w.dtype == np.float32 and (w.shape[1] <= 1 or w.strides[1] == 4)):
        w = _f32(w)
    c, hc, wc = x.shape
    h, wd = shape
    out = np.empty((c, h, wd), dtype=np.float32)

    def run(lo: int, hi: int) -> None:
        scratch = np.empty(max(hc * wd, 1), dtype=np.float32)
        lib.ls_up2_blend(_p(x), lo, hi, hc, wc, _p(p), p.strides[0] // 4, p.strides[1] // 4,
                         _p(w), w.strides[0] // 4, _p(out), out.strides[0] // 4,
                         out.strides[1] // 4, h, wd, _p(scratch))

    k = parallel.parts(c, c * h * wd, BLEND_SPLIT)
    parallel.run_all([lambda a=a, b=b: run(a, b) for a, b in parallel.bands(c, k)])
    return out


def push_holes(
    lib: ctypes.CDLL, x: np.ndarray, holes: np.ndarray, w0: np.ndarray, out: np.ndarray
) -> None:
    """The push at the holes only: out[c].flat[holes] += (1 − w0) · (fill._up_at(x, taps))[c]
    with fill._tap_indices' taps, in place. x (C, hc, wc) float32; w0 (H, W) float32; out
    (C, H, W) float32, each plane contiguous; holes (N,) flat indices."""
    x = _f32(x)
    w0 = _f32(w0)
    hl = np.ascontiguousarray(holes, dtype=np.int64)
    if not out[0].flags.c_contiguous:
        raise ValueError("push_holes: contiguous output planes expected")
    c, hc, wc = x.shape
    lib.ls_push_holes(_p(x), 0, c, hc, wc, w0.shape[1], len(hl), _p(hl), _p(w0), _p(out),
                      out.strides[0] // 4)


def push_final(
    lib: ctypes.CDLL,
    x: np.ndarray,
    p: np.ndarray,
    w: np.ndarray,
    where: np.ndarray | None,
    out: np.ndarray,
    clip: bool,
) -> None:
    """The last push step (``ls_push_final``): out (H, W, C) float32 = p + (1 − w)·up(x) where
    w < 1 (and ``where``), else p; clamped to [0, 1] when ``clip``. x (C, hc, wc) coarse; p
    (C, H, W) float32 planes with contiguous rows; w (H, W) float32; where (H, W) bool or None.
    Row bands on threads."""
    x = _f32(x)
    if not _rows_ok(p):
        p = _f32(p)
    w = np.ascontiguousarray(w, dtype=np.float32)
    mask = None if where is None else np.ascontiguousarray(where, dtype=np.uint8)
    c, hc, wc = x.shape
    h, wd = w.shape
    if out.dtype != np.float32 or out.shape != (h, wd, c):
        raise ValueError("push_final: an (H, W, C) float32 output expected")
    so = [s // 4 for s in out.strides]

    def run(lo: int, hi: int) -> None:
        rows = (hi - lo) // 2 + 4 if hc != h else hi - lo
        scratch = np.empty(c * (rows + 1) * wd + 1, dtype=np.float32)
        lib.ls_push_final(_p(x), c, hc, wc, _p(p), p.strides[0] // 4, p.strides[1] // 4, _p(w),
                          wd, _p(mask), h, wd, _p(out), so[2], so[0], so[1], int(clip), lo, hi,
                          _p(scratch))

    k = parallel.parts(h, c * h * wd, PARALLEL_WORK * 2)
    parallel.run_all([lambda a=a, b=b: run(a, b) for a, b in parallel.bands(h, k)])


def srgb8_rgba(lib: ctypes.CDLL, values: np.ndarray, table: np.ndarray) -> np.ndarray:
    """colour.linear_to_srgb8_fast of (..., C) float32 values (C = 3 or 4; the first three
    encoded) -> (..., 4) uint8 RGBA codes, alpha 255, in row bands on threads."""
    v = np.ascontiguousarray(values, dtype=np.float32)
    ch = v.shape[-1]
    if ch not in (3, 4):
        raise ValueError(f"srgb8_rgba: 3 or 4 channels expected, got {ch}")
    out = np.empty(v.shape[:-1] + (4,), dtype=np.uint8)
    n = v.size // ch
    flat, codes = v.reshape(n, ch), out.reshape(n, 4)

    def run(a: int, b: int) -> None:
        lib.ls_srgb8_rgba(_p(flat[a:b]), b - a, ch, _p(table), _p(codes[a:b]))

    k = parallel.parts(n, n, PARALLEL_WORK * 4)
    parallel.run_all([lambda a=a, b=b: run(a, b) for a, b in parallel.bands(n, k)])
    return out


def gaussian_weights(sigma: float, radius: int) -> np.ndarray:
    """scipy's Gaussian taps for offsets 0..radius (float64), read off its impulse response:
    the filtered impulse is each weight exactly (one non-zero product, the rest adds zeros)."""
    from scipy import ndimage

    impulse = np.zeros(2 * radius + 1)
    impulse[radius] = 1.0
    resp = ndimage.gaussian_filter1d(impulse, sigma, mode="constant", truncate=4.0)
    return np.ascontiguousarray(resp[radius:])


def gaussian(
    lib: ctypes.CDLL,
    img: np.ndarray,
    sigma: float,
    radius: int,
    mult: np.ndarray | None = None,
    scale: np.ndarray | None = None,
    rows: tuple[int, int] | None = None,
    spans: np.ndarray | None = None,
) -> np.ndarray:
    """blur._gaussian(img · mult) · scale (float32 products, as numpy) of (C, H, W) float32
    planes: new (C, H, W) array, filled only in ``rows`` (all by default).

    spans : None, or (H, 2) int64: per row the columns [start, stop) whose output is wanted; the
    rest of the row is 0 (pass it only where ``scale`` is 0 outside the spans: the same values).
    """
    if not _rows_ok(img):
        img = _f32(img)
    c, h, w = img.shape
    fw = gaussian_weights(sigma, radius)
    out = np.zeros((c, h, w), dtype=np.float32) if rows else np.empty((c, h, w), np.float32)
    lo, hi = rows or (0, h)
    mult = None if mult is None else _f32(mult)
    scale = None if scale is None else _f32(scale)
    if spans is not None:
        spans = np.ascontiguousarray(spans, dtype=np.int64)
    stride = w + 2 * radius + 72  # the kernel's scratch rows (its 32-lane blocks overrun)

    def run(a: int, b: int) -> None:
        n = (2 * radius + 3) * stride + (w + 32 + 1) // 2 + 2 * radius + 1
        scratch = np.empty(n + 8, np.float64)
        scratch = scratch[(-scratch.ctypes.data % 64) // 8 :]  # 64-byte aligned rows
        lib.ls_gaussian(_p(img), c, h, w, img.strides[0] // 4, img.strides[1] // 4, _p(mult),
                        w, _p(fw), radius, _p(out), h * w, w, _p(scale), w, a, b, _p(spans),
                        _p(scratch))

    k = parallel.parts(hi - lo, c * (hi - lo) * w, PARALLEL_WORK)
    parallel.run_all([lambda a=a, b=b: run(lo + a, lo + b) for a, b in parallel.bands(hi - lo, k)])
    return out


def push_disk(
    lib: ctypes.CDLL, x: np.ndarray, spans: np.ndarray, w0: np.ndarray, out: np.ndarray
) -> None:
    """:func:`push_holes` (or :func:`up2_blend`, the same bits) at the texels outside each row's
    span (``ls_push_disk``), in place:
    x (C, hc, wc) coarse float32; spans (H, 2) int64 [start, stop) per row; w0 (H, W) float32;
    out (C, H, W) float32, contiguous. Row bands on threads."""
    x = _f32(x)
    w0 = _f32(w0)
    spans = np.ascontiguousarray(spans, dtype=np.int64)
    if not (out.dtype == np.float32 and out.flags.c_contiguous and out.shape[1:] == w0.shape):
        raise ValueError("push_disk: a contiguous (C, H, W) float32 output expected")
    c, hc, wc = x.shape
    h, w = w0.shape
    if not (h in (2 * hc - 1, 2 * hc) and w in (2 * wc - 1, 2 * wc)):
        raise ValueError("push_disk: a fine level twice the coarse one expected")

    def run(lo: int, hi: int) -> None:
        lib.ls_push_disk(_p(x), c, hc, wc, w, _p(spans), _p(w0), _p(out), h * w, lo, hi)

    holes = c * (h * w - int(np.minimum(spans[:, 1] - spans[:, 0], w).clip(0).sum()))
    k = parallel.parts(h, holes, PARALLEL_WORK)
    parallel.run_all([lambda a=a, b=b: run(a, b) for a, b in parallel.bands(h, k)])
