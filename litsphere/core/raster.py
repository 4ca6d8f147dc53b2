"""Rasterizing spherical triangles into layers: per triangle, the texels inside its projected
bounds, the inside test, the piece, the gnomonic map to the planar point, the source sample.

The per-triangle set-up (normalized vertices, bounds, planes, piece homographies) is computed for
all triangles at once (``prepare``); ``rasterize`` then does the per-texel work of one triangle.
Arrays per texel are channel-first and broadcast along rows and columns where they can be.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from litsphere.core import compiled, kernels, parallel
from litsphere.core.capture import PIECE_INDEX, PlanarTriangle, cross, piece_homographies
from litsphere.core.images import SourceImage
from litsphere.core.sampling import sample_planes
from litsphere.core.spheremap import texel_axes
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


@dataclass
class Prepared:
    """Set-up of n triangles. s : (n, 3, 3) unit vertices; bounds : (n, 4) xmin, xmax, ymin, ymax;
    tests : (n, 3, 4) columns = unit edge-plane normals e0..e2 and S0 + S1 + S2; corners : (n, 3, 3)
    columns g0..g2 (corner piece k when n·gk > 0); hom : (n, 4, 3, 3) piece homographies;
    size : (n,) longest chord."""

    s: np.ndarray
    bounds: np.ndarray
    tests: np.ndarray
    corners: np.ndarray
    hom: np.ndarray
    size: np.ndarray


def _normalize(v: np.ndarray) -> np.ndarray:
    length = np.sqrt(np.einsum("...i,...i->...", v, v))[..., None]
    return v / np.where(length > 0.0, length, 1.0)


def prepare_normals(normals: np.ndarray) -> np.ndarray:
    """Normalize (..., 3, 3) normals and clamp slightly back-facing z (within TOL) to 0."""
    s = _normalize(np.asarray(normals, dtype=np.float64))
    if np.any(s[..., 2] < 0.0):
        s[..., 2] = np.maximum(s[..., 2], 0.0)
        s = _normalize(s)
    return s


def arc_bounds(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """[xmin, xmax, ymin, ymax] of the great-circle arcs a -> b, bulges included.

    a, b : (m, 3) unit -> (m, 4). The coordinate c along the arc a·cos t + u·sin t is
    A·cos(t − φ): its extremes at t = φ and φ ± π count when they fall inside (0, θ).
    """
    cosang = np.einsum("mi,mi->m", a, b)
    u = b - cosang[:, None] * a
    nu = np.sqrt(np.einsum("mi,mi->m", u, u))
    ok = nu > 1e-12
    u = u / np.where(ok, nu, 1.0)[:, None]
    theta = np.arctan2(nu, cosang)
    out = np.empty((len(a), 4))
    for c in (0, 1):
        lo = np.minimum(a[:, c], b[:, c])
        hi = np.maximum(a[:, c], b[:, c])
        phi = np.arctan2(u[:, c], a[:, c])
        for t in (phi, phi + np.pi, phi - np.pi):
            inner = ok & (t > 0.0) & (t < theta)
            v = a[:, c] * np.cos(t) + u[:, c] * np.sin(t)
            lo = np.where(inner, np.minimum(lo, v), lo)
            hi = np.where(inner, np.maximum(hi, v), hi)
        out[:, 2 * c] = lo
        out[:, 2 * c + 1] = hi
    return out


def projected_bounds(normals: np.ndarray) -> np.ndarray:
    """Bounds [xmin, xmax, ymin, ymax] of a spherical triangle's projection onto the disk.

    normals : (3, 3) unit -> (4,). Not just the vertices' box: an arc can bulge outwards.
    """
    s = np.asarray(normals, dtype=np.float64).reshape(3, 3)
    e = arc_bounds(s, s[[1, 2, 0]])
    return np.array([e[:, 0].min(), e[:, 1].max(), e[:, 2].min(), e[:, 3].max()])


def prepare(normals: np.ndarray, points: np.ndarray, midpoints: np.ndarray) -> Prepared:
    """Set up n triangles at once. normals : (n, 3, 3) (any length), points : (n, 3, 2),
    midpoints : (n, 3); the triangles must have passed ``capture.spherical_problem``."""
    s = prepare_normals(np.asarray(normals, dtype=np.float64).reshape(-1, 3, 3))
    n = len(s)
    nxt, prv = s[:, [1, 2, 0]], s[:, [2, 0, 1]]
    b = arc_bounds(s.reshape(-1, 3), nxt.reshape(-1, 3)).reshape(n, 3, 4)
    bounds = np.stack(
        [b[..., 0].min(1), b[..., 1].max(1), b[..., 2].min(1), b[..., 3].max(1)], axis=1
    )
    det = np.einsum("ni,ni->n", s[:, 0], cross(s[:, 1] - s[:, 0], s[:, 2] - s[:, 0]))
    e = cross(nxt, prv) * np.where(det >= 0.0, 1.0, -1.0)[:, None, None]  # e_k = S(k+1) x S(k+2)
    tests = np.concatenate([_normalize(e), s.sum(axis=1)[:, None, :]], axis=1).transpose(0, 2, 1)
    q = _normalize(s + nxt)  # Q01, Q12, Q20
    g = cross(q, q[:, [2, 0, 1]])  # g0 = Q01 x Q20, g1 = Q12 x Q01, g2 = Q20 x Q12
    g *= np.where(np.einsum("nki,nki->nk", g, s) < 0.0, -1.0, 1.0)[..., None]
    sph = np.concatenate([s, q], axis=1)[:, PIECE_INDEX]  # (n, 4, 3, 3)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3, 2)
    t = np.asarray(midpoints, dtype=np.float64).reshape(-1, 3, 1)
    m = p + t * (p[:, [1, 2, 0]] - p)  # M01, M12, M20
    pla = np.concatenate([p, m], axis=1)[:, PIECE_INDEX]  # (n, 4, 3, 2)
    hom = piece_homographies(sph, pla)
    size = np.sqrt(np.einsum("nki,nki->nk", s - nxt, s - nxt)).max(axis=1)
    return Prepared(s, bounds, tests, g.transpose(0, 2, 1), hom, size)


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


def rasterize(
    prep: Prepared,
    index: int,
    planar_image: SourceImage,
    resolution: int,
    supersample: int = 1,
    filter: str = "bilinear",
) -> Layer | None:
    """The layer of triangle ``index`` of ``prep``; None when it covers no texel.

    With supersample k > 1 the layer lies on the k-times finer sub-sample grid (rows and columns
    in sub-samples): ``bake.composite(..., supersample=k)`` composites per sub-sample, then
    averages each texel.
    """
    return rasterize_many(prep, [(index, planar_image)], resolution, supersample, filter)[0]


def _box(prep: Prepared, index: int, r: int) -> tuple[int, int, int, int]:
    """Texel rows j0:j1 and columns i0:i1 that may hold triangle ``index`` (one texel of margin)."""
    xmin, xmax, ymin, ymax = prep.bounds[index].tolist()
    i0 = max(math.floor((xmin + 1.0) * 0.5 * r) - 1, 0)
    i1 = min(math.floor((xmax + 1.0) * 0.5 * r) + 2, r)
    j0 = max(math.floor((1.0 - ymax) * 0.5 * r) - 1, 0)
    j1 = min(math.floor((1.0 - ymin) * 0.5 * r) + 2, r)
    return j0, j1, i0, i1


def rasterize_many(
    prep: Prepared,
    items: Sequence[tuple[int, SourceImage]],
    resolution: int,
    supersample: int = 1,
    filter: str = "bilinear",
) -> list[Layer | None]:
    """Layers of several triangles of ``prep`` at once: items are (index, image) pairs.

    The inside tests run per triangle over its bounding box; everything after (piece, planar
    point, sample, scatter) runs once over the covered samples of all of them. Returns one
    Layer (or None when it covers nothing) per item, in order.
    """
    r, k = int(resolution), int(supersample)
    ax, _, _, _ = _axes(r, k)
    boxes: list[tuple[int, int, int, int] | None] = []
    work = []  # (slot, index, j0, i0, rows start, rows stop, columns) in sub-samples
    for slot, (index, _) in enumerate(items):
        j0, j1, i0, i1 = _box(prep, index, r)
        if i1 <= i0 or j1 <= j0:
            boxes.append(None)
            continue
        h, w = (j1 - j0) * k, (i1 - i0) * k
        boxes.append((j0 * k, i0 * k, h, w))
        work.append((slot, index, j0 * k, i0 * k, 0, h, w))
    lib = kernels.get()
    if lib is not None:
        return _rasterize_compiled(lib, prep, items, boxes, work, r, k, filter)
    # The inside tests: big boxes are cut into row bands; the pieces are shared out in order.
    n_par = parallel.parts(len(work) * 2, sum(t[5] * t[6] for t in work), PARALLEL_INSIDE)
    if n_par > 1:
        split = [
            n_par if parallel.always() else max(1, min(n_par, t[5] * t[6] // PARALLEL_INSIDE))
            for t in work
        ]
        work = [
            (*t[:4], t[4] + lo, t[4] + hi, t[6])
            for t, n_bands in zip(work, split, strict=True)
            for lo, hi in parallel.bands(t[5], n_bands)
        ]
    tests32 = prep.tests.astype(np.float32)
    found = [
        p
        for group in parallel.run_all(
            [
                lambda g=g: [_inside(prep, tests32, t, r, k) for t in g]
                for g in parallel.groups(work, [t[6] * (t[5] - t[4]) for t in work], n_par)
            ]
        )
        for p in group
    ]
    parts_idx = [f for f in found if len(f[0])]
    parts_tri = [
        np.full(len(f[0]), t[0], dtype=np.intp)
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
    sizes = np.array([0 if b is None else b[2] * b[3] for b in boxes], dtype=np.intp)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    box_arr = np.array([(0, 0, 0, 1) if b is None else b for b in boxes], dtype=np.intp)
    buffer = np.zeros((4, int(sizes.sum())), dtype=np.float32)

    def run_chunks(spans: list[tuple[int, int]]) -> np.ndarray:
        covered = np.zeros(len(items), dtype=bool)
        for lo, hi in spans:
            gj, gi = grow[lo:hi], gcol[lo:hi]
            sl = slot[lo:hi]
            rgba, keep = _map_and_sample(
                prep, index_of.take(sl), sl, ax[gi], ay_all[gj], images, image_number, filter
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
    boxes: list, starts: np.ndarray, buffer: np.ndarray, covered: np.ndarray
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


def _rasterize_compiled(
    lib, prep: Prepared, items: Sequence, boxes: list, work: list, r: int, k: int, filter: str
) -> list[Layer | None]:
    """rasterize_many on the compiled kernel (``kernel.c: ls_raster``): the same layers, bit for
    bit. work: (slot, index, j0, i0, 0, h, w) per item with a box, in sub-samples."""
    images = {id(img): img for _, img in items}
    number = {key: n for n, key in enumerate(images)}
    sizes = np.array([0 if b is None else b[2] * b[3] for b in boxes], dtype=np.intp)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.intp)
    if not work:
        return [None] * len(items)
    buffer = np.empty((4, int(sizes.sum())), dtype=np.float32)  # the kernel writes every texel
    rows = [
        (t[0], t[1], number[id(items[t[0]][1])], t[2], t[3], t[4], t[5], t[6], int(starts[t[0]]))
        for t in work
    ]
    n_par = parallel.parts(len(rows) * 2, sum(t[5] * t[6] for t in work), compiled.PARALLEL_WORK)
    table = np.array(compiled.band_rows(rows, n_par), dtype=np.int64).reshape(-1, 9)
    x, y, _, _ = _axes(r, k)
    axes = (x, y, *_axes32(r, k))
    small = prep.size < SMALL_TRIANGLE
    tol = (-TOL.inside_slack, float(np.float32(-TOL.inside_slack_f32)))
    hit = compiled.raster(lib, table, prep, small, axes, list(images.values()), filter, tol, buffer)
    covered = np.zeros(len(items), dtype=bool)
    covered[table[hit, 0]] = True
    return _cut_layers(boxes, starts, buffer, covered)


def _inside(
    prep: Prepared, tests32: np.ndarray, task: tuple, r: int, k: int
) -> tuple[np.ndarray, np.ndarray]:
    """Sub-sample rows and columns (m,) intp on the (R k)² grid of the samples inside a
    triangle, for rows ``lo:hi`` of its box (in sub-samples), in row-major order. task: (slot, index, j0, i0, lo,
    hi, w) with j0, i0 the box's first sub-sample row and column."""
    ax, ay, anz, ainside = _axes(r, k)
    ax32, ay32 = _axes32(r, k)
    _, index, j0, i0, lo, hi, w = task
    rows, cols = slice(j0 + lo, j0 + hi), slice(i0, i0 + w)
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


