"""The compiled kernels (core/kernel.c) against the numpy code they replace: the same bits for full
bakes, per-triangle layers, incremental drags (frames and dirty rectangles), the pull-push and
the Gaussian; and the cache that holds the built library (cold, read-only, broken, no compiler).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest
from conftest import unavailable
from core_helpers import ramp_image
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage
from test_core_incremental import apply_edit, assert_same, demo_skin, edits, holey_sphere

from litsphere.core import blur, compiled, kernels, parallel, synthetic
from litsphere.core.bake import BakeSettings, bake_sphere
from litsphere.core.blur import BlurCache, _gaussian, disk_blur_planes, gaussian_planes
from litsphere.core.capture import PlanarTriangle, SphericalTriangle
from litsphere.core.fill import PullPushCache, pull_push_planes
from litsphere.core.incremental import IncrementalBaker
from litsphere.core.raster import rasterize_many
from litsphere.core.raster_setup import prepare


@pytest.fixture(scope="module", autouse=True)
def built():
    """The kernels, built (or loaded) once for this module; a machine without a C compiler skips
    (the numpy code then bakes) except in CI (LITSPHERE_REQUIRE_KERNELS=1), where it fails; a
    compiler that fails is an error."""
    if kernels._compiler() is None:
        unavailable("the compiled kernels", "LITSPHERE_REQUIRE_KERNELS", "no C compiler found")
    lib = kernels.ensure()
    assert lib is not None, kernels.status()
    return lib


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
    from litsphere.core.project import Sphere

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
    from litsphere.core import compiled
    from litsphere.core.fill import clamp_numpy, down2_numpy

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


@pytest.fixture
def fresh(monkeypatch, tmp_path):
    """A kernels module that has loaded nothing, with its cache in tmp_path/cache."""
    monkeypatch.setenv("LITSPHERE_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("LITSPHERE_KERNEL", "auto")
    kernels._reset_for_tests()
    yield tmp_path / "cache"
    kernels._reset_for_tests()
    monkeypatch.undo()
    kernels.ensure()  # the rest of the session: the real cache again


def bakes_like_numpy() -> None:
    sph, images = holey_sphere(64, blur=1.0)
    st_ = BakeSettings(resolution=64, blur=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with kernels.using("numpy"):
            want = bake_sphere(sph, images, st_)
        assert_same(bake_sphere(sph, images, st_), want)


def test_a_cold_cache_is_built_once_then_loaded(fresh):
    assert kernels.get() is None  # auto mode never compiles
    assert "not built" in kernels.status()
    assert kernels.ensure() is not None
    built = list((fresh / "kernels").glob("litsphere-kernel-*.so"))
    assert len(built) == 1
    kernels._reset_for_tests()
    assert kernels.get() is not None  # a new process: loaded from the cache, no compiler run
    assert kernels.status() == "compiled kernels"
    bakes_like_numpy()


def test_xdg_cache_home_is_respected(monkeypatch, tmp_path):
    monkeypatch.delenv("LITSPHERE_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert kernels.cache_dir() == tmp_path / "xdg" / "litsphere"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert kernels.cache_dir() == tmp_path / "home" / ".cache" / "litsphere"


@contextlib.contextmanager
def read_only_folder(path: Path):
    """``path`` (a folder) made read-only for this process: no write permission, and for root
    (CI runs as root, whom permissions do not stop) the immutable attribute as well (chattr
    +i, ext4 and most Linux file systems), which stops root too; where the file system has no
    such attribute, root cannot be stopped and the test is skipped."""
    path.chmod(0o500)
    immutable = False
    try:
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            chattr = shutil.which("chattr")
            made = chattr and subprocess.run([chattr, "+i", str(path)], capture_output=True)
            if not made or made.returncode != 0:  # a file system without the attribute
                pytest.skip(f"as root, {path} cannot be made read-only (chattr +i: "
                            f"{made.stderr.decode().strip() if made else 'not found'})")
            immutable = True
            probe = path / "probe"
            with pytest.raises(OSError):
                probe.write_text("x")  # the folder really refuses root now
        yield
    finally:
        if immutable:
            subprocess.run([shutil.which("chattr"), "-i", str(path)], check=True)
        path.chmod(0o700)


def test_a_read_only_cache_falls_back_to_numpy(fresh):
    fresh.mkdir(parents=True)
    with read_only_folder(fresh):
        assert kernels.ensure() is None
        assert kernels.status().startswith("numpy (the cache cannot be written")
        assert not (fresh / "kernels").exists()
        with kernels.using("compiled"):
            bakes_like_numpy()


def test_an_unwritable_cache_path_falls_back_to_numpy(fresh):
    fresh.parent.mkdir(parents=True, exist_ok=True)
    fresh.write_text("a file where the cache folder should be")  # the folder cannot be made
    assert kernels.ensure() is None
    assert "cannot be written" in kernels.status()
    with kernels.using("compiled"):
        assert kernels.get() is None
        bakes_like_numpy()
    assert fresh.read_text().startswith("a file")  # left as it was


def test_a_broken_cached_library_is_rebuilt(fresh):
    target = fresh / "kernels" / kernels.library_name(kernels._compiler(), kernels.FLAGS)
    target.parent.mkdir(parents=True)
    target.write_bytes(b"not a shared library")
    assert kernels.get() is None  # auto: a broken file is not used
    assert kernels.ensure() is not None
    assert target.read_bytes()[:4] == b"\x7fELF" or os.name != "posix"
    bakes_like_numpy()


def test_no_compiler_falls_back_to_numpy(fresh, monkeypatch):
    monkeypatch.setattr(kernels, "_compiler", lambda: None)
    assert kernels.ensure() is None
    assert kernels.status().startswith("numpy (no C compiler")
    with kernels.using("compiled"):
        assert kernels.get() is None
        bakes_like_numpy()


def test_a_failing_compiler_falls_back_to_numpy(fresh, monkeypatch, tmp_path):
    fake = tmp_path / "badcc"
    fake.write_text("#!/bin/sh\necho 'fatal: no' >&2\nexit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("CC", str(fake))
    assert kernels.ensure() is None
    assert "failed" in kernels.status()
    bakes_like_numpy()


def test_the_numpy_mode_turns_the_kernels_off(monkeypatch):
    monkeypatch.setenv("LITSPHERE_KERNEL", "numpy")
    assert kernels.get() is None
    monkeypatch.setenv("LITSPHERE_KERNEL", "auto")
    assert kernels.get() is not None
    with pytest.raises(ValueError):
        with kernels.using("fast"):
            pass


def test_the_library_name_follows_the_source(monkeypatch, tmp_path):
    name = kernels.library_name("cc", kernels.FLAGS)
    other = tmp_path / "kernel.c"
    other.write_text(Path(kernels.SOURCE).read_text() + "\n/* changed */\n")
    monkeypatch.setattr(kernels, "SOURCE", other)
    assert kernels.library_name("cc", kernels.FLAGS) != name


def test_srgb8_rgba_codes_are_those_of_the_table():
    """The upload's RGBA encode (one kernel pass) gives linear_to_srgb8_fast's codes, alpha 255,
    out-of-range and non-finite values included."""
    from litsphere.core.colour import linear_to_srgb8_fast, linear_to_srgb8_rgba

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
