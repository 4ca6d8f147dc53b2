"""Writing PNG files byte by byte for the reader tests: 16-bit with any row filters, bad headers."""

from __future__ import annotations

import struct
import zlib

import numpy as np

from litsphere.core.files.png16 import CHANNELS, SIGNATURE


def chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))


def ihdr(w: int, h: int, depth: int = 8, ctype: int = 2) -> bytes:
    return chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, ctype, 0, 0, 0))


def _predict(a: np.ndarray, b: np.ndarray, c: np.ndarray, kind: int) -> np.ndarray:
    """PNG predictor ``kind`` (0..4) from left a, up b, upper-left c (int arrays)."""
    if kind == 0:
        return np.zeros_like(a)
    if kind == 1:
        return a
    if kind == 2:
        return b
    if kind == 3:
        return (a + b) >> 1
    pa, pb, pc = np.abs(b - c), np.abs(a - c), np.abs(a + b - 2 * c)
    return np.where((pa <= pb) & (pa <= pc), a, np.where(pb <= pc, b, c))


def png16_bytes(samples: np.ndarray, kinds: list[int] | None = None) -> bytes:
    """A 16-bit PNG of ``samples (H, W, C) uint16`` (C = 1..4), row filters ``kinds`` (default 0)."""
    h, w, ch = samples.shape
    ctype = {v: k for k, v in CHANNELS.items()}[ch]
    bpp = 2 * ch
    raw = samples.astype(">u2").reshape(h, w * ch).view(np.uint8).reshape(h, w * ch * 2)
    x = raw.astype(np.int32)
    left = np.zeros_like(x)
    left[:, bpp:] = x[:, :-bpp]
    up = np.zeros_like(x)
    up[1:] = x[:-1]
    ul = np.zeros_like(x)
    ul[1:, bpp:] = x[:-1, :-bpp]
    kinds = [0] * h if kinds is None else list(kinds)
    rows = []
    for y in range(h):
        k = kinds[y]
        f = (x[y] - _predict(left[y], up[y], ul[y], k)) & 255
        rows.append(bytes([k]) + f.astype(np.uint8).tobytes())
    body = zlib.compress(b"".join(rows), 6)
    return SIGNATURE + ihdr(w, h, 16, ctype) + chunk(b"IDAT", body) + chunk(b"IEND", b"")


def header_only_png(w: int, h: int, depth: int = 8, ctype: int = 2) -> bytes:
    """A PNG whose header declares w x h, with a tiny (wrong) image data chunk."""
    return SIGNATURE + ihdr(w, h, depth, ctype) + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(
        b"IEND", b"")


def blank_png(w: int, h: int) -> bytes:
    """A complete, valid 1-bit grey PNG of w x h zeros (compressed a row block at a time, so a
    20000² file costs little memory to make)."""
    row = b"\0" * (1 + (w + 7) // 8)
    z = zlib.compressobj(9)
    block = row * max(1, 1_000_000 // len(row))
    rows_per_block = len(block) // len(row)
    parts = []
    done = 0
    while done < h:
        n = min(rows_per_block, h - done)
        parts.append(z.compress(block if n == rows_per_block else row * n))
        done += n
    parts.append(z.flush())
    return SIGNATURE + ihdr(w, h, 1, 0) + chunk(b"IDAT", b"".join(parts)) + chunk(b"IEND", b"")
