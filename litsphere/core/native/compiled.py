"""numpy arrays in, the compiled kernels (``kernel.c`` via ``kernels.get()``) out: one wrapper per
kernel, each the drop-in for a numpy step of raster.py, bake.py, fill.py or blur.py, bit for bit.

Every wrapper takes the library ``lib`` (a ``kernels.Library`` from ``kernels.get()``, not None)
first, and checks what it hands over (core/native/boundary.py: dtypes, shapes, strides, writability,
indices) before a pointer crosses: a bad argument is a TypeError or ValueError, never a crash.
Steps big enough are cut into row bands or groups run on ``litsphere.core.baking.parallel``'s threads
(cffi releases the GIL during a call); the bands write disjoint outputs. The raster's wrappers
are in core/native/compiled_raster.py (re-exported here).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from litsphere.core.baking import parallel
from litsphere.core.native import boundary
from litsphere.core.native.boundary import array, ptr
from litsphere.core.native.compiled_raster import (  # noqa: F401 (re-exported: the raster's wrappers)
    PARALLEL_WORK,
    RasterInputs,
    band_rows,
    raster,
    raster_over,
)

#: Samples from which a pyramid's reduction (:func:`reduce2`, its input) and its push step
#: (:func:`up2_blend`, its output) share the threads; the smaller levels run in one call
#: (:func:`pull_levels`, :func:`push_levels` and the disk extension's pair).
REDUCE_SPLIT = PARALLEL_WORK * 4
BLEND_SPLIT = PARALLEL_WORK * 2


def _f32(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float32)


def _rows_ok(a: np.ndarray) -> bool:
    return boundary.rows_ok(a)


def over(lib, pairs: Sequence[tuple[np.ndarray, np.ndarray]]) -> None:
    """dst = src 'over' dst in place for (dst, src) pairs of (4, h, w) float32 views (dst
    writable)."""
    n = len(pairs)
    if n == 0:
        return
    addr = np.empty((n, 2), dtype=np.int64)
    strides = np.empty((n, 6), dtype=np.int64)
    shape = np.empty((n, 2), dtype=np.int64)
    for k, (dst, src) in enumerate(pairs):
        array("over", f"dst {k}", dst, np.float32, 3, write=True)
        array("over", f"src {k}", src, np.float32, 3)
        if dst.shape != src.shape or dst.shape[0] != 4:
            boundary.fail("over", f"pair {k}: (4, h, w) views of one shape expected, got "
                          f"{dst.shape} and {src.shape}")
        addr[k] = dst.ctypes.data, src.ctypes.data
        strides[k, :3] = [s // 4 for s in dst.strides]
        strides[k, 3:] = [s // 4 for s in src.strides]
        shape[k] = dst.shape[1:]
    lib.c.ls_over(n, ptr(lib, addr), ptr(lib, strides), ptr(lib, shape))


def reduce2(lib, g: np.ndarray, extra: np.ndarray | None = None) -> np.ndarray:
    """fill._reduce2: (C, h, w) float32 -> (C, ceil(h/2), ceil(w/2)) (axes of length 1 kept).
    extra: another (h, w) plane reduced as channel C of the result (the pull's weight), so the
    threads share C + 1 planes."""
    if not _rows_ok(g):
        g = _f32(g)
    if g.ndim != 3:
        boundary.fail("reduce2", f"g must be (C, h, w), got {g.shape}")
    c, h, w = g.shape
    planes = [(g, k) for k in range(c)]
    if extra is not None:
        e = np.asarray(extra)[None]
        if e.shape[1:] != (h, w):
            boundary.fail("reduce2", f"extra must have shape {(h, w)}, got {e.shape[1:]}")
        planes.append((e if _rows_ok(e) else _f32(e), 0))
    out = np.empty((len(planes), (h + 1) // 2 if h > 1 else h, (w + 1) // 2 if w > 1 else w),
                   np.float32)

    def run(lo: int, hi: int) -> None:
        line = np.empty(max(w, 1), dtype=np.float32)
        for n in range(lo, hi):
            src, k = planes[n]
            dst = out[n:]
            lib.c.ls_reduce2(ptr(lib, src), k, k + 1, h, w, src.strides[0] // 4,
                             src.strides[1] // 4, ptr(lib, dst) - k * (dst.strides[0] // 4),
                             dst.strides[0] // 4, dst.strides[1] // 4, ptr(lib, line))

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
    boundary.chain("level kernels", levels)
    return (np.array([q.ctypes.data for q in levels], dtype=np.int64),
            np.array([q.shape[1] for q in levels], dtype=np.int64),
            np.array([q.shape[2] for q in levels], dtype=np.int64))


def pull_levels(lib, q: np.ndarray) -> list[np.ndarray]:
    """fill.PullPushCache.pull's loop from ``q`` (C + 1, h, w) float32, contiguous, reduced but
    not clamped (clamped here, in place) down to (1, 1), in one ``ls_pull_levels`` call:
    [q, its reduction, ...] each (C + 1, h', w') float32, bit for bit the step-by-step ones
    (for the levels below REDUCE_SPLIT, which no thread would share)."""
    boundary.chain("pull_levels", [q])
    boundary.contiguous("pull_levels", "q", q, write=True)
    levels = [q, *_new_levels(q.shape[0], _level_shapes(*q.shape[1:])[1:])]
    ptrs, hs, ws = _table(levels)
    line = np.empty(max(q.shape[2], 1), dtype=np.float32)
    lib.c.ls_pull_levels(ptr(lib, ptrs), q.shape[0] - 1, len(levels), ptr(lib, hs), ptr(lib, ws),
                         ptr(lib, line))
    return levels


def push_levels(lib, levels: Sequence[np.ndarray]) -> np.ndarray:
    """fill._push_compiled's steps over ``levels`` (finest first, each (C + 1, h, w) float32,
    contiguous; the last the top): x = colour / weight at the top, then p + (1 − w)·up(x)
    level after level, in one ``ls_push_levels`` call; returns x at levels[0], (C, h, w)."""
    ptrs, hs, ws = _table(levels)
    c1, h, w = levels[0].shape
    out = np.empty((c1 - 1, h, w), dtype=np.float32)
    pong = np.empty((2, max((c1 - 1) * h * w, 1)), dtype=np.float32)
    scratch = np.empty((h + 1) * w, dtype=np.float32)
    if c1 < 2:
        boundary.fail("push_levels", "levels of C + 1 >= 2 planes (colour and weight) expected")
    lib.c.ls_push_levels(ptr(lib, ptrs), c1 - 1, len(levels), ptr(lib, hs), ptr(lib, ws),
                         ptr(lib, out), ptr(lib, pong[0]), ptr(lib, pong[1]), ptr(lib, scratch))
    return out


def pull_dirty(lib, levels: Sequence[np.ndarray], rows: slice, cols: slice) -> None:
    """fill.PullPushCache.pull's level-by-level update after levels[0] (C + 1, h, w) changed in
    ``rows`` x ``cols``, for levels[1:] (each contiguous float32), in place, in one
    ``ls_pull_dirty`` call: the same reductions, clamps and stores, bit for bit."""
    if len(levels) < 2:
        return
    ptrs, hs, ws = _table(levels)
    for k, q in enumerate(levels[1:], 1):
        boundary.contiguous("pull_dirty", f"levels[{k}]", q, write=True)
    c1 = levels[0].shape[0]
    (r0, r1, rs), (q0, q1, qs) = rows.indices(int(hs[0])), cols.indices(int(ws[0]))
    if rs != 1 or qs != 1 or r1 < r0 or q1 < q0:
        boundary.fail("pull_dirty", f"rows and cols must be forward slices, got {rows}, {cols}")
    box = np.array([r0, r1, q0, q1], dtype=np.int64)
    slab = np.empty(c1 * (int(hs[1]) + 3) * (int(ws[1]) + 3), dtype=np.float32)
    line = np.empty(int(ws[0]) + 8, dtype=np.float32)
    lib.c.ls_pull_dirty(ptr(lib, ptrs), c1, len(levels), ptr(lib, hs), ptr(lib, ws), ptr(lib, box),
                        ptr(lib, slab), ptr(lib, line))


def pull_scaled(lib, q: np.ndarray, factors: Sequence[np.ndarray]) -> list[np.ndarray]:
    """blur._extend's pull from colour level ``q`` (C, h, w) float32, contiguous, in one
    ``ls_pull_scaled`` call: for each of ``factors`` (the next levels' (h', w') float32 clamp
    factors) the level reduced from the one above and scaled by it; returns those levels."""
    boundary.chain("pull_scaled", [q])
    shapes = _level_shapes(*q.shape[1:])[1 : len(factors) + 1]
    facs = [np.ascontiguousarray(f, dtype=np.float32) for f in factors]
    if [f.shape for f in facs] != shapes or len(facs) != len(factors):
        raise ValueError("pull_scaled: one factor per level, of its shape, expected")
    levels = _new_levels(q.shape[0], shapes)
    ptrs, hs, ws = _table([q, *levels])
    fptrs = np.array([0] + [f.ctypes.data for f in facs], dtype=np.int64)
    line = np.empty(max(q.shape[2], 1), dtype=np.float32)
    lib.c.ls_pull_scaled(ptr(lib, ptrs), ptr(lib, fptrs), q.shape[0], len(ptrs), ptr(lib, hs),
                         ptr(lib, ws), ptr(lib, line))
    return levels


def push_disk_levels(
    lib, colours: Sequence[np.ndarray], weights: Sequence[np.ndarray],
    spans: Sequence[np.ndarray],
) -> np.ndarray:
    """blur._extend's push over ``colours`` (finest first, each (C, h, w) float32 contiguous;
    the last the top) in one ``ls_push_disk_levels`` call: x = top / its weight, then
    :func:`push_disk` into each finer level in place (with that level's ``weights`` (h, w) and
    ``spans`` (h, 2) of weight 1). Returns the finest x: colours[0], or the top's x alone."""
    ptrs, hs, ws = _table(colours)
    for k, q in enumerate(colours[:-1]):
        boundary.contiguous("push_disk_levels", f"colours[{k}]", q, write=True)
    if len(weights) != len(colours) or len(spans) != len(colours):
        boundary.fail("push_disk_levels", "one weight and one spans array per level expected")
    wts = [np.ascontiguousarray(w, dtype=np.float32) for w in weights]
    for k, (w, q) in enumerate(zip(wts, colours, strict=True)):
        if w.shape != q.shape[1:]:
            boundary.fail("push_disk_levels", f"weights[{k}] {w.shape} is not {q.shape[1:]}")
    sps = [boundary.spans("push_disk_levels", a, q.shape[1], f"spans[{k}]")
           for k, (a, q) in enumerate(zip(spans, colours, strict=True))]
    wp, sp = (np.array([a.ctypes.data for a in arrays], dtype=np.int64) for arrays in (wts, sps))
    c = colours[0].shape[0]
    xtop = np.empty((c, *colours[-1].shape[1:]), dtype=np.float32)
    lib.c.ls_push_disk_levels(ptr(lib, ptrs), ptr(lib, wp), ptr(lib, sp), c, len(colours),
                              ptr(lib, hs), ptr(lib, ws), ptr(lib, xtop))
    return xtop if len(colours) == 1 else colours[0]


