"""Sphere-map geometry (conventions §1): texel <-> view-space normal, and the disk mask.

Texel (i, j) -- column i from the left, row j from the top -- of an R x R map has its centre at
u = (i + 1/2) / R, v = (j + 1/2) / R; disk coordinates x = 2u - 1, y = 1 - 2v; inside the disk
(x² + y² <= 1) it stands for the unit normal n = (x, y, sqrt(1 - x² - y²)).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from litsphere.core import arguments

#: Largest grid the public grid functions make (an 8192² sphere, or 4096² with 4x4 sub-samples
#: per side is 16384 samples): (R, R, 3) float64 normals of it are already 6.4 GB.
MAX_GRID = 16384


def texel_axes(resolution: int, supersample: int = 1, columns: tuple[int, int] | None = None,
               rows: tuple[int, int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Disk coordinates of the sample centres along the two axes: the one owner of the texel grid.

    Texel i of an R-texel axis, split into k sub-samples, has its sub-sample a at
    u = (i + (a + 1/2) / k) / R; x = 2u - 1 across the columns, y = 1 - 2u down the rows.

    Parameters
    ----------
    resolution : int
        R, texels on a side.
    supersample : int
        k, sub-samples per texel along each axis.
    columns, rows : (start, stop) or None
        The texel columns and rows to cover (default: all R).

    Returns
    -------
    x : ((stop - start) k,) float64
        Across the columns, left to right: sub-sample a of column i at index (i - start) k + a.
    y : ((stop - start) k,) float64
        Down the rows, top to bottom, likewise.
    """
    r, k = int(resolution), int(supersample)
    sub = (np.arange(k, dtype=np.float64) + 0.5) / k

    def axis(span: tuple[int, int] | None) -> np.ndarray:
        lo, hi = (0, r) if span is None else span
        return (np.arange(lo, hi, dtype=np.float64)[:, None] + sub[None, :]).ravel() / r

    return 2.0 * axis(columns) - 1.0, 1.0 - 2.0 * axis(rows)


def texel_centres(resolution: int) -> np.ndarray:
    """Disk coordinates of the texel centres.

    Returns
    -------
    xy : (R, R, 2) float64
        ``xy[j, i] = (x, y)`` of texel (i, j).
    """
    r = arguments.count(resolution, "resolution", 1, MAX_GRID)
    x, y = texel_axes(r)
    xy = np.empty((r, r, 2), dtype=np.float64)
    xy[..., 0] = x[None, :]
    xy[..., 1] = y[:, None]
    return xy


def xy_to_normal(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Normals for disk coordinates.

    Parameters
    ----------
    xy : (..., 2) float
        Disk coordinates.

    Returns
    -------
    normals : (..., 3) float64
        Unit normals. Outside the disk, the rim normal in the same direction,
        ``normalize(x, y, 0)`` (finite, never NaN; (0, 0, 1) at the origin cannot occur there).
    inside : (...,) bool
        Whether the point lies in the closed disk.
    """
    xy = np.asarray(xy, dtype=np.float64)
    r2 = xy[..., 0] ** 2 + xy[..., 1] ** 2
    inside = r2 <= 1.0
    n = np.empty(xy.shape[:-1] + (3,), dtype=np.float64)
    scale = np.where(inside, 1.0, 1.0 / np.sqrt(np.maximum(r2, 1e-300)))
    n[..., 0] = xy[..., 0] * scale
    n[..., 1] = xy[..., 1] * scale
    n[..., 2] = np.sqrt(np.maximum(1.0 - r2, 0.0))
    return n, inside


@lru_cache(maxsize=2)
def _texel_normals_cached(resolution: int) -> tuple[np.ndarray, np.ndarray]:
    n, inside = xy_to_normal(texel_centres(resolution))
    n.setflags(write=False)
    inside.setflags(write=False)
    return n, inside


def texel_normals(resolution: int) -> tuple[np.ndarray, np.ndarray]:
    """Normals of every texel centre and the disk mask.

    Returns
    -------
    normals : (R, R, 3) float64, read-only (cached)
    inside : (R, R) bool, read-only -- texel centre inside the closed unit disk.
    """
    return _texel_normals_cached(arguments.count(resolution, "resolution", 1, MAX_GRID))


@lru_cache(maxsize=8)
def disk_mask(resolution: int) -> np.ndarray:
    """``inside`` of :func:`texel_normals` (without the normals): (R, R) bool, read-only."""
    x, y = texel_axes(arguments.count(resolution, "resolution", 1, MAX_GRID))
    mask = (y * y)[:, None] + (x * x)[None, :] <= 1.0
    mask.setflags(write=False)
    return mask


def normal_to_uv(normals: np.ndarray) -> np.ndarray:
    """Texture coordinates (u right, v down, in [0, 1]) of normals: (..., 3) -> (..., 2) float64."""
    n = np.asarray(normals, dtype=np.float64)
    uv = np.empty(n.shape[:-1] + (2,), dtype=np.float64)
    uv[..., 0] = 0.5 * (n[..., 0] + 1.0)
    uv[..., 1] = 0.5 * (1.0 - n[..., 1])
    return uv


def uv_to_normal(uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`normal_to_uv`: (..., 2) -> (normals (..., 3) float64, inside (...,) bool)."""
    uv = np.asarray(uv, dtype=np.float64)
    xy = np.stack([2.0 * uv[..., 0] - 1.0, 1.0 - 2.0 * uv[..., 1]], axis=-1)
    return xy_to_normal(xy)


def normal_to_texel(normals: np.ndarray, resolution: int) -> np.ndarray:
    """Continuous texel coordinates (column, row) of normals; texel (i, j) spans [i, i+1) x [j, j+1).

    normals : (..., 3) -> (..., 2) float64.
    """
    return normal_to_uv(normals) * float(resolution)
