"""The GPU bake: covering geometry (numpy) and agreement with the core's numpy bake (GL)."""

from __future__ import annotations

import numpy as np
import pytest
from bench_helpers import point_in_triangles, rgba_image, unit
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from strategies import near_degenerate_spherical_triangles, spherical_triangles

from litsphere.core.baking.sampling import sample
from litsphere.core.files.images import SourceImage
from litsphere.core.geometry.capture import (
    classify_planes,
    piece_homographies,
    planar_pieces,
    spherical_pieces,
)
from litsphere.core.geometry.spheremap import texel_normals
from litsphere.render.gpu_bake import RasterJob, convex_hull, covering_fan


def test_convex_hull_square_with_interior_points():
    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [0.2, 0.7], [1, 0.5]], float)
    hull = convex_hull(pts)
    assert len(hull) == 4
    area = 0.5 * np.sum(hull[:, 0] * np.roll(hull[:, 1], -1) - np.roll(hull[:, 0], -1) * hull[:, 1])
    assert area == pytest.approx(1.0)  # counter-clockwise, the unit square


@settings(max_examples=60, deadline=None)
@given(st.one_of(spherical_triangles(), near_degenerate_spherical_triangles()))
def test_covering_fan_covers_every_inside_texel(tri):
    from litsphere.core.geometry.capture import spherical_problem

    assume(spherical_problem(tri) is None)
    r = 96
    n, inside = texel_normals(r)
    g = classify_planes(unit(tri))
    claimed = inside & np.all(n @ g[:, :3] >= 0.0, axis=-1)
    fan = covering_fan(unit(tri), margin=2.0 * 2.0 / r).reshape(-1, 3, 2).astype(np.float64)
    pts = n[claimed][:, :2]
    assert point_in_triangles(pts, fan).all()


def _jobs(tris, planar, image="a"):
    return [RasterJob(unit(s), p, np.full(3, 0.5), image) for s, p in zip(tris, planar, strict=True)]


@pytest.mark.gl
def test_rasterize_matches_core_sampling(gl_ctx):
    """Per texel, the GPU's premultiplied sample equals core.sampling at the core's planar point."""
    from litsphere.render.gpu_bake import GpuBaker

    img = rgba_image(50, 70, seed=3, alpha=True)
    src = SourceImage(img[..., :3], img[..., 3])
    tri = unit(np.array([[0.0, 0.0, 1.0], [0.9, 0.2, 0.3], [0.1, 0.95, 0.2]]))
    pl = np.array([[5.0, 4.0], [66.0, 10.0], [30.0, 47.0]])
    r = 64
    rgb, cov = GpuBaker(gl_ctx).rasterize(_jobs([tri], [pl]), {"a": src.premultiplied()}, r)
    n, inside = texel_normals(r)
    g = classify_planes(tri)
    claimed = inside & np.all(n @ g[:, :3] >= 0.0, axis=-1)
    h = piece_homographies(spherical_pieces(tri), planar_pieces(pl, np.full(3, 0.5)))
    nn = n[claimed]
    corner = nn @ g[:, 3:] > 0.0
    piece = np.where(corner[:, 0], 0, np.where(corner[:, 1], 1, np.where(corner[:, 2], 2, 3)))
    hh = np.einsum("nk,nkc->nc", nn, h[piece])
    want = sample(src, hh[:, :2] / hh[:, 2:])
    assert np.abs(rgb[claimed] - want[:, :3]).max() < 1e-4
    assert np.abs(cov[claimed] - want[:, 3]).max() < 1e-4
    assert np.all(cov[~claimed & (np.abs(n @ g[:, :3]).min(-1) > 1e-3)] == 0.0)


# --------------------------------------------------------------------------- against core.bake

GPU_SETTINGS = [
    dict(),
    dict(supersample=2),
    dict(filter="nearest"),
    dict(colour="srgb"),
    dict(fill="none"),
    dict(fill="nearest", blur=1.5),
]


