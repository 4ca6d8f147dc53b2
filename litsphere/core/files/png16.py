"""A reader for 16-bit PNG files, which Pillow reduces to 8 bits (RGB, RGBA, grey + alpha).

Only non-interlaced 16-bit files of colour type 0 (grey), 2 (RGB), 4 (grey + alpha) and
6 (RGBA) are read here; :func:`read_png16` returns None for anything else, and the caller falls
back to Pillow. The size in the header is checked by the caller's ``check_size`` before anything
the size of the image is allocated, and the decompression is bounded by that size (a stream that
inflates beyond it is refused, not followed).

Unfiltering: rows whose filters are None/Sub/Up are done all at once (Sub: a running sum along
each row; Up: a running sum down the columns, restarted at every row that is not Up), whatever
the image's shape. Paeth is Sub on the first row (nothing above) and Up in a one-pixel-wide image
(nothing to the left): those are rewritten so. When a row still uses Average or Paeth (which
depend on the pixel to the left as it is being decoded), the image is decoded along
anti-diagonals (a pixel needs its left, upper and upper-left neighbours, all on earlier
diagonals): W + H - 1 numpy steps of up to min(W, H) pixels, so at most MAX_DIAGONALS of them are
taken (a 1 x 3,000,000 Average file would be ~80 minutes of steps); beyond, the file is refused
by name.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable
from pathlib import Path

import numpy as np

from litsphere.errors import InputError

SIGNATURE = b"\x89PNG\r\n\x1a\n"
CHANNELS = {0: 1, 2: 3, 4: 2, 6: 4}  # PNG colour type -> samples per pixel
#: Most anti-diagonals (W + H - 1) decoded one numpy step each (~30 µs a step: about 2 s);
#: every image of up to 20,000 x 20,000 pixels is within it.
MAX_DIAGONALS = 40_000
NONE, SUB, UP, AVERAGE, PAETH = range(5)


def header(head: bytes) -> tuple[int, int, int, int, int] | None:
    """(width, height, bit depth, colour type, interlace) from a file's first 33 bytes, or None."""
    if len(head) < 33 or head[:8] != SIGNATURE or head[12:16] != b"IHDR":
        return None
    w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", head[16:29])
    return w, h, depth, ctype, interlace


def read_png16(path: Path, check_size: Callable[[int, int], None]) -> np.ndarray | None:
    """(H, W, C) uint16 samples of a 16-bit PNG (C = 1 grey, 2 grey+alpha, 3 RGB, 4 RGBA).

    None when the file is not a non-interlaced 16-bit PNG of those colour types. Raises
    InputError naming the file when it is one but is truncated or corrupt; ``check_size(w, h)``
    raises before the image's memory is allocated.
    """
    with open(path, "rb") as fh:
        info = header(fh.read(33))
        if info is None:
            return None
        w, h, depth, ctype, interlace = info
        if depth != 16 or ctype not in CHANNELS or interlace != 0:
            return None
        check_size(w, h)
        ch = CHANNELS[ctype]
        stride = w * ch * 2
        expected = h * (stride + 1)
        fh.seek(8)
        raw = _inflate_idat(fh, expected, path)
    if len(raw) < expected:
        raise InputError("truncated PNG: the image data ends early", path)
    rows = np.frombuffer(raw, dtype=np.uint8, count=expected).reshape(h, stride + 1)
    kinds = rows[:, 0]
    if kinds.max(initial=0) > 4:
        raise InputError(f"corrupt PNG: unknown row filter {int(kinds.max())}", path)
    data = rows[:, 1:]
    bpp = ch * 2
    kinds = kinds.copy()
    if kinds[0] == PAETH:  # nothing above: the prediction is the left pixel
        kinds[0] = SUB
    if w == 1:  # nothing to the left: Paeth predicts the pixel above
        kinds[kinds == PAETH] = UP
    if np.isin(kinds, (AVERAGE, PAETH)).any():
        if w + h - 1 > MAX_DIAGONALS:
            raise InputError(
                f"a {w}x{h} 16-bit PNG with Average or Paeth row filters is too long and thin "
                f"to decode (width + height at most {MAX_DIAGONALS + 1}); save it with other "
                "filters, or as 8-bit", path)
        out = _unfilter_diagonal(data, kinds, bpp)
    else:
        out = _unfilter_rows(data, kinds, bpp)
    pairs = out.reshape(h, w * ch, 2)
    return ((pairs[..., 0].astype(np.uint16) << 8) | pairs[..., 1]).reshape(h, w, ch)


def _inflate_idat(fh, expected: int, path: Path) -> bytes:
    """The IDAT chunks of an open PNG (after the signature), inflated to at most ``expected``+1 bytes."""
    inflater = zlib.decompressobj()
    parts: list[bytes] = []
    got = 0
    while True:
        head = fh.read(8)
        if len(head) < 8:
            break
        length, kind = struct.unpack(">I", head[:4])[0], head[4:]
        if kind == b"IEND":
            break
        if kind != b"IDAT":
            fh.seek(length + 4, 1)
            continue
        body = fh.read(length)
        fh.read(4)  # CRC
        try:
            piece = inflater.decompress(body, expected + 1 - got)
        except zlib.error as exc:
            raise InputError(f"corrupt PNG image data ({exc})", path) from exc
        parts.append(piece)
        got += len(piece)
        if got > expected:
            raise InputError("corrupt PNG: more image data than the header declares", path)
        if len(body) < length:
            break
    return b"".join(parts)