def _map_and_sample(
    prep: Prepared,
    tri: np.ndarray,
    slot: np.ndarray,
    px: np.ndarray,
    py: np.ndarray,
    images: dict,
    image_number: list[int],
    filter: str,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Premultiplied rgba (4, m) of samples at disk coordinates (px, py) inside triangles ``tri``
    (indices into prep; ``slot`` their item numbers); also the mask of the samples kept (None:
    all), when some turned out to lie in a triangle's antipode."""
    pz = np.sqrt(np.maximum(1.0 - ((py * py) + (px * px)), 0.0))  # as _z_plane, bit for bit
    keep = None
    # The edge planes also hold the antipodal triangle, which lies in z <= 0: only samples at the
    # very rim (z within the slack) can be in it; test those against S0 + S1 + S2.
    low = np.flatnonzero(pz < 1e-3)
    if len(low):
        t4 = prep.tests[:, :, 3].take(tri[low], axis=0)  # (m, 3)
        back = np.einsum("mi,mi->m", t4, np.stack([px[low], py[low], pz[low]], axis=1)) <= 0.0
        if back.any():
            keep = np.ones(len(tri), dtype=bool)
            keep[low[back]] = False
            tri, slot, px, py, pz = tri[keep], slot[keep], px[keep], py[keep], pz[keep]
    corner = prep.corners  # (n, 3, 3): column c is g_c
    piece = np.full(len(tri), 3, dtype=np.intp)
    for c in (2, 1, 0):
        g = corner[:, :, c]
        piece[g[:, 0].take(tri) * px + g[:, 1].take(tri) * py + g[:, 2].take(tri) * pz > 0.0] = c
    hom = prep.hom.reshape(-1, 3, 3)  # (n·4, 3, 3)
    hp = tri * 4 + piece
    hx, hy, hw = (
        hom[:, 0, j].take(hp) * px + hom[:, 1, j].take(hp) * py + hom[:, 2, j].take(hp) * pz
        for j in range(3)
    )
    good = hw > 0.0
    if not good.all():
        hw = np.where(good, hw, 1.0)
        hx = np.where(good, hx, np.nan)
    sx, sy = hx / hw, hy / hw
    if len(images) == 1:
        return sample_planes(next(iter(images.values())), sx, sy, filter), keep
    rgba = np.empty((4, len(tri)), dtype=np.float32)
    which = np.array(image_number, dtype=np.intp).take(slot)
    for number, img in enumerate(images.values()):
        sel = np.flatnonzero(which == number)
        rgba[:, sel] = sample_planes(img, sx[sel], sy[sel], filter)
    return rgba, keep


def bake_layer(
    normals: np.ndarray,
    planar: PlanarTriangle,
    image: SourceImage,
    resolution: int,
    supersample: int = 1,
    filter: str = "bilinear",
) -> Layer | None:
    """Bake one spherical triangle (normals (3, 3), checked by ``capture.spherical_problem``)."""
    prep = prepare(normals[None], planar.points[None], planar.midpoints[None])
    return rasterize(prep, 0, image, resolution, supersample, filter)