@pytest.fixture(scope="module")
def overlapping_case():
    """A synthetic capture plus overlapping, half-transparent and off-image triangles."""
    from litsphere.core.geometry.capture import PlanarTriangle, SphericalTriangle
    from litsphere.core.geometry.synthetic import synthetic_sphere

    sphere, images = synthetic_sphere(4, 8, resolution=96, art_size=160)
    img = rgba_image(40, 60, seed=5, alpha=True)
    images["noise"] = SourceImage(img[..., :3], img[..., 3], None, "noise")
    over = unit(np.array([[0.1, 0.1, 1.0], [0.8, 0.3, 0.5], [0.2, 0.9, 0.4]]))
    sphere.planar.append(PlanarTriangle("n0", "noise", np.array([[-10.0, 5.0], [70.0, 8.0], [30.0, 50.0]]), np.array([0.3, 0.5, 0.7])))
    sphere.spherical.append(SphericalTriangle("n0", over))
    sphere.spherical.append(SphericalTriangle("t3", unit(np.array([[-0.5, -0.5, 0.7], [0.3, -0.6, 0.7], [-0.1, 0.2, 1.0]]))))
    return sphere, images


@pytest.mark.gl
@pytest.mark.parametrize("knobs", GPU_SETTINGS, ids=lambda k: ",".join(f"{a}={b}" for a, b in k.items()) or "default")
def test_gpu_bake_agrees_with_numpy_bake(gl_ctx, overlapping_case, knobs):
    from litsphere.core.baking.bake import BakeSettings, bake_sphere
    from litsphere.render.gpu_bake import gpu_bake
    from litsphere.tolerances import TOL

    sphere, images = overlapping_case
    st = BakeSettings(resolution=sphere.resolution, **knobs)
    a = bake_sphere(sphere, images, st)
    b = gpu_bake(sphere, images, st, ctx=gl_ctx)
    assert b.rgb.shape == a.rgb.shape and b.rgb.dtype == np.float32
    assert np.abs(b.rgb - a.rgb).max() <= TOL.gpu_bake_agreement
    assert np.abs(b.coverage - a.coverage).max() <= TOL.gpu_bake_agreement
    assert 0.3 < a.coverage.mean() < 1.0  # the case has holes and partial coverage


@pytest.mark.gl
def test_gpu_bake_skips_like_numpy(gl_ctx):
    from litsphere.core.baking.bake import bake_sphere
    from litsphere.core.geometry.capture import PlanarTriangle, SphericalTriangle
    from litsphere.core.projectfile.model import Sphere
    from litsphere.errors import DegenerateWarning
    from litsphere.render.gpu_bake import gpu_bake

    img = rgba_image(16, 16)
    images = {"a": SourceImage(img[..., :3], img[..., 3])}
    pts = np.array([[1.0, 1.0], [15.0, 1.0], [8.0, 15.0]])
    sphere = Sphere(resolution=32, planar=[PlanarTriangle("p", "a", pts, np.full(3, 0.5))], spherical=[
        SphericalTriangle("p", unit(np.array([[1.0, 0, 0.1], [0, 1.0, 0.1], [-1.0, 0, 0.1]]) * [1, 1, 0]) + [0, 0, 1e-14]),
        SphericalTriangle("missing", unit(np.eye(3) + 0.1)),
        SphericalTriangle("p", unit(np.array([[0, 0, 1.0], [0.5, 0, 1], [0, 0.5, 1]]))),
    ], name="s")
    with pytest.warns(DegenerateWarning):
        a = bake_sphere(sphere, images)
    with pytest.warns(DegenerateWarning):
        b = gpu_bake(sphere, images, ctx=gl_ctx)
    assert b.skipped == a.skipped == [0, 1]
    assert b.warnings == a.warnings
    assert np.abs(b.rgb - a.rgb).max() <= 1 / 255


@pytest.mark.gl
def test_gpu_bake_all_hole_sphere(gl_ctx):
    from litsphere.core.baking.bake import bake_sphere
    from litsphere.core.projectfile.model import Sphere
    from litsphere.render.gpu_bake import gpu_bake

    sphere = Sphere(resolution=16, name="empty")
    a, b = bake_sphere(sphere, {}), gpu_bake(sphere, {}, ctx=gl_ctx)
    assert np.all(np.isfinite(b.rgb)) and b.coverage.max() == 0.0
    assert np.array_equal(a.rgb, b.rgb) and b.warnings == a.warnings


@pytest.mark.gl
def test_gpu_bake_refuses_sizes_beyond_the_gpu(gl_ctx):
    from litsphere.errors import LitsphereError
    from litsphere.render.gpu_bake import baker_for

    limit = int(gl_ctx.info["GL_MAX_TEXTURE_SIZE"])
    baker = baker_for(gl_ctx)
    baker._check_size(limit, "ok")
    with pytest.raises(LitsphereError, match="largest texture"):
        baker._check_size(limit + 1, "a huge source image")
