"""Generated source images ("swatches") the editor offers: flat colour, gradient, noise.

A swatch is a small JSON dict, e.g. ``{"swatch": "gradient", "colors": [[1, 0, 0], [0, 0, 1]],
"size": [256, 256]}``; colours are sRGB in [0, 1]. ``gradient`` runs from the first colour at the
top to the last at the bottom (evenly spaced stops, mixed in linear light), or left to right with
``"direction": "horizontal"``; ``radial`` runs from the centre outwards; ``noise`` mixes the first
two colours with smooth value noise (``"seed"``, ``"scale"`` in pixels).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from litsphere.core.files.colour import srgb_to_linear
from litsphere.core.files.images import SourceImage
from litsphere.errors import InputError, short

KINDS = ("flat", "gradient", "radial", "noise")


#: The noise's feature size may be no finer than a pixel: below, it is per-pixel noise all the
#: same, and its lattice ((size / scale)² cells) would grow without bound.
MIN_SCALE = 1.0


def _real(v: Any) -> bool:
    """A finite int or float (not a bool): what a number in a file may be."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:  # an integer beyond float64
        return False


def _colours(spec: dict[str, Any], where: str, path) -> np.ndarray:
    cols = spec.get("colors", [[1.0, 1.0, 1.0]])
    if not isinstance(cols, list) or not cols:
        raise InputError(
            f"{where}: 'colors' must be a non-empty list of [r, g, b] in 0..1, got {short(cols)}",
            path,
        )
    for i, c in enumerate(cols):
        if not (isinstance(c, list) and len(c) == 3 and all(_real(v) and 0 <= v <= 1 for v in c)):
            raise InputError(
                f"{where}: 'colors' entry {i} must be [r, g, b], numbers in 0..1, got {short(c)}",
                path,
            )
    return np.array(cols, dtype=np.float64)


def validate_swatch(spec: Any, where: str = "swatch", path=None) -> dict[str, Any]:
    """Check a swatch spec; returns it unchanged. Raises InputError naming ``where`` and the field."""
    if not isinstance(spec, dict):
        raise InputError(f"{where}: must be a file path or a swatch object, got {short(spec)}", path)
    kind = spec.get("swatch")
    if kind not in KINDS:
        raise InputError(f"{where}: 'swatch' must be one of {', '.join(KINDS)}, got {short(kind)}",
                         path)
    _colours(spec, where, path)
    size = spec.get("size", [256, 256])
    if (
        not isinstance(size, list)
        or len(size) != 2
        or not all(isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 8192 for v in size)
    ):
        raise InputError(
            f"{where}: 'size' must be [width, height], integers in 1..8192, got {short(size)}", path
        )
    if spec.get("direction", "vertical") not in ("vertical", "horizontal"):
        raise InputError(f"{where}: 'direction' must be 'vertical' or 'horizontal'", path)
    for key, lo, what in (("seed", 0.0, "a finite number at least 0"),
                          ("scale", MIN_SCALE, f"a finite number of pixels, at least {MIN_SCALE:g}")):
        if key in spec and not (_real(spec[key]) and spec[key] >= lo):
            raise InputError(f"{where}: {key!r} must be {what}, got {short(spec[key])}", path)
    return spec


def _ramp(t: np.ndarray, stops: np.ndarray) -> np.ndarray:
    """t (H, W) in [0, 1], stops (m, 3) linear -> (H, W, 3) piecewise-linear ramp."""
    if len(stops) == 1:
        return np.broadcast_to(stops[0], t.shape + (3,)).astype(np.float32)
    pos = np.clip(t, 0.0, 1.0) * (len(stops) - 1)
    i = np.minimum(np.floor(pos).astype(int), len(stops) - 2)
    f = (pos - i)[..., None]
    return (stops[i] * (1 - f) + stops[i + 1] * f).astype(np.float32)


def make_swatch(spec: dict[str, Any], name: str = "") -> SourceImage:
    """Generate the image of a (validated) swatch spec: linear rgb, opaque."""
    validate_swatch(spec)
    w, h = spec.get("size", [256, 256])
    stops = srgb_to_linear(_colours(spec, "swatch", None)).astype(np.float64)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    u, v = (xx + 0.5) / w, (yy + 0.5) / h
    kind = spec["swatch"]
    if kind == "flat":
        rgb = _ramp(np.zeros((h, w)), stops[:1])
    elif kind == "gradient":
        rgb = _ramp(u if spec.get("direction") == "horizontal" else v, stops)
    elif kind == "radial":
        rgb = _ramp(np.hypot(2 * u - 1, 2 * v - 1), stops)
    else:
        scale = float(spec.get("scale", 32.0))
        rng = np.random.default_rng(int(spec.get("seed", 0)))
        gw, gh = int(np.ceil(w / scale)) + 2, int(np.ceil(h / scale)) + 2
        grid = rng.random((gh, gw))
        gx, gy = xx / scale, yy / scale
        x0, y0 = np.floor(gx).astype(int), np.floor(gy).astype(int)
        fx, fy = gx - x0, gy - y0
        fx, fy = fx * fx * (3 - 2 * fx), fy * fy * (3 - 2 * fy)
        t = (grid[y0, x0] * (1 - fx) + grid[y0, x0 + 1] * fx) * (1 - fy) + (
            grid[y0 + 1, x0] * (1 - fx) + grid[y0 + 1, x0 + 1] * fx
        ) * fy
        two = stops if len(stops) > 1 else np.stack([stops[0] * 0.5, stops[0]])
        rgb = _ramp(t, two[:2])
    return SourceImage(np.ascontiguousarray(rgb), np.ones((h, w), np.float32), None, name)
