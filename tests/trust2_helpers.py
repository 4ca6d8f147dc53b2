"""Fixtures of the second trust battery (tests/test_trust2_*.py): tiny projects, a CLI in a
subprocess with its own environment and streams, and the one-error-line check."""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image

from litsphere.cli import main

REPO = Path(__file__).resolve().parents[1]


def disk_png(path: Path, size: int = 32, mode: str = "RGB") -> Path:
    """A grey disk on black, ``size`` square: a circle the finder finds."""
    yy, xx = np.mgrid[:size, :size]
    inside = (xx - size / 2 + 0.5) ** 2 + (yy - size / 2 + 0.5) ** 2 < (0.4 * size) ** 2
    a = np.zeros((size, size, 3), np.uint8)
    a[inside] = (200, 150, 100)
    Image.fromarray(a).convert(mode).save(path)
    return path


def tiny_project(folder: Path, names: tuple[str, ...] = ("a",), resolution: int = 16) -> Path:
    """A project in ``folder`` with one 2-ring x 6-sector circle capture per name (same art)."""
    art = disk_png(folder / "art.png")
    seed = folder / "seed.json"
    rc = main(["capture", str(art), "-o", str(seed), "--circle", "16,16,12", "--rings", "2",
               "--sectors", "6", "--resolution", str(resolution), "--name", "seed"])
    assert rc == 0
    data = json.loads(seed.read_text())
    seed.unlink()
    one = data["spheres"].pop("seed")
    data["spheres"] = {n: copy.deepcopy(one) for n in names}
    path = folder / "p.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def run_cli(args: list[str], cwd: Path | None = None, env: dict | None = None, stdout=None,
            stderr=None, timeout: float = 120) -> subprocess.CompletedProcess:
    """``litsphere ARGS`` in a fresh interpreter (its own locale, streams, limits)."""
    full = {**os.environ, **(env or {})}
    full["PYTHONPATH"] = str(REPO) + os.pathsep + full.get("PYTHONPATH", "")
    return subprocess.run(
        [sys.executable, "-c", "import sys; from litsphere.cli import main; sys.exit(main())",
         *map(str, args)],
        cwd=cwd, env=full, timeout=timeout,
        stdout=subprocess.PIPE if stdout is None else stdout,
        stderr=subprocess.PIPE if stderr is None else stderr,
    )


def error_lines(text: str | bytes) -> list[str]:
    if isinstance(text, bytes):
        text = text.decode("utf-8", "replace")
    return [ln for ln in text.splitlines() if ln.startswith("error:")]


def assert_one_error(rc: int, err: str | bytes, *words: str) -> str:
    """Exit 2, exactly one ``error:`` line, no usage block or traceback, naming ``words``."""
    if isinstance(err, bytes):
        err = err.decode("utf-8", "replace")
    lines = error_lines(err)
    assert rc == 2, (rc, err)
    assert len(lines) == 1, err
    assert "usage:" not in err and "Traceback" not in err and "internal error" not in err, err
    assert len(lines[0]) < 600, lines[0][:300]  # a value of 5000 digits is cut, not echoed
    for w in words:
        assert w.lower() in lines[0].lower(), (w, lines[0])
    return lines[0]


def thin_png16(w: int, h: int, kind: int, ch: int = 3, seed: int | None = 0) -> tuple[bytes, np.ndarray]:
    """A 16-bit PNG of one row (h == 1) or one column (w == 1) with every row filtered ``kind``
    (0-4), made without a loop over rows; (its bytes, its samples (H, W, ch) uint16): random
    samples, or with ``seed`` None a slow ramp (a file of a few kB, like a planted one)."""
    import zlib

    from png_helpers import SIGNATURE, chunk, ihdr

    assert w == 1 or h == 1
    if seed is None:
        samples = np.broadcast_to((np.arange(w * h) // 4096 % 65536).astype(np.uint16).reshape(
            h, w, 1), (h, w, ch)).copy()
    else:
        samples = np.random.default_rng(seed).integers(0, 65536, size=(h, w, ch), dtype=np.uint16)
    bpp = 2 * ch
    x = samples.astype(">u2").reshape(h, w * bpp // 2).view(np.uint8).reshape(h, w * bpp)
    x = x.astype(np.int32)
    left = np.zeros_like(x)
    left[:, bpp:] = x[:, :-bpp]
    up = np.zeros_like(x)
    up[1:] = x[:-1]
    # one row: nothing above (Paeth = Sub); one column: nothing to the left (Paeth = Up)
    pred = {0: 0, 1: left, 2: up, 3: (left + up) >> 1, 4: left if h == 1 else up}[kind]
    f = ((x - pred) & 255).astype(np.uint8)
    raw = np.concatenate([np.full((h, 1), kind, np.uint8), f], axis=1).tobytes()
    ctype = {1: 0, 2: 4, 3: 2, 4: 6}[ch]
    body = zlib.compress(raw, 9)
    return SIGNATURE + ihdr(w, h, 16, ctype) + chunk(b"IDAT", body) + chunk(b"IEND", b""), samples


def exif_bytes(orientation) -> bytes:
    """An EXIF block holding only ``orientation`` (as Pillow writes it, ``Exif\\0\\0`` first)."""
    from PIL import Image

    e = Image.Exif()
    e[0x0112] = orientation
    return e.tobytes()
