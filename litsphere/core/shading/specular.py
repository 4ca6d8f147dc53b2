"""Split a lit sphere into a diffuse and a specular pass (issue 23; Blender Workbench's two-pass
MatCaps, after Zubiaga et al. 2015's low/high-frequency decomposition).

All in linear light, ``(R, R, 3) float32``. The diffuse is *predicted* one of two ways, each a
fit re-weighted ``iterations`` times by asymmetric least squares (texels more than ``OUTLIER``
robust scales above it weigh ``ABOVE``: the fit settles on the lower envelope, under the
highlights):

- **dichromatic** (:func:`fit_chroma`): a white highlight leaves the chroma as it is, so the
  diffuse's brightness is fitted as an affine function of the chroma (exact for an ambient and
  one or two coloured Lambert lights);
- **spherical harmonics** (:func:`fit_diffuse`): the functions of order <= ``order``
  (:func:`litsphere.core.shading.detail.basis`, the (order + 1)² functions that span the real SH of
  degree <= order on the hemisphere), for grey art, where the chroma says nothing;

``method="auto"`` takes the dichromatic one unless its residual is much the larger. Then:

- **specular**: grey (a white lobe, as Workbench adds it to any tint): the excess over the
  prediction less ``threshold`` robust scales, never negative;
- **diffuse** ``= sphere - specular``, so ``diffuse + specular`` is the lit sphere (to float32
  rounding); its own SH fit over the whole sphere is kept (``coef``, :func:`fit_sphere`) so a
  renderer can turn it (:mod:`litsphere.core.shading.light`).

Measured in ``litsphere bench`` (section *split*, :mod:`litsphere.bench.split`) against spheres
painted as Lambert + ambient + a white Blinn-Phong lobe and captured like any art.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from litsphere.core.geometry.spheremap import texel_normals
from litsphere.core.shading.detail import FIT_POINTS, _evaluate_grid, basis
from litsphere.tolerances import TOL

#: Order and robust iterations of the diffuse fit (chosen by the bench's *split* section).
DEFAULT_ORDER = 4
DEFAULT_ITERATIONS = 20
MAX_ORDER = 16
MAX_ITERATIONS = 50
#: Residuals above this many robust scales weigh ABOVE in the next iteration.
OUTLIER = 2.0
ABOVE = 0.01
#: "auto" takes the dichromatic fit unless its robust residual is this many times the SH fit's
#: (its prediction multiplies the noise by about |β|; grey art's residual is the shading itself).
CHROMA_SLACK = 3.0
#: The back of the sphere, which no lit sphere shows, is fitted to the diffuse's shadow (its
#: 1st percentile per channel) with this weight, so a turned light finds shade there rather
#: than a polynomial's extrapolation (without it the turned diffuse at 60 deg was off by RMS
#: 168 linear x 255 on a front-lit case).
BACK_WEIGHT = 0.03
SHADOW_PERCENTILE = 1.0
#: The specular starts this many robust scales above the prediction.
DEFAULT_THRESHOLD = 1.0


@dataclass
class DiffuseSpecular:
    """The two passes, ``(R, R, 3) float32`` linear each; ``coef ((order + 1)², 3)`` is the
    diffuse fit (:func:`litsphere.core.shading.detail.basis`); ``diffuse + specular`` is the sphere."""

    diffuse: np.ndarray
    specular: np.ndarray
    coef: np.ndarray | None = None
    order: int = -1

    def combined(self) -> np.ndarray:
        """``diffuse + specular``: (R, R, 3) float32."""
        return (self.diffuse + self.specular).astype(np.float32)

    def tinted(self, colour) -> np.ndarray:
        """Workbench's shading, ``diffuse · colour + specular``; colour (3,) linear."""
        c = np.asarray(colour, dtype=np.float32).reshape(1, 1, 3)
        return (self.diffuse * c + self.specular).astype(np.float32)


