"""Hole filling: pull-push (Gortler et al. 1996, "The Lumigraph", §3.3) and a nearest-texel fill.

Pull-push over the whole square, so texels outside the disk get colour too. Weights are clamped
at 1; the pull uses a tent filter (taps 1, 3, 3, 1 over 4 per axis on the cell-centred pyramid,
so a coarse texel is fully known once a quarter of its footprint is); the push composites
w·x + (1 − w)·coarse with the coarse level interpolated bilinearly. Texels with weight 1 are
returned bit-exact.
"""

from __future__ import annotations

import numpy as np

from litsphere.core.baking import parallel
from litsphere.core.baking.current_backend import current
from litsphere.core.native import compiled


def _axis(a: np.ndarray, axis: int, sl: slice) -> np.ndarray:
    idx = [slice(None)] * a.ndim
    idx[axis] = sl
    return a[tuple(idx)]


def _down(a: np.ndarray, axis: int) -> np.ndarray:
    """Tent-filtered 2:1 reduction along ``axis`` (zeros beyond the edges): taps (1, 3, 3, 1) / 4.

    Coarse texel i = (f[2i−1] + 3 f[2i] + 3 f[2i+1] + f[2i+2]) / 4, for length ceil(n / 2).
    """
    even = _axis(a, axis, slice(0, None, 2))
    odd = _axis(a, axis, slice(1, None, 2))
    m, lo = even.shape[axis], odd.shape[axis]
    out = even * np.float32(0.75)
    _axis(out, axis, slice(0, lo))[...] += odd * np.float32(0.75)
    _axis(out, axis, slice(1, None))[...] += _axis(odd, axis, slice(0, m - 1)) * np.float32(0.25)
    _axis(out, axis, slice(0, m - 1))[...] += _axis(even, axis, slice(1, None)) * np.float32(0.25)
    return out


