"""Bounds on what a file may ask for (issue 9, item 4): no size in a file makes us allocate, loop
or recurse without a bound.

Each bound is what is still meaningful, so a real project never meets one:

- ``blur``: a Gaussian sigma wider than the sphere (sigma > resolution texels) makes the disk one
  flat colour, and its cost grows with sigma (about 5 s at 512² for sigma = 512 on one core).
- planar points: pixel coordinates within ±``MAX_COORDINATE`` (about 100 times the side of the
  largest image a reader accepts); far beyond, the subdivision's arithmetic overflows.
- normals: directions whose length is within [``TOL.zero_normal``, ``MAX_NORMAL_LENGTH``].
- the bake's memory: estimated from the (sub-)sample grid, the fill and the blur (its scratch
  bounded by R², :func:`blur_scratch_bytes`), and refused, before anything is allocated, when
  it exceeds what the machine has available now.
- project files: at most ``MAX_PROJECT_BYTES`` and nested at most ``MAX_NESTING`` deep (a real
  project nests 6 deep).
"""

from __future__ import annotations

from litsphere.core.baking import blur_fft, headroom, parallel
from litsphere.core.projectfile import schema
from litsphere.errors import InputError

MAX_COORDINATE = schema.MAX_COORDINATE
MAX_NORMAL_LENGTH = schema.MAX_NORMAL_LENGTH
MAX_PROJECT_BYTES = 256 * 1024 * 1024
MAX_NESTING = 64

#: Peak bytes of a bake per texel of the R² output, measured with tracemalloc (which counts
#: zeroed pages not yet touched, so it bounds the resident size) at 1024² and 2048² on the numpy
#: path, the hungrier one: the layers, composite and result (90 B with fill "none"), plus the
#: pull-push pyramid, plus the blur's planes (99 B in all with fill and blur since the one-shot
#: bake keeps no caches); each rounded up by about 10%. A supersampled bake adds its (R k)²
#: grid of sub-samples (86 B per sub-sample at 1024², k = 2, all in). The compiled path, which
#: keeps no layers, peaks at 32-80 B per texel, under every estimate (tests/test_trust_project.py).
BAKE_BYTES_BASE = 96
BAKE_BYTES_FILL = 14
BAKE_BYTES_BLUR = 14
BAKE_BYTES_PER_SUBSAMPLE = 72
#: Estimates below this are never refused (nor is memory looked up for them).
BAKE_BYTES_ALWAYS_OK = 512 * 1024 * 1024


def blur_in_bounds(blur: float, resolution: int) -> float:
    """A blur typed into the editor, made one that the file accepts: from 0 to the resolution
    (NaN: 0), rounded to 4 decimals; the bound is ``schema.blur_at``'s."""
    return round(schema.blur_at(blur, resolution), 4)


def blur_scratch_bytes(resolution: int, sigma: float, threads: int | None = None) -> int:
    """The blur's scratch: for the compiled direct sum (``compiled.gaussian``) per thread
    2·radius + 3 rows of R + 2·radius + 72 float64, radius = int(4σ + 0.5), which grows as
    σ·(R + 8σ); above ``blur_fft.WIDE_RADIUS`` the FFT's batch and line copies (bounded by R²)."""
    if not sigma > 0:
        return 0
    radius = blur_fft.gaussian_radius(sigma)
    if blur_fft.is_wide(radius):  # by FFT: a batch of spectra, the lines of 3 planes twice
        return blur_fft.BATCH_BYTES + 2 * 3 * 4 * int(resolution) ** 2
    k = parallel.threads() if threads is None else int(threads)
    return k * 8 * (2 * radius + 3) * (int(resolution) + 2 * radius + 72)


def bake_bytes(resolution: int, supersample: int = 1, fill: bool = True,
               blur: bool | float = True) -> int:
    """Estimated peak bytes of one bake at ``resolution``² with k x k sub-samples, with a hole
    fill (pull-push or nearest) and a blur or without; ``blur`` a sigma (texels) adds the
    blur's scratch (:func:`blur_scratch_bytes`)."""
    r = int(resolution)
    per_texel = BAKE_BYTES_BASE + BAKE_BYTES_FILL * bool(fill) + BAKE_BYTES_BLUR * bool(blur)
    sub = (r * int(supersample)) ** 2 if supersample > 1 else 0
    scratch = 0 if isinstance(blur, bool) else blur_scratch_bytes(r, blur)
    return per_texel * r * r + BAKE_BYTES_PER_SUBSAMPLE * sub + scratch


def available_memory() -> int | None:
    """Bytes this process may still allocate now: the lowest of MemAvailable, its address-space
    limit's headroom and its cgroup's (``core.headroom``), or None where none can be read (then
    no bake is refused)."""
    return headroom.headroom()[0]


def gb(n: float) -> str:
    return f"{n / 1e9:.1f} GB"


def check_bake_memory(settings, what: str = "the bake") -> None:
    """Raise InputError before a bake (``core.bake.BakeSettings``) whose estimated memory this
    process cannot have now (free memory, its address-space limit, its cgroup's limit)."""
    resolution, supersample = int(settings.resolution), int(settings.supersample)
    blur = float(settings.blur)
    need = bake_bytes(resolution, supersample, settings.fill != "none", blur)
    if need <= BAKE_BYTES_ALWAYS_OK:
        return
    have = available_memory()
    if have is None or need <= have:
        return
    limit = headroom.headroom()[1] or "available on this machine"
    grid = f"{resolution}²" + (f" with {supersample}×{supersample} sub-samples" if supersample > 1 else "")
    raise InputError(
        f"{what} at {grid} needs about {gb(need)} of memory and {gb(have)} is {limit}: "
        "lower the resolution"
    )
