"""The planar -> spherical mapping of the capture model (conventions §3), batched over triangles:
the one place its maths lives. The bake (``raster_setup.prepare``), the GPU bake (through it)
and the geometry tests all call these functions; ``capture``'s per-triangle helpers
(``planar_pieces``, ``spherical_pieces``, ``classify_planes``, ...) are thin calls into them.

Every function takes n triangles at once (a leading axis n; ``...`` where any leading axes do).
Pieces are in the order corner 0, corner 1, corner 2, centre: planar (P0, M01, M20),
(M01, P1, M12), (M20, M12, P2), (M01, M12, M20), with M01 = P0 + t01 (P1 − P0), ...; on the
sphere the same with the arc midpoints Q01 = normalize(S0 + S1), ... (the uniform 4-1
subdivision). Inside a pair of pieces a normal n maps to wa·A + wb·B + wc·C with
w ∝ (n·(b×c), n·(c×a), n·(a×b)) (the gnomonic, central-projection barycentrics); that map is
projective in n, so one 3 x 3 matrix per piece takes n to homogeneous planar coordinates
(:func:`piece_homographies`).
"""

from __future__ import annotations

import numpy as np

#: Piece corner indices into the 6 points (V0, V1, V2, M01, M12, M20).
PIECE_INDEX = np.array([[0, 3, 5], [3, 1, 4], [5, 4, 2], [3, 4, 5]])
#: The next and the previous vertex of each vertex k: k + 1, k + 2 (mod 3).
NEXT = [1, 2, 0]
PREV = [2, 0, 1]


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


def unit(v: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 3) float64 of length 1 (a zero vector stays zero)."""
    length = np.sqrt(np.einsum("...i,...i->...", v, v))[..., None]
    return v / np.where(length > 0.0, length, 1.0)


def front_vertices(normals: np.ndarray) -> np.ndarray:
    """The vertices the bake uses: (n, 3, 3) normals (any length) -> (n, 3, 3) unit vectors,
    a slightly back-facing z (which ``capture.spherical_problem`` let through, within
    ``TOL.back_facing_z``) clamped to 0 and normalized again."""
    s = unit(np.asarray(normals, dtype=np.float64))
    if np.any(s[..., 2] < 0.0):
        s[..., 2] = np.maximum(s[..., 2], 0.0)
        s = unit(s)
    return s


def arc_midpoints(s: np.ndarray) -> np.ndarray:
    """(n, 3, 3) unit vertices S0, S1, S2 -> (n, 3, 3) arc midpoints Q01, Q12, Q20."""
    return unit(s + s[:, NEXT])


def planar_midpoints(points: np.ndarray, midpoints: np.ndarray) -> np.ndarray:
    """(n, 3, 2) P0, P1, P2 and (n, 3) t01, t12, t20 -> (n, 3, 2) M01, M12, M20."""
    p = np.asarray(points, dtype=np.float64)
    t = np.asarray(midpoints, dtype=np.float64)[..., None]
    return p + t * (p[:, NEXT] - p)


def planar_pieces(points: np.ndarray, midpoints: np.ndarray) -> np.ndarray:
    """The 4-1 subdivision of n planar triangles: (n, 3, 2), (n, 3) -> (n, 4, 3, 2) float64."""
    p = np.asarray(points, dtype=np.float64)
    return np.concatenate([p, planar_midpoints(p, midpoints)], axis=1)[:, PIECE_INDEX]


def spherical_pieces(s: np.ndarray, q: np.ndarray | None = None) -> np.ndarray:
    """The uniform 4-1 subdivision of n spherical triangles: (n, 3, 3) unit vertices (and their
    arc midpoints, computed when not given) -> (n, 4, 3, 3) float64 unit vectors."""
    q = arc_midpoints(s) if q is None else q
    return np.concatenate([s, q], axis=1)[:, PIECE_INDEX]


def orientation(s: np.ndarray) -> np.ndarray:
    """det(S0, S1, S2) of (n, 3, 3) vertices as S0 · ((S1 − S0) × (S2 − S0)) (accurate for tiny
    triangles) -> (n,)."""
    return np.einsum("ni,ni->n", s[:, 0], cross(s[:, 1] - s[:, 0], s[:, 2] - s[:, 0]))


def edge_planes(s: np.ndarray) -> np.ndarray:
    """(n, 3, 3) vertices -> (n, 3, 3) rows e_k = S(k+1) × S(k+2), oriented towards the interior
    (n is inside the triangle when n·e_k >= 0 for every k); not normalized."""
    sign = np.where(orientation(s) >= 0.0, 1.0, -1.0)
    return cross(s[:, NEXT], s[:, PREV]) * sign[:, None, None]


def corner_planes(s: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(n, 3, 3) vertices and arc midpoints -> (n, 3, 3) rows g_k: n is in corner piece k when
    n·g_k > 0, else in the centre piece. g0 = Q01 × Q20 (the great circle through Q01 and Q20
    separates S0 from the centre), g1 = Q12 × Q01, g2 = Q20 × Q12, each signed so that
    g_k·S_k > 0."""
    g = cross(q, q[:, PREV])
    g *= np.where(np.einsum("nki,nki->nk", g, s) < 0.0, -1.0, 1.0)[..., None]
    return g


