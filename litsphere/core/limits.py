"""Bounds on what a file may ask for (issue 9, item 4): no size in a file makes us allocate, loop
or recurse without a bound.

Each bound is what is still meaningful, so a real project never meets one:

- ``blur``: a Gaussian sigma wider than the sphere (sigma > resolution texels) makes the disk one
  flat colour, and its cost grows with sigma (about 5 s at 512² for sigma = 512 on one core).
- planar points: pixel coordinates within ±``MAX_COORDINATE`` (about 100 times the side of the
  largest image a reader accepts); far beyond, the subdivision's arithmetic overflows.
- normals: directions whose length is within [``TOL.zero_normal``, ``MAX_NORMAL_LENGTH``].
- the bake's memory: estimated from the (sub-)sample grid and refused, before anything is
  allocated, when it exceeds what the machine has available.
- project files: at most ``MAX_PROJECT_BYTES`` and nested at most ``MAX_NESTING`` deep (a real
  project nests 6 deep).
"""

from __future__ import annotations

import math
import os
import sys

from litsphere.errors import InputError

MAX_COORDINATE = 1.0e7
MAX_NORMAL_LENGTH = 1.0e6
MAX_PROJECT_BYTES = 256 * 1024 * 1024
MAX_NESTING = 64

#: Peak bytes of a bake per texel of the R² output (the layers, the composite, the pull-push
#: pyramid, the blur's planes and the result), measured with tracemalloc with fill and blur
#: (163 B at 1024², 153 B at 2048²; an 8192² bake was seen at 9.1 GB, 135 B) and rounded up;
#: and per sub-sample of the (R k)² grid of a supersampled bake.
BAKE_BYTES_PER_TEXEL = 192
BAKE_BYTES_PER_SUBSAMPLE = 64
#: Estimates below this are never refused (nor is memory looked up for them).
BAKE_BYTES_ALWAYS_OK = 512 * 1024 * 1024
#: The share of the available memory one bake may take.
BAKE_MEMORY_SHARE = 0.8


def blur_in_bounds(blur: float, resolution: int) -> float:
    """A blur typed into the editor, made one that the file accepts: from 0 to the resolution
    (NaN: 0), rounded to 4 decimals."""
    b = float(blur)
    if math.isnan(b):
        return 0.0
    return round(min(max(b, 0.0), float(resolution)), 4)


def bake_bytes(resolution: int, supersample: int = 1) -> int:
    """Estimated peak bytes of one bake at ``resolution``² with k x k sub-samples."""
    r = int(resolution)
    sub = (r * int(supersample)) ** 2 if supersample > 1 else 0
    return BAKE_BYTES_PER_TEXEL * r * r + BAKE_BYTES_PER_SUBSAMPLE * sub


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation now (Linux: ``MemAvailable``), or None
    where it cannot be read (then no bake is refused)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    if sys.platform != "win32" and hasattr(os, "sysconf"):
        try:
            return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
        except (OSError, ValueError):
            return None
    return None


def gb(n: float) -> str:
    return f"{n / 1e9:.1f} GB"


def check_bake_memory(resolution: int, supersample: int = 1, what: str = "the bake") -> None:
    """Raise InputError before a bake whose estimated memory the machine does not have."""
    need = bake_bytes(resolution, supersample)
    if need <= BAKE_BYTES_ALWAYS_OK:
        return
    have = available_memory()
    if have is None or need <= BAKE_MEMORY_SHARE * have:
        return
    grid = f"{resolution}²" + (f" with {supersample}×{supersample} sub-samples" if supersample > 1 else "")
    raise InputError(
        f"{what} at {grid} needs about {gb(need)} of memory and this machine has "
        f"{gb(have)} available: lower the resolution"
    )
