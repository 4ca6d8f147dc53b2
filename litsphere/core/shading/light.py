"""The light that moves (issue 23, after Todo, Anjyo and Yokoyama 2013): a lit sphere's
lighting turned relative to the camera, by yaw and pitch in degrees.

A lit sphere is split (:mod:`litsphere.core.shading.specular`) and each pass turns its own way:

- **diffuse**: turns as a whole: the turned diffuse at n is the pass at ``m = Lᵀ n`` (L the
  light's rotation; bilinear) where m faces the viewer, and past the rim, where the lit sphere
  holds nothing, its spherical-harmonic fit f (:func:`core.specular.fit_sphere`, a polynomial
  in the normal, defined on the whole sphere) at m, blended into over ``0 <= m.z < BAND``.
  (Keeping the pass's misfit ``diffuse - f`` fixed in the view instead, and turning f alone,
  measured 2-3x worse at 15-30°: the misfit sits at the terminator, which moves.)
- **specular**: the lobe moves with the half vector. Its peak normal h₀ (the specular's
  weighted mean direction) gives the captured light ``l₀ = reflect(-v, h₀)``; the turned light
  ``L l₀`` gives ``h = normalize(L l₀ + v)``, and the turned specular at n is the captured one at
  ``Q n``, Q the shortest rotation taking h to h₀ (exact for a lobe that depends on n·h alone,
  as Blinn-Phong's). Normals ``Q n`` on the back read 0.

At 0, 0 both passes are returned as they are: the lit sphere as captured. This is all numpy on
the lit sphere's texels, done once per light setting: a renderer draws the turned passes as
any lit sphere, so a scene with no light control runs no code for it.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from litsphere.core.geometry.spheremap import texel_centres, xy_to_normal
from litsphere.core.shading.specular import DiffuseSpecular, evaluate

VIEW = np.array([0.0, 0.0, 1.0])
#: Width (in m.z) of the band where the turned diffuse passes from the pass into its fit.
BAND = 0.1
#: Largest |yaw| and |pitch| in degrees.
MAX_ANGLE = 180.0


def light_rotation(yaw: float, pitch: float) -> np.ndarray:
    """(3, 3) float64: the light turned by ``yaw`` about the view's up axis (+: towards +x, the
    right) then by ``pitch`` about its x axis (+: upwards, towards +y), in degrees."""
    for name, v in (("yaw", yaw), ("pitch", pitch)):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) \
                or not math.isfinite(v) or abs(v) > MAX_ANGLE:
            raise ValueError(f"{name} must be a finite angle in degrees, |{name}| <= "
                             f"{MAX_ANGLE:g}, got {v!r}")
    a, b = math.radians(yaw), math.radians(pitch)
    ry = np.array([[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0],
                   [-math.sin(a), 0.0, math.cos(a)]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(b), math.sin(b)],
                   [0.0, -math.sin(b), math.cos(b)]])
    return ry @ rx


def shortest_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(3, 3) rotation taking unit ``a`` to unit ``b`` about ``a × b`` (identity when equal;
    a half turn about an axis normal to them when opposite)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    v, c = np.cross(a, b), float(a @ b)
    if c < -1.0 + 1e-12:
        axis = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        return 2.0 * np.outer(axis, axis) - np.eye(3)
    k = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + k + k @ k / (1.0 + c)


def highlight_normal(specular: np.ndarray) -> np.ndarray | None:
    """The specular's peak normal h₀ (its mean direction, weighted by specular²), or None when
    the specular is 0 everywhere. specular : (R, R, 3) -> (3,) unit."""
    r = specular.shape[0]
    n, inside = xy_to_normal(texel_centres(r))
    w = (specular[..., 0].astype(np.float64) ** 2) * inside
    if not np.any(w > 0.0):
        return None
    h = (w[..., None] * n).sum(axis=(0, 1))
    return h / np.linalg.norm(h)


def _sample(plane: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Bilinear lookup of one (R, R) plane at normals (..., 3) (0 where n.z < 0)."""
    r = plane.shape[0]
    col = (0.5 + 0.5 * normals[..., 0]) * r - 0.5
    row = (0.5 - 0.5 * normals[..., 1]) * r - 0.5
    out = ndimage.map_coordinates(plane, [row.ravel(), col.ravel()], order=1, mode="nearest")
    return np.where(normals[..., 2] >= 0.0, out.reshape(normals.shape[:-1]), 0.0)


def lobe_rotation(h0: np.ndarray | None, rot: np.ndarray) -> np.ndarray | None:
    """Q of the module doc: (3, 3), the shortest rotation taking the turned half vector to the
    captured peak ``h0`` (None: no highlight; or the light turned to straight behind)."""
    if h0 is None:
        return None
    l0 = 2.0 * float(h0 @ VIEW) * h0 - VIEW
    h = rot @ l0 + VIEW
    norm = np.linalg.norm(h)
    if norm < 1e-9:  # the light turned to straight behind: no highlight can be seen
        return None
    return shortest_rotation(h / norm, h0)


def turn_light(split: DiffuseSpecular, yaw: float, pitch: float) -> DiffuseSpecular:
    """Both passes with the light turned (module doc): (R, R, 3) float32 each, diffuse >= 0."""
    rot = light_rotation(yaw, pitch)
    if yaw == 0 and pitch == 0:
        return split
    if split.coef is None:
        raise ValueError("the split has no diffuse fit to turn (coef is None)")
    r = split.diffuse.shape[0]
    n, _ = xy_to_normal(texel_centres(r))  # the rim's normal outside the disk
    m = n @ rot  # Lᵀ n, row by row
    inner = np.stack([_sample(split.diffuse[..., c].astype(np.float64), m) for c in range(3)], -1)
    w = np.clip(m[..., 2:3] / BAND, 0.0, 1.0)
    turned = w * inner + (1.0 - w) * evaluate(split.coef, split.order, m)
    diffuse = np.clip(turned, 0.0, None).astype(np.float32)
    h0 = highlight_normal(split.specular)
    if h0 is None:
        return DiffuseSpecular(diffuse, split.specular, split.coef, split.order)
    q = lobe_rotation(h0, rot)
    if q is None:
        return DiffuseSpecular(diffuse, np.zeros_like(split.specular), split.coef, split.order)
    spec = _sample(split.specular[..., 0].astype(np.float64), n @ q.T)
    specular = np.repeat(spec[..., None], 3, axis=2).astype(np.float32)
    return DiffuseSpecular(diffuse, specular, split.coef, split.order)
