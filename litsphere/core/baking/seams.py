"""Soft seams (issue 13): blend neighbouring spherical triangles across their shared edges.

The paper's only cure for the creases between captured triangles is blurring the whole map,
which throws away detail everywhere. Here a sphere's optional key ``"seam_width": DEG``
(degrees on the sphere; absent or 0: off, the bake unchanged bit for bit) blends the map
towards its disk blur only near the edges where two triangles meet:

    out = w · blur(rgb) + (1 − w) · rgb,   w = ½ (1 + cos(π d / width)) for d < width, else 0,

d the angular distance of a texel to the nearest shared edge (texel distance on the disk times
2/R, divided by max(z, 0.1): exact across radial edges, an overestimate along the rim) and the
blur's sigma half the width (in texels at the disk centre). The geometry (which triangle owns a
texel, the weights) is cached per triangle set, resolution and width, so a re-bake of the same
triangles (a colour change, the editor's bake after a release) redoes only the blend; the
weights follow the triangles, so a dragged triangle redoes them.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from litsphere.core.baking.blur import disk_blur
from litsphere.core.baking.raster_setup import arc_bounds, prepare_normals
from litsphere.core.geometry.capture import gnomonic_weights, normalize_normals
from litsphere.core.geometry.spheremap import texel_normals
from litsphere.core.projectfile.schema import SEAM_WIDTH, number_problem
from litsphere.errors import InputError
from litsphere.tolerances import TOL

KEY = SEAM_WIDTH.key
MAX_WIDTH = SEAM_WIDTH.hi
_CACHE: OrderedDict[tuple, SeamGeometry] = OrderedDict()
_CACHE_SIZE = 4


@dataclass(frozen=True)
class SeamGeometry:
    """owner (R, R) int32 (index of the triangle drawn at each texel, -1: none); boundary
    (R, R) bool (texels with a 4-neighbour of another triangle); distance (R, R) float64
    (degrees to the nearest boundary); weight (R, R) float32 (the blend, 0 away from seams);
    sigma: the blur's, texels."""

    owner: np.ndarray
    boundary: np.ndarray
    distance: np.ndarray
    weight: np.ndarray
    sigma: float


def seam_width(sphere, source=None) -> float:
    """The sphere's ``seam_width`` in degrees (0 when absent); InputError when malformed."""
    v = SEAM_WIDTH.get(sphere)
    problem = number_problem(v, SEAM_WIDTH.lo, SEAM_WIDTH.hi, SEAM_WIDTH.unit)
    if problem is not None:
        where = f"sphere {sphere.name!r}, field '{KEY}'" if getattr(sphere, "name", "") else KEY
        raise InputError(f"{where}: {problem}", source)
    return float(v)


def owner_map(triangles: list[np.ndarray], resolution: int) -> np.ndarray:
    """(R, R) int32: the last of ``triangles`` (each (3, 3) normals) covering each texel, -1 none.

    Each triangle is tested over the texels of its projected bounds (arcs bulge: the bounds come
    from ``raster_setup.arc_bounds``) and one texel more each side, not the whole disk: the cost
    is the triangles' boxes, not n·R² (2000 small triangles at 512²: 46 s before)."""
    r = int(resolution)
    n, inside = texel_normals(r)
    owner = np.full(inside.shape, -1, np.int32)
    if not len(triangles):
        return owner
    tris = [normalize_normals(np.asarray(t, dtype=np.float64)) for t in triangles]
    s = prepare_normals(np.stack(tris))
    b = arc_bounds(s.reshape(-1, 3), s[:, [1, 2, 0]].reshape(-1, 3)).reshape(-1, 3, 4)
    # texel i covers x in [2i/R - 1, 2(i+1)/R - 1], row j covers y in [1 - 2(j+1)/R, 1 - 2j/R]
    half = r / 2.0
    i0 = np.floor((b[..., 0].min(1) + 1.0) * half) - 1
    i1 = np.ceil((b[..., 1].max(1) + 1.0) * half) + 1
    j0 = np.floor((1.0 - b[..., 3].max(1)) * half) - 1
    j1 = np.ceil((1.0 - b[..., 2].min(1)) * half) + 1
    boxes = np.clip(np.stack([j0, j1, i0, i1], axis=1), 0, r).astype(np.int64)
    for t, (tri, (a, z, c, d)) in enumerate(zip(tris, boxes, strict=True)):
        if a >= z or c >= d:
            continue
        rows, cols = slice(a, z), slice(c, d)
        box_in = inside[rows, cols]
        pts = n[rows, cols][box_in]
        w = gnomonic_weights(pts, tri)
        hit = np.all(w >= -TOL.inside_slack, axis=1) & (pts @ tri.sum(axis=0) > 0)
        sub = owner[rows, cols]
        flat = sub[box_in]
        flat[hit] = t
        sub[box_in] = flat
    return owner