def _check(rgb: np.ndarray, order: int, iterations: int) -> np.ndarray:
    img = np.asarray(rgb, dtype=np.float32)
    if img.ndim != 3 or img.shape[2] < 3 or img.shape[0] != img.shape[1]:
        raise ValueError(f"rgb must have shape (R, R, 3), got {img.shape}")
    if not np.all(np.isfinite(img[..., :3])):
        raise ValueError("rgb holds NaN or infinite values")
    if isinstance(order, bool) or not 0 <= int(order) <= MAX_ORDER:
        raise ValueError(f"order must be from 0 to {MAX_ORDER}, got {order!r}")
    if isinstance(iterations, bool) or not 0 <= int(iterations) <= MAX_ITERATIONS:
        raise ValueError(f"iterations must be from 0 to {MAX_ITERATIONS}, got {iterations!r}")
    return np.clip(img[..., :3], 0.0, None)


def _scale(res: np.ndarray) -> float:
    """A robust scale of the residuals below the fit (1.4826 · median |r|: the highlights lie
    above it), never below about the 8-bit quantum."""
    below = res[res <= 0.0]
    m = float(np.median(-below)) if len(below) else 0.0
    return max(1.4826 * m, TOL.split_floor)


def _weights(res: np.ndarray, s: float) -> np.ndarray:
    """Asymmetric least squares (Eilers' baseline): texels more than ``OUTLIER`` scales above
    the fit weigh ``ABOVE``, the rest 1, so the fit settles on the lower envelope."""
    return np.where(res > OUTLIER * s, ABOVE, 1.0)


def fit_diffuse(rgb: np.ndarray, order: int = DEFAULT_ORDER,
                iterations: int = DEFAULT_ITERATIONS) -> tuple[np.ndarray, float]:
    """The robust fit: (coef ((order + 1)², 3) float64, the robust scale of its residual)."""
    img = _check(rgb, order, iterations)
    n, inside = texel_normals(img.shape[0])
    rows, cols = np.nonzero(inside)
    step = max(1, int(np.ceil(len(rows) / FIT_POINTS)))
    a = basis(n[rows[::step], cols[::step]], int(order))  # (P, K)
    b = img[rows[::step], cols[::step]].astype(np.float64)  # (P, 3)
    w = np.ones(len(a))
    ridge = TOL.detail_ridge
    for it in range(int(iterations) + 1):
        aw = a * w[:, None]
        gram = aw.T @ a
        gram[np.diag_indices_from(gram)] += ridge * np.trace(gram) / len(gram)
        coef = np.linalg.solve(gram, aw.T @ b)
        res = (b - a @ coef).min(axis=1)  # the grey part above the fit
        s = _scale(res)
        if it < int(iterations):
            w = _weights(res, s)
    return coef, s


#: The two ways of predicting the diffuse (:func:`split_specular`'s ``method``).
METHODS = ("auto", "chroma", "sh")
#: An orthonormal basis of the chroma plane (perpendicular to grey, (1, 1, 1)).
_CHROMA = np.array([[1.0, -1.0, 0.0], [1.0, 1.0, -2.0]]) / np.array([[2**0.5], [6**0.5]])


def fit_chroma(rgb: np.ndarray, iterations: int = DEFAULT_ITERATIONS) -> tuple[np.ndarray, float]:
    """The dichromatic fit (Shafer 1985; the specular-free image of Tan and Ikeuchi 2005): a
    white specular leaves the chroma ``c = rgb - mean(rgb)`` as it is, so the diffuse's mean is
    predicted from it, ``mean(D) = α + β·q`` with q the chroma's two coordinates, fitted with
    the highlights down-weighted as in :func:`fit_diffuse`. Exact for ambient plus one or two
    coloured Lambert lights; degenerate for grey art (its robust scale then says so).

    Returns (abc (3,) float64 = α, β₁, β₂; the robust scale of the residual)."""
    img = _check(rgb, 0, iterations)
    _, inside = texel_normals(img.shape[0])
    x = img[inside].astype(np.float64)
    x = x[:: max(1, int(np.ceil(len(x) / FIT_POINTS)))]
    m = x.mean(axis=1)
    a = np.concatenate([np.ones((len(x), 1)), x @ _CHROMA.T], axis=1)  # (P, 3)
    w = np.ones(len(x))
    for it in range(int(iterations) + 1):
        aw = a * w[:, None]
        gram = aw.T @ a
        gram[np.diag_indices_from(gram)] += TOL.detail_ridge * np.trace(gram) / 3.0
        abc = np.linalg.solve(gram, aw.T @ m)
        res = m - a @ abc
        s = _scale(res)
        if it < int(iterations):
            w = _weights(res, s)
    return abc, s


