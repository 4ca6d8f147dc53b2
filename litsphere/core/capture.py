"""The capture model (conventions §3): planar and spherical triangles, their 4-1 subdivisions,
and the gnomonic (central-projection) barycentric mapping between paired pieces.

Pieces are always in the order corner 0, corner 1, corner 2, centre:
planar (P0, M01, M20), (M01, P1, M12), (M20, M12, P2), (M01, M12, M20), and the same with the arc
midpoints Q01 = normalize(S0 + S1), ... on the sphere. Inside a pair, a normal n maps to
wa·A + wb·B + wc·C with w ∝ (n·(b×c), n·(c×a), n·(a×b)). That map is projective in n, so one
3 x 3 matrix per piece takes n to homogeneous planar coordinates (see :func:`piece_homographies`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from litsphere.tolerances import TOL

# Piece corner indices into the 6 points (V0, V1, V2, M01, M12, M20).
PIECE_INDEX = np.array([[0, 3, 5], [3, 1, 4], [5, 4, 2], [3, 4, 5]])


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


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of (..., 3) arrays (faster than np.cross for small batches; exact
    antisymmetry, cross(b, a) == -cross(a, b) bit for bit, which keeps shared edges crack-free)."""
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def planar_pieces(points: np.ndarray, midpoints: np.ndarray) -> np.ndarray:
    """The 4-1 subdivision of a planar triangle.

    points : (3, 2), midpoints : (3,) -> (4, 3, 2) float64.
    """
    p = np.asarray(points, dtype=np.float64).reshape(3, 2)
    t = np.asarray(midpoints, dtype=np.float64).reshape(3)
    m01 = p[0] + t[0] * (p[1] - p[0])
    m12 = p[1] + t[1] * (p[2] - p[1])
    m20 = p[2] + t[2] * (p[0] - p[2])
    six = np.stack([p[0], p[1], p[2], m01, m12, m20])
    return six[PIECE_INDEX]


def normalize_normals(normals: np.ndarray) -> np.ndarray:
    """(..., 3) -> unit (..., 3) float64; zero vectors stay zero (callers check them first)."""
    n = np.asarray(normals, dtype=np.float64)
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    return n / np.where(length > 0.0, length, 1.0)


def spherical_pieces(normals: np.ndarray) -> np.ndarray:
    """The uniform 4-1 subdivision of a spherical triangle (vertices normalized first).

    normals : (3, 3) -> (4, 3, 3) float64 unit vectors.
    """
    s = normalize_normals(np.asarray(normals, dtype=np.float64).reshape(3, 3))
    q = normalize_normals(np.stack([s[0] + s[1], s[1] + s[2], s[2] + s[0]]))
    six = np.concatenate([s, q])
    return six[PIECE_INDEX]


def orientation(normals: np.ndarray) -> float:
    """det(S0, S1, S2) computed as S0 · ((S1 − S0) × (S2 − S0)), accurate for tiny triangles."""
    s = np.asarray(normals, dtype=np.float64).reshape(3, 3)
    return float(np.dot(s[0], cross(s[1] - s[0], s[2] - s[0])))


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


def gnomonic_weights(n: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Barycentric coordinates of the central projection of n onto the plane of a triangle.

    n : (..., 3), tri : (3, 3) rows a, b, c -> (..., 3) float64, w ∝ (n·(b×c), n·(c×a), n·(a×b)),
    summing to 1. Where the sum vanishes (n parallel to the plane), returns (1/3, 1/3, 1/3).
    """
    t = np.asarray(tri, dtype=np.float64).reshape(3, 3)
    cr = cross(t[[1, 2, 0]], t[[2, 0, 1]]).T  # columns b×c, c×a, a×b
    raw = np.asarray(n, dtype=np.float64) @ cr
    total = raw.sum(axis=-1, keepdims=True)
    ok = np.abs(total) > 1e-300
    return np.where(ok, raw / np.where(ok, total, 1.0), 1.0 / 3.0)


def piece_homographies(spherical: np.ndarray, planar: np.ndarray) -> np.ndarray:
    """Matrices that take a normal to homogeneous planar coordinates, one per piece pair.

    spherical : (..., 4, 3, 3) from :func:`spherical_pieces`; planar : (..., 4, 3, 2) from
    :func:`planar_pieces` (leading axes: several triangles at once). Returns H : (..., 4, 3, 3)
    float64 with ``n @ H[p] = (hx, hy, hw)``; the planar point is (hx, hy) / hw, and hw > 0 for
    every n on the piece of a non-degenerate, positively or negatively oriented triangle (the
    sign is folded in so that hw > 0).
    """
    sph = np.asarray(spherical, dtype=np.float64)
    # cr[..., p, k] = cross of the two vertices other than k (b×c, c×a, a×b), shape (..., 4, 3, 3)
    cr = cross(sph[..., [1, 2, 0], :], sph[..., [2, 0, 1], :])
    sign = np.where(np.einsum("...i,...i->...", sph[..., 0, :], cr[..., 0, :]) >= 0.0, 1.0, -1.0)
    cr *= sign[..., None, None]
    h = np.empty(sph.shape, dtype=np.float64)
    h[..., :2] = np.einsum("...ki,...kj->...ij", cr, np.asarray(planar, dtype=np.float64))
    h[..., 2] = cr.sum(axis=-2)
    return h


def classify_planes(normals: np.ndarray) -> np.ndarray:
    """Planes for the inside test and the choice of piece.

    normals : (3, 3) unit -> G : (3, 6) float64 with columns e0, e1, e2 (edge planes: n is inside
    the triangle when n·ek >= 0 for all k) and g0, g1, g2 (n is in corner piece k when n·gk > 0;
    otherwise in the centre piece). All oriented towards the triangle's interior.
    """
    s = np.asarray(normals, dtype=np.float64).reshape(3, 3)
    q = normalize_normals(np.stack([s[0] + s[1], s[1] + s[2], s[2] + s[0]]))
    e = cross(s[[1, 2, 0]], s[[2, 0, 1]])
    sign = 1.0 if orientation(s) >= 0.0 else -1.0
    e *= sign
    # Great circle through Q01 and Q20 separates S0 from the centre, and so on.
    g = cross(q[[0, 1, 2]], q[[2, 0, 1]])
    g *= np.where(np.einsum("ki,ki->k", g, s) < 0.0, -1.0, 1.0)[:, None]
    return np.concatenate([e, g]).T
