"""The compiled kernels (core/native/kernel.c) against the numpy code they replace: the same bits for full
bakes, per-triangle layers, incremental drags (frames and dirty rectangles), the pull-push and
the Gaussian; on both installed builds (the CPU's pick and the portable one).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from conftest import unavailable
from core_helpers import ramp_image
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage
from test_core_incremental import apply_edit, assert_same, demo_skin, edits, holey_sphere

from litsphere.core.baking import blur, parallel
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.baking.blur import BlurCache, _gaussian, disk_blur_planes, gaussian_planes
from litsphere.core.baking.fill import PullPushCache, pull_push_planes
from litsphere.core.baking.incremental import IncrementalBaker
from litsphere.core.baking.raster import rasterize_many
from litsphere.core.baking.raster_setup import prepare
from litsphere.core.geometry import synthetic
from litsphere.core.geometry.capture import PlanarTriangle, SphericalTriangle
from litsphere.core.native import compiled, kernels


@pytest.fixture(scope="module", autouse=True, params=["auto", "avx2", "portable"])
def built(request):
    """The installed kernels, once per build: every test of this module runs on the build this
    CPU picks ('auto': AVX-512 where it has it), on the AVX2 one (x86-64 CPUs without AVX-512)
    and on the portable one (any CPU of the architecture). Not installed (no C compiler at
    install): skipped, except in CI (LITSPHERE_REQUIRE_KERNELS=1), where it fails."""
    with kernels.using_isa("portable"):
        portable = kernels.ensure()
        if portable is None:
            unavailable("the compiled kernels", "LITSPHERE_REQUIRE_KERNELS", kernels.status())
    if request.param == "avx2" and not portable.c.ls_cpu_avx2():
        pytest.skip("this CPU has no AVX2 (or is not x86-64)")
    with kernels.using_isa(request.param):
        lib = kernels.ensure()
        assert lib is not None, kernels.status()
        if request.param != "auto":
            assert lib.isa == request.param
        elif portable.c.ls_cpu_avx512():
            assert lib.isa == "avx512", kernels.status()  # the AVX-512 path really runs
        yield lib


def both(fn):
    """fn() on the numpy code and on the kernels: (numpy result, compiled result)."""
    with kernels.using("numpy"):
        want = fn()
    with kernels.using("compiled"):
        got = fn()
    return want, got


def two_images_sphere(resolution: int):
    """The 84-triangle capture with every other planar triangle on a second, smaller image, and
    one planar triangle reaching outside its image."""
    sph, images = synthetic.synthetic_sphere(4, 12, resolution, 256)
    images = dict(images)
    images["ramp"] = ramp_image(48, name="ramp")
    for k, planar in enumerate(sph.planar):
        if k % 2:
            planar.image = "ramp"
            planar.points = planar.points * (48 / 256)
    sph.planar[0].points = sph.planar[0].points + (-30.0, 200.0)
    return sph, images


def small_and_rim_sphere(resolution: int):
    """Tiny triangles (the float64 inside test), slivers and triangles with vertices on the rim
    (the antipode test), all on one ramp."""
    def unit(v):
        v = np.asarray(v, float)
        return v / np.linalg.norm(v)

    tris = [
        [unit([0.1, 0.1, 1.0]), unit([0.11, 0.1, 1.0]), unit([0.1, 0.112, 1.0])],
        [unit([0.3, -0.2, 1.0]), unit([0.3 + 1e-6, -0.2, 1.0]), unit([0.3, -0.2 + 1e-6, 1.0])],
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], unit([0.5, 0.5, 0.2])],
        [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], unit([0.4, -0.4, 0.8])],
        [unit([-0.9, 0.1, 0.05]), unit([-0.1, 0.9, 0.05]), unit([-0.5, 0.5, 0.02])],
    ]
    planar = [PlanarTriangle("p", "ramp", np.array([[4.0, 4.0], [60.0, 6.0], [30.0, 58.0]]),
                             np.array([0.5, 0.4, 0.6]))]
    from litsphere.core.projectfile.project import Sphere

    spherical = [SphericalTriangle("p", np.array(t, float)) for t in tris]
    return Sphere(resolution, 0.0, "pull-push", planar, spherical, name="s"), {
        "ramp": ramp_image(64, name="ramp")
    }


CASES = {
    "holey": holey_sphere,
    "84": lambda r: synthetic.synthetic_sphere(4, 12, r, 256),
    "two images": two_images_sphere,
    "small and rim": small_and_rim_sphere,
}


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize(
    "knobs",
    [
        dict(resolution=97),
        dict(resolution=200, blur=2.5),
        dict(resolution=128, blur=1.0, fill="nearest"),
        dict(resolution=64, fill="none", blur=1.0),
        dict(resolution=96, supersample=2, blur=1.0),
        dict(resolution=128, filter="nearest"),
        dict(resolution=128, colour="srgb", blur=1.0),
        dict(resolution=512, blur=2.0),
    ],
    ids=lambda k: ",".join(f"{a}={b}" for a, b in k.items()),
)
def test_full_bakes_are_bit_identical(case, knobs):
    sph, images = CASES[case](knobs["resolution"])
    st_ = BakeSettings(**knobs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        want, got = both(lambda: bake_sphere(sph, images, st_))
    assert_same(got, want)


def test_demo_skin_and_a_grid_without_the_cached_z_plane():
    """The demo's skin (four big instanced triangles) at 512² with blur, and a sub-sample grid
    above raster.CACHED_GRID (the z plane computed per triangle)."""
    sph, images = demo_skin()
    for st_ in (BakeSettings(resolution=512, blur=2.0), BakeSettings(resolution=1040,
                                                                      supersample=2)):
        want, got = both(lambda st_=st_: bake_sphere(sph, images, st_))
        assert_same(got, want)


def test_layers_are_bit_identical_per_triangle():
    """rasterize_many's layers: the same boxes, None for the same triangles, the same bits."""
    sph, images = two_images_sphere(200)
    by = {p.id: p for p in sph.planar}
    tris = sph.spherical
    prep = prepare(
        np.stack([t.normals for t in tris]),
        np.stack([by[t.planar].points for t in tris]),
        np.stack([by[t.planar].midpoints for t in tris]),
    )
    items = [(i, images[by[t.planar].image]) for i, t in enumerate(tris)]
    for k in (1, 3):
        want, got = both(lambda k=k: rasterize_many(prep, items, 200, k))
        assert [a is None for a in want] == [b is None for b in got]
        for a, b in zip(want, got, strict=True):
            if a is not None:
                assert (a.j0, a.i0, a.rgba.shape) == (b.j0, b.i0, b.rgba.shape)
                assert np.array_equal(a.rgba, b.rgba)


