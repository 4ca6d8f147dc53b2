"""Source images and sphere-map files: read (bounded, kept as their codes), save PNG atomically.

Reading: images over :data:`MAX_IMAGE_PIXELS` are refused from their header, before any of their
memory is allocated; a file's pixels become a :class:`SourceImage` of its sRGB codes (see
``sourceimage.py``); 16-bit PNGs go through ``png16.py`` (Pillow reduces them to 8 bits).
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np

from litsphere.core import arguments
from litsphere.core.files.atomic import atomic_write_bytes, check_output_path  # (also re-exported)
from litsphere.core.files.colour import linear_to_srgb, srgb_to_linear
from litsphere.core.files.png16 import read_png16
from litsphere.core.files.sourceimage import SourceImage
from litsphere.core.projectfile.schema import RESOLUTION
from litsphere.errors import DegenerateWarning, InputError, require_file

#: Largest source image read, in pixels (width x height): 200 megapixels, e.g. 14142², at about
#: 20 bytes a pixel of working memory (codes + premultiplied float32 planes) some 4 GB. Checked
#: from the file's header, before its pixels are decoded; Pillow's own bomb limit is set to it.
MAX_IMAGE_PIXELS = 200_000_000
#: Largest side of a lit sphere image read (``render --sphere``, imported MatCaps): a texture
#: beyond this is wider than any GPU samples it, and the bake's own limit (core.schema).
MAX_SPHERE_SIDE = int(RESOLUTION.hi)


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


def _open(path: Path, max_pixels: int):
    """The Pillow image of ``path``, its size checked before its pixels are decoded, loaded."""
    from PIL import Image

    # Pillow's bomb check, lifted to ours (it warns above it and refuses twice it): the size is
    # checked here, from the header, with a message that says what the limit is.
    Image.MAX_IMAGE_PIXELS = MAX_IMAGE_PIXELS
    with warnings.catch_warnings(record=True) as caught:  # Pillow's, re-said naming the file
        warnings.simplefilter("always")
        try:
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
    for w in caught:
        if not issubclass(w.category, Image.DecompressionBombWarning):
            warnings.warn(f"{path}: {w.message}", UserWarning, stacklevel=3)
    return im


#: EXIF orientation tag, and what each value asks of the stored pixels (H, W, ...) to show them
#: as a viewer does (EXIF 2.3 §4.6.4: 6 = the stored image is turned 90° clockwise to view).
ORIENTATION_TAG = 0x0112
_ORIENT = {
    2: lambda a: a[:, ::-1],
    3: lambda a: a[::-1, ::-1],
    4: lambda a: a[::-1],
    5: lambda a: a.swapaxes(0, 1),
    6: lambda a: np.rot90(a, -1),
    7: lambda a: a[::-1, ::-1].swapaxes(0, 1),
    8: lambda a: np.rot90(a, 1),
}


def exif_orientation(path: Path, im=None) -> int:
    """The EXIF orientation (1-8) of an image file (or of ``im``, its open Pillow image): 1 when
    there is none or it cannot be read (a damaged EXIF block is no reason to refuse the art)."""
    from PIL import Image

    try:
        with warnings.catch_warnings():  # Pillow warns of a corrupt EXIF block: it is ignored
            warnings.simplefilter("ignore")
            if im is None:
                with Image.open(path) as opened:
                    value = opened.getexif().get(ORIENTATION_TAG, 1)
            else:
                value = im.getexif().get(ORIENTATION_TAG, 1)
    except Exception:  # noqa: BLE001 - Pillow's EXIF parser on a damaged block
        return 1
    return value if type(value) is int and value in _ORIENT else 1


def oriented(a: np.ndarray, orientation: int) -> np.ndarray:
    """Pixels ``(H, W, ...)`` as stored -> as a viewer shows them for EXIF ``orientation``
    (5-8 swap width and height), contiguous."""
    turn = _ORIENT.get(orientation)
    return a if turn is None else np.ascontiguousarray(turn(a))


def _why(exc: Exception) -> str:
    text = str(exc).strip() or type(exc).__name__
    return text if isinstance(exc, OSError | ValueError | SyntaxError) else f"{type(exc).__name__}: {text}"


def _codes(im) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Pillow image -> sRGB codes (H, W, C) uint8/uint16, or (rgb, alpha) floats for mode F."""
    mode = im.mode
    if "transparency" in im.info and mode in ("L", "RGB", "P"):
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
    The pixels are as a viewer shows them: an EXIF orientation (a phone's JPEG, a PNG's eXIf
    chunk) is applied, so width and height are the shown ones (conventions §3).
    """
    path = require_file(arguments.file_path(path), "an image file", "image file not found")
    if path.suffix.lower() == ".exr":  # a MatCap from Blender (issue 23): diffuse + specular
        from litsphere.core.files.exr import (
            load_exr_source,  # lazy: circular (exr checks sizes here)
        )

        return load_exr_source(path, name, max_pixels)
    try:
        deep = read_png16(path, lambda w, h: check_size(w, h, path, max_pixels))
    except OSError as exc:
        raise InputError(f"cannot read image ({exc.strerror or exc})", path) from exc
    if deep is not None:
        image = SourceImage.from_codes(oriented(deep, exif_orientation(path)), path, name)
    else:
        im = _open(path, max_pixels)
        try:
            turn = exif_orientation(path, im)
            got = _codes(im)
        except Exception as exc:  # noqa: BLE001 - Pillow's conversions of odd modes
            raise InputError(f"cannot read image ({_why(exc)})", path) from exc
        finally:
            im.close()
        if isinstance(got, tuple):
            image = SourceImage(oriented(got[0], turn), oriented(got[1], turn), path=path, name=name)
        else:
            image = SourceImage.from_codes(oriented(got, turn), path, name)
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


def save_png(
    path: str | Path, rgb_linear: np.ndarray, *, bits: int = 8, alpha: np.ndarray | None = None
) -> None:
    """Write linear rgb (H, W, 3) (+ straight alpha (H, W)) as an sRGB PNG, atomically.

    bits : 8 (default) or 16.
    """
    import io

    from PIL import Image

    path = check_output_path(arguments.file_path(path))
    rgb_linear = arguments.image(rgb_linear, "rgb_linear", (3,))
    if alpha is not None:
        alpha = arguments.image(alpha, "alpha", (), planes=False)
        if alpha.shape != rgb_linear.shape[:2]:
            raise ValueError(f"alpha must have shape {rgb_linear.shape[:2]} (that of rgb_linear), "
                             f"got {alpha.shape}")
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
    path = arguments.file_path(path)
    pixels = arguments.image(pixels, "pixels", (3, 4), integer=True)
    atomic_write_bytes(path, encode_pixels(pixels, path))
