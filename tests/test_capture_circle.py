"""Circle capture (core.circle): the geometry of the fan and rings, the arc midpoints, and the
measured convergence of the bake against the analytic painted sphere."""

from __future__ import annotations

import math

import numpy as np
import pytest

from litsphere.bench.capture import convergence
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.geometry.capture import orientation, spherical_problem
from litsphere.core.geometry.circle import (
    Circle,
    arc_midpoints,
    circle_capture,
    circle_sphere,
    disk_triangles,
    matcap_circle,
)
from litsphere.core.geometry.synthetic import painted_sphere


def test_landmarks_map_as_the_conventions_say():
    c = Circle(100.0, 80.0, 50.0)
    pts = c.project(np.array([[0, 0, 1], [0, 1, 0], [1, 0, 0], [-1, 0, 0], [0, -1, 0]]))
    np.testing.assert_allclose(pts, [[100, 80], [100, 30], [150, 80], [50, 80], [100, 130]])
    # An ellipse turned 90° counter-clockwise on screen: +nx now points up, +ny to the left.
    e = Circle(100.0, 80.0, 50.0, 20.0, 90.0)
    np.testing.assert_allclose(
        e.project(np.array([[1, 0, 0], [0, 1, 0]])), [[100, 30], [80, 80]], atol=1e-12
    )


@pytest.mark.parametrize("rings,sectors", [(1, 3), (2, 8), (6, 24), (5, 7)])
def test_triangles_tile_the_hemisphere_exactly(rings, sectors):
    tris = disk_triangles(rings, sectors)
    assert tris.shape == (sectors * (2 * rings - 1), 3, 3)
    np.testing.assert_allclose(np.linalg.norm(tris, axis=-1), 1.0, atol=1e-15)
    assert (tris[..., 2] >= 0.0).all()
    # All counter-clockwise seen from the viewer, none degenerate (the rim ones included) ...
    assert all(orientation(t) > 0 for t in tris)
    assert all(spherical_problem(t) is None for t in tris)

    # ... and their solid angles add up to the hemisphere's 2π (no gap, no overlap).
    def solid_angle(t):
        a, b, c = t
        num = abs(np.dot(a, np.cross(b, c)))
        den = 1 + a @ b + b @ c + c @ a
        return 2 * math.atan2(num, den)

    assert sum(solid_angle(t) for t in tris) == pytest.approx(2 * math.pi, rel=1e-12)
    # The outermost ring is on the silhouette exactly.
    assert np.isclose(tris[..., 2], 0.0).any() and tris[..., 2].min() == 0.0


def test_planar_vertices_are_the_projections_and_ids_pair_up():
    c = Circle(40.5, 60.25, 30.0, 20.0, 25.0)
    planar, spherical = circle_capture("art", c, 3, 10, id_prefix="k")
    assert len(planar) == len(spherical) == 50
    assert [p.id for p in planar] == [s.planar for s in spherical] == [f"k{i}" for i in range(50)]
    for p, s in zip(planar, spherical, strict=True):
        assert p.image == "art"
        np.testing.assert_allclose(p.points, c.project(s.normals), atol=1e-12)
        assert ((p.midpoints >= 0) & (p.midpoints <= 1)).all()


def test_arc_midpoints_are_the_projected_arc_midpoints():
    tris = disk_triangles(4, 16)
    t = arc_midpoints(tris)
    for tri, tt in zip(tris, t, strict=True):
        for e, (a, b) in enumerate(((0, 1), (1, 2), (2, 0))):
            q = (tri[a] + tri[b]) / np.linalg.norm(tri[a] + tri[b])
            m = tri[a, :2] + tt[e] * (tri[b, :2] - tri[a, :2])
            d = tri[b, :2] - tri[a, :2]
            # The planar midpoint is the foot of the projected arc midpoint on the edge ...
            assert abs((q[:2] - m) @ d) < 1e-12
            same_ring = abs(tri[a, 2] - tri[b, 2]) < 1e-12
            radial = abs(tri[a, 0] * tri[b, 1] - tri[a, 1] * tri[b, 0]) < 1e-12
            if same_ring:  # ... at t = 1/2 on a ring edge (the bisector) ...
                assert tt[e] == pytest.approx(0.5, abs=1e-12)
            elif radial:  # ... on the edge itself, nearer the rim, on a radial one.
                assert np.linalg.norm(q[:2] - m) < 1e-12
                outer = b if np.linalg.norm(tri[b, :2]) > np.linalg.norm(tri[a, :2]) else a
                assert (tt[e] > 0.5) == (outer == b)
    # The biggest change is on the rim's radial edges: θ from 67.5° to 90° puts the arc midpoint
    # at (sin 78.75° − sin 67.5°) / (1 − sin 67.5°) of the way.
    expected = (math.sin(math.radians(78.75)) - math.sin(math.radians(67.5))) / (
        1 - math.sin(math.radians(67.5))
    )
    assert np.abs(t - 0.5).max() == pytest.approx(expected - 0.5, abs=1e-12)


