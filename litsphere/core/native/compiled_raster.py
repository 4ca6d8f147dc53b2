"""The raster kernel's wrappers (``ls_raster``, re-exported by core/native/compiled.py): the layers of
rasterize_many and their composite, with every work row checked against what it indexes
(core/native/boundary.py) before the kernel runs."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from litsphere.core.baking import parallel
from litsphere.core.native import boundary
from litsphere.core.native.boundary import ptr

#: Work (texels, any step) from which a kernel call is cut into parts for the threads.
PARALLEL_WORK = 60_000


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
    """One bake's ls_raster arguments, made contiguous and checked once; ``run`` calls the kernel
    on a part of the work table."""

    def __init__(self, lib, inputs: RasterInputs) -> None:
        prep, images = inputs.prep, inputs.images
        self.lib = lib
        self.planes = [np.ascontiguousarray(img.premultiplied_planes(), dtype=np.float32)
                       for img in images]  # kept alive while the kernel reads them
        sizes = [img.size for img in images]
        for k, (p, (w, h)) in enumerate(zip(self.planes, sizes, strict=True)):
            if p.shape != (4, w * h):
                boundary.fail("ls_raster", f"image {k}: planes {p.shape} do not match its size "
                              f"{w}x{h} (was it changed after its planes were made?)")
        axes = [np.ascontiguousarray(a, dtype=t) for a, t in
                zip(inputs.axes, (np.float64, np.float64, np.float32, np.float32), strict=True)]
        self.arrays = [
            np.ascontiguousarray(prep.tests, dtype=np.float64),
            np.ascontiguousarray(prep.tests, dtype=np.float32),
            np.ascontiguousarray(prep.corners, dtype=np.float64),
            np.ascontiguousarray(prep.hom, dtype=np.float64),
            np.ascontiguousarray(inputs.small, dtype=np.uint8),
            *axes,
            np.array([p.ctypes.data for p in self.planes], dtype=np.int64),
            np.array([w for w, _ in sizes], dtype=np.int64),
            np.array([h for _, h in sizes], dtype=np.int64),
            np.array([bool(img.opaque) for img in images], dtype=np.int64),
        ]
        self.filter = 1 if inputs.filter == "nearest" else 0
        self.tolerances = (float(inputs.tolerances[0]), float(inputs.tolerances[1]))

    def run(self, part: np.ndarray, out: np.ndarray, total: int, grid_n: int) -> np.ndarray:
        """ls_raster over the (m, 9) int64 rows ``part`` into ``out``; covered (m,) uint8."""
        part = np.ascontiguousarray(part, dtype=np.int64)
        boundary.raster_work(part, self.arrays, len(self.planes), out, total, grid_n)
        covered = np.zeros(len(part), dtype=np.uint8)
        if not len(part):
            return covered
        scratch = np.empty(7 * int(part[:, 7].max()) + 1, dtype=np.float64)
        lib = self.lib
        lib.c.ls_raster(len(part), ptr(lib, part), *(ptr(lib, a) for a in self.arrays),
                        self.filter, self.tolerances[0], self.tolerances[1], ptr(lib, out),
                        total, grid_n, ptr(lib, covered), ptr(lib, scratch))
        return covered


def _output(name: str, a: np.ndarray) -> np.ndarray:
    boundary.array(name, "the output", a, np.float32, write=True)
    return boundary.contiguous(name, "the output", a, write=True)


def raster_over(lib, work: np.ndarray, inputs: RasterInputs, grid: np.ndarray) -> np.ndarray:
    """``ls_raster`` in composite mode: every covered sample of the ``work`` rows (as for
    :func:`raster`, field 8 unused) goes 'over' ``grid`` (4, n, n) float32, in row order -- the
    composite of the layers (bake.composite_grid), bit for bit, with no layer buffer. With
    threads the grid is cut into row bands of about equal work, each band running every row in
    order. Returns covered (len(work),) bool."""
    _output("raster_over", grid)
    if grid.ndim != 3 or grid.shape[0] != 4 or grid.shape[1] != grid.shape[2]:
        boundary.fail("raster_over", f"a (4, n, n) grid expected, got {grid.shape}")
    work = np.asarray(work, dtype=np.int64)
    n = grid.shape[1]
    call = _RasterCall(lib, inputs)
    boundary.raster_work(np.ascontiguousarray(work), call.arrays, len(call.planes), grid, n * n, n)
    if not len(work):
        return np.zeros(0, dtype=bool)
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


def raster(lib, work: np.ndarray, inputs: RasterInputs, buffer: np.ndarray) -> np.ndarray:
    """``ls_raster`` over ``work`` (n, 9) int64 rows (see kernel.c), writing ``buffer`` (4, total)
    float32 (the layers); returns covered (n,) bool per row."""
    _output("raster", buffer)
    if buffer.ndim != 2 or buffer.shape[0] != 4:
        boundary.fail("raster", f"a (4, total) buffer expected, got {buffer.shape}")
    work = np.ascontiguousarray(work, dtype=np.int64)
    call = _RasterCall(lib, inputs)
    boundary.raster_work(work, call.arrays, len(call.planes), buffer, buffer.shape[1], 0)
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