def clamp(lib, q: np.ndarray) -> None:
    """fill._clamp in place: q (C + 1, h, w) float32, contiguous per plane."""
    array("clamp", "q", q, np.float32, 3, write=True)
    if q.shape[0] < 1 or not q[0].flags.c_contiguous:
        boundary.fail("clamp", "float32 planes, each contiguous, expected")
    lib.c.ls_clamp(ptr(lib, q), q.shape[0] - 1, q[0].size, q.strides[0] // 4)


def up2_blend(
    lib, x: np.ndarray, p: np.ndarray, w: np.ndarray, shape: tuple[int, int]
) -> np.ndarray:
    """fill._blend(p, w, fill._up2(x, shape)): x (C, hc, wc), p (C, h, w), w (h, w) -> new
    (C, h, w) float32."""
    x = _f32(x)
    if not _rows_ok(p):
        p = _f32(p)
    w = np.asarray(w)
    if not (w.dtype == np.float32 and w.ndim == 2 and (w.shape[1] <= 1 or w.strides[1] == 4)
            and w.strides[0] % 4 == 0):
        w = _f32(w)
    h, wd = (int(n) for n in shape)
    if x.ndim != 3 or p.shape != (x.shape[0], h, wd) or w.shape != (h, wd):
        boundary.fail("up2_blend", f"x (C, hc, wc), p (C, {h}, {wd}) and w ({h}, {wd}) "
                      f"expected, got {x.shape}, {p.shape}, {w.shape}")
    c, hc, wc = x.shape
    boundary.coarse_of("up2_blend", (h, wd), (hc, wc))
    out = np.empty((c, h, wd), dtype=np.float32)

    def run(lo: int, hi: int) -> None:
        scratch = np.empty(max(hc * wd, 1), dtype=np.float32)
        lib.c.ls_up2_blend(ptr(lib, x), lo, hi, hc, wc, ptr(lib, p), p.strides[0] // 4,
                           p.strides[1] // 4, ptr(lib, w), w.strides[0] // 4, ptr(lib, out),
                           out.strides[0] // 4, out.strides[1] // 4, h, wd, ptr(lib, scratch))

    k = parallel.parts(c, c * h * wd, BLEND_SPLIT)
    parallel.run_all([lambda a=a, b=b: run(a, b) for a, b in parallel.bands(c, k)])
    return out


def push_holes(
    lib, x: np.ndarray, holes: np.ndarray, w0: np.ndarray, out: np.ndarray
) -> None:
    """The push at the holes only: out[c].flat[holes] += (1 − w0) · (fill._up_at(x, taps))[c]
    with fill._tap_indices' taps, in place. x (C, hc, wc) float32; w0 (H, W) float32; out
    (C, H, W) float32, each plane contiguous; holes (N,) flat indices."""
    x = _f32(x)
    w0 = _f32(w0)
    array("push_holes", "out", out, np.float32, 3, write=True)
    if x.ndim != 3 or w0.ndim != 2 or out.shape != (x.shape[0], *w0.shape):
        boundary.fail("push_holes", f"x (C, hc, wc), w0 (H, W) and out (C, H, W) expected, got "
                      f"{x.shape}, {w0.shape}, {out.shape}")
    if not out[0].flags.c_contiguous:
        boundary.fail("push_holes", "contiguous output planes expected")
    c, hc, wc = x.shape
    boundary.coarse_of("push_holes", w0.shape, (hc, wc))
    hl = boundary.indices("push_holes", "holes", holes, w0.size)
    lib.c.ls_push_holes(ptr(lib, x), 0, c, hc, wc, w0.shape[1], len(hl), ptr(lib, hl),
                        ptr(lib, w0), ptr(lib, out), out.strides[0] // 4)


def push_final(
    lib,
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
    array("push_final", "out", out, np.float32, 3, write=True)
    if x.ndim != 3 or w.ndim != 2:
        boundary.fail("push_final", f"x (C, hc, wc) and w (H, W) expected, got {x.shape}, {w.shape}")
    c, hc, wc = x.shape
    h, wd = w.shape
    if out.shape != (h, wd, c):
        boundary.fail("push_final", f"an ({h}, {wd}, {c}) float32 output expected, got {out.shape}")
    if p.shape != (c, h, wd) or mask is not None and mask.shape != (h, wd):
        boundary.fail("push_final", f"p ({c}, {h}, {wd}) and where ({h}, {wd}) expected")
    boundary.coarse_of("push_final", (h, wd), (hc, wc), same_ok=True)
    so = [s // 4 for s in out.strides]

    def run(lo: int, hi: int) -> None:
        rows = (hi - lo) // 2 + 4 if hc != h else hi - lo
        scratch = np.empty(c * (rows + 1) * wd + 1, dtype=np.float32)
        lib.c.ls_push_final(ptr(lib, x), c, hc, wc, ptr(lib, p), p.strides[0] // 4,
                            p.strides[1] // 4, ptr(lib, w), wd, ptr(lib, mask), h, wd,
                            ptr(lib, out), so[2], so[0], so[1], int(bool(clip)), lo, hi,
                            ptr(lib, scratch))

    k = parallel.parts(h, c * h * wd, PARALLEL_WORK * 2)
    parallel.run_all([lambda a=a, b=b: run(a, b) for a, b in parallel.bands(h, k)])


def srgb8_rgba(lib, values: np.ndarray, table: np.ndarray) -> np.ndarray:
    """colour.linear_to_srgb8_fast of (..., C) float32 values (C = 3 or 4; the first three
    encoded) -> (..., 4) uint8 RGBA codes, alpha 255, in row bands on threads."""
    v = np.ascontiguousarray(values, dtype=np.float32)
    ch = v.shape[-1]
    if ch not in (3, 4):
        raise ValueError(f"srgb8_rgba: 3 or 4 channels expected, got {ch}")
    table = np.ascontiguousarray(table)
    array("srgb8_rgba", "table", table, np.uint8, 1)
    if len(table) < 65536:
        boundary.fail("srgb8_rgba", f"a table of 65536 codes expected, got {len(table)}")
    out = np.empty(v.shape[:-1] + (4,), dtype=np.uint8)
    n = v.size // ch
    flat, codes = v.reshape(n, ch), out.reshape(n, 4)

    def run(a: int, b: int) -> None:
        lib.c.ls_srgb8_rgba(ptr(lib, flat[a:b]), b - a, ch, ptr(lib, table), ptr(lib, codes[a:b]))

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
    lib,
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
    if img.ndim != 3:
        boundary.fail("gaussian", f"img must be (C, H, W), got {img.shape}")
    c, h, w = img.shape
    radius = int(radius)
    if not (radius >= 0 and np.isfinite(sigma) and sigma > 0):
        boundary.fail("gaussian", f"sigma > 0 and radius >= 0 expected, got {sigma}, {radius}")
    if rows is not None and not 0 <= rows[0] <= rows[1] <= h:
        boundary.fail("gaussian", f"rows {rows} outside [0, {h}]")
    for name, a in (("mult", mult), ("scale", scale)):
        if a is not None and np.shape(a) != (h, w):
            boundary.fail("gaussian", f"{name} must have shape {(h, w)}, got {np.shape(a)}")
    fw = gaussian_weights(sigma, radius)
    out = np.zeros((c, h, w), dtype=np.float32) if rows else np.empty((c, h, w), np.float32)
    lo, hi = rows or (0, h)
    mult = None if mult is None else _f32(mult)
    scale = None if scale is None else _f32(scale)
    if spans is not None:
        spans = boundary.spans("gaussian", spans, h)
    stride = w + 2 * radius + 72  # the kernel's scratch rows (its 32-lane blocks overrun)

    def run(a: int, b: int) -> None:
        n = (2 * radius + 3) * stride + (w + 32 + 1) // 2 + 2 * radius + 1
        scratch = np.empty(n + 8, np.float64)
        scratch = scratch[(-scratch.ctypes.data % 64) // 8 :]  # 64-byte aligned rows
        lib.c.ls_gaussian(ptr(lib, img), c, h, w, img.strides[0] // 4, img.strides[1] // 4,
                          ptr(lib, mult), w, ptr(lib, fw), radius, ptr(lib, out), h * w, w,
                          ptr(lib, scale), w, a, b, ptr(lib, spans), ptr(lib, scratch))

    k = parallel.parts(hi - lo, c * (hi - lo) * w, PARALLEL_WORK)
    parallel.run_all([lambda a=a, b=b: run(lo + a, lo + b) for a, b in parallel.bands(hi - lo, k)])
    return out


def push_disk(
    lib, x: np.ndarray, spans: np.ndarray, w0: np.ndarray, out: np.ndarray
) -> None:
    """:func:`push_holes` (or :func:`up2_blend`, the same bits) at the texels outside each row's
    span (``ls_push_disk``), in place:
    x (C, hc, wc) coarse float32; spans (H, 2) int64 [start, stop) per row; w0 (H, W) float32;
    out (C, H, W) float32, contiguous. Row bands on threads."""
    x = _f32(x)
    w0 = _f32(w0)
    array("push_disk", "out", out, np.float32, 3, write=True)
    if x.ndim != 3 or w0.ndim != 2 or out.shape != (x.shape[0], *w0.shape):
        boundary.fail("push_disk", f"x (C, hc, wc), w0 (H, W) and out (C, H, W) expected, got "
                      f"{x.shape}, {w0.shape}, {out.shape}")
    boundary.contiguous("push_disk", "out", out)
    c, hc, wc = x.shape
    h, w = w0.shape
    boundary.coarse_of("push_disk", (h, w), (hc, wc))
    spans = boundary.spans("push_disk", spans, h)

    def run(lo: int, hi: int) -> None:
        lib.c.ls_push_disk(ptr(lib, x), c, hc, wc, w, ptr(lib, spans), ptr(lib, w0), ptr(lib, out),
                           h * w, lo, hi)

    holes = c * (h * w - int(np.minimum(spans[:, 1] - spans[:, 0], w).clip(0).sum()))
    k = parallel.parts(h, holes, PARALLEL_WORK)
    parallel.run_all([lambda a=a, b=b: run(a, b) for a, b in parallel.bands(h, k)])