@settings(max_examples=25, deadline=None)
@given(
    kind=st.sampled_from(["holey", "skin"]),
    resolution=st.sampled_from([64, 97, 200]),
    blur=st.sampled_from([0.0, 1.0, 2.5]),
    fill=st.sampled_from(["pull-push", "nearest", "none"]),
    supersample=st.sampled_from([1, 2]),
    threads=st.sampled_from([1, 2]),
    frames=st.lists(edits, min_size=1, max_size=4),
)
def test_drags_match_frame_by_frame_with_the_same_dirty_rectangles(
    kind, resolution, blur, fill, supersample, threads, frames
):
    """Two incremental bakers, one per code path, through the same edits: every frame, the
    re-baked layer count and the re-blurred rectangle are the same."""
    make = holey_sphere if kind == "holey" else (lambda r: demo_skin())
    sph, images = make(resolution)
    stg = BakeSettings(resolution=resolution, blur=blur, fill=fill, supersample=supersample)
    numpy_baker, compiled_baker = IncrementalBaker(images), IncrementalBaker(images)
    with warnings.catch_warnings(), parallel.using_threads(threads, always=threads > 1):
        warnings.simplefilter("ignore")
        for edit in [None, *frames]:
            if edit is not None:
                apply_edit(sph, edit)
            with kernels.using("numpy"):
                want = numpy_baker.bake(sph, stg)
            with kernels.using("compiled"):
                got = compiled_baker.bake(sph, stg)
            assert_same(got, want)
            assert compiled_baker.last_rebaked == numpy_baker.last_rebaked
            assert compiled_baker.last_reblurred == numpy_baker.last_reblurred