def test_matcap_circle_is_the_inscribed_disk():
    assert matcap_circle(512, 512) == Circle(256.0, 256.0, 256.0)
    assert matcap_circle(300, 200) == Circle(150.0, 100.0, 100.0)


@pytest.mark.parametrize(
    "circle,why",
    [
        (Circle(10, 10, 0), "radius must be > 0"),
        (Circle(10, 10, -3), "radius must be > 0"),
        (Circle(10, 10, 5, 0), "radius must be > 0"),
        (Circle(float("nan"), 10, 5), "cx must be finite"),
        (Circle(10, 10, float("inf")), "r must be finite"),
        (Circle(10, 10, 5, 5, float("nan")), "angle must be finite"),
        (Circle(10, 10, 5, "wide"), "ry must be a number"),
        (Circle(None, 10, 5), "cx must be a number"),
    ],
)
def test_bad_circles_are_refused(circle, why):
    assert why in circle.problem()
    with pytest.raises(ValueError, match=why):
        circle_capture("art", circle)


def test_circle_problems_against_the_image():
    assert Circle(50, 50, 80).problem(100, 100) is None  # partly outside: fine (holes, filled)
    assert "outside the 100x100 image" in Circle(150, 50, 10).problem(100, 100)
    assert "absurd" in Circle(50, 50, 1e9).problem(100, 100)


@pytest.mark.parametrize("rings,sectors", [(0, 8), (65, 8), (4, 2), (4, 257), (2.5, 8), (True, 8)])
def test_density_bounds(rings, sectors):
    with pytest.raises(ValueError, match="must be an integer"):
        circle_capture("art", Circle(1, 1, 1), rings, sectors)


def test_bad_midpoints_mode():
    with pytest.raises(ValueError, match="midpoints"):
        circle_capture("art", Circle(1, 1, 1), midpoints="wobbly")


def test_rim_triangles_leave_no_crack_and_skip_nothing():
    """The whole disk is covered, rim included: every texel centre inside the disk is claimed
    by a triangle (no crack at the thin rim ring), and no triangle is skipped."""
    art = painted_sphere(128, 60.0)
    for rings, sectors in ((1, 3), (2, 8), (16, 64)):
        s = circle_sphere("art", Circle(64.0, 64.0, 60.0), rings, sectors, resolution=64)
        res = bake_sphere(s, {"art": art}, BakeSettings(resolution=64, fill="none"))
        assert not res.skipped and not res.warnings
        xy = (np.arange(64) + 0.5) / 32 - 1
        inside = np.hypot(xy[None, :], xy[:, None]) < 1 - 1e-9
        # Coverage is the art's alpha: 1 inside the painted disk, except its anti-aliased rim.
        inner = np.hypot(xy[None, :], xy[:, None]) < 0.97
        assert (res.coverage[inner] > 0.999).all()
        assert (res.coverage[inside] > 0).all()


def test_capture_converges_at_second_order():
    """Error against the analytic sphere falls steadily, about 4x per halving (second order),
    and the arc midpoints beat t = 1/2 at every density."""
    dens = [(2, 8), (4, 16), (8, 32)]
    arc = convergence(dens, resolution=128, art_size=256)
    half = convergence(dens, resolution=128, art_size=256, midpoints="half")
    rms = [c.rms for c in arc]
    assert rms[0] > rms[1] > rms[2]
    rates = [a / b for a, b in zip(rms, rms[1:], strict=False)]
    assert all(r > 3.0 for r in rates), rates
    assert rms[1] < 1.5  # under 1.5 steps RMS already at 112 triangles
    assert all(h.rms > 1.3 * a.rms for a, h in zip(arc, half, strict=True))
