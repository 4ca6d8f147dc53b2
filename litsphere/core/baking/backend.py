"""The bake's backends: the object that does each step's arithmetic, chosen once per bake and
passed down through it (docs/core.md, "Backends").

- :class:`Backend` is the numpy reference: every other backend is tested against its bits.
- :class:`Compiled` runs the same steps on the compiled kernels (``core.kernel.c`` through
  ``core.compiled``), bit for bit the same.
- The GPU backend (``render.gpu_bake.GpuBackend``) replaces the raster and composite and hands
  the fill and blur to a CPU backend; the core never imports it (no GL in the core).

:func:`cpu` is the one place that decides numpy or compiled (the kernels when they are loaded,
``core.kernels.get``); ``core.bake_policy.choose`` decides CPU or GPU. The step modules (bake,
raster, fill, blur, colour) call a backend's methods and never ask which one it is.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from litsphere.core.baking import bake, blur, fill, raster
from litsphere.core.files import colour
from litsphere.core.native import compiled, kernels


class Backend:
    """The numpy reference backend. Methods are the steps whose arithmetic a backend may do
    differently (with the same bits); shapes as in the step modules that call them."""

    #: What the CLI, the status bar and the bake-choice cache call this backend.
    name = "numpy"

    @property
    def cpu(self) -> Backend:
        """The CPU backend that runs the fill and the blur (itself, for a CPU backend)."""
        return self

    # -- raster and composite (core.raster, core.bake) --------------------------------------
    def rasterize(self, prep, items, resolution: int, supersample: int, filter: str, sampler):
        """``raster.rasterize_many``: one Layer (or None) per (index, image) item."""
        return raster.rasterize_numpy(prep, items, resolution, supersample, filter, sampler)

    def composite(self, items: Sequence[bake.LayerInput], settings, sampler=None) -> np.ndarray:
        """The layers of ``items`` 'over' in order -> (R, R, 4) premultiplied (``bake.composite``)."""
        return bake.composite(bake.bake_layers(items, settings, sampler, backend=self),
                              settings.resolution, settings.supersample, backend=self)

    def over_all(self, pairs: Sequence[tuple[np.ndarray, np.ndarray]]) -> None:
        """dst = src 'over' dst for each (dst, src) pair in order, both (4, h, w) premultiplied."""
        for dst, src in pairs:
            dst *= 1.0 - src[3]
            dst += src

    # -- blur (core.blur) --------------------------------------------------------------------
    def gaussian(self, img, sigma: float, radius: int, mult=None, scale=None, rows=None, spans=None):
        """Gaussian(img · mult) · scale of (C, H, W) float32 planes -> new (C, H, W); correct at
        least in ``rows`` (start, stop) and, per row, in ``spans`` (H, 2) (elsewhere the kernels
        write 0, numpy the full result: callers keep only those)."""
        src = img if mult is None else img * mult
        out = blur.scipy_gaussian(src, sigma, radius)
        if scale is not None:
            out *= scale
        return out

    def extend_disk(self, blurred, mask, out, clip: bool):
        """The disk blur's outward extension: ``fill.pull_push_planes(blurred, mask, ...)``."""
        return fill.pull_push_planes(blurred, mask, out=out, clip=clip, backend=self)

    # -- fill (core.fill) --------------------------------------------------------------------
    def clamp(self, q) -> None:
        fill.clamp_numpy(q)

    def down2(self, q):
        return fill.down2_numpy(q)

    def first_reduction(self, p0, w0):
        return fill.first_reduction_numpy(p0, w0)

    def pull_levels(self, q) -> list[np.ndarray]:
        """The clamped levels from ``q`` (level 1, unclamped) up to the 1 x 1 top."""
        levels = []
        while True:
            self.clamp(q)
            levels.append(q)
            if q.shape[1] == 1 and q.shape[2] == 1:
                return levels
            q = self.down2(q)

    def pull_dirty(self, levels, p0, w0, rows: slice, cols: slice) -> None:
        """Recompute the cached levels where fine rows x cols changed (``PullPushCache.pull``)."""
        shape = w0.shape
        for level in range(len(levels)):
            if rows.stop <= rows.start or cols.stop <= cols.start:
                return
            rows, cols, shape = fill.pull_dirty_level(self, levels, level, p0, w0, rows, cols, shape)

    def push_levels(self, levels):
        """x of the second-finest of ``levels`` (a suffix of the pyramid, top last): the top's
        colour, pushed down through the others."""
        top = levels[-1]
        c = top.shape[0] - 1
        x = top[:c] / np.where(top[c] > 0.0, top[c], 1.0)
        for q in reversed(levels[:-1]):
            x = self.push_level(x, q[:c], q[c], q.shape[1:])
        return x

    def push_level(self, x, p, w, shape):
        """One push step p + (1 − w)·up(x): x (C, h', w') coarse, p (C, h, w), w (h, w)."""
        return fill.push_level_numpy(x, p, w, shape)

    def hole_taps(self, cache, holes, fine, coarse, w0):
        """What :meth:`push_holes` needs besides the coarse level: (tap indices, 1 − w)."""
        taps = cache.taps_for(holes, fine, coarse) if cache is not None else \
            fill.tap_indices(*np.divmod(holes, fine[1]), coarse)
        return taps, 1.0 - w0.ravel().take(holes)

    def push_holes(self, x, holes, w0, target, taps) -> None:
        """target (C, H, W) += (1 − w)·up(x) at the flat ``holes``, in place."""
        idx, keep = taps
        up = fill.up_at(x, idx)
        for k in range(target.shape[0]):
            plane = target[k].reshape(-1)
            plane[holes] = plane.take(holes) + keep * up[k]

    def push_into(self, levels, p0, w0, where, out, clip):
        """The whole push fused into ``out`` (not None) when this backend has such a thing, else
        None (then the push runs level by level)."""
        return None

    # -- colour (core.colour) ----------------------------------------------------------------
    def srgb8_rgba(self, rgb, table) -> np.ndarray:
        """(..., 3) linear -> (..., 4) uint8 sRGB codes through ``table``, alpha 255."""
        out = np.empty(np.shape(rgb)[:-1] + (4,), dtype=np.uint8)
        out[..., :3] = colour.linear_to_srgb8_fast(np.asarray(rgb)[..., :3])
        out[..., 3] = 255
        return out