@pytest.mark.parametrize("sigma", [0.1, 0.5, 1.0, 2.0, 3.3, 6.0])
@pytest.mark.parametrize("shape", [(3, 64, 64), (1, 37, 130), (4, 129, 7), (2, 5, 5)])
def test_gaussian_equals_scipy(sigma, shape):
    img = np.random.default_rng(len(shape) + int(10 * sigma)).random(shape, dtype=np.float32)
    want = ndimage.gaussian_filter(img, (0.0, sigma, sigma), mode="constant", truncate=4.0)
    with kernels.using("compiled"), parallel.using_threads(2, always=True):
        got = _gaussian(img, sigma)
    assert np.array_equal(got, want)


@pytest.mark.parametrize("sigma", [0.5, 2.0, 6.0])
@pytest.mark.parametrize("shape", [(3, 64, 64), (1, 37, 130), (2, 129, 7), (1, 5, 5)])
def test_gaussian_spans_keep_the_bits_inside_and_zero_outside(built, sigma, shape):
    """With per-row spans the kernel computes only those columns (its passes narrowed to what
    they read): there the bits of scipy's Gaussian times the scale, elsewhere 0; rows with an
    empty span are all 0."""
    rng = np.random.default_rng(shape[1] + int(10 * sigma))
    img = rng.random(shape, dtype=np.float32)
    mult = rng.random(shape[1:], dtype=np.float32)
    scale = rng.random(shape[1:], dtype=np.float32)
    h, w = shape[1:]
    start = rng.integers(-3, w + 3, h)
    spans = np.stack([start, start + rng.integers(-2, w + 4, h)], axis=1)
    want = ndimage.gaussian_filter(img * mult, (0.0, sigma, sigma), mode="constant",
                                   truncate=4.0) * scale
    radius = int(4.0 * sigma + 0.5)
    for threads in (1, 2):
        with parallel.using_threads(threads, always=True):
            got = compiled.gaussian(built, img, sigma, radius, mult, scale, spans=spans)
        cols = np.arange(w)
        keep = (cols >= spans[:, :1]) & (cols < spans[:, 1:])
        assert np.array_equal(got[:, keep], want[:, keep])
        assert not got[:, ~keep].any()


@pytest.mark.parametrize("r", [3, 4, 5, 17, 64, 129, 200])
def test_disk_extension_equals_pull_push(built, r):
    """The disk blur's extension (the mask's pyramid cached per R, each level pushed only where
    its weight is < 1, found from row spans) is
    pull_push_planes on the disk mask bit for bit, channel-first or into an (R, R, C) output,
    clamped or not, on one thread or two, for any colour (zeros outside the disk or not)."""
    rng = np.random.default_rng(r)
    m = blur.disk_region(r).astype(np.float32)
    for colour in (rng.random((3, r, r), dtype=np.float32) * m,
                   rng.random((2, r, r), dtype=np.float32) * 1.5 - 0.2):
        for clip in (False, True):
            want = pull_push_planes(colour, m, clip=clip)
            for threads in (1, 2):
                with parallel.using_threads(threads, always=True):
                    got = blur.extend_compiled(built, colour.copy(), blur.disk_extension(built, r), None, clip)
                    into = np.empty((r, r, colour.shape[0]), np.float32)
                    blur.extend_compiled(built, colour.copy(), blur.disk_extension(built, r), into, clip)
                assert np.array_equal(got, want)
                assert np.array_equal(into, np.moveaxis(want, 0, 2))


def test_disk_blur_and_its_cache_are_bit_identical():
    rng = np.random.default_rng(3)
    img = rng.random((3, 150, 150), dtype=np.float32)
    for sigma in (0.7, 2.0):
        caches = {}
        for m in ("numpy", "compiled"):
            with kernels.using(m):
                caches[m] = BlurCache()
                first = disk_blur_planes(img, sigma, cache=caches[m])
                edited = img.copy()
                edited[:, 40:52, 90:101] += 0.25
                second = disk_blur_planes(edited, sigma, cache=caches[m])
                plain = gaussian_planes(edited, sigma)
                caches[m] = (first, second, plain, caches[m].last_box)
        a, b = caches["numpy"], caches["compiled"]
        for x, y in zip(a[:3], b[:3], strict=True):
            assert np.array_equal(x, y)
        assert a[3] == b[3]


