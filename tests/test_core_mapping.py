"""core/geometry/mapping.py is the mapping the bake runs: raster_setup.prepare's planes and homographies
are mapping's functions of the triangles (bit for bit the per-triangle capture helpers the
geometry tests test), and a change in mapping changes the bake."""

from __future__ import annotations

import numpy as np

from litsphere.core.baking import raster_setup
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.geometry import capture, mapping, synthetic
from litsphere.core.native import kernels


def triangles(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    normals = rng.normal(size=(n, 3, 3))
    normals[..., 2] = np.abs(normals[..., 2]) + 0.05
    return normals, rng.random((n, 3, 2)) * 300.0, rng.random((n, 3))


def test_the_bake_set_up_is_the_per_triangle_maths_bit_for_bit():
    normals, points, mids = triangles(60)
    prep = raster_setup.prepare(normals, points, mids)
    for i in range(len(normals)):
        sph = capture.spherical_pieces(normals[i])
        pla = capture.planar_pieces(points[i], mids[i])
        assert np.array_equal(prep.s[i], sph[[0, 1, 2], [0, 1, 2]])  # the corners' own vertices
        assert np.array_equal(prep.hom[i], capture.piece_homographies(sph, pla))
        planes = capture.classify_planes(prep.s[i])
        assert np.array_equal(prep.tests[i][:, :3], mapping.unit(planes[:, :3].T).T)
        assert np.array_equal(prep.corners[i], planes[:, 3:])


def test_batched_pieces_have_the_subdivision_shapes_and_known_points():
    p = np.array([[[0.0, 0.0], [4.0, 0.0], [0.0, 2.0]]])
    pieces = mapping.planar_pieces(p, np.array([[0.25, 0.5, 1.0]]))
    assert pieces.shape == (1, 4, 3, 2)
    assert np.array_equal(pieces[0, 3], [[1.0, 0.0], [2.0, 1.0], [0.0, 0.0]])  # M01, M12, M20
    s = mapping.front_vertices(np.eye(3)[None] * [[2.0], [3.0], [1.0]])
    q = mapping.arc_midpoints(s)
    np.testing.assert_allclose(q[0, 0], [2**-0.5, 2**-0.5, 0.0], atol=1e-15)
    assert mapping.spherical_pieces(s).shape == (1, 4, 3, 3)
    assert mapping.orientation(s)[0] > 0 and mapping.orientation(s[:, ::-1])[0] < 0


def test_homographies_take_each_piece_onto_its_planar_piece():
    normals, points, mids = triangles(20, seed=3)
    s = mapping.front_vertices(normals)
    sph, pla = mapping.spherical_pieces(s), mapping.planar_pieces(points, mids)
    h = mapping.piece_homographies(sph, pla)
    rng = np.random.default_rng(1)
    w = rng.dirichlet([1, 1, 1], 50)  # (50, 3)
    n = mapping.unit(np.einsum("mk,tpki->tpmi", w, sph))  # points on each spherical piece
    hx = np.einsum("tpmi,tpij->tpmj", n, h)
    assert (hx[..., 2] > 0).all()
    got = hx[..., :2] / hx[..., 2:]
    want = np.einsum("tpmk,tpkj->tpmj",
                     np.stack([[mapping.gnomonic_weights(n[t, p], sph[t, p]) for p in range(4)]
                               for t in range(len(s))]), pla)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)


def test_a_change_in_mapping_changes_the_bake(monkeypatch):
    sph, images = synthetic.synthetic_sphere(2, 6, 64, 64)
    st = BakeSettings(resolution=64)
    with kernels.using("numpy"):
        before = bake_sphere(sph, images, st).rgb
        real = mapping.arc_midpoints
        monkeypatch.setattr(mapping, "arc_midpoints", lambda s: mapping.unit(real(s) + 0.05))
        after = bake_sphere(sph, images, st).rgb
    assert not np.array_equal(before, after)  # the bake runs mapping's maths, not a copy
