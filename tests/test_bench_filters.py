"""The bench's own numerics: the footprint (mip) filter, the exact painting, the truth map."""

from __future__ import annotations

import numpy as np
import pytest
from bench_helpers import rgba_image

from litsphere.bench.cases import exact_painting, grid_capture, painting, shade, truth_map
from litsphere.bench.footprint import (
    FootprintSampler,
    footprint_bake,
    footprints,
    mip_pyramid,
    sample_footprint,
)
from litsphere.bench.metrics import map_error
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.baking.sampling import sample
from litsphere.core.files.images import SourceImage


@pytest.mark.parametrize("shape", [(64, 64), (37, 50), (1, 9)])
def test_mip_pyramid_levels_and_mean(shape):
    pm = rgba_image(*shape, seed=2, alpha=True)
    levels = mip_pyramid(pm)
    assert levels[-1].shape[:2] == (1, 1)
    for a, b in zip(levels, levels[1:], strict=False):
        assert b.shape[0] == (a.shape[0] + 1) // 2 and b.shape[1] == (a.shape[1] + 1) // 2
    if shape == (64, 64):  # powers of two: every level keeps the mean exactly
        for lev in levels:
            assert lev.mean(axis=(0, 1)) == pytest.approx(pm.mean(axis=(0, 1)), abs=1e-5)


def test_footprint_of_one_pixel_is_the_core_bilinear_sample():
    img = rgba_image(20, 30, seed=4, alpha=True)
    src = SourceImage(img[..., :3], img[..., 3])
    pts = np.random.default_rng(1).uniform([-2, -2], [32, 22], size=(500, 2))
    got = sample_footprint(mip_pyramid(src.premultiplied()), pts, np.ones(len(pts)))
    want = sample(src, pts)
    assert np.abs(got - want).max() < 1e-5


def test_footprint_of_the_whole_image_is_its_mean():
    img = rgba_image(32, 32, seed=6)
    levels = mip_pyramid(img)
    got = sample_footprint(levels, np.array([[16.0, 16.0]]), np.array([64.0]))
    assert got[0] == pytest.approx(img.mean(axis=(0, 1)), abs=1e-5)


def test_truth_map_is_a_texel_average():
    """The k x k sub-samples of a 32² texel are the 2x2 sub-samples of its four 64² texels, so a
    32² truth at sub=4 is the block mean of the 64² truth at sub=2 wherever all lie in the disk."""
    coarse, fine = truth_map(32, sub=4), truth_map(64, sub=2)
    block = fine.reshape(32, 2, 32, 2, 3).mean(axis=(1, 3))
    c = (np.arange(32) + 0.5) / 16 - 1
    deep = np.hypot(c[None, :], c[:, None]) < 0.9
    assert np.abs(coarse - block)[deep].max() < 1e-5
    # and it converges to the point value at the centre of the map as texels shrink
    centre = shade(np.array([0.0, 0.0, 1.0]))
    errs = [np.abs(truth_map(r, sub=4)[r // 2 - 1 : r // 2 + 1, r // 2 - 1 : r // 2 + 1].mean(axis=(0, 1)) - centre).max()
            for r in (32, 128, 512)]
    assert errs[2] < errs[1] < errs[0]


def test_exact_painting_bakes_to_the_analytic_sphere():
    """Painted through the capture's own mapping, the bake is exact up to sampling: far below
    the orthographic painting's model error, and supersampling brings it closer still."""
    r, size = 64, 256
    truth = truth_map(r, sub=4)
    c = (np.arange(r) + 0.5) / r * 2 - 1
    inside = np.hypot(c[None, :], c[:, None]) < 0.9
    case = grid_capture(4, 8, painting(size), resolution=r)
    ortho = bake_sphere(case.sphere, case.images).rgb
    case.images = {"painting": exact_painting(case, size)}
    exact = [bake_sphere(case.sphere, case.images, BakeSettings(resolution=r, supersample=k)).rgb for k in (1, 4)]

    def rms(x):
        return float(np.sqrt(np.mean((x - truth)[inside] ** 2)))

    assert rms(exact[0]) < 0.25 * rms(ortho)
    assert rms(exact[1]) < 0.6 * rms(exact[0])


def test_footprint_bake_matches_bilinear_without_minification():
    """Where the source is not shrunk (painting as large as the map), the footprint filter stays
    at level 0 and bakes what the bilinear bake does."""
    case = grid_capture(2, 4, painting(64), resolution=64)
    a = bake_sphere(case.sphere, case.images, BakeSettings(resolution=64))
    b = footprint_bake(case.sphere, case.images, BakeSettings(resolution=64))
    assert np.abs(a.rgb - b.rgb)[16:48, 16:48].max() < 0.02


def test_footprint_is_the_source_pixels_one_sample_step_covers():
    """At the centre of the map the orthographic capture of an S² painting maps one sample step
    (2 / R disk units) onto S / R source pixels; the footprints the sampler sees say so."""
    r, size = 64, 1024
    case = grid_capture(4, 8, painting(size), resolution=r)
    sampler, seen = FootprintSampler(), []

    def spy(image, samples):
        seen.append((samples.disk_x, samples.disk_y, footprints(samples)))
        return sampler(image, samples)

    bake_sphere(case.sphere, case.images, BakeSettings(resolution=r), sampler=spy)
    x, y, foot = (np.concatenate(a) for a in zip(*seen, strict=True))
    centre = np.hypot(x, y) < 0.3
    assert centre.sum() > 100
    assert np.abs(foot[centre] / (size / r) - 1.0).max() < 0.03


def test_footprint_bake_beats_bilinear_where_the_source_is_minified():
    """A 1024² painting baked to 64²: bilinear taps alias (RMS about 2 steps against the
    analytic map), the mip levels the footprints pick do not (about 0.8)."""
    r, size = 64, 1024
    case = grid_capture(4, 8, painting(size), resolution=r)
    case.images = {"painting": exact_painting(case, size)}
    truth = truth_map(r, sub=4)
    st = BakeSettings(resolution=r)
    mip = map_error(footprint_bake(case.sphere, case.images, st).rgb, truth)
    bilinear = map_error(bake_sphere(case.sphere, case.images, st).rgb, truth)
    assert mip.rms < 0.45 * bilinear.rms and mip.max < 0.6 * bilinear.max
