"""Pull-push hole filling and the disk-respecting blur."""

from __future__ import annotations

import numpy as np
import pytest

from litsphere.core.baking.blur import angular_blur, disk_blur
from litsphere.core.baking.fill import nearest_fill, pull_push
from litsphere.core.geometry.spheremap import disk_mask


@pytest.mark.parametrize("shape", [(64, 64), (37, 21), (1, 1), (1, 9), (512, 512)])
def test_pull_push_keeps_covered_texels_bit_exact(shape):
    rng = np.random.default_rng(0)
    w = (rng.random(shape) > 0.6).astype(np.float32)
    w[rng.random(shape) > 0.9] = 0.3
    colour = rng.random(shape + (3,)).astype(np.float32)
    out = pull_push(colour * w[..., None], w)
    full = w == 1.0
    assert np.array_equal(out[full], (colour * w[..., None])[full])
    assert np.isfinite(out).all() and out.min() >= 0 and out.max() <= 1


def test_pull_push_constant_fills_everywhere_with_the_constant():
    w = np.zeros((50, 70), np.float32)
    w[20:23, 30:31] = 1.0
    w[40, 5] = 0.5
    c = np.array([0.2, 0.6, 0.9], np.float32)
    out = pull_push(np.broadcast_to(c, (50, 70, 3)) * w[..., None], w)
    assert np.allclose(out, c, atol=1e-6)


def test_pull_push_interpolates_smoothly_between_known_texels():
    # Left column 0, right column 1: the hole between gets values in between, rising left to right.
    w = np.zeros((32, 32), np.float32)
    w[:, 0] = w[:, -1] = 1.0
    p = np.zeros((32, 32, 1), np.float32)
    p[:, -1] = 1.0
    out = pull_push(p, w)[16, :, 0]
    assert out[0] == 0.0 and out[-1] == 1.0
    assert np.all(np.diff(out) >= -1e-6) and 0.2 < out[16] < 0.8


def test_pull_push_with_nothing_known_is_zero():
    assert not pull_push(np.zeros((8, 8, 3)), np.zeros((8, 8))).any()


def test_nearest_fill():
    w = np.zeros((5, 5), np.float32)
    w[0, 0] = 1.0
    w[4, 4] = 0.5
    p = np.zeros((5, 5, 1), np.float32)
    p[4, 4] = 0.25
    out = nearest_fill(p, w)
    assert out[1, 0, 0] == 0.0 and out[3, 4, 0] == pytest.approx(0.5)


def test_disk_blur_keeps_a_constant_and_does_not_darken_the_rim():
    r = 64
    img = np.full((r, r, 3), 0.7, np.float32)
    img[~disk_mask(r)] = 0.0  # garbage outside the disk must not leak in
    out = disk_blur(img, 3.0)
    assert np.allclose(out, 0.7, atol=1e-5)  # inside (rim included), and extended outside


def test_disk_blur_reduces_variation_and_preserves_mean():
    r = 64
    rng = np.random.default_rng(1)
    img = rng.random((r, r, 3)).astype(np.float32)
    m = disk_mask(r)
    out = disk_blur(img, 2.0)
    assert out[m].std() < 0.5 * img[m].std()
    assert abs(out[m].mean() - img[m].mean()) < 0.01
    assert np.array_equal(disk_blur(img, 0.0), img)


def test_disk_blur_matches_plain_gaussian_away_from_the_rim():
    from scipy import ndimage

    r = 96
    yy, xx = np.mgrid[0:r, 0:r]
    img = np.stack([np.sin(xx / 5.0) * 0.4 + 0.5] * 3, axis=2).astype(np.float32)
    out = disk_blur(img, 1.5)
    plain = np.stack([ndimage.gaussian_filter(img[..., c], 1.5) for c in range(3)], axis=2)
    centre = np.hypot(xx - r / 2, yy - r / 2) < r / 2 - 10
    assert np.abs(out[centre] - plain[centre]).max() < 1e-4


def test_angular_blur_of_constant_is_constant():
    img = np.full((24, 24, 3), 0.4, np.float32)
    assert np.allclose(angular_blur(img, 0.2, samples=500), 0.4, atol=1e-5)


@pytest.mark.parametrize("shape", [(64, 64), (37, 50), (2, 9), (33, 2)])
def test_pull_push_cache_with_dirty_rectangles_is_bit_exact(shape):
    from litsphere.core.baking.fill import PullPushCache, pull_push_planes

    rng = np.random.default_rng(4)
    w = (rng.random(shape) > 0.5).astype(np.float32)
    p = rng.random((3,) + shape).astype(np.float32) * w
    cache = PullPushCache()
    pull_push_planes(p, w, cache=cache)
    for _ in range(6):
        r0, c0 = rng.integers(0, shape[0]), rng.integers(0, shape[1])
        r1, c1 = rng.integers(r0, shape[0] + 1), rng.integers(c0, shape[1] + 1)
        w[r0:r1, c0:c1] = rng.random((r1 - r0, c1 - c0)) > 0.3
        p[:, r0:r1, c0:c1] = rng.random((3, r1 - r0, c1 - c0)) * w[r0:r1, c0:c1]
        got = pull_push_planes(p, w, cache=cache, dirty=(slice(r0, r1), slice(c0, c1)))
        assert np.array_equal(got, pull_push_planes(p, w))
