"""Source images and sphere-map files: load as linear-light float32 (+ alpha), save PNG atomically.

Memory: a file's pixels stay as their sRGB integer codes (uint8, or uint16 for 16-bit files;
1 to 4 channels); the premultiplied linear planes that sampling reads (16 bytes a pixel) are built
from them, a strip of rows at a time, the first time they are asked for. ``rgb`` and ``alpha`` are
derived on access and not kept. So an 8000² RGB source costs about 20 bytes a pixel, not the
100 it took with float copies of everything. Images over :data:`MAX_IMAGE_PIXELS` are refused
from their header, before any of their memory is allocated.
"""

from __future__ import annotations

import os
import re
import tempfile
import threading
import warnings
from pathlib import Path

import numpy as np

from litsphere.core.colour import linear_to_srgb, srgb8_to_linear, srgb_to_linear
from litsphere.core.png16 import read_png16
from litsphere.errors import DegenerateWarning, InputError

#: Largest source image read, in pixels (width x height): 200 megapixels, e.g. 14142², at about
#: 20 bytes a pixel of working memory (codes + premultiplied float32 planes) some 4 GB. Checked
#: from the file's header, before its pixels are decoded; Pillow's own bomb limit is set to it.
MAX_IMAGE_PIXELS = 200_000_000
#: Pixels converted to float at a time when the planes are built (bounds the temporaries).
STRIP_PIXELS = 1 << 20

_SRGB16_TABLE: np.ndarray | None = None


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
            self._codes = codes
            return
        self._rgb = np.ascontiguousarray(rgb, dtype=np.float32)
        self._alpha = np.ascontiguousarray(alpha, dtype=np.float32)
        if self._rgb.ndim != 3 or self._rgb.shape[2] != 3:
            raise ValueError(f"rgb must have shape (H, W, 3), got {self._rgb.shape}")
        if self._alpha.shape != self._rgb.shape[:2]:
            raise ValueError(f"alpha must have shape {self._rgb.shape[:2]}, got {self._alpha.shape}")

    @classmethod
    def from_codes(cls, codes: np.ndarray, path: Path | None = None, name: str = "") -> SourceImage:
        """From sRGB codes (H, W, C) uint8/uint16 (C = 1 grey, 2 grey+alpha, 3 RGB, 4 RGBA)."""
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
        """The file's sRGB codes (H, W, C) uint8/uint16, or None for an image made from floats."""
        return self._codes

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
        12 bytes a pixel each time; sampling reads :meth:`premultiplied_planes`)."""
        return self._rgb if self._codes is None else self._code_rgb(self._codes)

    @property
    def alpha(self) -> np.ndarray:
        """(H, W) float32 in [0, 1] (derived for an image from codes)."""
        return self._alpha if self._codes is None else self._code_alpha(self._codes)

    def srgb8_rgba(self) -> np.ndarray:
        """(H, W, 4) uint8 sRGB codes and alpha (what a texture of the art uploads)."""
        from litsphere.core.colour import linear_to_srgb8_fast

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


#: Largest side of a lit sphere image read (``render --sphere``, imported MatCaps): a texture
#: beyond this is wider than any GPU samples it, and the bake's own limit is 8192.
MAX_SPHERE_SIDE = 8192


def _limit(max_pixels: int) -> str:
    if max_pixels == MAX_SPHERE_SIDE**2:
        return f"a lit sphere image may be at most {MAX_SPHERE_SIDE}x{MAX_SPHERE_SIDE} pixels"
    return (f"the limit is {max_pixels / 1e6:.0f} megapixels "
            f"(about {max_pixels * 20 / 1e9:.0f} GB of working memory)")


def check_size(w: int, h: int, path: Path, max_pixels: int = MAX_IMAGE_PIXELS) -> None:
    """Refuse (InputError naming the file) an empty image or one of over ``max_pixels``."""
    if w < 1 or h < 1:
        raise InputError(f"image is empty ({w}x{h} pixels)", path)
    if w * h > max_pixels:
        raise InputError(
            f"image is {w}x{h} ({w * h / 1e6:.0f} megapixels), larger than litsphere reads: "
            + _limit(max_pixels),
            path,
        )


def _check_file(path: Path) -> None:
    if not path.exists():
        raise InputError("image file not found", path)
    if path.is_dir():
        raise InputError("is a folder, not an image file", path)
    if not path.is_file():
        raise InputError("is not a regular file (a device, pipe or socket), not an image", path)


def _open(path: Path, max_pixels: int):
    """The Pillow image of ``path``, its size checked before its pixels are decoded, loaded."""
    from PIL import Image

    # Pillow's bomb check, lifted to ours (it warns above it and refuses twice it): the size is
    # checked here, from the header, with a message that says what the limit is.
    Image.MAX_IMAGE_PIXELS = MAX_IMAGE_PIXELS
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            im = Image.open(path)
    except Image.DecompressionBombError as exc:  # over twice the limit: Pillow gives the count
        found = re.search(r"\((\d+) pixels\)", str(exc))
        size = f" ({int(found.group(1)) / 1e6:.0f} megapixels)" if found else ""
        raise InputError(f"image{size} is larger than litsphere reads: {_limit(max_pixels)}",
                         path) from exc
    except Exception as exc:  # noqa: BLE001 - Pillow's plugins raise many kinds on corrupt files
        raise InputError(f"cannot read image ({_why(exc)})", path) from exc
    check_size(im.width, im.height, path, max_pixels)
    try:
        im.load()
    except Exception as exc:  # noqa: BLE001 - as above: truncated or corrupt pixel data
        im.close()
        raise InputError(f"cannot read image ({_why(exc)})", path) from exc
    return im


def _why(exc: Exception) -> str:
    text = str(exc).strip() or type(exc).__name__
    return text if isinstance(exc, OSError | ValueError | SyntaxError) else f"{type(exc).__name__}: {text}"


def _codes(im) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Pillow image -> sRGB codes (H, W, C) uint8/uint16, or (rgb, alpha) floats for mode F."""
    mode = im.mode
    if "transparency" in im.info and mode in ("L", "RGB", "P", "I;16"):
        im = im.convert("RGBA" if mode != "L" else "LA")
        mode = im.mode
    if mode in ("L", "LA", "RGB", "RGBA"):
        a = np.asarray(im)
    elif mode.startswith("I;16"):
        a = np.asarray(im).astype(np.uint16)
    elif mode == "I":
        a = np.clip(np.asarray(im), 0, 65535).astype(np.uint16)
    elif mode == "F":
        g = srgb_to_linear(np.clip(np.asarray(im, dtype=np.float32), 0.0, 1.0))
        return np.repeat(g[..., None], 3, axis=2), np.ones(g.shape, np.float32)
    elif mode == "1":
        a = np.asarray(im.convert("L"))
    else:  # P, PA, CMYK, YCbCr, LAB, HSV, La, RGBa, RGBX, ...
        a = np.asarray(im.convert("RGBA" if "A" in mode or "a" in mode else "RGB"))
    return np.ascontiguousarray(a[..., None] if a.ndim == 2 else a)


