"""Warnings for input that bakes but cannot be what the user meant (issue 9, item 6): a planar
triangle whose points coincide or are collinear, one that samples only transparent or
out-of-image pixels (a 1×1 source warns where it is read, in core/files/images.py). The bake goes on;
each problem is one line naming the sphere, the planar triangle's id and the problem.

The checks run on every bake (the editor's drag frames included), so results are cached per
(points, image): a frame whose triangles did not change costs one dictionary lookup each.
"""

from __future__ import annotations

import weakref
from collections.abc import Iterable, Mapping

import numpy as np

from litsphere.core.baking.sampling import sample
from litsphere.core.files.images import SourceImage
from litsphere.core.geometry.capture import PlanarTriangle, planar_problem

#: Barycentric grid of the probe points of a triangle: (n + 1)(n + 2) / 2 of them (66).
PROBE_STEPS = 10
_CACHE_SIZE = 8192
_cache: dict[tuple, tuple[weakref.ref, str | None]] = {}  # weak: an image dies with its users


def _probe_weights(n: int = PROBE_STEPS) -> np.ndarray:
    """(K, 3) barycentric weights on a regular grid over a triangle, corners and edges included."""
    rows = [(i, j, n - i - j) for i in range(n + 1) for j in range(n + 1 - i)]
    return np.array(rows, dtype=np.float64) / n


_WEIGHTS = _probe_weights()


def sampling_problem(points: np.ndarray, image: SourceImage) -> str | None:
    """Why a planar triangle ``points (3, 2)`` on ``image`` bakes nothing useful, or None.

    Out of the image: its bounding box misses [0, W] x [0, H]. Transparent: none of the probe
    points (a barycentric grid, corners included) samples any opacity.
    """
    w, h = image.size
    p = np.asarray(points, dtype=np.float64).reshape(3, 2)
    if p[:, 0].max() < 0 or p[:, 0].min() > w or p[:, 1].max() < 0 or p[:, 1].min() > h:
        return f"lies outside its image {image.name!r} ({w}×{h}): it bakes as a hole"
    q = _WEIGHTS @ p
    if image.opaque:  # alpha 1 at every pixel: a probe samples opacity iff it lies in the image
        seen = np.any((q[:, 0] >= 0.0) & (q[:, 0] <= w) & (q[:, 1] >= 0.0) & (q[:, 1] <= h))
    else:
        seen = np.any(sample(image, q)[:, 3] > 0.0)
    if not seen:
        return (f"samples only transparent or out-of-image pixels of its image {image.name!r}: "
                "it bakes as a hole")
    return None


def triangle_problem(planar: PlanarTriangle, image: SourceImage) -> str | None:
    """The first problem of a planar triangle: coincident or collinear points, then sampling.
    Remembered per (points, image) while the image lives: every editor frame asks again."""
    p = planar.points
    key = (p.tobytes(), id(image))
    hit = _cache.get(key)
    if hit is None or hit[0]() is not image:
        if len(_cache) >= _CACHE_SIZE:
            _cache.clear()
        hit = (weakref.ref(image), _first_problem(p, image))
        _cache[key] = hit
    return hit[1]


def _first_problem(p: np.ndarray, image: SourceImage) -> str | None:
    for a, b in ((0, 1), (1, 2), (2, 0)):
        if np.array_equal(p[a], p[b]):
            return f"points P{a} and P{b} coincide"
    geometry = planar_problem(p)
    if geometry is not None:
        return geometry
    return sampling_problem(p, image)


def planar_warnings(
    sphere_name: str, planars: Iterable[PlanarTriangle], images: Mapping[str, SourceImage]
) -> list[str]:
    """One line per distinct planar triangle with a problem: ``sphere 'x': planar triangle 't0':
    <problem>`` (triangles whose image is not in ``images`` are the bake's to report)."""
    out, seen = [], set()
    for planar in planars:
        if planar.id in seen or planar.image not in images:
            continue
        seen.add(planar.id)
        problem = triangle_problem(planar, images[planar.image])
        if problem is not None:
            out.append(f"sphere {sphere_name!r}: planar triangle {planar.id!r}: {problem}")
    return out
