"""Source images and sphere-map files: load as linear-light float32 (+ alpha), save PNG atomically."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from litsphere.core.atomic import atomic_write_bytes  # the one writer (also re-exported)
from litsphere.core.colour import linear_to_srgb, srgb8_to_linear, srgb_to_linear
from litsphere.errors import InputError


@dataclass(eq=False)
class SourceImage:
    """An artwork in linear light.

    rgb : (H, W, 3) float32 linear, straight (not premultiplied) colour.
    alpha : (H, W) float32 in [0, 1].
    path : the file it came from (None for generated swatches).
    name : key in the project's images.

    Treat the arrays as read-only once the image has been sampled: the premultiplied copy and
    the opacity are cached (make a new SourceImage to change them).
    """

    rgb: np.ndarray
    alpha: np.ndarray
    path: Path | None = None
    name: str = ""
    _premultiplied: np.ndarray | None = field(default=None, repr=False)
    _planes: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        self.rgb = np.ascontiguousarray(self.rgb, dtype=np.float32)
        self.alpha = np.ascontiguousarray(self.alpha, dtype=np.float32)
        if self.rgb.ndim != 3 or self.rgb.shape[2] != 3:
            raise ValueError(f"rgb must have shape (H, W, 3), got {self.rgb.shape}")
        if self.alpha.shape != self.rgb.shape[:2]:
            raise ValueError(f"alpha must have shape {self.rgb.shape[:2]}, got {self.alpha.shape}")

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return int(self.rgb.shape[1]), int(self.rgb.shape[0])

    def premultiplied(self) -> np.ndarray:
        """(H, W, 4) float32: rgb·alpha and alpha, cached (what bilinear sampling reads)."""
        if self._premultiplied is None:
            # A pixel with a non-finite value carries nothing (a hole, like a transparent one);
            # values are clamped to [0, 1].
            bad = ~np.isfinite(self.rgb).all(axis=2) | ~np.isfinite(self.alpha)
            alpha = np.clip(np.where(bad, 0.0, self.alpha), 0.0, 1.0).astype(np.float32)
            rgb = np.clip(np.where(bad[..., None], 0.0, self.rgb), 0.0, 1.0)
            pm = np.empty(self.rgb.shape[:2] + (4,), dtype=np.float32)
            pm[..., :3] = rgb * alpha[..., None]
            pm[..., 3] = alpha
            self._premultiplied = pm
        return self._premultiplied

    @property
    def opaque(self) -> bool:
        """Whether alpha is 1 everywhere (cached; assign a new alpha array to change it)."""
        hit = self.__dict__.get("_opaque")
        if hit is None or hit[0] is not self.alpha:
            hit = (self.alpha, bool(self.premultiplied()[..., 3].min() >= 1.0))
            self.__dict__["_opaque"] = hit
        return hit[1]

    def premultiplied_planes(self) -> np.ndarray:
        """(4, H·W) float32 channel-first copy of :meth:`premultiplied`, cached (fast gathers)."""
        if self._planes is None:
            pm = self.premultiplied()
            self._planes = np.ascontiguousarray(pm.reshape(-1, 4).T)
        return self._planes


def _open(path: Path):
    from PIL import Image, UnidentifiedImageError

    if not path.exists():
        raise InputError("image file not found", path)
    if path.is_dir():
        raise InputError("is a folder, not an image file", path)
    try:
        im = Image.open(path)
        im.load()
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as exc:
        raise InputError(f"cannot read image ({exc})", path) from exc
    return im


def _to_float(im) -> tuple[np.ndarray, np.ndarray]:
    """PIL image -> (sRGB-encoded rgb (H, W, 3) in [0, 1] or uint8, alpha (H, W) float32)."""
    mode = im.mode
    if mode in ("I;16", "I;16B", "I;16L", "I"):
        a = np.asarray(im, dtype=np.float64)
        g = np.clip(a / 65535.0, 0.0, 1.0).astype(np.float32)
        return np.repeat(g[..., None], 3, axis=2), np.ones(g.shape, np.float32)
    if mode == "F":
        g = np.clip(np.asarray(im, dtype=np.float32), 0.0, 1.0)
        return np.repeat(g[..., None], 3, axis=2), np.ones(g.shape, np.float32)
    if mode not in ("RGB", "RGBA"):
        im = im.convert("RGBA" if ("A" in mode or "transparency" in im.info) else "RGB")
    a = np.asarray(im)
    rgb = a[..., :3]
    alpha = (
        a[..., 3].astype(np.float32) / 255.0
        if a.shape[2] == 4
        else np.ones(a.shape[:2], np.float32)
    )
    return rgb, alpha


def _read_png16(path: Path) -> np.ndarray | None:
    """16-bit RGB(A) PNG -> (H, W, C) uint16, or None if the file is not one (Pillow reads them as 8-bit)."""
    import struct
    import zlib

    data = path.read_bytes()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        return None
    pos, idat, ihdr = 8, [], None
    while pos + 8 <= len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
        pos += 12 + length
    if ihdr is None:
        return None
    w, h, depth, ctype, _, _, interlace = ihdr
    if depth != 16 or ctype not in (2, 6) or interlace != 0:
        return None
    ch = 3 if ctype == 2 else 4
    raw = np.frombuffer(zlib.decompress(b"".join(idat)), dtype=np.uint8)
    stride = w * ch * 2
    rows = raw.reshape(h, stride + 1)
    out = np.zeros((h, stride), dtype=np.int32)
    bpp = ch * 2
    prev = np.zeros(stride, dtype=np.int32)
    for y in range(h):
        f, line = rows[y, 0], rows[y, 1:].astype(np.int32)
        if f == 0:
            cur = line
        elif f == 2:
            cur = (line + prev) & 255
        else:
            cur = np.zeros(stride, dtype=np.int32)
            for x in range(stride):
                left = cur[x - bpp] if x >= bpp else 0
                up = prev[x]
                if f == 1:
                    pred = left
                elif f == 3:
                    pred = (left + up) >> 1
                else:
                    ul = prev[x - bpp] if x >= bpp else 0
                    p = left + up - ul
                    pa, pb, pc = abs(p - left), abs(p - up), abs(p - ul)
                    pred = left if (pa <= pb and pa <= pc) else (up if pb <= pc else ul)
                cur[x] = (line[x] + pred) & 255
        out[y] = cur
        prev = cur
    b = out.astype(np.uint16).reshape(h, w * ch, 2)
    return ((b[..., 0] << 8) | b[..., 1]).reshape(h, w, ch)


def load_image(path: str | Path, name: str = "") -> SourceImage:
    """Read an image file as linear light. Raises InputError naming the file."""
    path = Path(path)
    im = _open(path)
    if im.width < 1 or im.height < 1:
        raise InputError("image is empty", path)
    deep = _maybe_png16(path) if im.format == "PNG" else None
    if deep is not None:
        v = deep.astype(np.float32) / 65535.0
        rgb = srgb_to_linear(v[..., :3])
        alpha = v[..., 3] if v.shape[2] == 4 else np.ones(v.shape[:2], np.float32)
        return SourceImage(rgb, alpha, path=path, name=name)
    rgb, alpha = _to_float(im)
    lin = srgb8_to_linear(rgb) if rgb.dtype == np.uint8 else srgb_to_linear(rgb)
    return SourceImage(lin, alpha, path=path, name=name)


def _maybe_png16(path: Path) -> np.ndarray | None:
    with open(path, "rb") as fh:
        head = fh.read(33)
    if len(head) < 33 or head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return None
    if head[24] != 16 or head[25] not in (2, 6):
        return None
    return _read_png16(path)


def load_sphere_png(path: str | Path) -> np.ndarray:
    """Import an existing lit sphere (MatCap) file: (R, R, 3) float32 linear. Must be square."""
    img = load_image(path)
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


def image_format(path: str | Path) -> str:
    """Pillow's format name for ``path``'s suffix (``"PNG"``...); InputError naming ``path``."""
    from PIL import Image

    path = Path(path)
    fmt = Image.registered_extensions().get(path.suffix.lower())
    if fmt is None or fmt not in Image.SAVE:
        raise InputError(f"cannot write images of type {path.suffix or '(no suffix)'!r}: use .png",
                         path)
    return fmt


def encode_pixels(pixels: np.ndarray, path: str | Path) -> bytes:
    """``(H, W, 3|4) uint8`` sRGB pixels -> the bytes of an image file in the format of
    ``path``'s suffix (.png, .jpg, ...)."""
    import io

    from PIL import Image

    fmt = image_format(path)
    image = Image.fromarray(np.ascontiguousarray(pixels))
    if fmt == "JPEG" and image.mode == "RGBA":
        image = image.convert("RGB")
    buf = io.BytesIO()
    try:
        image.save(buf, format=fmt)
    except (OSError, ValueError, KeyError) as exc:
        raise InputError(f"cannot encode as {fmt} ({exc})", path) from exc
    return buf.getvalue()


def save_pixels(path: str | Path, pixels: np.ndarray) -> None:
    """Write ``(H, W, 3|4) uint8`` sRGB pixels (a render, a screenshot) atomically."""
    atomic_write_bytes(path, encode_pixels(pixels, path))
