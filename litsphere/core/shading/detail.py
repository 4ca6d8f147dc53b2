"""Split a lit sphere into a smooth lighting layer and the detail that remains (paper §5).

The paper's future work: a lit sphere captured from textured art carries brush strokes that
"swim" when the model turns, because every lookup is by the view-space normal. Separating the
low-frequency lighting from the detail lets a renderer look the two up in different frames
(:mod:`litsphere.render.features`, ``stick``).

- **Lighting**: a least-squares fit over the disk's texels of the functions of the normal of
  spherical-harmonic order <= ``order`` (on the hemisphere, ``P_a(x) P_b(y)`` with a + b <=
  order and ``z P_a(x) P_b(y)`` with a + b < order: the same span as the (order + 1)² real
  spherical harmonics there, since z² = 1 - x² - y²). Every texel weighs the same: the screen
  area it covers on an orthographic sphere. Order 12 was chosen by
  ``tools/detail_split_study.py`` (docs/detail.md): on a synthetic sphere with known lighting
  (a 6° highlight included) plus brush-sized detail it recovers both best among orders 2-16 and
  angular blurs of 3-20°.
- **Detail**: the difference in linear light, ``detail = original - lighting``: always
  invertible, bounded in [-1, 1] (a ratio blows up where the lighting is dark).

Files: the lighting is an 8-bit sRGB PNG (a MatCap of its own); the detail is computed against
the lighting *as stored in 8 bits* and written as a 16-bit PNG of ``0.5 + 0.5 · detail``, so
``lighting + detail`` gives the original back within 1/255 (tested on real MatCaps and bakes).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.polynomial import legendre

from litsphere.core.files.colour import linear_to_srgb8, srgb8_to_linear
from litsphere.core.files.images import load_sphere_png, save_png
from litsphere.core.geometry.spheremap import texel_normals
from litsphere.errors import InputError
from litsphere.tolerances import TOL

#: Spherical-harmonic order of the lighting layer (chosen by tools/detail_split_study.py).
DEFAULT_ORDER = 12
MAX_ORDER = 24
#: At most this many disk texels enter the fit (a regular subset): the lighting is smooth.
FIT_POINTS = 8000


@dataclass
class SplitSphere:
    """A lit sphere as lighting + detail, both ``(R, R, 3) float32`` linear light.

    ``lighting`` is in [0, 1] (it is exactly what its 8-bit PNG holds); ``detail`` in [-1, 1];
    ``lighting + detail`` is the original sphere.
    """

    lighting: np.ndarray
    detail: np.ndarray
    order: int

    def recombine(self) -> np.ndarray:
        """``lighting + detail`` clipped to [0, 1]: (R, R, 3) float32."""
        return np.clip(self.lighting + self.detail, 0.0, 1.0).astype(np.float32)


def basis(normals: np.ndarray, order: int) -> np.ndarray:
    """The fit's functions at unit normals: (..., 3) -> (..., (order + 1)²) float64."""
    n = np.asarray(normals, dtype=np.float64)
    px = legendre.legvander(n[..., 0], order)  # (..., order + 1)
    py = legendre.legvander(n[..., 1], order)
    out = np.empty(n.shape[:-1] + ((order + 1) ** 2,))
    k = 0
    for a in range(order + 1):
        for b in range(order + 1 - a):
            np.multiply(px[..., a], py[..., b], out=out[..., k])
            k += 1
    for a in range(order):
        for b in range(order - a):
            np.multiply(px[..., a], py[..., b], out=out[..., k])
            out[..., k] *= n[..., 2]
            k += 1
    return out


def _check(rgb: np.ndarray, order: int) -> np.ndarray:
    img = np.asarray(rgb, dtype=np.float32)
    if img.ndim != 3 or img.shape[2] < 3 or img.shape[0] != img.shape[1]:
        raise ValueError(f"rgb must have shape (R, R, 3), got {img.shape}")
    if not np.all(np.isfinite(img[..., :3])):
        raise ValueError("rgb holds NaN or infinite values")
    if not 0 <= int(order) <= MAX_ORDER:
        raise ValueError(f"order must be from 0 to {MAX_ORDER}, got {order!r}")
    return img[..., :3]