class Compiled(Backend):
    """The compiled kernels: each step as the numpy reference computes it, bit for bit."""

    name = "kernels"

    def __init__(self, lib) -> None:
        self.lib = lib

    def rasterize(self, prep, items, resolution, supersample, filter, sampler):
        return raster.rasterize_compiled(self.lib, prep, items, resolution, supersample, filter)

    def composite(self, items, settings, sampler=None):
        return bake.composite_straight(self.lib, items, settings)

    def over_all(self, pairs) -> None:
        compiled.over(self.lib, pairs)  # layers and composites are float32 (its boundary checks)

    def gaussian(self, img, sigma, radius, mult=None, scale=None, rows=None, spans=None):
        return compiled.gaussian(self.lib, img, sigma, radius, mult, scale, rows=rows, spans=spans)

    def extend_disk(self, blurred, mask, out, clip):
        r = blurred.shape[1]
        if r <= 2:
            return super().extend_disk(blurred, mask, out, clip)
        return blur.extend_compiled(self.lib, blurred, blur.disk_extension(self.lib, r), out, clip)

    def clamp(self, q) -> None:
        compiled.clamp(self.lib, q)  # every level is made contiguous per plane (reduce2, copies)

    def down2(self, q):
        return compiled.reduce2(self.lib, q)

    def first_reduction(self, p0, w0):
        return compiled.reduce2(self.lib, p0, extra=w0)  # one array, the threads share the planes

    def pull_levels(self, q):
        levels = []
        while q.size >= compiled.REDUCE_SPLIT:
            self.clamp(q)
            levels.append(q)
            if q.shape[1] == 1 and q.shape[2] == 1:
                return levels
            q = self.down2(q)
        return levels + compiled.pull_levels(self.lib, q)  # the small ones in one call

    def pull_dirty(self, levels, p0, w0, rows, cols) -> None:
        if rows.stop <= rows.start or cols.stop <= cols.start or not levels:
            return
        rows, cols, _ = fill.pull_dirty_level(self, levels, 0, p0, w0, rows, cols, w0.shape)
        if len(levels) > 1 and rows.stop > rows.start and cols.stop > cols.start:
            compiled.pull_dirty(self.lib, levels, rows, cols)  # the coarser ones in one call

    def push_levels(self, levels):
        return compiled.push_levels(self.lib, levels)

    def push_level(self, x, p, w, shape):
        return compiled.up2_blend(self.lib, x, p, w, tuple(shape))

    def hole_taps(self, cache, holes, fine, coarse, w0):
        return None  # the kernel finds the taps and the weights itself

    def push_holes(self, x, holes, w0, target, taps) -> None:
        compiled.push_holes(self.lib, x, holes, w0, target)

    def push_into(self, levels, p0, w0, where, out, clip):
        return fill.push_compiled(self.lib, levels, p0, w0, where, out, clip)

    def srgb8_rgba(self, rgb, table):
        return compiled.srgb8_rgba(self.lib, rgb, table)


#: The numpy reference, one for all.
NUMPY = Backend()


@lru_cache(maxsize=4)
def _compiled(lib) -> Compiled:
    return Compiled(lib)


def cpu() -> Backend:
    """The CPU backend to use now: the compiled kernels when they are loaded (and the mode is
    not 'numpy', ``kernels.using``), else the numpy reference. The only numpy-or-compiled
    decision of the bake; asked once per bake (the editor's kernels may arrive while it runs)."""
    lib = kernels.get()
    return NUMPY if lib is None else _compiled(lib)


def resolve(backend: Backend | None, sampler=None) -> Backend:
    """``backend``, or the CPU one chosen now (:func:`cpu`) for None; the numpy reference when a
    ``sampler`` is given (a Python callable per sample: only the numpy raster calls it)."""
    return NUMPY if sampler is not None else backend or cpu()
