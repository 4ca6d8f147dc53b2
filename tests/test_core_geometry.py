"""Sphere-map geometry, colour curve, and the capture model's pieces and gnomonic mapping."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from litsphere.core.files.colour import linear_to_srgb, srgb8_to_linear, srgb_to_linear
from litsphere.core.files.images import load_image
from litsphere.core.geometry import capture, spheremap
from litsphere.tolerances import TOL
from tests.strategies import front_normals, spherical_triangles


def test_texel_normals_known_answers():
    n, inside = spheremap.texel_normals(4)
    # Texel (i=2, j=1): u = 2.5/4, v = 1.5/4 -> x = 0.25, y = 0.25.
    assert np.allclose(n[1, 2], [0.25, 0.25, np.sqrt(1 - 0.125)])
    assert inside.sum() == 12  # the four corners lie outside
    assert not inside[0, 0] and inside[1, 1]
    assert np.allclose(np.linalg.norm(n, axis=-1), 1.0)


@pytest.mark.parametrize("r", [16, 17, 512])
def test_texel_normal_roundtrip(r):
    n, inside = spheremap.texel_normals(r)
    uv = spheremap.normal_to_uv(n[inside])
    centres = (np.argwhere(inside)[:, ::-1] + 0.5) / r
    assert np.allclose(uv, centres, atol=1e-12)
    back, ok = spheremap.uv_to_normal(uv)
    assert ok.all() and np.allclose(back, n[inside], atol=1e-12)
    texel = spheremap.normal_to_texel(n[inside], r)
    assert np.array_equal(np.floor(texel).astype(int), np.argwhere(inside)[:, ::-1])


def test_convention_matches_reference_matcap(test_data):
    """check_normal+y.png stores pixel/255 = n·0.5 + 0.5 as sRGB-encoded codes (conventions §1)."""
    img = load_image(test_data / "matcaps" / "check_normal+y.png")
    r = img.size[0]
    n, inside = spheremap.texel_normals(r)
    encoded = linear_to_srgb(img.rgb)
    core = inside & (np.hypot(n[..., 0], n[..., 1]) < 0.95)
    err = np.abs(encoded[core] - (n[core] * 0.5 + 0.5))
    assert np.percentile(err, 99) < 3 / 255


def test_srgb_known_values_and_roundtrip():
    assert srgb_to_linear(np.array([0.0, 1.0]))[1] == pytest.approx(1.0)
    assert srgb_to_linear(np.array(0.5)) == pytest.approx(0.21404, abs=1e-4)
    v = np.linspace(0, 1, 1001, dtype=np.float32)
    assert np.abs(linear_to_srgb(srgb_to_linear(v)) - v).max() < 1e-5
    codes = np.arange(256, dtype=np.uint8)
    assert np.array_equal(
        np.rint(linear_to_srgb(srgb8_to_linear(codes)) * 255).astype(np.uint8), codes
    )


def test_planar_pieces_known_answer():
    p = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]])
    pieces = capture.planar_pieces(p, [0.25, 0.5, 1.0])
    m01, m12, m20 = [1.0, 0.0], [2.0, 2.0], [0.0, 0.0]  # t20 = 1 puts M20 on P0
    assert np.allclose(pieces[0], [p[0], m01, m20])
    assert np.allclose(pieces[1], [m01, p[1], m12])
    assert np.allclose(pieces[2], [m20, m12, p[2]])
    assert np.allclose(pieces[3], [m01, m12, m20])


def test_spherical_pieces_use_arc_midpoints():
    pieces = capture.spherical_pieces(np.array([[2.0, 0, 0], [0, 3.0, 0], [0, 0, 1.0]]))
    s = np.sqrt(0.5)
    assert np.allclose(pieces[3], [[s, s, 0], [0, s, s], [s, 0, s]])
    assert np.allclose(pieces[0][0], [1, 0, 0])


@settings(max_examples=60, deadline=None)
@given(spherical_triangles(), st.floats(0.01, 0.99), st.floats(0.01, 0.99))
def test_gnomonic_weights_exact_at_vertices_and_sum_to_one(tri, a, b):
    # Well-conditioned triangles only (near-flat ones are the hard-case tests' business): the
    # error of the weights grows like 1 / (|det| / longest chord²).
    chord = max(np.linalg.norm(tri[i] - tri[j]) for i, j in ((0, 1), (1, 2), (2, 0)))
    assume(chord > 1e-3 and abs(capture.orientation(tri)) > 1e-3 * chord**2)
    w = capture.gnomonic_weights(tri, tri)
    assert np.allclose(w, np.eye(3), atol=1e-9)
    if a + b < 1:
        n = capture.normalize_normals(a * tri[0] + b * tri[1] + (1 - a - b) * tri[2])
        w = capture.gnomonic_weights(n, tri)
        assert w.sum() == pytest.approx(1.0) and (w > -1e-12).all()


def test_gnomonic_maps_arcs_to_straight_edges():
    tri = capture.normalize_normals(np.array([[0.3, 0.1, 1.0], [-0.2, 0.5, 1.0], [0.1, -0.4, 0.9]]))
    t = np.linspace(0, 1, 11)[:, None]
    arc = capture.normalize_normals(tri[0] * (1 - t) + tri[1] * t)  # points on the great circle
    w = capture.gnomonic_weights(arc, tri)
    assert np.abs(w[:, 2]).max() < 1e-12  # the edge S0-S1 maps to P0-P1
    assert np.all(np.diff(w[:, 1]) > 0)


@pytest.mark.parametrize(
    "normals, reason",
    [
        ([[1, 0, 0], [-0.5, 0.8660254, 0], [-0.5, -0.8660254, 0]], "great circle"),
        ([[1, 0, 0], [-1, 0, 0], [0, 0, 1]], "antipodal"),
        ([[0, 0, 1], [0, 0, 1], [1, 0, 1]], "coincide"),
        ([[0, 0, 1], [0, 0.6, 0.8], [0, 1, 0]], "great circle"),  # three points on one meridian
        ([[0, 0, 0], [0, 1, 0], [1, 0, 0]], "zero"),
        ([[0, 0, 1], [0, 1, -0.5], [1, 0, 0]], "faces away"),
        ([[np.nan, 0, 1], [0, 1, 0], [1, 0, 0]], "not finite"),
    ],
)
def test_spherical_problem_reasons(normals, reason):
    assert reason in capture.spherical_problem(np.array(normals, float))


def test_spherical_problem_accepts_tiny_and_non_unit():
    c = np.array([0.3, 0.2, 0.9])
    c /= np.linalg.norm(c)
    a = np.cross(c, [0, 0, 1.0])
    a /= np.linalg.norm(a)
    b = np.cross(c, a)
    tiny = np.array([c, c + 1e-6 * a, c + 1e-6 * b])
    assert capture.spherical_problem(tiny) is None
    assert capture.spherical_problem(capture.spherical_pieces(np.eye(3))[0] * 7.5) is None
    # exactly on the rim is fine too
    assert capture.spherical_problem(np.array([[1, 0, 0], [0, 1, 0], [0.5, 0.5, 0.7071]])) is None


@settings(max_examples=40, deadline=None)
@given(front_normals())
def test_classify_planes_pick_the_right_piece(n):
    tri = np.eye(3)  # the octant, counter-clockwise
    planes = capture.classify_planes(tri)
    d = n @ planes
    pieces = capture.spherical_pieces(tri)
    inside = bool((d[:3] >= -TOL.inside_slack).all())
    assert inside == bool((n >= -TOL.inside_slack).all())  # the octant: e_k are the axes
    if inside:
        corner = [k for k in range(3) if d[3 + k] > 0]
        assert len(corner) <= 1
        p = corner[0] if corner else 3
        w = capture.gnomonic_weights(n, pieces[p])
        assert (w >= -10 * TOL.inside_slack).all()  # n may lie within the slack outside


def test_piece_homographies_match_gnomonic_weights():
    rng = np.random.default_rng(3)
    tri = capture.normalize_normals(np.array([[0.1, 0.2, 1.0], [0.6, 0.1, 0.8], [0.2, 0.7, 0.7]]))[
        ::-1
    ]
    sph = capture.spherical_pieces(tri)
    pla = capture.planar_pieces(rng.random((3, 2)) * 100, [0.3, 0.6, 0.9])
    hom = capture.piece_homographies(sph, pla)
    for p in range(4):
        n = capture.normalize_normals(rng.dirichlet([1, 1, 1], 20) @ sph[p])
        h = n @ hom[p]
        assert (h[:, 2] > 0).all()
        expect = capture.gnomonic_weights(n, sph[p]) @ pla[p]
        assert np.allclose(h[:, :2] / h[:, 2:], expect, atol=1e-9)


def test_planar_problem_flags_collinear_and_coincident_points_only():
    from litsphere.core.geometry.capture import planar_problem
    from litsphere.tolerances import TOL

    assert planar_problem([[0, 0], [10, 0], [0, 10]]) is None
    assert planar_problem([[0, 0], [10, 0], [20, 0]]) == "the points are collinear"
    assert planar_problem([[5, 5], [5, 5], [5, 5]]) == "the points are collinear"
    assert planar_problem([[0, 0], [1, 0], [np.nan, 1]]) == "the points are collinear"
    eps = TOL.planar_area  # twice the area: just above and just below the threshold
    assert planar_problem([[0, 0], [1, 0], [0, 2 * eps]]) is None
    assert planar_problem([[0, 0], [1, 0], [0, eps / 2]]) == "the points are collinear"


@pytest.mark.parametrize("r, k", [(1, 1), (4, 1), (5, 3), (64, 2)])
def test_texel_axes_own_the_grid(r, k):
    """Known answers of the texel grid (conventions §1), its sub-samples and its sub-ranges."""
    from litsphere.core.geometry.spheremap import texel_axes, texel_centres

    x, y = texel_axes(r, k)
    assert x.shape == y.shape == (r * k,)
    assert x[0] == -1.0 + 1.0 / (r * k) and y[0] == 1.0 - 1.0 / (r * k)  # first sub-sample centre
    assert np.allclose(x, -y)  # columns run right as rows run down
    # Sub-samples of a texel average to its centre, which texel_centres reports.
    centres = texel_centres(r)
    assert np.allclose(x.reshape(r, k).mean(axis=1), centres[0, :, 0], atol=1e-15)
    assert np.allclose(y.reshape(r, k).mean(axis=1), centres[:, 0, 1], atol=1e-15)
    # A range of columns/rows is that slice of the whole axis, bit for bit.
    lo, hi = r // 3, r
    xs, ys = texel_axes(r, k, columns=(lo, hi), rows=(0, hi - lo))
    assert np.array_equal(xs, x[lo * k:hi * k]) and np.array_equal(ys, y[:(hi - lo) * k])