def split_specular(rgb: np.ndarray, order: int = DEFAULT_ORDER,
                   iterations: int = DEFAULT_ITERATIONS,
                   threshold: float = DEFAULT_THRESHOLD, method: str = "auto") -> DiffuseSpecular:
    """Diffuse and specular passes of a lit sphere ``rgb (R, R, 3)`` linear (module doc).

    ``method``: "sh" predicts the diffuse by the robust SH fit, "chroma" by the dichromatic fit
    (:func:`fit_chroma`), "auto" by whichever leaves the smaller robust residual. The specular
    is the grey excess over the prediction; the returned ``coef`` is always an SH fit of the
    diffuse (what :mod:`litsphere.core.shading.light` turns). Outside the disk (the fill's texels) the
    specular is 0 and the diffuse is the sphere."""
    img = _check(rgb, order, iterations)
    if not (np.isfinite(threshold) and threshold >= 0.0):
        raise ValueError(f"threshold must be a finite number >= 0, got {threshold!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    r = img.shape[0]
    _, inside = texel_normals(r)
    coef, s = fit_diffuse(img, order, iterations) if method != "chroma" else (None, np.inf)
    abc, sc = fit_chroma(img, iterations) if method != "sh" else (None, np.inf)
    chroma = sc <= CHROMA_SLACK * s
    if chroma:
        pred = abc[0] + img @ _CHROMA.T @ abc[1:]
        excess, s = img.mean(axis=2) - pred, sc
    else:
        excess = (img - _evaluate_grid(coef, int(order), r)).min(axis=2)
    spec = np.clip(excess - threshold * s, 0.0, None)
    spec = np.minimum(spec, img.min(axis=2)) * inside  # diffuse stays >= 0
    specular = np.repeat(spec[..., None], 3, axis=2).astype(np.float32)
    diffuse = (img - specular).astype(np.float32)
    coef = fit_sphere(diffuse, order)
    return DiffuseSpecular(diffuse, specular, coef, int(order))


def fit_sphere(diffuse: np.ndarray, order: int = DEFAULT_ORDER,
               back_weight: float | None = None) -> np.ndarray:
    """The SH fit of a diffuse pass over the whole sphere: its disk's texels, and the mirrored
    normals of the back (z -> -z) held at the pass's shadow with ``back_weight``.
    diffuse (R, R, 3) -> coef ((order + 1)², 3) float64."""
    img = _check(diffuse, order, 0)
    n, inside = texel_normals(img.shape[0])
    rows, cols = np.nonzero(inside)
    step = max(1, int(np.ceil(len(rows) / FIT_POINTS)))
    front = n[rows[::step], cols[::step]]
    b = img[rows[::step], cols[::step]].astype(np.float64)
    shadow = np.percentile(b, SHADOW_PERCENTILE, axis=0)
    back = front * np.array([1.0, 1.0, -1.0])
    a = np.concatenate([basis(front, int(order)), basis(back, int(order))])
    bw = BACK_WEIGHT if back_weight is None else float(back_weight)
    w = np.concatenate([np.ones(len(front)), np.full(len(back), bw)])
    rhs = np.concatenate([b, np.broadcast_to(shadow, b.shape)])
    aw = a * w[:, None]
    gram = aw.T @ a
    gram[np.diag_indices_from(gram)] += TOL.detail_ridge * np.trace(gram) / len(gram)
    return np.linalg.solve(gram, aw.T @ rhs)


def evaluate(coef: np.ndarray, order: int, normals: np.ndarray) -> np.ndarray:
    """The diffuse fit at any unit normals (the back of the sphere too): (..., 3) -> (..., 3)."""
    return basis(normals, order) @ np.asarray(coef, dtype=np.float64)
