"""Rasterizing spherical triangles into layers: per triangle, the texels inside its projected
bounds, the inside test, the piece, the gnomonic map to the planar point, the source sample.

The per-triangle set-up (normalized vertices, bounds, planes, piece homographies) is computed for
all triangles at once (``raster_setup.prepare``); ``rasterize_many`` then does the per-texel work
of several triangles, on the compiled kernel (``kernel.c: ls_raster``) or in numpy, bit for bit
the same. Arrays per texel are channel-first and broadcast along rows and columns where they can.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from litsphere.core.baking import parallel
from litsphere.core.baking.current_backend import current
from litsphere.core.baking.raster_sample import Sampler, map_and_sample
from litsphere.core.baking.raster_setup import Prepared
from litsphere.core.files.images import SourceImage
from litsphere.core.geometry.spheremap import texel_axes
from litsphere.core.native import compiled
from litsphere.tolerances import TOL


@dataclass
class Layer:
    """One spherical triangle's contribution: premultiplied rgba over rows j0:j1, columns i0:i1
    of the texel grid, or of the sub-sample grid for a supersampled bake.

    rgba : (h, w, 4) float32 (may be a transposed view of a channel-first array).
    """

    j0: int
    i0: int
    rgba: np.ndarray

    @property
    def slices(self) -> tuple[slice, slice]:
        return slice(self.j0, self.j0 + self.rgba.shape[0]), slice(
            self.i0, self.i0 + self.rgba.shape[1]
        )


#: Sub-sample grids up to this many samples on a side keep their z plane cached (16 MiB at 2048).
CACHED_GRID = 2048
#: Triangles whose longest chord is below this (radians, about) run the inside test in float64
#: with TOL.inside_slack; larger ones in float32 with TOL.inside_slack_f32, which is then far
#: below a sub-sample (R·k <= 4096: 5e-4 rad) and a 1e-4 part of the triangle.
SMALL_TRIANGLE = 0.02


@lru_cache(maxsize=4)
def _axes(r: int, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Sub-sample coordinates for the whole map: x (R k,), y (R k,) float64 and, for grids up to
    CACHED_GRID, nz (R k, R k) float32 and inside (R k, R k); larger grids compute them per
    triangle."""
    x, y = texel_axes(r, k)
    nz = inside = None
    if r * k <= CACHED_GRID:
        nz, inside = _z_plane(x, y)
        nz = nz.astype(np.float32)
        nz.setflags(write=False)
        inside.setflags(write=False)
    x.setflags(write=False)
    y.setflags(write=False)
    return x, y, nz, inside


