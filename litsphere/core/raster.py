"""Rasterizing spherical triangles into layers: per triangle, the texels inside its projected
bounds, the inside test, the piece, the gnomonic map to the planar point, the source sample.

The per-triangle set-up (normalized vertices, bounds, planes, piece homographies) is computed for
all triangles at once (``prepare``); ``rasterize`` then does the per-texel work of one triangle.
Arrays per texel are channel-first and broadcast along rows and columns where they can be.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from litsphere.core.capture import PIECE_INDEX, PlanarTriangle, cross
from litsphere.core.images import SourceImage
from litsphere.core.sampling import sample_planes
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
        return slice(self.j0, self.j0 + self.rgba.shape[0]), slice(self.i0, self.i0 + self.rgba.shape[1])


@dataclass
class Prepared:
    """Set-up of n triangles. s : (n, 3, 3) unit vertices; bounds : (n, 4) xmin, xmax, ymin, ymax;
    tests : (n, 3, 4) columns = unit edge-plane normals e0..e2 and S0 + S1 + S2; corners : (n, 3, 3)
    columns g0..g2 (corner piece k when n·gk > 0); hom : (n, 4, 3, 3) piece homographies."""

    s: np.ndarray
    bounds: np.ndarray
    tests: np.ndarray
    corners: np.ndarray
    hom: np.ndarray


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
    bounds = np.stack([b[..., 0].min(1), b[..., 1].max(1), b[..., 2].min(1), b[..., 3].max(1)], axis=1)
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
    cr = cross(sph[:, :, [1, 2, 0]], sph[:, :, [2, 0, 1]])  # (n, 4, 3, 3): b×c, c×a, a×b
    sign = np.where(np.einsum("npi,npi->np", sph[:, :, 0], cr[:, :, 0]) >= 0.0, 1.0, -1.0)
    cr *= sign[..., None, None]
    hom = np.empty((n, 4, 3, 3))
    hom[..., :2] = np.einsum("npki,npkj->npij", cr, pla)
    hom[..., 2] = cr.sum(axis=2)
    return Prepared(s, bounds, tests, g.transpose(0, 2, 1), hom)


#: Sub-sample grids up to this many samples on a side keep their z plane cached (32 MiB at 2048).
CACHED_GRID = 2048


@lru_cache(maxsize=4)
def _axes(r: int, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Sub-sample coordinates for the whole map: x (R k,), y (R k,) and, for grids up to
    CACHED_GRID, nz (R k, R k) and inside (R k, R k); larger grids compute them per triangle."""
    sub = (np.arange(k) + 0.5) / k
    c = (np.arange(r)[:, None] + sub[None, :]).ravel() / r
    x = 2.0 * c - 1.0
    y = 1.0 - 2.0 * c
    nz = inside = None
    if r * k <= CACHED_GRID:
        nz, inside = _z_plane(x, y)
        nz.setflags(write=False)
        inside.setflags(write=False)
    x.setflags(write=False)
    y.setflags(write=False)
    return x, y, nz, inside


def _z_plane(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """nz = sqrt(1 − x² − y²) (0 outside the disk) and the disk mask, both (len(y), len(x))."""
    r2 = (y * y)[:, None] + (x * x)[None, :]
    return np.sqrt(np.maximum(1.0 - r2, 0.0)), r2 <= 1.0


def rasterize(prep: Prepared, index: int, planar_image: SourceImage, resolution: int,
              supersample: int = 1, filter: str = "bilinear") -> Layer | None:
    """The layer of triangle ``index`` of ``prep``; None when it covers no texel.

    With supersample k > 1 the layer lies on the k-times finer sub-sample grid (rows and columns
    in sub-samples): ``bake.composite(..., supersample=k)`` composites per sub-sample, then
    averages each texel.
    """
    r, k = int(resolution), int(supersample)
    xmin, xmax, ymin, ymax = prep.bounds[index]
    i0 = max(int(np.floor((xmin + 1.0) * 0.5 * r)) - 1, 0)
    i1 = min(int(np.floor((xmax + 1.0) * 0.5 * r)) + 2, r)
    j0 = max(int(np.floor((1.0 - ymax) * 0.5 * r)) - 1, 0)
    j1 = min(int(np.floor((1.0 - ymin) * 0.5 * r)) + 2, r)
    if i1 <= i0 or j1 <= j0:
        return None
    ax, ay, anz, ainside = _axes(r, k)
    x, y = ax[i0 * k : i1 * k], ay[j0 * k : j1 * k]
    if anz is None:
        nz, inside = _z_plane(x, y)
    else:
        nz = anz[j0 * k : j1 * k, i0 * k : i1 * k]
        inside = ainside[j0 * k : j1 * k, i0 * k : i1 * k].copy()
    tests = prep.tests[index]
    for c in range(3):  # edge planes, over the bounding box
        d = (tests[0, c] * x)[None, :] + (tests[1, c] * y)[:, None]
        d += tests[2, c] * nz
        inside &= d >= -TOL.inside_slack
    flat = np.flatnonzero(inside)
    jj, ii = np.divmod(flat, len(x))
    px, py, pz = x[ii], y[jj], nz[jj, ii]
    front = tests[0, 3] * px + tests[1, 3] * py + tests[2, 3] * pz > 0.0  # not the antipodal triangle
    if not front.all():
        flat, px, py, pz = flat[front], px[front], py[front], pz[front]
    if len(flat) == 0:
        return None
    g = prep.corners[index]
    piece = np.full(len(flat), 3, dtype=np.intp)
    for c in (2, 1, 0):
        piece[g[0, c] * px + g[1, c] * py + g[2, c] * pz > 0.0] = c
    hom = prep.hom[index]
    hx, hy, hw = (hom[:, 0, j].take(piece) * px + hom[:, 1, j].take(piece) * py + hom[:, 2, j].take(piece) * pz
                  for j in range(3))
    good = hw > 0.0
    if not good.all():
        hw = np.where(good, hw, 1.0)
        hx = np.where(good, hx, np.nan)
    rgba = sample_planes(planar_image, hx / hw, hy / hw, filter)  # (4, N), each in [0, 1]
    acc = np.zeros((4, len(y) * len(x)), dtype=np.float32)
    acc[:, flat] = rgba
    acc = acc.reshape(4, len(y), len(x))
    return Layer(j0 * k, i0 * k, acc.transpose(1, 2, 0))


def bake_layer(normals: np.ndarray, planar: PlanarTriangle, image: SourceImage, resolution: int,
               supersample: int = 1, filter: str = "bilinear") -> Layer | None:
    """Bake one spherical triangle (normals (3, 3), checked by ``capture.spherical_problem``)."""
    prep = prepare(normals[None], planar.points[None], planar.midpoints[None])
    return rasterize(prep, 0, image, resolution, supersample, filter)
