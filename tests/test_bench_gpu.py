"""The GPU bake: covering geometry (numpy) and agreement with the core's numpy bake (GL)."""

from __future__ import annotations

import numpy as np
import pytest
from bench_helpers import point_in_triangles, rgba_image, spherical_triangles, unit
from hypothesis import given, settings

from litsphere.core.capture import classify_planes, piece_homographies, planar_pieces, spherical_pieces
from litsphere.core.images import SourceImage
from litsphere.core.sampling import sample
from litsphere.core.spheremap import texel_normals
from litsphere.render.gpu_bake import RasterJob, convex_hull, covering_fan


def test_convex_hull_square_with_interior_points():
    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [0.2, 0.7], [1, 0.5]], float)
    hull = convex_hull(pts)
    assert len(hull) == 4
    area = 0.5 * np.sum(hull[:, 0] * np.roll(hull[:, 1], -1) - np.roll(hull[:, 0], -1) * hull[:, 1])
    assert area == pytest.approx(1.0)  # counter-clockwise, the unit square


@settings(max_examples=40, deadline=None)
@given(spherical_triangles())
def test_covering_fan_covers_every_inside_texel(tri):
    r = 96
    n, inside = texel_normals(r)
    g = classify_planes(unit(tri))
    claimed = inside & np.all(n @ g[:, :3] >= 0.0, axis=-1)
    fan = covering_fan(unit(tri), margin=2.0 * 2.0 / r).reshape(-1, 3, 2).astype(np.float64)
    pts = n[claimed][:, :2]
    assert point_in_triangles(pts, fan).all()


def _jobs(tris, planar, image="a"):
    jobs = []
    for s, p in zip(tris, planar, strict=True):
        s = unit(s)
        jobs.append(RasterJob(s, spherical_pieces(s), planar_pieces(p, np.full(3, 0.5)), image))
    return jobs


@pytest.mark.gl
def test_rasterize_matches_core_sampling(gl_ctx):
    """Per texel, the GPU's premultiplied sample equals core.sampling at the core's planar point."""
    from litsphere.render.gpu_bake import GpuBaker

    img = rgba_image(50, 70, seed=3, alpha=True)
    src = SourceImage(img[..., :3], img[..., 3])
    tri = unit(np.array([[0.0, 0.0, 1.0], [0.9, 0.2, 0.3], [0.1, 0.95, 0.2]]))
    pl = np.array([[5.0, 4.0], [66.0, 10.0], [30.0, 47.0]])
    r = 64
    rgb, cov = GpuBaker(gl_ctx).rasterize(_jobs([tri], [pl]), {"a": img}, r)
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
