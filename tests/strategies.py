"""Hypothesis strategies shared by the core and bench tests: front-hemisphere normals, random and
near-degenerate spherical triangles, planar triangles (with collapsed midpoints and collinear
points)."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

finite = st.floats(allow_nan=False, allow_infinity=False)


@st.composite
def front_normals(draw, min_z: float = 0.0) -> np.ndarray:
    """A unit normal with z >= min_z: (3,) float64, uniform-ish in angle."""
    theta = draw(st.floats(0.0, float(np.arccos(np.clip(min_z, 0.0, 1.0)))))
    phi = draw(st.floats(0.0, 2 * np.pi))
    return np.array([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)])


@st.composite
def raw_normals(draw) -> np.ndarray:
    """A front-facing normal of any length in [1e-3, 1e3] (the bake normalizes): (3,) float64."""
    n = draw(front_normals())
    return n * draw(st.floats(1e-3, 1e3))


@st.composite
def spherical_triangles(draw) -> np.ndarray:
    """Three front-hemisphere unit normals (any shape, possibly degenerate): (3, 3) float64."""
    return np.stack([draw(front_normals()) for _ in range(3)])


@st.composite
def near_degenerate_spherical_triangles(draw) -> np.ndarray:
    """Hard cases: tiny (edges down to 1e-7 rad), slivers, nearly on one great circle, vertices
    on the rim, nearly coincident. (3, 3) float64 unit normals, z >= 0."""
    kind = draw(st.sampled_from(["tiny", "sliver", "great_circle", "rim", "coincident"]))
    c = draw(front_normals(min_z=0.05))
    # An orthonormal frame at c.
    a = np.cross(c, [0.0, 0.0, 1.0] if abs(c[2]) < 0.9 else [1.0, 0.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(c, a)
    if kind == "tiny":
        size = 10 ** draw(st.floats(-7.0, -3.0))
        angles = [draw(st.floats(0, 2 * np.pi)) for _ in range(3)]
        pts = [c + size * (np.cos(t) * a + np.sin(t) * b) for t in angles]
    elif kind == "sliver":
        length = draw(st.floats(0.01, 1.0))
        width = 10 ** draw(st.floats(-9.0, -2.0))
        pts = [c - length * a, c + length * a, c + width * b + draw(st.floats(-1, 1)) * length * a]
    elif kind == "great_circle":
        eps = 10 ** draw(st.floats(-14.0, -6.0))
        t = [draw(st.floats(-1.2, 1.2)) for _ in range(3)]
        pts = [
            np.cos(x) * c + np.sin(x) * a + (eps if i == 2 else 0.0) * b for i, x in enumerate(t)
        ]
    elif kind == "rim":
        phis = [draw(st.floats(0, 2 * np.pi)) for _ in range(2)]
        pts = [np.array([np.cos(p), np.sin(p), 0.0]) for p in phis] + [c]
    else:
        eps = 10 ** draw(st.floats(-16.0, -8.0))
        pts = [c, c + eps * a, draw(front_normals())]
    tri = np.array([p / np.linalg.norm(p) for p in pts])
    tri[:, 2] = np.maximum(tri[:, 2], 0.0)
    return tri / np.linalg.norm(tri, axis=1, keepdims=True)


@st.composite
def planar_triangles(draw, size: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """(points (3, 2) in and around a size x size image, midpoints (3,) in [0, 1], including
    the collapsing values 0 and 1, and collinear or coincident points)."""
    coord = st.floats(-0.25 * size, 1.25 * size)
    kind = draw(st.sampled_from(["random", "collinear", "coincident"]))
    p0 = np.array([draw(coord), draw(coord)])
    p1 = np.array([draw(coord), draw(coord)])
    if kind == "random":
        p2 = np.array([draw(coord), draw(coord)])
    elif kind == "collinear":
        p2 = p0 + draw(st.floats(-2.0, 2.0)) * (p1 - p0)
    else:
        p2 = p1.copy()
    mid = st.one_of(st.sampled_from([0.0, 1.0, 0.5]), st.floats(0.0, 1.0))
    return np.stack([p0, p1, p2]), np.array([draw(mid) for _ in range(3)])