def load_image(
    path: str | Path, name: str = "", *, max_pixels: int = MAX_IMAGE_PIXELS
) -> SourceImage:
    """Read an image file as linear light (kept as its codes). Raises InputError naming the file.

    Refuses, before decoding its pixels, an image over ``max_pixels`` (:data:`MAX_IMAGE_PIXELS`).
    """
    path = Path(path)
    _check_file(path)
    try:
        deep = read_png16(path, lambda w, h: check_size(w, h, path, max_pixels))
    except OSError as exc:
        raise InputError(f"cannot read image ({exc.strerror or exc})", path) from exc
    if deep is not None:
        image = SourceImage.from_codes(deep, path, name)
    else:
        im = _open(path, max_pixels)
        try:
            got = _codes(im)
        finally:
            im.close()
        if isinstance(got, tuple):
            image = SourceImage(got[0], got[1], path=path, name=name)
        else:
            image = SourceImage.from_codes(got, path, name)
    if image.size == (1, 1):
        warnings.warn(f"{path}: the image is 1x1 pixel: whatever samples it gets that one colour",
                      DegenerateWarning, stacklevel=2)
    return image


def load_sphere_png(path: str | Path) -> np.ndarray:
    """Import an existing lit sphere (MatCap) file: (R, R, 3) float32 linear. Must be square,
    at most :data:`MAX_SPHERE_SIDE` on a side."""
    img = load_image(path, max_pixels=MAX_SPHERE_SIDE**2)
    w, h = img.size
    if w != h:
        raise InputError(f"a lit sphere image must be square, got {w}x{h}", path)
    return img.rgb


def encode(rgb_linear: np.ndarray, bits: int = 8, alpha: np.ndarray | None = None) -> np.ndarray:
    """Linear float (H, W, 3) (+ alpha (H, W)) -> sRGB integer codes (H, W, 3|4), uint8 or uint16."""
    if bits not in (8, 16):
        raise ValueError(f"bits must be 8 or 16, got {bits}")
    top = 255.0 if bits == 8 else 65535.0
    enc = linear_to_srgb(np.nan_to_num(np.asarray(rgb_linear, dtype=np.float32)))
    if alpha is not None:
        a = np.clip(np.nan_to_num(np.asarray(alpha, dtype=np.float32)), 0.0, 1.0)
        enc = np.concatenate([enc, a[..., None]], axis=2)
    return np.rint(enc * top).astype(np.uint8 if bits == 8 else np.uint16)


def _png16_bytes(codes: np.ndarray) -> bytes:
    import struct
    import zlib

    h, w, ch = codes.shape
    be = codes.astype(">u2").reshape(h, w * ch).view(np.uint8).reshape(h, w * ch * 2)
    raw = np.concatenate([np.zeros((h, 1), np.uint8), be], axis=1).tobytes()

    def chunk(kind: bytes, body: bytes) -> bytes:
        return (
            struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
        )

    ihdr = struct.pack(">IIBBBBB", w, h, 16, 6 if ch == 4 else 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", ihdr)
        + chunk(b"sRGB", b"\x00")
        + chunk(b"IDAT", zlib.compress(raw, 6))
        + chunk(b"IEND", b"")
    )


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write a file atomically: temp file in the same folder, fsync, os.replace.

    The file gets the permissions a plain ``open`` would give it (0666 less the umask), not
    the owner-only 0600 of the temporary file.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def save_png(
    path: str | Path, rgb_linear: np.ndarray, *, bits: int = 8, alpha: np.ndarray | None = None
) -> None:
    """Write linear rgb (H, W, 3) (+ straight alpha (H, W)) as an sRGB PNG, atomically.

    bits : 8 (default) or 16.
    """
    import io

    from PIL import Image

    path = Path(path)
    if not path.parent.is_dir():
        raise InputError("output folder does not exist", path.parent)
    codes = encode(rgb_linear, bits, alpha)
    if bits == 16:
        data = _png16_bytes(codes)
    else:
        buf = io.BytesIO()
        Image.fromarray(codes, "RGBA" if codes.shape[2] == 4 else "RGB").save(buf, format="PNG")
        data = buf.getvalue()
    atomic_write_bytes(path, data)
