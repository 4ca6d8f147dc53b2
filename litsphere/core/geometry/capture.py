"""The capture model (conventions §3): planar and spherical triangles, the checks that say
whether one can be baked, and per-triangle forms of the mapping between them.

The mapping itself (4-1 subdivisions, arc midpoints, gnomonic weights, piece homographies,
inside and piece planes) lives in ``core.mapping``, batched over triangles, which the bake
calls; the per-triangle helpers here (:func:`planar_pieces`, :func:`spherical_pieces`,
:func:`classify_planes`, :func:`orientation`) are thin calls into it, so the geometry tests
test the maths that bakes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from litsphere.core.geometry import mapping
from litsphere.core.geometry.mapping import PIECE_INDEX, cross, gnomonic_weights, piece_homographies
from litsphere.tolerances import TOL

__all__ = ["PIECE_INDEX", "PlanarTriangle", "SphericalTriangle", "classify_planes", "cross",
           "gnomonic_weights", "normalize_normals", "orientation", "piece_homographies",
           "planar_pieces", "planar_problem", "spherical_pieces", "spherical_problem",
           "spherical_problems"]


@dataclass(eq=False)
class PlanarTriangle:
    """A triangle in one source image.

    id : str -- referenced by spherical triangles.
    image : str -- key into the project's images.
    points : (3, 2) float64 -- P0, P1, P2 in source pixels (origin top-left, y down).
    midpoints : (3,) float64 -- t01, t12, t20 in [0, 1].
    extra : dict -- unknown JSON keys, kept on save.
    """

    id: str
    image: str
    points: np.ndarray
    midpoints: np.ndarray = field(default_factory=lambda: np.full(3, 0.5))
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.points = np.array(self.points, dtype=np.float64).reshape(3, 2)
        self.midpoints = np.array(self.midpoints, dtype=np.float64).reshape(3)


@dataclass(eq=False)
class SphericalTriangle:
    """A triangle on the front hemisphere, an instance of the planar triangle ``planar``.

    planar : str -- id of a PlanarTriangle of the same sphere.
    normals : (3, 3) float64 -- S0, S1, S2 (normalized when baked; need not be unit here).
    extra : dict -- unknown JSON keys, kept on save.
    """

    planar: str
    normals: np.ndarray
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.normals = np.array(self.normals, dtype=np.float64).reshape(3, 3)


def planar_pieces(points: np.ndarray, midpoints: np.ndarray) -> np.ndarray:
    """The 4-1 subdivision of a planar triangle (``mapping.planar_pieces`` of one).

    points : (3, 2), midpoints : (3,) -> (4, 3, 2) float64.
    """
    p = np.asarray(points, dtype=np.float64).reshape(1, 3, 2)
    return mapping.planar_pieces(p, np.asarray(midpoints, dtype=np.float64).reshape(1, 3))[0]


def normalize_normals(normals: np.ndarray) -> np.ndarray:
    """(..., 3) -> unit (..., 3) float64; zero vectors stay zero (callers check them first)."""
    n = np.asarray(normals, dtype=np.float64)
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    return n / np.where(length > 0.0, length, 1.0)


def spherical_pieces(normals: np.ndarray) -> np.ndarray:
    """The uniform 4-1 subdivision of a spherical triangle, its vertices normalized first
    (``mapping.spherical_pieces`` of ``mapping.front_vertices``: what the bake uses).

    normals : (3, 3) -> (4, 3, 3) float64 unit vectors.
    """
    s = mapping.front_vertices(np.asarray(normals, dtype=np.float64).reshape(1, 3, 3))
    return mapping.spherical_pieces(s)[0]


def orientation(normals: np.ndarray) -> float:
    """det(S0, S1, S2) computed as S0 · ((S1 − S0) × (S2 − S0)), accurate for tiny triangles
    (``mapping.orientation`` of one)."""
    return float(mapping.orientation(np.asarray(normals, dtype=np.float64).reshape(1, 3, 3))[0])


def planar_problem(points: np.ndarray) -> str | None:
    """Why a planar triangle deserves a warning, or None: ``points (3, 2)`` in pixels.

    A collinear triangle (twice its area below ``TOL.planar_area``) still bakes -- its pieces
    collapse to a segment, sampled continuously -- but it shows one line of the art.
    """
    p = np.asarray(points, dtype=np.float64).reshape(3, 2)
    area2 = abs((p[1, 0] - p[0, 0]) * (p[2, 1] - p[0, 1]) - (p[1, 1] - p[0, 1]) * (p[2, 0] - p[0, 0]))
    return "the points are collinear" if not area2 >= TOL.planar_area else None


def spherical_problems(normals: Sequence[np.ndarray]) -> list[str | None]:
    """:func:`spherical_problem` of each (3, 3) normals, the same answers: numpy tests every
    triangle at once with a margin over each tolerance, and only those near or past one are
    asked again one by one (a bake of n triangles pays ~1 µs each instead of ~10)."""
    try:
        n = np.asarray(np.stack([np.asarray(t, dtype=np.float64) for t in normals]))
    except ValueError:  # shapes differ: the one-by-one answers say which
        return [spherical_problem(t) for t in normals]
    if n.ndim != 3 or n.shape[1:] != (3, 3):
        return [spherical_problem(t) for t in normals]
    margin = 1.0 + 1e-6
    with np.errstate(all="ignore"):
        length = np.sqrt((n * n).sum(axis=2))  # (n, 3)
        s = n / length[..., None]
        a, b, c = s[:, 0], s[:, 1], s[:, 2]
        chords = np.stack([np.linalg.norm(x - y, axis=1) for x, y in ((a, b), (b, c), (c, a))])
        sums = np.stack([np.linalg.norm(x + y, axis=1) for x, y in ((a, b), (b, c), (c, a))])
        det = np.einsum("ij,ij->i", a, np.cross(b - a, c - a))
        suspect = ~np.isfinite(n).all(axis=(1, 2))
        suspect |= (length < TOL.zero_normal * margin).any(axis=1)
        suspect |= (s[..., 2] < -TOL.back_facing_z / margin).any(axis=1)
        suspect |= (chords < TOL.coincident_chord * margin).any(axis=0)
        suspect |= (sums < TOL.coincident_chord * margin).any(axis=0)
        suspect |= ~(np.abs(det) >= TOL.spherical_shape * chords.max(axis=0) ** 2 * margin + 1e-300)
    return [spherical_problem(n[i]) if suspect[i] else None for i in range(len(n))]


def spherical_problem(normals: np.ndarray) -> str | None:
    """Why a spherical triangle cannot be baked, or None when it is fine.

    normals : (3, 3) -- need not be unit length.
    The reason is a short phrase the editor can show, e.g. "vertices lie on one great circle".
    (Plain Python floats: this runs for every triangle on every editor frame.)
    """
    n = np.asarray(normals, dtype=np.float64)
    if n.shape != (3, 3):
        return f"needs 3 normals of 3 components, got shape {n.shape}"
    v = n.tolist()
    if not all(math.isfinite(c) for row in v for c in row):
        return "a normal is not finite"
    s = []
    for k, (x, y, z) in enumerate(v):
        length = math.sqrt(x * x + y * y + z * z)
        if length < TOL.zero_normal:
            return f"normal {k} is zero"
        s.append((x / length, y / length, z / length))
    for k in range(3):
        if s[k][2] < -TOL.back_facing_z:
            return f"normal {k} faces away from the viewer (z < 0)"
    longest = 0.0
    for i, j in ((0, 1), (1, 2), (2, 0)):
        d = math.dist(s[i], s[j])
        if d < TOL.coincident_chord:
            return f"vertices {i} and {j} coincide"
        if math.hypot(*(a + b for a, b in zip(s[i], s[j], strict=True))) < TOL.coincident_chord:
            return f"vertices {i} and {j} are antipodal"
        longest = max(longest, d)
    # det(S0, S1, S2) as S0 · ((S1 − S0) × (S2 − S0)): accurate for tiny triangles.
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = s
    ux, uy, uz = bx - ax, by - ay, bz - az
    wx, wy, wz = cx - ax, cy - ay, cz - az
    det = ax * (uy * wz - uz * wy) + ay * (uz * wx - ux * wz) + az * (ux * wy - uy * wx)
    if abs(det) < TOL.spherical_shape * longest**2:
        return "vertices lie on one great circle"
    return None


def classify_planes(normals: np.ndarray) -> np.ndarray:
    """Planes for the inside test and the choice of piece (``mapping.edge_planes`` and
    ``mapping.corner_planes`` of one triangle, as the bake computes them).

    normals : (3, 3) unit -> G : (3, 6) float64 with columns e0, e1, e2 (edge planes: n is inside
    the triangle when n·ek >= 0 for all k) and g0, g1, g2 (n is in corner piece k when n·gk > 0;
    otherwise in the centre piece). All oriented towards the triangle's interior.
    """
    s = np.asarray(normals, dtype=np.float64).reshape(1, 3, 3)
    e = mapping.edge_planes(s)[0]
    g = mapping.corner_planes(s, mapping.arc_midpoints(s))[0]
    return np.concatenate([e, g]).T
