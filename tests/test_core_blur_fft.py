"""core.blur_fft: a wide blur by FFT equals scipy's direct Gaussian within TOL.wide_blur, the
blur takes that path above WIDE_RADIUS (never the direct sum, whose cost grows with the radius),
and a wide blur gives the same bits on the numpy and the compiled paths, in a one-shot bake and
in the editor's repeated one."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage
from test_core_incremental import assert_same, holey_sphere

from litsphere.core.baking import blur, blur_fft
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.baking.incremental import IncrementalBaker
from litsphere.core.native import compiled, kernels
from litsphere.tolerances import TOL


def direct(img: np.ndarray, sigma: float) -> np.ndarray:
    return ndimage.gaussian_filter(img, (0.0, sigma, sigma), mode="constant", truncate=4.0)


@pytest.mark.parametrize(("shape", "sigma"), [
    ((3, 64, 64), 5.0), ((3, 64, 64), 40.0), ((1, 37, 90), 12.0), ((4, 90, 37), 60.0),
    ((3, 200, 200), 200.0), ((2, 1, 50), 30.0), ((2, 50, 1), 30.0), ((1, 1, 1), 3.0),
    ((3, 2, 3), 100.0),
])
def test_the_fft_gaussian_is_scipys(shape, sigma):
    img = np.random.default_rng(sum(shape)).random(shape, dtype=np.float32)
    got = blur_fft.gaussian_fft(img, sigma, blur.gaussian_radius(sigma))
    assert got.dtype == np.float32 and got.shape == img.shape
    assert float(np.abs(got - direct(img, sigma)).max()) <= TOL.wide_blur


def test_taps_are_scipys():
    for sigma, radius in ((2.0, 8), (40.0, 160), (0.7, 3)):
        want = compiled.gaussian_weights(sigma, radius)  # read off scipy's impulse response
        got = blur_fft.taps(sigma, radius)
        np.testing.assert_allclose(got[radius:], want, rtol=1e-12, atol=1e-17)
        np.testing.assert_array_equal(got, got[::-1])


def test_a_wide_blur_never_runs_the_direct_sum(monkeypatch):
    """Above WIDE_RADIUS the blur goes through the FFT (the direct sum at 8192² with the widest
    blur a file may ask for ran over an hour); at or below it, through the direct sum."""
    calls = []
    real = compiled.gaussian
    monkeypatch.setattr(compiled, "gaussian", lambda *a, **k: calls.append(1) or real(*a, **k))
    real_nd = ndimage.gaussian_filter
    monkeypatch.setattr(ndimage, "gaussian_filter",
                        lambda *a, **k: calls.append(2) or real_nd(*a, **k))
    img = np.random.default_rng(0).random((3, 96, 96), dtype=np.float32)
    wide = (blur_fft.WIDE_RADIUS + 1) / 4.0 + 0.2  # int(4σ + 0.5) > WIDE_RADIUS
    assert blur_fft.is_wide(blur.gaussian_radius(wide))
    for mode in ("numpy", "compiled"):
        with kernels.using(mode):
            blur.disk_blur_planes(img, wide)
            blur.gaussian_planes(img, wide)
            assert calls == [], mode
            blur.disk_blur_planes(img, blur_fft.WIDE_RADIUS / 4.0)
            assert calls, mode
        calls.clear()


@pytest.mark.parametrize("fill", ["pull-push", "none"])
def test_a_wide_blur_bakes_the_same_on_both_paths_and_again_and_again(fill, monkeypatch):
    sph, images = holey_sphere(128, fill=fill)
    st = BakeSettings(resolution=128, blur=64.0, fill=fill)  # radius 256: by FFT
    with kernels.using("numpy"):
        want = bake_sphere(sph, images, st)
    with kernels.using("compiled"):
        assert_same(bake_sphere(sph, images, st), want)
        baker = IncrementalBaker(images)
        baker.bake(sph, st)
        tri = sph.spherical[3]
        tri.normals = tri.normals * np.array([1.0, 1.0, 1.02])  # a small drag of one vertex
        got = baker.bake(sph, st)
        assert baker.last_reblurred is None  # a wide blur is redone whole, not patched
    with kernels.using("numpy"):
        assert_same(got, bake_sphere(sph, images, st))
    # and it is the blur asked for: the same bake by the direct sum (normalized by a blurred
    # mask of at least ~1/4 inside the disk: the FFT's error at most a few times TOL.wide_blur)
    blur._disk_weights.cache_clear()
    monkeypatch.setattr(blur_fft, "WIDE_RADIUS", 10**9)
    with kernels.using("compiled"):
        slow = bake_sphere(sph, images, st)
    blur._disk_weights.cache_clear()
    assert float(np.abs(slow.rgb - got.rgb).max()) <= 8 * TOL.wide_blur
