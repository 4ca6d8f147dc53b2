"""Error and time measurements of the bench: 8-bit errors over the disk and its rim, median times."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from litsphere.core.files.colour import linear_to_srgb
from litsphere.core.geometry.spheremap import texel_axes

#: Texels whose centre lies at disk radius >= this form the "outer ring" (rim) of the disk.
#: 0.9 is the last ~26 degrees before the silhouette, where the sphere map is most compressed.
RIM_RADIUS = 0.9


@dataclass(frozen=True)
class Error:
    """RMS and maximum error in 8-bit sRGB units over the disk and over its outer ring."""

    rms: float
    max: float
    rim_rms: float
    rim_max: float


def disk_radius(resolution: int) -> np.ndarray:
    """Disk radius of every texel centre of an R x R sphere map: (R, R) float64."""
    x, y = texel_axes(resolution)
    return np.hypot(x[None, :], y[:, None])


def masked_error(diff: np.ndarray, mask: np.ndarray, rim: np.ndarray) -> Error:
    """Error figures of a per-pixel difference (H, W, C) in 8-bit units over mask and rim."""
    per = np.sqrt(np.mean(diff**2, axis=-1)) if diff.ndim == 3 else np.abs(diff)
    peak = np.max(np.abs(diff), axis=-1) if diff.ndim == 3 else np.abs(diff)

    def stats(m: np.ndarray) -> tuple[float, float]:
        if not np.any(m):
            return float("nan"), float("nan")
        return float(np.sqrt(np.mean(per[m] ** 2))), float(np.max(peak[m]))

    rms, mx = stats(mask)
    rrms, rmx = stats(mask & rim)
    return Error(rms, mx, rrms, rmx)


def map_error(rgb_linear: np.ndarray, truth_linear: np.ndarray) -> Error:
    """Error of a sphere map (R, R, 3) linear against the truth (R, R, 3) linear, in 8-bit sRGB.

    Only texels whose centre is inside the disk count; the rim is radius >= RIM_RADIUS.
    """
    r = disk_radius(rgb_linear.shape[0])
    diff = 255.0 * (linear_to_srgb(rgb_linear).astype(np.float64) - linear_to_srgb(truth_linear))
    return masked_error(diff, r <= 1.0, r >= RIM_RADIUS)


def image_error(img: np.ndarray, ref: np.ndarray, mask: np.ndarray, rim: np.ndarray) -> Error:
    """Error of an 8-bit (or 0..255 float) image (H, W, 3) against a reference, over masks."""
    diff = np.asarray(img, dtype=np.float64) - np.asarray(ref, dtype=np.float64)
    return masked_error(diff, mask, rim)


def interleaved_ms(fns: Sequence[Callable[[], object]], repeats: int = 3, warmup: int = 0
                   ) -> list[tuple[float, object]]:
    """Median wall times (ms) of several functions timed in turns (f0, f1, ..., f0, f1, ...), so
    that a burst of load from elsewhere on a shared machine hits every variant alike.

    Returns [(ms, last result)] in the order of ``fns``.
    """
    results: list[object] = [None] * len(fns)
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(warmup):
        for i, fn in enumerate(fns):
            results[i] = fn()
    for _ in range(max(1, repeats)):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            results[i] = fn()
            times[i].append(time.perf_counter() - t0)
    return [(1000.0 * float(np.median(t)), r) for t, r in zip(times, results, strict=True)]