@pytest.mark.parametrize("shape", [(64, 64), (65, 33), (1, 40), (40, 1), (3, 2), (1, 1)])
def test_pull_push_is_bit_identical(shape):
    rng = np.random.default_rng(sum(shape))
    w = rng.random(shape, dtype=np.float32)
    w[w < 0.4] = 0.0
    w[w > 0.8] = 1.0
    p = rng.random((3, *shape), dtype=np.float32) * w
    where = rng.random(shape) < 0.7
    for kw in (dict(), dict(where=where)):
        want, got = both(lambda kw=kw: pull_push_planes(p, w, **kw))
        assert np.array_equal(got, want)
        # into a channel-last output (the compiled push: its small levels in one call)
        want, got = both(lambda kw=kw: pull_push_planes(p, w, out=np.empty((*shape, 3), np.float32),
                                                        clip=True, **kw))
        assert np.array_equal(got, want)
    # a cached pull that re-pulls only a dirty rectangle
    results = {}
    for m in ("numpy", "compiled"):
        with kernels.using(m):
            cache = PullPushCache()
            pull_push_planes(p, w, cache=cache)
            q = p.copy()
            q[:, : shape[0] // 2 + 1, : shape[1] // 2 + 1] *= 0.5
            dirty = (slice(0, shape[0] // 2 + 1), slice(0, shape[1] // 2 + 1))
            results[m] = pull_push_planes(q, w, cache=cache, dirty=dirty)
    assert np.array_equal(results["numpy"], results["compiled"])


@pytest.mark.parametrize("shape", [(64, 64), (65, 33), (1, 40), (40, 1), (3, 2), (1, 1)])
def test_the_small_levels_in_one_call_equal_the_steps(built, shape):
    """compiled.pull_levels / push_levels: the same bits as the level-by-level calls."""
    from litsphere.core.baking.fill import clamp_numpy, down2_numpy
    from litsphere.core.native import compiled

    rng = np.random.default_rng(7 + sum(shape))
    q = rng.random((4, *shape), dtype=np.float32) * 1.5
    q[3][q[3] < 0.3] = 0.0  # holes, and weights above 1 to clamp
    want = [q.copy()]
    clamp_numpy(want[0])
    while want[-1].shape[1:] != (1, 1):
        nxt = down2_numpy(want[-1])
        clamp_numpy(nxt)
        want.append(nxt)
    got = compiled.pull_levels(built, q.copy())
    assert len(got) == len(want)
    for a, b in zip(got, want, strict=True):
        assert np.array_equal(a, b)
    top = want[-1]
    x = top[:3] / np.where(top[3] > 0.0, top[3], 1.0)
    for lv in reversed(want[:-1]):
        x = compiled.up2_blend(built, x, lv[:3], lv[3], tuple(lv.shape[1:]))
    assert np.array_equal(compiled.push_levels(built, want), x)
    assert np.array_equal(compiled.push_levels(built, want[-1:]), want[-1][:3] / np.where(
        want[-1][3] > 0.0, want[-1][3], 1.0))


# ------------------------------------------------------------------------------ the cache


def test_the_numpy_mode_turns_the_kernels_off(monkeypatch):
    monkeypatch.setenv("LITSPHERE_KERNEL", "numpy")
    assert kernels.get() is None
    monkeypatch.setenv("LITSPHERE_KERNEL", "auto")
    assert kernels.get() is not None
    with pytest.raises(ValueError):
        with kernels.using("fast"):
            pass


def test_srgb8_rgba_codes_are_those_of_the_table():
    """The upload's RGBA encode (one kernel pass) gives linear_to_srgb8_fast's codes, alpha 255,
    out-of-range and non-finite values included."""
    from litsphere.core.files.colour import linear_to_srgb8_fast, linear_to_srgb8_rgba

    rng = np.random.default_rng(7)
    v = np.concatenate([rng.random(30000), rng.normal(size=3000) * 2,
                        [np.nan, np.inf, -np.inf, 0.0, 1.0, -0.0, 0.5 / 65535]])
    v = v[: len(v) // 3 * 3].astype(np.float32).reshape(-1, 3)
    want, got = both(lambda: linear_to_srgb8_rgba(v))
    assert np.array_equal(got, want) and (got[:, 3] == 255).all()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # numpy's cast of NaN
        assert np.array_equal(got[:, :3], linear_to_srgb8_fast(v))
    planes = rng.random((37, 41, 4), dtype=np.float32)  # four channels in: the first three used
    assert np.array_equal(both(lambda: linear_to_srgb8_rgba(planes))[1][..., :3],
                          linear_to_srgb8_fast(planes[..., :3]))
