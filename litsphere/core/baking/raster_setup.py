"""The per-triangle set-up of the raster, for all triangles at once: unit vertices, projected
bounds on the disk (arcs bulge: their extremes are found analytically), the edge planes of the
inside test, the planes that pick a piece, and one homography per piece (n -> planar point),
all from ``core.mapping`` (the mapping's maths, which the geometry tests test).

``core.raster`` does the per-texel work from it; ``render.gpu_bake`` uploads the same planes and
homographies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from litsphere.core.geometry import mapping


@dataclass
class Prepared:
    """Set-up of n triangles. s : (n, 3, 3) unit vertices; bounds : (n, 4) xmin, xmax, ymin, ymax;
    tests : (n, 3, 4) columns = unit edge-plane normals e0..e2 and S0 + S1 + S2; corners : (n, 3, 3)
    columns g0..g2 (corner piece k when n·gk > 0); hom : (n, 4, 3, 3) piece homographies;
    size : (n,) longest chord."""

    s: np.ndarray
    bounds: np.ndarray
    tests: np.ndarray
    corners: np.ndarray
    hom: np.ndarray
    size: np.ndarray


def prepare_normals(normals: np.ndarray) -> np.ndarray:
    """Normalize (..., 3, 3) normals and clamp slightly back-facing z (within TOL) to 0
    (``mapping.front_vertices``)."""
    return mapping.front_vertices(normals)


def arc_bounds(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """[xmin, xmax, ymin, ymax] of the great-circle arcs a -> b, bulges included.

    a, b : (m, 3) unit -> (m, 4). The coordinate c along the arc a·cos t + u·sin t is
    A·cos(t − φ): its extremes at t = φ and φ ± π count when they fall inside (0, θ).
    """
    cosang = np.einsum("mi,mi->m", a, b)
    u = b - cosang[:, None] * a
    nu = np.sqrt(np.einsum("mi,mi->m", u, u))
    ok = nu > 1e-12
    u = u / np.where(ok, nu, 1.0)[:, None]
    theta = np.arctan2(nu, cosang)
    out = np.empty((len(a), 4))
    for c in (0, 1):
        lo = np.minimum(a[:, c], b[:, c])
        hi = np.maximum(a[:, c], b[:, c])
        phi = np.arctan2(u[:, c], a[:, c])
        for t in (phi, phi + np.pi, phi - np.pi):
            inner = ok & (t > 0.0) & (t < theta)
            v = a[:, c] * np.cos(t) + u[:, c] * np.sin(t)
            lo = np.where(inner, np.minimum(lo, v), lo)
            hi = np.where(inner, np.maximum(hi, v), hi)
        out[:, 2 * c] = lo
        out[:, 2 * c + 1] = hi
    return out


def projected_bounds(normals: np.ndarray) -> np.ndarray:
    """Bounds [xmin, xmax, ymin, ymax] of a spherical triangle's projection onto the disk.

    normals : (3, 3) unit -> (4,). Not just the vertices' box: an arc can bulge outwards.
    """
    s = np.asarray(normals, dtype=np.float64).reshape(3, 3)
    e = arc_bounds(s, s[[1, 2, 0]])
    return np.array([e[:, 0].min(), e[:, 1].max(), e[:, 2].min(), e[:, 3].max()])


def prepare(normals: np.ndarray, points: np.ndarray, midpoints: np.ndarray) -> Prepared:
    """Set up n triangles at once. normals : (n, 3, 3) (any length), points : (n, 3, 2),
    midpoints : (n, 3); the triangles must have passed ``capture.spherical_problem``."""
    s = mapping.front_vertices(np.asarray(normals, dtype=np.float64).reshape(-1, 3, 3))
    n = len(s)
    b = arc_bounds(s.reshape(-1, 3), s[:, mapping.NEXT].reshape(-1, 3)).reshape(n, 3, 4)
    bounds = np.stack(
        [b[..., 0].min(1), b[..., 1].max(1), b[..., 2].min(1), b[..., 3].max(1)], axis=1
    )
    e = mapping.edge_planes(s)  # e_k = S(k+1) x S(k+2), towards the interior
    tests = np.concatenate([mapping.unit(e), s.sum(axis=1)[:, None, :]], axis=1).transpose(0, 2, 1)
    q = mapping.arc_midpoints(s)  # Q01, Q12, Q20
    g = mapping.corner_planes(s, q)
    sph = mapping.spherical_pieces(s, q)  # (n, 4, 3, 3)
    pla = mapping.planar_pieces(np.asarray(points, dtype=np.float64).reshape(-1, 3, 2),
                                np.asarray(midpoints, dtype=np.float64).reshape(-1, 3))
    hom = mapping.piece_homographies(sph, pla)
    return Prepared(s, bounds, tests, g.transpose(0, 2, 1), hom, mapping.chord_lengths(s))
