"""Measured properties of the circle capture (issue 10): convergence with density, arc vs half
midpoints, the MatCap round trip, the accuracy of the automatic circle.

Each function measures one property and returns plain records; ``litsphere bench`` shows the
convergence rows (:func:`capture_rows`), ``tools/bench_capture.py`` prints every table, and
``tests/test_capture_*.py`` assert on the same functions at small sizes.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from litsphere.bench.metrics import RIM_RADIUS, interleaved_ms
from litsphere.bench.report import Row
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.files.colour import linear_to_srgb
from litsphere.core.files.images import SourceImage, encode, load_image
from litsphere.core.geometry.circle import (
    DEFAULT_RINGS,
    DEFAULT_SECTORS,
    Circle,
    circle_sphere,
    find_circle,
)
from litsphere.core.geometry.matcap import import_matcap
from litsphere.core.geometry.spheremap import texel_centres
from litsphere.core.geometry.synthetic import analytic_sphere, painted_sphere

#: The issue's range of densities, rings x sectors, 2 x 8 to 16 x 64.
DENSITIES = ((2, 8), (4, 16), (8, 32), (16, 64))
#: The round trip is compared on the disk's inner 95% (radius ≤ 0.95), as the issue asks.
INNER = 0.95


@dataclass(frozen=True)
class Convergence:
    """One density: error of the baked map against the analytic one on the inner disk, in 8-bit
    sRGB steps before rounding (so the rate shows below one step)."""

    rings: int
    sectors: int
    triangles: int
    midpoints: str
    rms: float
    max: float
    rim_rms: float  # the outer ring of the inner disk, radius RIM_RADIUS to INNER
    rim_max: float
    ms: float


def convergence(
    densities: Sequence[tuple[int, int]] = DENSITIES,
    resolution: int = 256,
    art_size: int = 512,
    midpoints: str = "arc",
    repeats: int = 1,
) -> list[Convergence]:
    """Circle captures of :func:`painted_sphere` (radius 0.45·art_size, centred) baked at
    ``resolution``, against :func:`analytic_sphere`, on the inner disk (radius ≤ INNER)."""
    r = 0.45 * art_size
    art = painted_sphere(art_size, r)
    circle = Circle(art_size / 2.0, art_size / 2.0, r)
    truth, _ = analytic_sphere(resolution)
    spheres = [
        circle_sphere("art", circle, k, m, resolution=resolution, midpoints=midpoints)
        for k, m in densities
    ]
    st = BakeSettings(resolution=resolution)
    timed = interleaved_ms(
        [lambda s=s: bake_sphere(s, {"art": art}, st) for s in spheres], repeats, warmup=1
    )
    radius = texel_radius(resolution)
    inner = radius <= INNER
    rim = inner & (radius >= RIM_RADIUS)
    ref = 255.0 * linear_to_srgb(truth)
    out = []
    for (k, m), s, (ms, res) in zip(densities, spheres, timed, strict=True):
        got = 255.0 * linear_to_srgb(res.rgb)
        rms, mx = code_error(got, ref, inner)
        rim_rms, rim_max = code_error(got, ref, rim)
        out.append(Convergence(k, m, len(s.spherical), midpoints, rms, mx, rim_rms, rim_max, ms))
    return out


def texel_radius(resolution: int) -> np.ndarray:
    """Disk radius of every texel centre: (R, R) float64."""
    xy = texel_centres(resolution)
    return np.hypot(xy[..., 0], xy[..., 1])


def code_error(codes: np.ndarray, reference: np.ndarray, mask: np.ndarray) -> tuple[float, float]:
    """(RMS, max) difference of two images (H, W, C) in 0..255 units over mask (H, W)."""
    d = codes[mask].astype(np.float64) - reference[mask].astype(np.float64)
    return float(np.sqrt(np.mean(d**2))), float(np.abs(d).max())


@dataclass(frozen=True)
class RoundTrip:
    """A MatCap imported, baked at its own size: 8-bit RMS and max over the inner disk."""

    name: str
    rings: int
    sectors: int
    rms: float
    max: float
    ms: float


def matcap_round_trip(
    path: str | Path, rings: int = DEFAULT_RINGS, sectors: int = DEFAULT_SECTORS
) -> RoundTrip:
    """import_matcap -> bake at the MatCap's own size -> compare its 8-bit codes with the file's
    (the centred side x side square of a non-square file) on the inner disk."""
    m = import_matcap(path, rings=rings, sectors=sectors)
    s = m.sphere
    st = BakeSettings.for_sphere(s)
    ((ms, res),) = interleaved_ms([lambda: bake_sphere(s, {m.key: m.source}, st)])
    side = s.resolution
    w, h = m.source.size
    x0, y0 = (w - side) // 2, (h - side) // 2
    original = encode(m.source.rgb[y0 : y0 + side, x0 : x0 + side])
    rms, mx = code_error(encode(res.rgb), original, texel_radius(side) <= INNER)
    return RoundTrip(Path(path).stem, rings, sectors, rms, mx, ms)


@dataclass(frozen=True)
class CircleTrial:
    """The automatic circle on a painted sphere of known circle (pixels)."""

    size: int
    truth: Circle
    found: Circle
    method: str  # "alpha" (transparent background) or "edges" (composited over a background)

    @property
    def centre_error(self) -> float:
        return float(np.hypot(self.found.cx - self.truth.cx, self.found.cy - self.truth.cy))

    @property
    def radius_error(self) -> float:
        return float(self.found.r - self.truth.r)


def background(size: int, rng: np.random.Generator) -> np.ndarray:
    """A random background (size, size, 3) linear: a tinted gradient with a little noise."""
    yy, xx = np.mgrid[0:size, 0:size] / size
    a, b = rng.uniform(0.0, 1.0, 3), rng.uniform(0.0, 1.0, 3)
    t = (xx * np.cos(rng.uniform(0, 6.3)) + yy * np.sin(rng.uniform(0, 6.3)))[..., None]
    bg = a + (b - a) * np.clip(t, 0.0, 1.0) + rng.normal(0.0, 0.01, (size, size, 3))
    return np.clip(bg, 0.0, 1.0)


def circle_trials(
    count: int, seed: int = 0, sizes: tuple[int, int] = (160, 640)
) -> list[CircleTrial]:
    """``count`` painted spheres at random sizes, radii (15..45% of the side) and centres (wholly
    inside the image), each found twice: on its alpha mask and composited over a random
    background (edges)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        size = int(rng.integers(*sizes))
        r = float(rng.uniform(0.15, 0.45) * size)
        cx, cy = (float(rng.uniform(r + 1, size - r - 1)) for _ in range(2))
        art = painted_sphere(size, r, (cx, cy))
        truth = Circle(cx, cy, r)
        out.append(CircleTrial(size, truth, find_circle(art), "alpha"))
        a = art.alpha[..., None]
        flat = SourceImage(art.rgb * a + background(size, rng) * (1 - a), np.ones((size, size)))
        out.append(CircleTrial(size, truth, find_circle(flat), "edges"))
    return out