def fit_lighting(rgb: np.ndarray, order: int = DEFAULT_ORDER) -> np.ndarray:
    """The smooth lighting layer of a lit sphere: (R, R, 3) -> (R, R, 3) float32 in [0, 1].

    Outside the disk it is the fit at the rim normal in the same direction (as the fill
    extends the disk), so the detail there is what the fill put outside, and stays small.
    """
    img = _check(rgb, order)
    r = img.shape[0]
    n, inside = texel_normals(r)
    rows, cols = np.nonzero(inside)
    step = max(1, int(np.ceil(len(rows) / FIT_POINTS)))
    pick = slice(None, None, step)
    a = basis(n[rows[pick], cols[pick]], order)
    b = img[rows[pick], cols[pick]].astype(np.float64)
    # Ridge damping, relative to the matrix's scale: keeps the rim of high orders from ringing.
    gram = a.T @ a
    gram[np.diag_indices_from(gram)] += TOL.detail_ridge * np.trace(gram) / len(gram)
    coef = np.linalg.solve(gram, a.T @ b)  # ((order + 1)², 3)
    out = _evaluate_grid(coef, order, r)
    # Outside the disk the normal is the rim's in the same direction: a function of the angle
    # alone, so the fit is evaluated along the rim once (8R angles) and interpolated.
    outside = ~inside
    rim_angles = np.linspace(-np.pi, np.pi, 8 * r + 1)
    rim = basis(np.stack([np.cos(rim_angles), np.sin(rim_angles), 0.0 * rim_angles], -1),
                order) @ coef
    phi = np.arctan2(n[outside][:, 1], n[outside][:, 0])
    out[outside] = np.stack([np.interp(phi, rim_angles, rim[:, c]) for c in range(3)], -1)
    return np.clip(out, 0.0, 1.0).astype(np.float32)


def _evaluate_grid(coef: np.ndarray, order: int, r: int) -> np.ndarray:
    """The fit at every texel's disk normal, separably: x depends on the column only, y on the
    row only. coef ((order + 1)², 3) -> (R, R, 3) float64 (outside the disk: not meaningful)."""
    n, _ = texel_normals(r)
    c = 2.0 * (np.arange(r) + 0.5) / r - 1.0
    px = legendre.legvander(c, order)  # (R, order + 1), columns
    py = legendre.legvander(-c, order)  # rows: y = 1 - 2v
    plain = np.zeros((order + 1, order + 1, 3))
    withz = np.zeros((order + 1, order + 1, 3))
    k = 0
    for a in range(order + 1):
        for b in range(order + 1 - a):
            plain[a, b] = coef[k]
            k += 1
    for a in range(order):
        for b in range(order - a):
            withz[a, b] = coef[k]
            k += 1
    grid = np.einsum("ia,abc,jb->jic", px, plain, py, optimize=True)
    grid += n[..., 2:3] * np.einsum("ia,abc,jb->jic", px, withz, py, optimize=True)
    return grid


def split_sphere(rgb: np.ndarray, order: int = DEFAULT_ORDER) -> SplitSphere:
    """Lighting (rounded to what an 8-bit sRGB PNG holds) and detail = original - lighting."""
    img = _check(rgb, order)
    lighting = srgb8_to_linear(linear_to_srgb8(fit_lighting(img, order)))
    detail = (np.clip(img, 0.0, 1.0) - lighting).astype(np.float32)
    return SplitSphere(lighting, detail, int(order))


def detail_paths(path: str | Path) -> tuple[Path, Path]:
    """``x.png`` -> (``x_lighting.png``, ``x_detail.png``) beside it."""
    p = Path(path)
    stem = p.name[: -len(p.suffix)] if p.suffix else p.name
    return p.with_name(f"{stem}_lighting.png"), p.with_name(f"{stem}_detail.png")


def save_split(path: str | Path, split: SplitSphere,
               paths: tuple[Path, Path] | None = None) -> tuple[Path, Path]:
    """Write the two PNGs of :func:`detail_paths` (or ``paths``: the lighting's and the
    detail's, e.g. made distinct by ``filenames.derived_paths``) (lighting 8-bit sRGB, detail
    16-bit as ``0.5 + 0.5 · detail``, sRGB-encoded like any PNG); returns their paths."""
    light_path, detail_path = detail_paths(path) if paths is None else paths
    save_png(light_path, split.lighting, bits=8)
    save_png(detail_path, 0.5 + 0.5 * split.detail, bits=16)
    return light_path, detail_path


def load_split(lighting_png: str | Path, detail_png: str | Path, order: int = -1) -> SplitSphere:
    """Read the two PNGs of :func:`save_split` back (``order`` is not stored: -1)."""
    lighting = load_sphere_png(lighting_png)
    detail = 2.0 * load_sphere_png(detail_png) - 1.0
    if lighting.shape != detail.shape:
        raise InputError(f"detail is {detail.shape[0]}² but the lighting {lighting.shape[0]}²",
                         detail_png)
    return SplitSphere(lighting, detail.astype(np.float32), order)
