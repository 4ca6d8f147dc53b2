"""The checks at the compiled kernels' boundary (core/native/compiled.py): nothing crosses into C until its
dtype, shape, strides, writability and indices are known to keep every access in bounds.

A pointer goes in as a typed cffi pointer (``ptr``): kernel.h's declared type must match the
array's dtype (cffi refuses a ``double *`` where ``float *`` is declared, and a wrong number of
arguments), so the compiler-checked declarations and these checks meet. A failed check raises
TypeError (a wrong kind of argument) or ValueError (a wrong shape, stride, index or a read-only
output) naming the kernel and the argument; no check costs more than one pass over an index
array.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

_CTYPES = {np.dtype(np.float32): "float *", np.dtype(np.float64): "double *",
           np.dtype(np.int64): "int64_t *", np.dtype(np.uint8): "uint8_t *"}


def fail(kernel: str, what: str) -> None:
    """Raise ValueError('<kernel>: <what>')."""
    raise ValueError(f"{kernel}: {what}")


def array(kernel: str, name: str, a: object, dtype: type, ndim: int | None = None,
          write: bool = False) -> np.ndarray:
    """``a`` itself once it is an ndarray of ``dtype`` (and ``ndim``, element-aligned strides,
    writable when ``write``); else TypeError / ValueError naming ``kernel`` and ``name``."""
    if not isinstance(a, np.ndarray):
        raise TypeError(f"{kernel}: {name} must be a numpy array, got {type(a).__name__}")
    if a.dtype != np.dtype(dtype):
        raise TypeError(f"{kernel}: {name} must be {np.dtype(dtype)}, got {a.dtype}")
    if ndim is not None and a.ndim != ndim:
        fail(kernel, f"{name} must have {ndim} axes, got shape {a.shape}")
    if any(s % a.itemsize for s in a.strides) or a.ctypes.data % a.itemsize:
        fail(kernel, f"{name}: strides {a.strides} are not whole elements")
    if write and not a.flags.writeable:
        fail(kernel, f"{name} is read-only (a kernel would write into it)")
    return a


def ptr(lib, a: np.ndarray | None):
    """``a``'s first element as kernel.h's pointer type for its dtype (NULL for None)."""
    if a is None:
        return lib.ffi.NULL
    return lib.ffi.cast(_CTYPES[a.dtype], a.ctypes.data)


def contiguous(kernel: str, name: str, a: np.ndarray, write: bool = False) -> np.ndarray:
    """``a`` checked C-contiguous (and writable when ``write``)."""
    if not a.flags.c_contiguous:
        fail(kernel, f"{name} must be C-contiguous")
    if write and not a.flags.writeable:
        fail(kernel, f"{name} is read-only (a kernel would write into it)")
    return a


def rows_ok(a: object) -> bool:
    """Whether ``a`` is a (C, h, w) float32 array whose rows are contiguous (any plane and row
    strides, in whole elements): what the plane kernels read without a copy."""
    return (isinstance(a, np.ndarray) and a.dtype == np.float32 and a.ndim == 3
            and (a.shape[2] <= 1 or a.strides[2] == 4)
            and a.strides[0] % 4 == 0 and a.strides[1] % 4 == 0)


def halves(n: int) -> int:
    """The size reduce2 makes of an axis of n (ceil(n / 2); 1 stays 1)."""
    return (n + 1) // 2 if n > 1 else n


def coarse_of(kernel: str, fine: tuple[int, int], coarse: tuple[int, int],
              same_ok: bool = False) -> None:
    """Check that ``coarse`` (hc, wc) is, axis by axis, the level reduce2 makes of ``fine``
    (h, w) (h = 2hc or 2hc - 1; with ``same_ok`` also hc = h), none empty: the push kernels'
    taps stay inside."""
    if min(*fine, *coarse) < 1:
        fail(kernel, f"empty level {fine} / {coarse}")
    for n, m in zip(fine, coarse, strict=True):
        if not (n in (2 * m - 1, 2 * m) or same_ok and n == m):
            fail(kernel, f"the coarse level {coarse} is not the reduction of the fine one {fine}")


def chain(kernel: str, levels: Sequence[np.ndarray], name: str = "levels") -> None:
    """Levels finest first, (C, h, w) float32 C-contiguous, the same C, each the reduction of
    the one before (what the level kernels walk)."""
    if not len(levels):
        fail(kernel, f"no {name}")
    for k, q in enumerate(levels):
        array(kernel, f"{name}[{k}]", q, np.float32, 3)
        contiguous(kernel, f"{name}[{k}]", q)
        if q.shape[0] != levels[0].shape[0] or min(q.shape) < 1:
            fail(kernel, f"{name}[{k}] has shape {q.shape}, after {levels[0].shape}")
        if k and q.shape[1:] != tuple(halves(n) for n in levels[k - 1].shape[1:]):
            fail(kernel, f"{name}[{k}] {q.shape} is not the reduction of {levels[k - 1].shape}")


def spans(kernel: str, a: object, rows: int, name: str = "spans") -> np.ndarray:
    """(rows, 2) int64 [start, stop) per row, contiguous (the kernels clamp the values)."""
    s = np.ascontiguousarray(a, dtype=np.int64)
    if s.shape != (rows, 2):
        fail(kernel, f"{name} must have shape ({rows}, 2), got {s.shape}")
    return s


def indices(kernel: str, name: str, a: object, size: int) -> np.ndarray:
    """A flat int64 index array, every entry in [0, size)."""
    idx = np.ascontiguousarray(a, dtype=np.int64).reshape(-1)
    if len(idx) and (int(idx.min()) < 0 or int(idx.max()) >= size):
        fail(kernel, f"{name} has indices outside [0, {size}): "
             f"{int(idx.min())} .. {int(idx.max())}")
    return idx


def raster_work(work: np.ndarray, arrays: Sequence[np.ndarray], n_images: int,
                buffer: np.ndarray, total: int, grid_n: int) -> None:
    """ls_raster's work rows (m, 9) int64 against what they index: triangles (tests, corners,
    hom, small: ``arrays[:5]``), images, the sub-sample axes (``arrays[5:9]``) and the output
    (the layer buffer (4, total), or the (4, n, n) grid when ``grid_n``)."""
    k = "ls_raster"
    if work.ndim != 2 or work.shape[1] != 9:
        fail(k, f"work must be (m, 9) int64, got {work.shape}")
    n_tri = len(arrays[0])
    shapes = [(n_tri, 3, 4), (n_tri, 3, 4), (n_tri, 3, 3), (n_tri, 4, 3, 3), (n_tri,)]
    for a, want, name in zip(arrays[:5], shapes, ("tests", "tests32", "corners", "hom", "small"),
                             strict=True):
        if a.shape != want:
            fail(k, f"{name} has shape {a.shape}, expected {want}")
    ax, ay, ax32, ay32 = arrays[5:9]
    if ax.ndim != 1 or ay.ndim != 1 or ax32.shape != ax.shape or ay32.shape != ay.shape:
        fail(k, "the sub-sample axes must be 1-D, float64 and float32 of one length each")
    if buffer.ndim < 2 or buffer.shape[0] != 4 or buffer.size != 4 * total:
        fail(k, f"the output must be 4 planes of {total}, got {buffer.shape}")
    if not len(work):
        return
    t, im, j0, i0, lo, hi, bw, start = (work[:, c] for c in range(1, 9))
    bad = (t < 0) | (t >= n_tri) | (im < 0) | (im >= n_images) | (j0 < 0) | (i0 < 0)
    bad |= (lo < 0) | (hi < lo) | (bw < 0) | (j0 + hi > len(ay)) | (i0 + bw > len(ax))
    if grid_n > 0:
        bad |= (j0 + hi > grid_n) | (i0 + bw > grid_n)
    else:
        bad |= (start < 0) | (start + hi * bw > total)
    if bad.any():
        fail(k, f"work row {int(np.flatnonzero(bad)[0])} indexes outside its arrays")