def _up(a: np.ndarray, axis: int, n: int) -> np.ndarray:
    """Bilinear 1:2 expansion along ``axis`` to length n (2m or 2m − 1; edge values clamped)."""
    m = a.shape[axis]
    quarter = a * np.float32(0.25)
    even = a * np.float32(0.75)
    odd = even.copy()
    if m > 1:
        _axis(even, axis, slice(1, None))[...] += _axis(quarter, axis, slice(0, m - 1))
        _axis(odd, axis, slice(0, m - 1))[...] += _axis(quarter, axis, slice(1, None))
    _axis(even, axis, slice(0, 1))[...] += _axis(quarter, axis, slice(0, 1))
    _axis(odd, axis, slice(m - 1, m))[...] += _axis(quarter, axis, slice(m - 1, m))
    shape = list(a.shape)
    shape[axis] = n
    out = np.empty(shape, dtype=a.dtype)
    _axis(out, axis, slice(0, None, 2))[...] = _axis(even, axis, slice(0, (n + 1) // 2))
    _axis(out, axis, slice(1, None, 2))[...] = _axis(odd, axis, slice(0, n // 2))
    return out


def pull_push(premultiplied: np.ndarray, weight: np.ndarray, *, backend=None) -> np.ndarray:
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
    return to_hwc(pull_push_planes(np.moveaxis(p0, 2, 0), weight, backend=backend))


def to_hwc(planes: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """(C, H, W) -> contiguous (H, W, C) (into ``out`` when given), one channel at a time
    (faster than a transposed copy)."""
    if out is None:
        out = np.empty(planes.shape[1:] + planes.shape[:1], dtype=planes.dtype)
    for c in range(planes.shape[0]):
        out[..., c] = planes[c]
    return out


class PullPushCache:
    """Remembers the pulled pyramid of the last pull-push, so that when the input changed only
    inside a rectangle (an editor drag) the next pull recomputes, at every level, only the cells
    that rectangle reaches. The push still runs over everything. The result is bit for bit that
    of a fresh pull-push. A call with nothing to fill drops the pyramid (the next pulls it all)."""

    def __init__(self) -> None:
        self.levels: list[np.ndarray] | None = None  # clamped levels 1 .. top, (C + 1, h, w) each
        self._taps: tuple | None = None  # (holes, shapes, tap indices) of the last call

    def taps_for(self, holes: np.ndarray, fine: tuple[int, int], coarse: tuple[int, int]) -> tuple:
        """Tap indices for the level-0 holes, reused while the holes stay the same."""
        last = self._taps
        if last is not None and last[1] == (fine, coarse) and np.array_equal(last[0], holes):
            return last[2]
        taps = tap_indices(*np.divmod(holes, fine[1]), coarse)
        self._taps = (holes, (fine, coarse), taps)
        return taps

    def pull(
        self, p0: np.ndarray, w0: np.ndarray, dirty: tuple[slice, slice] | None, backend
    ) -> list[np.ndarray]:
        """Levels 1 .. top (premultiplied colour + clamped weight) of (p0 (C, H, W), w0 (H, W));
        ``dirty``: the rows and columns that changed since the last call (None: everything)."""
        h, w = w0.shape
        c = p0.shape[0]
        ok = self.levels is not None and self.levels[0].shape == (c + 1, (h + 1) // 2, (w + 1) // 2)
        if dirty is None or not ok:
            self.levels = backend.pull_levels(backend.first_reduction(p0, w0))
            return self.levels
        backend.pull_dirty(self.levels, p0, w0, *dirty)
        return self.levels


def pull_dirty_level(backend, levels, level, p0, w0, rows, cols, shape):
    """Recompute the cells of ``levels[level]`` whose taps (2i − 1 .. 2i + 2) touch the fine
    rows x cols that changed (of a level of ``shape``), on an even-aligned slab with one more
    cell on each side, so the kept ones see all four taps. Returns the coarse rows, columns and
    shape that changed, for the next level."""
    c0, c1, f0, f1 = _span(rows, shape[0])
    d0, d1, g0, g1 = _span(cols, shape[1])
    if level == 0:
        slab = backend.first_reduction(p0[:, f0:f1, g0:g1], w0[f0:f1, g0:g1])
    else:
        slab = backend.down2(levels[level - 1][:, f0:f1, g0:g1])
    region = slab[:, c0 - f0 // 2 : c1 - f0 // 2, d0 - g0 // 2 : d1 - g0 // 2].copy()
    backend.clamp(region)
    q = levels[level]
    q[:, c0:c1, d0:d1] = region
    return slice(c0, c1), slice(d0, d1), q.shape[1:]


#: Samples (channels × texels) of a push level, or of a pull step's input, from which it runs on
#: threads, split by channels (each channel's arithmetic is the same alone as in the stack).
PARALLEL_FILL = 150_000
PARALLEL_PULL = 500_000


def _by_channels(a: np.ndarray, fn, out: np.ndarray) -> np.ndarray:
    """``out[g] = fn(a[g])`` for groups g of a's channels (first axis), on threads when big
    (PARALLEL_PULL); fn must work channel by channel. Returns out."""
    k = parallel.parts(a.shape[0], a.size, PARALLEL_PULL)

    def run(lo: int, hi: int) -> None:
        out[lo:hi] = fn(a[lo:hi])

    parallel.run_all([lambda lo=lo, hi=hi: run(lo, hi) for lo, hi in parallel.bands(a.shape[0], k)])
    return out


def clamp_numpy(q: np.ndarray) -> None:
    """Clamp the weight (last channel) at 1 and scale the colour with it, in place: x·min(w, 1)."""
    den = q[-1]
    factor = np.minimum(den, 1.0) / np.where(den > 0.0, den, 1.0)

    def scale(g: np.ndarray) -> np.ndarray:
        g *= factor
        return g

    _by_channels(q, scale, q)


def _reduce2(g: np.ndarray) -> np.ndarray:
    """2:1 tent reduction of (C, h, w) along rows and columns (those of length > 1)."""
    for axis in (1, 2):
        if g.shape[axis] > 1:
            g = _down(g, axis)
    return g


def _half(shape: tuple[int, ...]) -> tuple[int, ...]:
    return (shape[0], *((n + 1) // 2 for n in shape[1:]))


def down2_numpy(q: np.ndarray) -> np.ndarray:
    """:func:`_reduce2`, by groups of channels on threads when big."""
    return _by_channels(q, _reduce2, np.empty(_half(q.shape), dtype=np.float32))


def _span(changed: slice, n: int) -> tuple[int, int, int, int]:
    """For fine indices [a, b) that changed (of n): coarse cells [c0, c1) to recompute and the
    even-aligned fine slab [f0, f1) that computes them with all their taps."""
    m = (n + 1) // 2
    c0 = max((changed.start - 1) // 2, 0)
    c1 = min(changed.stop // 2 + 1, m)
    f0 = max(2 * (c0 - 1), 0)
    f1 = min(2 * (c1 + 1) + 2, n)
    return c0, c1, f0, f1


def first_reduction_numpy(p0: np.ndarray, w0: np.ndarray) -> np.ndarray:
    """(C, H, W), (H, W) -> (C + 1, ceil(H/2), ceil(W/2)): premultiplied colour and weight, reduced
    (the C + 1 channels by groups on threads when big)."""
    c = p0.shape[0]
    out = np.empty(_half((c + 1, *w0.shape)), dtype=np.float32)
    k = parallel.parts(c + 1, (c + 1) * w0.size, PARALLEL_PULL)

    def run(lo: int, hi: int) -> None:
        if lo < c:
            out[lo : min(hi, c)] = _reduce2(p0[lo : min(hi, c)])
        if hi > c:
            out[c] = _reduce2(w0[None])[0]

    parallel.run_all([lambda lo=lo, hi=hi: run(lo, hi) for lo, hi in parallel.bands(c + 1, k)])
    return out


def pull_push_planes(
    premultiplied: np.ndarray,
    weight: np.ndarray,
    *,
    cache: PullPushCache | None = None,
    dirty: tuple[slice, slice] | None = None,
    where: np.ndarray | None = None,
    out: np.ndarray | None = None,
    clip: bool = False,
    backend=None,
) -> np.ndarray:
    """:func:`pull_push` on channel-first data: premultiplied (C, H, W), weight (H, W) ->
    filled (C, H, W) float32. Channel-first so that numpy's inner loops run along rows.

    out : None, or an (H, W, C) float32 array that receives the result channel-last (and is
        returned): the compiled kernel writes it in the last push step, with no second pass.
    clip : clamp the result to [0, 1] (as ``np.clip``), in that same step.

    cache, dirty : with a PullPushCache from the previous call, only the rows and columns in
    ``dirty`` (slices of the fine level) are assumed to have changed.
    where : (H, W) bool or None -- fill only the holes where it is set (the others keep the
    premultiplied input; the blur, which only reads the disk, passes the disk); when no hole is
    left the push is skipped. The filled texels are bit for bit those of a call without it.
    backend : the ``core.backend`` that computes it (None: the CPU one chosen now).
    """
    backend = current(backend)
    p0 = np.asarray(premultiplied, dtype=np.float32)
    w0 = np.clip(np.asarray(weight, dtype=np.float32), 0.0, 1.0)
    c = p0.shape[0]
    if w0.shape[0] == 1 and w0.shape[1] == 1:
        return deliver(p0 / np.where(w0 > 0.0, w0, 1.0), out, clip)
    need = w0 < 1.0
    if where is not None:
        need &= where
    if not need.any():  # nothing to fill: no pull, and the cached pyramid is stale from now on
        if cache is not None:
            cache.levels = None
        return deliver(p0.copy(), out, clip)
    # Pull: a pyramid of (premultiplied colour, clamped weight); level 0 is the input itself.
    levels = (cache or PullPushCache()).pull(p0, w0, dirty, backend)
    fused = None if out is None else backend.push_into(levels, p0, w0, where, out, clip)
    if fused is not None:
        return fused
    holes = np.flatnonzero(need)
    # Push: x = p + (1 − w)·up(coarser x), from the top down to level 1, then level 0. Each
    # colour channel pushes alone, so groups of channels run on threads when the image is big.
    full = where is None and len(holes) > 0.5 * w0.size
    n_par = parallel.parts(c, c * (w0.size if full else len(holes)), PARALLEL_FILL)
    if full:
        target = None if n_par == 1 else np.empty_like(p0)
    else:
        target = p0.copy()
        taps = backend.hole_taps(cache, holes, w0.shape, levels[0].shape[1:], w0)
    # The coarse levels push all channels together (small: one thread); the big ones by groups.
    small = [
        q
        for q in levels[:-1]
        if n_par == 1 or (q[:c].size < PARALLEL_FILL and not parallel.always())
    ]
    x_top = backend.push_levels(levels[len(levels) - 1 - len(small):])  # the top and the small
    big = levels[: len(levels) - 1 - len(small)]

    def push(lo: int, hi: int) -> np.ndarray | None:
        x = x_top[lo:hi]
        for q in reversed(big):
            x = backend.push_level(x, q[lo:hi], q[c], q.shape[1:])
        # Level 0: texels of weight 1 are the input, bit for bit; only the others need the coarse
        # level.
        if full:
            x = backend.push_level(x, p0[lo:hi], w0, w0.shape)
            if target is None:
                return x
            target[lo:hi] = x
            return None
        backend.push_holes(x, holes, w0, target[lo:hi], taps)
        return None

    done = parallel.run_all(
        [lambda lo=lo, hi=hi: push(lo, hi) for lo, hi in parallel.bands(c, n_par)]
    )
    return deliver(done[0] if target is None else target, out, clip)


def deliver(planes: np.ndarray, out: np.ndarray | None, clip: bool) -> np.ndarray:
    """The (C, H, W) result as pull_push_planes returns it: clamped if asked, channel-last into
    ``out`` when given."""
    if out is not None:
        planes = to_hwc(planes, out)
    if clip:
        np.clip(planes, 0.0, 1.0, out=planes)
    return planes


def push_compiled(
    lib, levels: list[np.ndarray], p0: np.ndarray, w0: np.ndarray, where: np.ndarray | None,
    out: np.ndarray, clip: bool,
) -> np.ndarray:
    """The push on the kernels: levels top .. 1 (all channels at once), then level 0 for every
    texel straight into ``out`` (H, W, C), clamped when ``clip``, in row bands on threads."""
    c = p0.shape[0]
    # The small levels (which up2_blend would not share among threads) in one call.
    m = len(levels) - 1
    while m > 0 and c * levels[m - 1][0].size < compiled.BLEND_SPLIT:
        m -= 1
    x = compiled.push_levels(lib, levels[m:])
    for q in reversed(levels[:m]):
        x = compiled.up2_blend(lib, x, q[:c], q[c], tuple(q.shape[1:]))
    compiled.push_final(lib, x, p0, w0, where, out, clip)
    return out


def push_level_numpy(x: np.ndarray, p: np.ndarray, w: np.ndarray, shape: tuple) -> np.ndarray:
    """One push step, p + (1 − w)·up(x): x (C, h', w') coarse, p (C, h, w), w (h, w)."""
    return _blend(p, w, _up2(x, tuple(shape)))


def _up2(x: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    for axis in (2, 1):  # columns first, on the smaller array: interleaving along rows is slow
        if x.shape[axis] != shape[axis - 1]:
            x = _up(x, axis, shape[axis - 1])
    return x


def _blend(p: np.ndarray, w: np.ndarray, up: np.ndarray) -> np.ndarray:
    """p + (1 − w)·up, in place in ``up``."""
    up *= 1.0 - w
    up += p
    return up


def up_at(x: np.ndarray, idx: tuple) -> np.ndarray:
    """The bilinear expansion of coarse x (C, h, w) (as :func:`_up` on both axes) at N fine
    texels only: (C, N) float32. ``idx``: their four tap index arrays from :func:`tap_indices`."""
    q1, q3 = np.float32(0.25), np.float32(0.75)
    out = np.empty((x.shape[0], len(idx[0])), dtype=np.float32)
    for c in range(x.shape[0]):
        plane = x[c].ravel()
        near = plane.take(idx[0]) * q3
        near += plane.take(idx[1]) * q1
        other = plane.take(idx[2]) * q3
        other += plane.take(idx[3]) * q1
        near *= q3
        other *= q1
        near += other
        out[c] = near
    return out


def tap_indices(j: np.ndarray, i: np.ndarray, coarse: tuple[int, int]) -> tuple[np.ndarray, ...]:
    """Flat indices into the coarse level of the four taps of fine texels (j, i)."""
    h, w = coarse

    def taps(f: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
        near = np.minimum(f >> 1, m - 1)
        other = np.clip(near - 1 + 2 * (f & 1), 0, m - 1)  # the neighbour on f's side
        return near, other

    jn, jo = taps(j, h)
    inear, iother = taps(i, w)
    jn *= w
    jo *= w
    return (jn + inear, jn + iother, jo + inear, jo + iother)


def nearest_fill(premultiplied: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Fill holes with the colour of the nearest texel of positive weight (straight colour).

    premultiplied : (H, W, C), weight : (H, W) -> (H, W, C) float32; zeros if nothing is covered.
    """
    p = np.asarray(premultiplied, dtype=np.float32)
    return to_hwc(nearest_fill_planes(np.moveaxis(p, 2, 0), weight))


def nearest_fill_planes(
    premultiplied: np.ndarray, weight: np.ndarray, *, where: np.ndarray | None = None
) -> np.ndarray:
    """:func:`nearest_fill` on channel-first data: (C, H, W), (H, W) -> (C, H, W) float32.

    where : (H, W) bool or None -- when no hole lies where it is set, the distance transform is
    skipped and the holes are left as they are (the blur, which reads only the disk, passes it).
    """
    from scipy import ndimage

    p = np.asarray(premultiplied, dtype=np.float32)
    w = np.asarray(weight, dtype=np.float32)
    known = w > 0.0
    x = p / np.where(known, w, 1.0)
    if known.all() or (where is not None and known[where].all()):
        return x
    if not known.any():
        return np.zeros_like(p)
    _, (jj, ii) = ndimage.distance_transform_edt(~known, return_indices=True)
    return x[:, jj, ii]