def art_circles(folder: str | Path) -> Iterator[tuple[str, tuple[int, int], Circle, str]]:
    """The automatic circle of every PNG in ``folder``: (name, (w, h), circle, method)."""
    for path in sorted(Path(folder).glob("*.png")):
        img = load_image(path)
        yield path.stem, img.size, find_circle(img), "edges" if img.opaque else "alpha"


def capture_rows(quick: bool, repeats: int) -> Iterator[Row]:
    """Rows for ``litsphere bench``: :func:`convergence` with arc and with half midpoints, the
    issue's densities and the default one (the row the times are relative to)."""
    dens = sorted({*(DENSITIES[:3] if quick else DENSITIES), (DEFAULT_RINGS, DEFAULT_SECTORS)})
    for mid in ("arc", "half"):
        for c in convergence(dens, midpoints=mid, repeats=repeats):
            yield Row(
                f"circle capture, {mid} midpoints",
                f"{c.rings}×{c.sectors} ({c.triangles} tri)",
                (c.rings, c.sectors) == (DEFAULT_RINGS, DEFAULT_SECTORS),
                c.rms,
                c.max,
                c.rim_rms,
                c.rim_max,
                c.ms,
                "painted sphere 256², disk r ≤ 0.95 (rim 0.9–0.95), vs analytic",
            )