#: Bytes of filtered rows unfiltered per numpy step by :func:`_unfilter_rows` (its scratch).
ROW_BLOCK_BYTES = 1 << 22


def _unfilter_rows(data: np.ndarray, kinds: np.ndarray, bpp: int) -> np.ndarray:
    """Rows filtered with None (0), Sub (1) or Up (2) only: (H, stride) uint8, a block of about
    ROW_BLOCK_BYTES at a time (a few numpy steps each, whatever the image's shape)."""
    h, stride = data.shape
    out = np.empty_like(data)
    prev = np.zeros(stride, np.uint8)
    rows = max(1, ROW_BLOCK_BYTES // max(stride, 1))
    for r0 in range(0, h, rows):
        r1 = min(h, r0 + rows)
        out[r0:r1] = _unfilter_block(data[r0:r1], kinds[r0:r1], bpp, prev)
        prev = out[r1 - 1]
    return out


def _unfilter_block(data: np.ndarray, kinds: np.ndarray, bpp: int, prev: np.ndarray) -> np.ndarray:
    """(n, stride) rows of None / Sub / Up below the decoded row ``prev`` (stride,); uint8 sums
    wrap mod 256 as the filters do. Up: a running sum down the columns from the last row that is
    not Up (``prev`` counts as one)."""
    n, stride = data.shape
    out = data.copy()
    sub = np.nonzero(kinds == SUB)[0]
    if len(sub):  # running sum of the pixel to the left, along each row
        out[sub] = np.cumsum(data[sub].reshape(len(sub), -1, bpp), axis=1,
                             dtype=np.uint8).reshape(len(sub), stride)
    up = kinds == UP
    if up.any():
        rows = np.concatenate([prev[None], out])  # rows[i + 1] is row i; rows[0] the one above
        total = np.cumsum(rows, axis=0, dtype=np.uint8)
        base = np.maximum.accumulate(np.where(up, 0, np.arange(1, n + 1)))  # last non-Up, in rows
        below = np.zeros_like(out)
        has = base > 0
        below[has] = total[base[has] - 1]
        idx = np.nonzero(up)[0]
        out[idx] = total[idx + 1] - below[idx]
    return out


def _unfilter_diagonal(data: np.ndarray, kinds: np.ndarray, bpp: int) -> np.ndarray:
    """Any mix of the five filters, decoded along anti-diagonals x + y = t (pixel units).

    The decoded bytes live in a buffer with a zero row above and a zero column to the left, so
    the left, upper and upper-left neighbours of every pixel exist; a diagonal of it (and of the
    filtered data) is a strided view: no index arrays.
    """
    h, stride = data.shape
    w = stride // bpp
    cur = np.zeros((h + 1) * (w + 1) * bpp, np.uint8)
    line = np.ascontiguousarray(data).reshape(-1)
    kinds = kinds.astype(np.intp)
    step = w * bpp  # from one pixel of a diagonal to the next, in the padded buffer
    for t in range(w + h - 1):
        y0, y1 = max(0, t - w + 1), min(h - 1, t)
        n = y1 - y0 + 1
        here = (w + 2 + t + y0 * w) * bpp  # padded (y0 + 1, t - y0 + 1)
        a = _diagonal(cur, here - bpp, n, bpp, step).astype(np.int16)  # left
        b = _diagonal(cur, here - (w + 1) * bpp, n, bpp, step).astype(np.int16)  # up
        c = _diagonal(cur, here - (w + 2) * bpp, n, bpp, step).astype(np.int16)  # upper left
        k = kinds[y0 : y1 + 1, None]
        pa, pb, pc = np.abs(b - c), np.abs(a - c), np.abs(a + b - 2 * c)
        paeth = np.where((pa <= pb) & (pa <= pc), a, np.where(pb <= pc, b, c))
        pred = np.choose(k, (np.zeros_like(a), a, b, (a + b) >> 1, paeth))
        src = _diagonal(line, (t + y0 * (w - 1)) * bpp, n, bpp, (w - 1) * bpp)
        _diagonal(cur, here, n, bpp, step)[...] = (src + pred) & 255
    return cur.reshape(h + 1, w + 1, bpp)[1:, 1:].reshape(h, stride)


def _diagonal(buf: np.ndarray, offset: int, n: int, bpp: int, step: int) -> np.ndarray:
    """(n, bpp) view of flat uint8 ``buf``: n runs of bpp bytes, ``step`` bytes apart."""
    return np.lib.stride_tricks.as_strided(buf[offset:], shape=(n, bpp), strides=(step, 1))
