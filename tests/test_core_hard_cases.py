"""Issue 2 item 6: the hard cases stay numerically stable, and property tests over random and
near-degenerate triangles (the image is always finite and in [0, 1])."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.geometry import capture, spheremap, synthetic
from litsphere.errors import DegenerateWarning
from litsphere.tolerances import TOL
from tests.core_helpers import OCTANT, flat_image, ramp_image, sphere_of
from tests.strategies import (
    near_degenerate_spherical_triangles,
    planar_triangles,
    raw_normals,
    spherical_triangles,
)

RIM3 = np.array([[1, 0, 0], [-0.5, np.sqrt(3) / 2, 0], [-0.5, -np.sqrt(3) / 2, 0]])  # 120° apart
ANTIPODAL = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 0.6, 0.8]])
COINCIDENT = np.array([[0.0, 0, 1], [0.0, 0, 1], [1.0, 0, 1]])


@pytest.mark.parametrize(
    "bad, reason", [(RIM3, "great circle"), (ANTIPODAL, "antipodal"), (COINCIDENT, "coincide")]
)
def test_degenerate_triangles_are_skipped_with_a_warning_naming_them(bad, reason):
    sph = sphere_of([OCTANT, bad, OCTANT @ np.diag([-1, 1, 1])], name="skin")
    with pytest.warns(
        DegenerateWarning, match=f"sphere 'skin': spherical triangle 1 skipped: .*{reason}"
    ):
        res = bake_sphere(sph, {"art": flat_image()})
    assert res.skipped == [1] and reason in res.warnings[0]
    assert np.isfinite(res.rgb).all() and np.isfinite(res.coverage).all()
    assert res.coverage.sum() > 0  # the others still bake
    assert capture.spherical_problem(bad) is not None


def _frame(c):
    c = np.asarray(c, float) / np.linalg.norm(c)
    a = np.cross(c, [0, 0, 1.0])
    a /= np.linalg.norm(a)
    return c, a, np.cross(c, a)


@pytest.mark.parametrize("size", [1e-6, 1e-4])
def test_tiny_triangles_are_finite_and_cover_at_most_a_texel(size):
    c, a, b = _frame([0.3, 0.2, 0.9])
    tri = np.array([c, c + size * a, c + size * b])
    assert capture.spherical_problem(tri) is None
    res = bake_sphere(
        sphere_of([tri], resolution=64), {"art": ramp_image()}, BakeSettings(64, supersample=4)
    )
    assert np.isfinite(res.rgb).all() and res.rgb.min() >= 0 and res.rgb.max() <= 1
    assert res.coverage.sum() <= 1.0


def test_a_texel_inside_a_tiny_triangle_is_covered():
    r = 64
    n, _ = spheremap.texel_normals(r)
    c = n[20, 40]
    _, a, b = _frame(c)
    s = 1e-6
    tri = np.array([c - s * a - s * b, c + 2 * s * a - s * b, c + 2 * s * b])
    res = bake_sphere(sphere_of([tri], resolution=r, fill="none"), {"art": flat_image()})
    assert res.coverage[20, 40] == 1.0 and res.coverage.sum() == 1.0


def test_slivers_and_rim_vertices_and_non_unit_normals():
    c, a, b = _frame([0.2, -0.3, 0.9])
    sliver = np.array([c - 0.6 * a, c + 0.6 * a, c + 1e-6 * b])
    rim = np.array([[1.0, 0, 0], [0, -1.0, 0], [0.5, -0.5, 0.7]])
    for tri in (sliver, rim):
        res = bake_sphere(sphere_of([tri], resolution=64, fill="none"), {"art": ramp_image()})
        assert np.isfinite(res.rgb).all() and not res.skipped
    res = bake_sphere(sphere_of([rim], resolution=64, fill="none"), {"art": flat_image()})
    xy = spheremap.texel_centres(64)
    assert (res.coverage[np.hypot(xy[..., 0], xy[..., 1]) > 0.97] > 0).any()  # reaches the rim
    unit = bake_sphere(sphere_of([rim], resolution=64), {"art": ramp_image()})
    scaled = bake_sphere(
        sphere_of([rim * [[3.0], [0.01], [250.0]]], resolution=64), {"art": ramp_image()}
    )
    assert np.abs(unit.rgb - scaled.rgb).max() < 1e-5


def test_slightly_back_facing_normal_within_tolerance_is_clamped():
    tri = np.array([[1.0, 0, -0.5 * TOL.back_facing_z], [0, 1.0, 0], [0, 0, 1.0]])
    res = bake_sphere(sphere_of([tri], resolution=32), {"art": flat_image()})
    assert not res.skipped and np.isfinite(res.rgb).all()


@pytest.mark.parametrize(
    "mids", [(0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.5)]
)
def test_collapsed_midpoints_stay_finite_and_continuous(mids):
    """The ramp encodes the planar point: neighbouring texels inside the triangle must map to
    nearby planar points (no jump at piece boundaries), even when a planar piece collapses."""
    r = 128
    tri = capture.normalize_normals(
        np.array([[0.05, 0.05, 1.0], [0.95, 0.1, 0.3], [0.1, 0.95, 0.3]])
    )
    pts = ((4.0, 4.0), (60.0, 4.0), (4.0, 60.0))
    res = bake_sphere(sphere_of([tri], pts, mids, resolution=r, fill="none"), {"art": ramp_image()})
    assert np.isfinite(res.rgb).all()
    full = res.coverage == 1.0
    p = res.rgb[..., :2] * 64  # planar point, pixels
    both_x = full[:, 1:] & full[:, :-1]
    both_y = full[1:, :] & full[:-1, :]
    jump = max(np.abs(np.diff(p, axis=1))[both_x].max(), np.abs(np.diff(p, axis=0))[both_y].max())
    # Without a discontinuity a step of one texel moves the planar point by at most a few pixels
    # (the triangle spans ~56 px over ~60 texels; a collapsed piece stretches its neighbour 2x).
    assert jump < 6.0


@pytest.mark.parametrize(
    "points",
    [((10, 10), (30, 30), (50, 50)), ((20, 20), (20, 20), (20, 20)), ((5, 5), (40, 5), (40, 5))],
)
def test_collinear_and_coincident_planar_points(points):
    res = bake_sphere(sphere_of([OCTANT], points, resolution=48), {"art": ramp_image()})
    assert np.isfinite(res.rgb).all() and res.coverage.sum() > 0
    if points[0] == points[1] == points[2]:
        n, inside = spheremap.texel_normals(48)
        octant = inside & (n[..., 0] > 0) & (n[..., 1] > 0)
        assert np.allclose(res.rgb[octant], res.rgb[octant][0], atol=1e-6)  # one colour


def test_float32_and_float64_inputs_agree_within_one_step():
    sph64, images = synthetic.synthetic_sphere(4, 12, resolution=96, art_size=192)
    sph32, _ = synthetic.synthetic_sphere(4, 12, resolution=96, art_size=192)
    for p in sph32.planar:
        p.points = p.points.astype(np.float32)
        p.midpoints = p.midpoints.astype(np.float32)
    for t in sph32.spherical:
        t.normals = t.normals.astype(np.float32)
    a = bake_sphere(sph64, images).rgb
    b = bake_sphere(sph32, images).rgb
    from litsphere.core.files.images import encode

    diff = np.abs(encode(a).astype(int) - encode(b).astype(int))
    assert diff.max() <= 1 and (diff > 0).mean() < 0.01
    assert np.abs(a - b).max() <= TOL.dtype_agreement


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.one_of(spherical_triangles(), near_degenerate_spherical_triangles()),
        min_size=1,
        max_size=4,
    ),
    planar_triangles(),
    st.sampled_from([1, 2]),
    st.sampled_from(["pull-push", "none"]),
    st.sampled_from([0.0, 1.5]),
)
def test_property_image_always_finite_and_in_range(tris, planar, k, fill, blur):
    pts, mids = planar
    img = ramp_image(64)
    img.alpha[:, :8] = 0.0  # a transparent strip
    sph = sphere_of(tris, pts, mids, resolution=32, fill=fill, blur=blur)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DegenerateWarning)
        res = bake_sphere(sph, {"art": img}, BakeSettings(32, blur, fill, supersample=k))
    for a in (res.rgb, res.coverage):
        assert np.isfinite(a).all() and a.min() >= 0.0 and a.max() <= 1.0
    assert res.rgb.dtype == np.float32 and res.rgb.shape == (32, 32, 3)
    for i in res.skipped:
        assert capture.spherical_problem(tris[i]) is not None


@settings(max_examples=30, deadline=None)
@given(st.lists(raw_normals(), min_size=3, max_size=3))
def test_property_normals_of_any_length(normals):
    tri = np.array(normals)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DegenerateWarning)
        a = bake_sphere(sphere_of([tri], resolution=24), {"art": ramp_image()})
        b = bake_sphere(
            sphere_of([capture.normalize_normals(tri)], resolution=24), {"art": ramp_image()}
        )
    assert np.isfinite(a.rgb).all()
    assert np.abs(a.rgb - b.rgb).max() < 1e-4