@lru_cache(maxsize=4)
def _axes32(r: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """float32 copies of the x and y of :func:`_axes`, for the inside tests."""
    x, y, _, _ = _axes(r, k)
    return x.astype(np.float32), y.astype(np.float32)


def _z_plane(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """nz = sqrt(1 − x² − y²) (0 outside the disk) and the disk mask, both (len(y), len(x))."""
    r2 = (y * y)[:, None] + (x * x)[None, :]
    return np.sqrt(np.maximum(1.0 - r2, 0.0)), r2 <= 1.0


class Box(NamedTuple):
    """A layer's bounding box on the (R k)² sub-sample grid: first row and column, rows, columns."""

    row0: int
    col0: int
    height: int
    width: int


class BoxRows(NamedTuple):
    """Rows ``lo:hi`` of the bounding box of item ``slot`` (triangle ``index`` of the Prepared),
    whose first sub-sample row and column are ``row0``, ``col0``: a share of the inside tests.
    Rows are relative to the box, all in sub-samples."""

    slot: int
    index: int
    row0: int
    col0: int
    lo: int
    hi: int
    width: int

    @property
    def samples(self) -> int:
        """Sub-samples this share tests."""
        return (self.hi - self.lo) * self.width


class KernelRow(NamedTuple):
    """One row of ``kernel.c``'s ls_raster work table (int64, these fields in this order):
    a BoxRows with the item's image number and the start of its box in the layer buffer."""

    slot: int
    index: int
    image: int
    row0: int
    col0: int
    lo: int
    hi: int
    width: int
    start: int


def _box_array(prep: Prepared, indices: np.ndarray, r: int) -> np.ndarray:
    """Texel rows j0:j1 and columns i0:i1 that may hold each triangle of ``indices`` (one texel
    of margin around its projected bounds): (n, 4) int64 rows j0, j1, i0, i1."""
    xmin, xmax, ymin, ymax = prep.bounds[indices].T
    i0 = np.maximum(np.floor((xmin + 1.0) * 0.5 * r) - 1, 0)
    i1 = np.minimum(np.floor((xmax + 1.0) * 0.5 * r) + 2, r)
    j0 = np.maximum(np.floor((1.0 - ymax) * 0.5 * r) - 1, 0)
    j1 = np.minimum(np.floor((1.0 - ymin) * 0.5 * r) + 2, r)
    return np.stack([j0, j1, i0, i1], axis=1).astype(np.int64)


def _boxes(
    prep: Prepared, items: Sequence[tuple[int, SourceImage]], r: int, k: int
) -> tuple[list[Box | None], list[BoxRows]]:
    """Each item's box on the sub-sample grid (None: empty), and all rows of each box there is."""
    boxes: list[Box | None] = []
    work: list[BoxRows] = []
    found = _box_array(prep, np.array([index for index, _ in items], dtype=np.intp), r)
    for slot, ((index, _), (j0, j1, i0, i1)) in enumerate(zip(items, found.tolist(), strict=True)):
        if i1 <= i0 or j1 <= j0:
            boxes.append(None)
            continue
        h, w = (j1 - j0) * k, (i1 - i0) * k
        boxes.append(Box(j0 * k, i0 * k, h, w))
        work.append(BoxRows(slot, index, j0 * k, i0 * k, 0, h, w))
    return boxes, work


def composite_compiled(
    lib,
    prep: Prepared,
    items: Sequence[tuple[int, SourceImage]],
    resolution: int,
    supersample: int = 1,
    filter: str = "bilinear",
) -> np.ndarray:
    """The 'over' composite, in item order, of the layers ``rasterize_many`` makes, written by
    the kernel straight into the grid (no layer is kept): (4, R k, R k) float32 premultiplied,
    bit for bit ``bake.composite_grid(rasterize_many(...))``. A one-shot bake's path."""
    r, k = int(resolution), int(supersample)
    grid = np.zeros((4, r * k, r * k), dtype=np.float32)
    _, work = _boxes(prep, items, r, k)
    if work:
        table = _kernel_table(items, work, np.zeros(len(items), dtype=np.int64))
        compiled.raster_over(lib, table, _kernel_inputs(prep, items, r, k, filter), grid)
    return grid


def _kernel_inputs(prep: Prepared, items: Sequence, r: int, k: int, filter: str):
    """What every ls_raster call of this bake reads besides its work table."""
    x, y, _, _ = _axes(r, k)
    return compiled.RasterInputs(prep, prep.size < SMALL_TRIANGLE, (x, y, *_axes32(r, k)),
                                 _images(items), filter, _inside_tolerances())


def _images(items: Sequence[tuple[int, SourceImage]]) -> list[SourceImage]:
    """The distinct sources of the items, in order of first use (the kernel's image numbers)."""
    return list({id(img): img for _, img in items}.values())


def _kernel_table(items: Sequence, work: list[BoxRows], starts: np.ndarray) -> np.ndarray:
    """The ls_raster work table: (len(work), 9) int64 KernelRow rows; ``starts``: where each
    item's box begins in the layer buffer (by item)."""
    number = {id(img): n for n, img in enumerate(_images(items))}
    image = np.array([number[id(img)] for _, img in items], dtype=np.int64)
    rows = np.array(work, dtype=np.int64).reshape(-1, len(BoxRows._fields))  # slot, index, ...
    slot = rows[:, 0]
    return np.column_stack([rows[:, :2], image[slot], rows[:, 2:], starts[slot]])


def _inside_tolerances() -> tuple[float, float]:
    """The inside test's slack in float64 and float32 (negative: edges count as inside)."""
    return -TOL.inside_slack, float(np.float32(-TOL.inside_slack_f32))


def rasterize_many(
    prep: Prepared,
    items: Sequence[tuple[int, SourceImage]],
    resolution: int,
    supersample: int = 1,
    filter: str = "bilinear",
    sampler: Sampler | None = None,
    backend=None,
) -> list[Layer | None]:
    """Layers of several triangles of ``prep`` at once: items are (index, image) pairs.

    The inside tests run per triangle over its bounding box; everything after (piece, planar
    point, sample, scatter) runs once over the covered samples of all of them. Returns one
    Layer (or None when it covers nothing) per item, in order. With supersample k > 1 the layers
    lie on the k-times finer sub-sample grid (``bake.composite`` averages them per texel).

    sampler : None samples the source with ``filter``; else it is called instead (numpy path
        only), e.g. the bench's footprint filter (``bench.footprint``).
    backend : the ``core.backend`` that computes it (None: the CPU one chosen now).
    """
    return current(backend, sampler).rasterize(prep, items, resolution, supersample, filter,
                                               sampler)


def rasterize_numpy(
    prep: Prepared,
    items: Sequence[tuple[int, SourceImage]],
    resolution: int,
    supersample: int = 1,
    filter: str = "bilinear",
    sampler: Sampler | None = None,
) -> list[Layer | None]:
    """The numpy reference of :func:`rasterize_many`."""
    r, k = int(resolution), int(supersample)
    ax, _, _, _ = _axes(r, k)
    boxes, work = _boxes(prep, items, r, k)
    # The inside tests: big boxes are cut into row bands; the pieces are shared out in order.
    n_par = parallel.parts(len(work) * 2, sum(t.samples for t in work), PARALLEL_INSIDE)
    if n_par > 1:
        split = [
            n_par if parallel.always() else max(1, min(n_par, t.samples // PARALLEL_INSIDE))
            for t in work
        ]
        work = [
            t._replace(lo=t.lo + lo, hi=t.lo + hi)
            for t, n_bands in zip(work, split, strict=True)
            for lo, hi in parallel.bands(t.hi - t.lo, n_bands)
        ]
    tests32 = prep.tests.astype(np.float32)
    found = [
        p
        for group in parallel.run_all(
            [
                lambda g=g: [_inside(prep, tests32, t, r, k) for t in g]
                for g in parallel.groups(work, [t.samples for t in work], n_par)
            ]
        )
        for p in group
    ]
    parts_idx = [f for f in found if len(f[0])]
    parts_tri = [
        np.full(len(f[0]), t.slot, dtype=np.intp)
        for t, f in zip(work, found, strict=True)
        if len(f[0])
    ]
    if not parts_idx:
        return [None] * len(items)
    # Sub-sample rows and columns on the (R k)² grid of the covered samples, triangle by triangle.
    grow = np.concatenate([f[0] for f in parts_idx])
    gcol = np.concatenate([f[1] for f in parts_idx])
    slot = np.concatenate(parts_tri)
    index_of = np.array([index for index, _ in items], dtype=np.intp)
    images = {id(img): img for _, img in items}
    image_number = [list(images).index(id(img)) for _, img in items]
    # One buffer holds every layer's bounding box; it is cut into layers at the end.
    sizes = np.array([0 if b is None else b.height * b.width for b in boxes], dtype=np.intp)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    box_arr = np.array([(0, 0, 0, 1) if b is None else b for b in boxes], dtype=np.intp)
    buffer = np.zeros((4, int(sizes.sum())), dtype=np.float32)

    def run_chunks(spans: list[tuple[int, int]]) -> np.ndarray:
        covered = np.zeros(len(items), dtype=bool)
        for lo, hi in spans:
            gj, gi = grow[lo:hi], gcol[lo:hi]
            sl = slot[lo:hi]
            rgba, keep = map_and_sample(
                prep, index_of.take(sl), sl, ax[gi], ay_all[gj], images, image_number, filter,
                sampler, 2.0 / (r * k),
            )
            if keep is not None:
                gj, gi, sl = gj[keep], gi[keep], sl[keep]
            local = (gj - box_arr[sl, 0]) * box_arr[sl, 3] + (gi - box_arr[sl, 1])
            pos = starts[sl] + local  # the samples of one chunk: texels no other chunk writes
            for c in range(4):  # plane by plane: 4x faster than one 2-D fancy assignment
                buffer[c][pos] = rgba[c]
            covered[sl] = True
        return covered

    ay_all = _axes(r, k)[1]
    n = len(grow)
    n_par = parallel.parts(n, n, PARALLEL_SAMPLES)
    # Chunks keep numpy's temporaries in cache; with threads, at least two per thread.
    step = CHUNK if n_par == 1 else max(min(CHUNK, -(-n // (2 * n_par))), 1)
    spans = [(lo, min(lo + step, n)) for lo in range(0, n, step)]
    covered = np.zeros(len(items), dtype=bool)
    for part in parallel.run_all(
        [
            lambda g=g: run_chunks(g)
            for g in parallel.groups(spans, [b - a for a, b in spans], n_par)
        ]
    ):
        covered |= part
    return _cut_layers(boxes, starts, buffer, covered)


def _cut_layers(
    boxes: list[Box | None], starts: np.ndarray, buffer: np.ndarray, covered: np.ndarray
) -> list[Layer | None]:
    """The layers: views of the (4, total) buffer, one box per item (None: nothing covered)."""
    out: list[Layer | None] = [None] * len(boxes)
    for s_, b in enumerate(boxes):
        if b is None or not covered[s_]:
            continue
        j0, i0, h, w = b
        acc = buffer[:, starts[s_] : starts[s_] + h * w].reshape(4, h, w)
        out[s_] = Layer(j0, i0, acc.transpose(1, 2, 0))
    return out


def rasterize_compiled(
    lib,
    prep: Prepared,
    items: Sequence,
    resolution: int,
    supersample: int,
    filter: str,
) -> list[Layer | None]:
    """rasterize_many on the compiled kernel (``kernel.c: ls_raster``): the same layers, bit for
    bit."""
    r, k = int(resolution), int(supersample)
    boxes, work = _boxes(prep, items, r, k)
    sizes = np.array([0 if b is None else b.height * b.width for b in boxes], dtype=np.intp)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.intp)
    if not work:
        return [None] * len(items)
    buffer = np.empty((4, int(sizes.sum())), dtype=np.float32)  # the kernel writes every texel
    n_par = parallel.parts(len(work) * 2, sum(t.samples for t in work), compiled.PARALLEL_WORK)
    rows = [KernelRow(*t) for t in _kernel_table(items, work, starts).tolist()]
    table = np.array(compiled.band_rows(rows, n_par), dtype=np.int64).reshape(-1, len(KernelRow._fields))
    hit = compiled.raster(lib, table, _kernel_inputs(prep, items, r, k, filter), buffer)
    covered = np.zeros(len(items), dtype=bool)
    covered[table[hit, KernelRow._fields.index("slot")]] = True
    return _cut_layers(boxes, starts, buffer, covered)


def _inside(
    prep: Prepared, tests32: np.ndarray, task: BoxRows, r: int, k: int
) -> tuple[np.ndarray, np.ndarray]:
    """Sub-sample rows and columns (m,) intp on the (R k)² grid of the samples inside triangle
    ``task.index``, for rows ``task.lo:task.hi`` of its box, in row-major order."""
    ax, ay, anz, ainside = _axes(r, k)
    ax32, ay32 = _axes32(r, k)
    index, i0 = task.index, task.col0
    rows, cols = slice(task.row0 + task.lo, task.row0 + task.hi), slice(i0, i0 + task.width)
    if prep.size[index] < SMALL_TRIANGLE:
        # Small: float64 with the tight slack, so a tiny triangle is not grown by the slack.
        x, y = ax[cols], ay[rows]
        nz, inside = _z_plane(x, y)
        tests, tol = prep.tests[index], -TOL.inside_slack
    else:
        x, y = ax32[cols], ay32[rows]
        if anz is None:
            nz, inside = _z_plane(ax[cols], ay[rows])
            nz = nz.astype(np.float32)
        else:
            nz = anz[rows, cols]
            inside = ainside[rows, cols].copy()
        tests, tol = tests32[index], np.float32(-TOL.inside_slack_f32)
    for c in range(3):  # edge planes, over the bounding box
        d = (tests[0, c] * x)[None, :] + (tests[1, c] * y)[:, None]
        d += tests[2, c] * nz
        inside &= d >= tol
    jj, ii = np.nonzero(inside)  # row-major, as flatnonzero
    jj += rows.start
    ii += i0
    return jj, ii


#: Box samples (all triangles) from which the inside tests run on threads, and the least a
#: row band of one box gets; samples mapped and sampled from which that runs on threads.
PARALLEL_INSIDE = 150_000
PARALLEL_SAMPLES = 64_000
#: Samples mapped and sampled per step of rasterize_many (so that its temporaries stay in cache).
CHUNK = 1 << 15
