"""SourceImage: an artwork kept as its file's sRGB codes, sampled through premultiplied planes.

Memory: a file's pixels stay as their sRGB integer codes (uint8, or uint16 for 16-bit files;
1 to 4 channels); the premultiplied linear planes that sampling reads (16 bytes a pixel) are built
from them, a strip of rows at a time, the first time they are asked for. ``rgb`` and ``alpha`` are
derived on access and not kept. So an 8000² RGB source costs about 20 bytes a pixel, not the
100 it took with float copies of everything. Images made from float arrays (swatches, synthetic
art, tests) keep those arrays.
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np

from litsphere.core.files.colour import linear_to_srgb8_fast, srgb8_to_linear, srgb_to_linear

#: Pixels converted to float at a time when the planes are built (bounds the temporaries).
STRIP_PIXELS = 1 << 20

_SRGB16_TABLE: np.ndarray | None = None


def _frozen(a: np.ndarray) -> np.ndarray:
    """A read-only view of ``a`` of our own: the caller reshaping or writing through it cannot
    change what a SourceImage's cached planes were derived from."""
    view = a.view()
    view.flags.writeable = False
    return view


def _srgb16_table() -> np.ndarray:
    """(65536,) float32: 16-bit sRGB code -> linear (made on first use, 256 KB)."""
    global _SRGB16_TABLE
    if _SRGB16_TABLE is None:
        _SRGB16_TABLE = srgb_to_linear(np.arange(65536, dtype=np.float32) / 65535.0)
    return _SRGB16_TABLE