def geometry(triangles: list[np.ndarray], resolution: int, width_deg: float) -> SeamGeometry:
    """The (cached) seam geometry of a triangle list at a resolution and width."""
    key = (int(resolution), float(width_deg),
           b"".join(np.asarray(t, np.float64).tobytes() for t in triangles))
    hit = _CACHE.get(key)
    if hit is not None:
        _CACHE.move_to_end(key)
        return hit
    r = int(resolution)
    owner = owner_map(triangles, r)
    boundary = np.zeros((r, r), bool)
    for axis in (0, 1):
        a = owner
        b = np.roll(owner, -1, axis=axis)
        pair = (a != b) & (a >= 0) & (b >= 0)
        if axis == 0:
            pair[-1, :] = False
        else:
            pair[:, -1] = False
        boundary |= pair
        boundary |= np.roll(pair, 1, axis=axis)
    n, _ = texel_normals(r)
    if boundary.any():
        d_tex = ndimage.distance_transform_edt(~boundary)
    else:
        d_tex = np.full((r, r), np.inf)
    distance = np.degrees(d_tex * (2.0 / r) / np.maximum(n[..., 2], 0.1))
    t = np.clip(distance / width_deg, 0.0, 1.0)
    weight = (0.5 * (1.0 + np.cos(np.pi * t))).astype(np.float32)
    weight[owner < 0] = 0.0
    sigma = max(0.5, 0.5 * math.radians(width_deg) * r / 2.0)
    geo = SeamGeometry(owner, boundary, distance, weight, sigma)
    _CACHE[key] = geo
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return geo


def soften(rgb: np.ndarray, geo: SeamGeometry) -> np.ndarray:
    """rgb (R, R, 3) float32 linear -> the same with its seams blended (float32)."""
    if not geo.weight.any():
        return rgb
    blurred = disk_blur(rgb, geo.sigma)
    w = geo.weight[..., None]
    return (w * blurred + (1.0 - w) * rgb).astype(np.float32)


def apply(sphere, rgb: np.ndarray, drawn: list[int] | None = None) -> np.ndarray:
    """The bake's seam step: ``rgb`` unchanged (the same object) when the sphere's
    ``seam_width`` is 0 or absent, else softened. ``drawn``: indices of the spherical triangles
    the bake used (default: all)."""
    width = seam_width(sphere)
    if width <= 0.0:
        return rgb
    drawn = None if drawn is None else set(drawn)  # a list: n lookups of n each
    tris = [s.normals for i, s in enumerate(sphere.spherical) if drawn is None or i in drawn]
    return soften(rgb, geometry(tris, rgb.shape[0], width))


@dataclass
class SeamFigures:
    """``jump``: mean |colour difference| across shared edges (neighbouring texels of two
    triangles), 1/255 of linear light; ``step``: the same between neighbouring texels farther
    than ``far`` from every seam (the texture's own step, what a jump is compared with); ``detail``: RMS of the high-pass (rgb less its Gaussian
    of sigma 2 texels) at texels farther than ``far`` degrees from every seam, as a fraction of
    the original's there."""

    jump: float
    step: float
    detail: float


def figures(rgb: np.ndarray, original: np.ndarray, geo: SeamGeometry, far: float) -> SeamFigures:
    """Seam jump and detail kept of ``rgb`` (a softened or blurred ``original``)."""
    jumps, steps = [], []
    away = (geo.distance > far) & (geo.owner >= 0)
    for axis in (0, 1):
        a, b = geo.owner, np.roll(geo.owner, -1, axis=axis)
        pair = (a != b) & (a >= 0) & (b >= 0)
        if axis == 0:
            pair[-1, :] = False
        else:
            pair[:, -1] = False
        diff = np.abs(rgb - np.roll(rgb, -1, axis=axis)).mean(axis=2)
        jumps.append(diff[pair])
        steps.append(diff[away & np.roll(away, -1, axis=axis)])
    jump = float(np.concatenate(jumps).mean() * 255.0)
    step = float(np.concatenate(steps).mean() * 255.0)

    def high(img: np.ndarray) -> np.ndarray:
        return img - ndimage.gaussian_filter(img, (2.0, 2.0, 0.0))

    kept = np.sqrt((high(rgb)[away] ** 2).mean()) / max(np.sqrt((high(original)[away] ** 2).mean()),
                                                         1e-12)
    return SeamFigures(jump, step, float(kept))