def gnomonic_weights(n: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Barycentric coordinates of the central projection of n onto the plane of a triangle.

    n : (..., 3), tri : (3, 3) rows a, b, c -> (..., 3) float64, w ∝ (n·(b×c), n·(c×a), n·(a×b)),
    summing to 1. Where the sum vanishes (n parallel to the plane), returns (1/3, 1/3, 1/3).
    """
    t = np.asarray(tri, dtype=np.float64).reshape(3, 3)
    cr = cross(t[NEXT], t[PREV]).T  # columns b×c, c×a, a×b
    raw = np.asarray(n, dtype=np.float64) @ cr
    total = raw.sum(axis=-1, keepdims=True)
    ok = np.abs(total) > 1e-300
    return np.where(ok, raw / np.where(ok, total, 1.0), 1.0 / 3.0)


def piece_homographies(spherical: np.ndarray, planar: np.ndarray) -> np.ndarray:
    """Matrices that take a normal to homogeneous planar coordinates, one per piece pair: the
    gnomonic map of :func:`gnomonic_weights` followed by the planar corners, as one matrix.

    spherical : (..., 4, 3, 3) from :func:`spherical_pieces`; planar : (..., 4, 3, 2) from
    :func:`planar_pieces`. Returns H : (..., 4, 3, 3) float64 with ``n @ H[p] = (hx, hy, hw)``;
    the planar point is (hx, hy) / hw, and hw > 0 for every n on the piece of a non-degenerate,
    positively or negatively oriented triangle (the sign is folded in so that hw > 0).
    """
    sph = np.asarray(spherical, dtype=np.float64)
    # cr[..., p, k] = cross of the two vertices other than k (b×c, c×a, a×b), shape (..., 4, 3, 3)
    cr = cross(sph[..., NEXT, :], sph[..., PREV, :])
    sign = np.where(np.einsum("...i,...i->...", sph[..., 0, :], cr[..., 0, :]) >= 0.0, 1.0, -1.0)
    cr *= sign[..., None, None]
    h = np.empty(sph.shape, dtype=np.float64)
    h[..., :2] = np.einsum("...ki,...kj->...ij", cr, np.asarray(planar, dtype=np.float64))
    h[..., 2] = cr.sum(axis=-2)
    return h


def chord_lengths(s: np.ndarray) -> np.ndarray:
    """(n, 3, 3) unit vertices -> (n,) the longest of the three chords |S_k − S(k+1)|."""
    d = s - s[:, NEXT]
    return np.sqrt(np.einsum("nki,nki->nk", d, d)).max(axis=1)