class SourceImage:
    """An artwork in linear light.

    Made either from float arrays, ``SourceImage(rgb (H, W, 3) float32 linear straight colour,
    alpha (H, W) float32 in [0, 1], path, name)`` (swatches, synthetic art, tests), or by
    :func:`load_image` / :meth:`from_codes` from sRGB integer codes ``(H, W, C)`` uint8 or uint16,
    C = 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA (files: kept at their own size).

    path : the file it came from (None for generated swatches). name : key in the project's images.
    Treat it as read-only once sampled: the planes and the opacity are cached.
    """

    def __init__(
        self,
        rgb: np.ndarray | None,
        alpha: np.ndarray | None,
        path: Path | None = None,
        name: str = "",
        *,
        codes: np.ndarray | None = None,
    ):
        self.path = path
        self.name = name
        self._planes: np.ndarray | None = None
        self._planes_lock = threading.Lock()  # the bake's threads sample at once: build once
        self._opaque: bool | None = None
        self._codes: np.ndarray | None = None
        self._rgb: np.ndarray | None = None
        self._alpha: np.ndarray | None = None
        if codes is not None:
            if codes.ndim != 3 or codes.shape[2] not in (1, 2, 3, 4) or codes.dtype not in (
                np.uint8, np.uint16):
                raise ValueError(f"codes must be (H, W, 1..4) uint8/uint16, got {codes.shape} {codes.dtype}")
            if codes.flags.writeable:  # ours now: a write would not reach the cached planes
                codes.flags.writeable = False
            self._codes = _frozen(codes)
            return
        # Array objects of our own (views): a caller reshaping theirs cannot change our size.
        self._rgb = np.ascontiguousarray(rgb, dtype=np.float32).view()
        self._alpha = np.ascontiguousarray(alpha, dtype=np.float32).view()
        if self._rgb.ndim != 3 or self._rgb.shape[2] != 3:
            raise ValueError(f"rgb must have shape (H, W, 3), got {self._rgb.shape}")
        if self._alpha.shape != self._rgb.shape[:2]:
            raise ValueError(f"alpha must have shape {self._rgb.shape[:2]}, got {self._alpha.shape}")

    @classmethod
    def from_codes(cls, codes: np.ndarray, path: Path | None = None, name: str = "") -> SourceImage:
        """From sRGB codes (H, W, C) uint8/uint16 (C = 1 grey, 2 grey+alpha, 3 RGB, 4 RGBA). The
        array is taken over: it is made read-only (its planes are cached from it)."""
        return cls(None, None, path, name, codes=codes)

    def __repr__(self) -> str:
        w, h = self.size
        return f"SourceImage({w}x{h}, name={self.name!r}, path={self.path})"

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        shape = self._codes.shape if self._codes is not None else self._rgb.shape
        return int(shape[1]), int(shape[0])

    @property
    def codes(self) -> np.ndarray | None:
        """The file's sRGB codes (H, W, C) uint8/uint16, or None for an image made from floats: a
        read-only view (the cached planes are derived from them; reshaping it changes nothing)."""
        return None if self._codes is None else _frozen(self._codes)

    def _linear(self, codes: np.ndarray) -> np.ndarray:
        """Codes (..., k) -> linear float32 (..., k) through a table."""
        if codes.dtype == np.uint8:
            return srgb8_to_linear(codes)
        return _srgb16_table()[codes]

    def _code_alpha(self, codes: np.ndarray) -> np.ndarray:
        """Alpha (...) float32 of codes (..., C); ones when C is 1 or 3."""
        if codes.shape[-1] in (2, 4):
            top = 255.0 if codes.dtype == np.uint8 else 65535.0
            return codes[..., -1].astype(np.float32) / np.float32(top)
        return np.ones(codes.shape[:-1], np.float32)

    def _code_rgb(self, codes: np.ndarray) -> np.ndarray:
        """Linear straight rgb (..., 3) float32 of codes (..., C)."""
        colour = codes[..., :3] if codes.shape[-1] >= 3 else codes[..., :1]
        lin = self._linear(colour)
        return lin if lin.shape[-1] == 3 else np.repeat(lin, 3, axis=-1)

    @property
    def rgb(self) -> np.ndarray:
        """(H, W, 3) float32 linear straight colour (derived, not kept, for an image from codes:
        12 bytes a pixel each time; sampling reads :meth:`premultiplied_planes`). For an image from
        floats a view of its own: reshaping it changes nothing; writes edit the image."""
        return self._rgb.view() if self._codes is None else self._code_rgb(self._codes)

    @property
    def alpha(self) -> np.ndarray:
        """(H, W) float32 in [0, 1] (derived for an image from codes)."""
        return self._alpha.view() if self._codes is None else self._code_alpha(self._codes)

    def srgb8_rgba(self) -> np.ndarray:
        """(H, W, 4) uint8 sRGB codes and alpha (what a texture of the art uploads)."""
        c = self._codes
        if c is not None and c.dtype == np.uint8:
            if c.shape[2] == 4:
                return c
            out = np.empty(c.shape[:2] + (4,), np.uint8)
            out[..., :3] = c[..., :3] if c.shape[2] == 3 else c[..., :1]
            out[..., 3] = c[..., 1] if c.shape[2] == 2 else 255
            return out
        a = np.round(np.clip(self.alpha, 0, 1) * 255).astype(np.uint8)
        return np.concatenate([linear_to_srgb8_fast(self.rgb), a[..., None]], axis=-1)

    def premultiplied_planes(self) -> np.ndarray:
        """(4, H·W) float32 channel-first rgb·alpha and alpha, cached: what sampling reads.

        A pixel with a non-finite value carries nothing (a hole, like a transparent one); values
        are clamped to [0, 1]. Built a strip of :data:`STRIP_PIXELS` at a time.
        """
        with self._planes_lock:
            if self._planes is None:
                self._planes = self._build_planes()
        return self._planes

    def _build_planes(self) -> np.ndarray:
        """(4, H·W) float32, a strip of rows at a time (temporaries ~STRIP_PIXELS·40 bytes)."""
        w, h = self.size
        planes = np.empty((4, w * h), np.float32)
        rows = max(1, STRIP_PIXELS // max(w, 1))
        for y0 in range(0, h, rows):
            y1 = min(h, y0 + rows)
            sl = slice(y0 * w, y1 * w)
            if self._codes is not None:
                strip = self._codes[y0:y1].reshape(-1, self._codes.shape[2])
                rgb, alpha = self._code_rgb(strip), self._code_alpha(strip)
            else:
                rgb = self._rgb[y0:y1].reshape(-1, 3)
                alpha = self._alpha[y0:y1].reshape(-1)
                bad = ~np.isfinite(rgb).all(axis=1) | ~np.isfinite(alpha)
                alpha = np.clip(np.where(bad, 0.0, alpha), 0.0, 1.0).astype(np.float32)
                rgb = np.clip(np.where(bad[:, None], 0.0, rgb), 0.0, 1.0)
            planes[:3, sl] = (rgb * alpha[:, None]).T
            planes[3, sl] = alpha
        return planes

    def premultiplied(self) -> np.ndarray:
        """(H, W, 4) float32 rgb·alpha and alpha: a strided view of :meth:`premultiplied_planes`."""
        w, h = self.size
        return self.premultiplied_planes().T.reshape(h, w, 4)

    @property
    def opaque(self) -> bool:
        """Whether alpha is 1 everywhere (cached)."""
        if self._opaque is None:
            c = self._codes
            if c is None:
                self._opaque = bool(self.premultiplied_planes()[3].min(initial=1.0) >= 1.0)
            elif c.shape[2] in (1, 3):
                self._opaque = True
            else:
                self._opaque = bool(c[..., -1].min(initial=0) == np.iinfo(c.dtype).max)
        return self._opaque
