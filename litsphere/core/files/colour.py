"""sRGB <-> linear-light conversion (the IEC 61966-2-1 curve), used only at the file boundary."""

from __future__ import annotations

import numpy as np

from litsphere.core.baking.current_backend import current


def srgb_to_linear(values: np.ndarray) -> np.ndarray:
    """sRGB-encoded values in [0, 1] (any shape) -> linear light, float32 (clipped to [0, 1])."""
    c = np.clip(np.asarray(values, dtype=np.float32), 0.0, 1.0)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4).astype(np.float32)


def linear_to_srgb(values: np.ndarray) -> np.ndarray:
    """Linear light in [0, 1] (any shape) -> sRGB-encoded values, float32 (clipped to [0, 1])."""
    c = np.clip(np.asarray(values, dtype=np.float32), 0.0, 1.0)
    return np.where(
        c <= 0.0031308, c * 12.92, 1.055 * np.power(c, 1.0 / 2.4, dtype=np.float32) - 0.055
    ).astype(np.float32)


def srgb8_to_linear(values: np.ndarray) -> np.ndarray:
    """uint8 sRGB codes (any shape) -> linear float32, through a 256-entry table."""
    return _SRGB8_TABLE[np.asarray(values, dtype=np.uint8)]


_SRGB8_TABLE = srgb_to_linear(np.arange(256, dtype=np.float32) / 255.0)


def linear_to_srgb8(values: np.ndarray) -> np.ndarray:
    """Linear light in [0, 1] (any shape) -> uint8 sRGB codes (exact curve, in float64)."""
    c = np.clip(np.asarray(values, dtype=np.float64), 0.0, 1.0)
    enc = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)
    return np.round(enc * 255.0).astype(np.uint8)


_FAST_STEPS = 65535
_FAST_TABLE: np.ndarray | None = None


def _fast_table() -> np.ndarray:
    """The 65,536-entry linear -> sRGB code table of the fast encoders, made once."""
    global _FAST_TABLE
    if _FAST_TABLE is None:
        _FAST_TABLE = linear_to_srgb8(np.arange(_FAST_STEPS + 1) / _FAST_STEPS)
    return _FAST_TABLE


def linear_to_srgb8_fast(values: np.ndarray) -> np.ndarray:
    """:func:`linear_to_srgb8` through a 65,536-entry table (~15x faster: for re-bakes every frame).

    Linear values are quantized to 1/65535 first, so a value within 1/65535 of a rounding
    threshold may land one code off; the 256 code points themselves round-trip exactly.
    """
    q = np.clip(np.asarray(values, dtype=np.float32), 0.0, 1.0)
    q *= _FAST_STEPS  # in place: a 512² sphere encodes in ~1 ms instead of ~5
    q += 0.5
    return _fast_table().take(q.astype(np.uint16))


def linear_to_srgb8_rgba(rgb: np.ndarray, *, backend=None) -> np.ndarray:
    """:func:`linear_to_srgb8_fast` of (..., 3) linear values as (..., 4) RGBA codes, alpha 255:
    what a texture upload wants, in one pass on the compiled kernel (0.2 ms for a 512² sphere
    against 2.7 ms for the table and the RGBA assembly), the same codes. backend: the
    ``core.backend`` that computes it (None: the CPU one chosen now)."""
    return current(backend).srgb8_rgba(rgb, _fast_table())
