"""The bake on threads (litsphere.core.baking.parallel): every split step gives the serial result bit for
bit -- full bakes, incremental drags, the Gaussian bands, the fill -- and the pool neither nests
nor deadlocks when bakes run on several threads at once."""

from __future__ import annotations

import multiprocessing
import os
import threading
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from litsphere.core.baking import parallel
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.baking.blur import _gaussian
from litsphere.core.baking.fill import PullPushCache, pull_push_planes
from litsphere.core.baking.incremental import IncrementalBaker
from litsphere.core.geometry import synthetic
from tests.test_core_incremental import apply_edit, assert_same, demo_skin, edits, holey_sphere


def sphere_for(kind: str, resolution: int):
    if kind == "holey":
        return holey_sphere(resolution)
    if kind == "skin":
        return demo_skin()
    return synthetic.synthetic_sphere(4, 12, resolution, 256)  # 84 triangles


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.uint8)


def test_bands_cover_the_range_in_order():
    for n in (1, 2, 7, 64, 513):
        for k in (1, 2, 3, 5):
            for align in (1, 2, 8):
                b = parallel.bands(n, k, align)
                assert b[0][0] == 0 and b[-1][1] == n
                assert all(lo < hi for lo, hi in b) and len(b) <= k
                assert all(b[i][1] == b[i + 1][0] for i in range(len(b) - 1))
                assert all(lo % align == 0 for lo, _ in b)


def test_groups_keep_order_and_balance():
    tasks = list(range(20))
    sizes = [1] * 10 + [10] * 10
    groups = parallel.groups(tasks, sizes, 2)
    assert [t for g in groups for t in g] == tasks and len(groups) == 2
    total = [sum(sizes[t] for t in g) for g in groups]
    assert abs(total[0] - total[1]) <= 10
    assert parallel.groups(tasks, sizes, 1) == [tasks]


def test_run_all_returns_in_order_and_raises_after_all_finished():
    with parallel.using_threads(3):
        assert parallel.run_all([lambda i=i: i * i for i in range(7)]) == [i * i for i in range(7)]
        done = []

        def slow_ok():
            threading.Event().wait(0.05)
            done.append(1)

        def bad():
            raise ValueError("boom")

        with pytest.raises(ValueError, match="boom"):
            parallel.run_all([bad, slow_ok, slow_ok])
        assert done == [1, 1]  # the others had finished when the error came out


def test_threads_switch_env_and_function(monkeypatch):
    try:
        monkeypatch.setenv("LITSPHERE_THREADS", "1")
        parallel.set_threads(None)  # read the environment again
        assert parallel.threads() == 1 and parallel.parts(100, 1e9, 1) == 1
        monkeypatch.setenv("LITSPHERE_THREADS", "3")
        parallel.set_threads(None)
        assert parallel.threads() == 3
        with parallel.using_threads(1):
            assert parallel.threads() == 1 and parallel.active() == 1
        assert parallel.threads() == 3
        monkeypatch.setenv("LITSPHERE_THREADS", "many")  # a bad value: the default, no failure
        parallel.set_threads(None)
        assert parallel.threads() >= 1
        with pytest.raises(ValueError):
            parallel.set_threads(0)
    finally:
        monkeypatch.undo()
        parallel.set_threads(None)


def test_no_nesting_inside_a_pool_thread():
    sph, images = sphere_for("84", 128)
    stg = BakeSettings(resolution=128, blur=1.0)
    with parallel.using_threads(1):
        want = bake_sphere(sph, images, stg)
    with parallel.using_threads(2, always=True):

        def inner():
            assert parallel.in_pool_thread() or threading.current_thread() is main
            return parallel.active(), bake_sphere(sph, images, stg)

        main = threading.current_thread()
        (a0, r0), (a1, r1) = parallel.run_all([inner, inner])
    assert a0 == 2 and a1 == 1  # the pool thread bakes serially: no task waits on the pool
    assert_same(r0, want)
    assert_same(r1, want)


def _bake_in_child(queue) -> None:
    sph, images = sphere_for("84", 128)
    with parallel.using_threads(2, always=True):
        queue.put(bake_sphere(sph, images, BakeSettings(resolution=128, blur=1.0)).rgb)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_forked_child_bakes_on_threads():
    sph, images = sphere_for("84", 128)
    with parallel.using_threads(2, always=True):  # the parent's pool exists before the fork
        want = bake_sphere(sph, images, BakeSettings(resolution=128, blur=1.0)).rgb
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # fork with threads: we mean it
        child = ctx.Process(target=_bake_in_child, args=(queue,))
        child.start()
    got = queue.get(timeout=60)  # a child waiting on the parent's dead pool would time out
    child.join(timeout=30)
    assert child.exitcode == 0 and np.array_equal(got, want)


@pytest.mark.parametrize("sigma", [0.5, 1.0, 2.0, 2.5, 6.0])
@pytest.mark.parametrize("shape", [(3, 270, 270), (3, 97, 131), (4, 13, 40), (1, 300, 17)])
def test_gaussian_bands_equal_scipy_bit_for_bit(shape, sigma):
    img = np.random.default_rng(shape[1]).random(shape, dtype=np.float32)
    want = ndimage.gaussian_filter(img, (0.0, sigma, sigma), mode="constant", truncate=4.0)
    for n in (2, 3, 5):
        with parallel.using_threads(n, always=True):
            assert np.array_equal(bits(_gaussian(img, sigma)), bits(want)), n


@pytest.mark.parametrize("hole_share", [0.1, 0.7])  # the holes-only and the whole-image push
def test_pull_push_planes_threads_equal_serial(hole_share):
    rng = np.random.default_rng(4)
    for shape in [(3, 512, 512), (3, 97, 64), (4, 33, 200), (2, 1, 50)]:
        w = np.where(rng.random(shape[1:]) < hole_share, rng.random(shape[1:]) * 0.5, 1.0)
        w = w.astype(np.float32)
        p = rng.random(shape, dtype=np.float32) * w
        where = rng.random(shape[1:]) < 0.8
        # A drag: the same cache, a changed rectangle, the pull redone only there.
        p2 = p.copy()
        p2[:, : shape[1] // 2, 5:20] *= 0.5
        dirty = (slice(0, shape[1] // 2), slice(5, 20))
        with parallel.using_threads(1):
            cache = PullPushCache()
            want = [pull_push_planes(p, w), pull_push_planes(p, w, where=where)]
            want += [
                pull_push_planes(p, w, cache=cache),
                pull_push_planes(p2, w, cache=cache, dirty=dirty),
            ]
        for n in (2, 3):
            with parallel.using_threads(n, always=True):
                cache = PullPushCache()
                got = [pull_push_planes(p, w), pull_push_planes(p, w, where=where)]
                got += [
                    pull_push_planes(p, w, cache=cache),
                    pull_push_planes(p2, w, cache=cache, dirty=dirty),
                ]
            for g, x in zip(got, want, strict=True):
                assert np.array_equal(bits(g), bits(x)), (shape, n)


@settings(max_examples=30, deadline=None)
@given(
    kind=st.sampled_from(["holey", "skin", "84"]),
    resolution=st.sampled_from([64, 97, 128, 200, 256]),
    blur=st.sampled_from([0.0, 1.0, 2.5]),
    fill=st.sampled_from(["pull-push", "nearest", "none"]),
    supersample=st.sampled_from([1, 2]),
    n=st.sampled_from([2, 3]),
)
def test_full_bakes_threads_equal_serial(kind, resolution, blur, fill, supersample, n):
    sph, images = sphere_for(kind, resolution)
    stg = BakeSettings(resolution=resolution, blur=blur, fill=fill, supersample=supersample)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with parallel.using_threads(1):
            want = bake_sphere(sph, images, stg)
        with parallel.using_threads(n, always=True):
            assert_same(bake_sphere(sph, images, stg), want)


@pytest.mark.slow
@pytest.mark.parametrize(("kind", "supersample"), [("skin", 1), ("84", 1), ("holey", 2)])
def test_full_bakes_at_512_threads_equal_serial(kind, supersample):
    sph, images = sphere_for(kind, 512)
    for blur in (0.0, 2.5):
        stg = BakeSettings(resolution=512, blur=blur, supersample=supersample)
        with parallel.using_threads(1):
            want = bake_sphere(sph, images, stg)
        with parallel.using_threads(2):  # the default thresholds: what the editor runs
            assert_same(bake_sphere(sph, images, stg), want)


@settings(max_examples=25, deadline=None)
@given(
    kind=st.sampled_from(["holey", "skin"]),
    resolution=st.sampled_from([64, 128, 200]),
    blur=st.sampled_from([0.0, 1.0, 2.5]),
    fill=st.sampled_from(["pull-push", "nearest"]),
    supersample=st.sampled_from([1, 2]),
    frames=st.lists(edits, min_size=1, max_size=4),
)
def test_incremental_drags_on_threads_equal_serial_fresh_bakes(
    kind, resolution, blur, fill, supersample, frames
):
    sph, images = sphere_for(kind, resolution)
    stg = BakeSettings(resolution=resolution, blur=blur, fill=fill, supersample=supersample)
    baker = IncrementalBaker(images)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with parallel.using_threads(2, always=True):
            baker.bake(sph, stg)
        for edit in frames:
            apply_edit(sph, edit)
            with parallel.using_threads(2, always=True):
                got = baker.bake(sph, stg)
            with parallel.using_threads(1):
                assert_same(got, bake_sphere(sph, images, stg))


def test_two_bakers_on_two_threads_at_once():
    """The editor's case: one bake on the GUI thread, another in its worker, both on the pool."""
    cases = [sphere_for("skin", 256), sphere_for("84", 256)]
    stg = BakeSettings(resolution=256, blur=2.0)
    with parallel.using_threads(1):
        want = [bake_sphere(s, i, stg) for s, i in cases]
    results: dict[int, list] = {0: [], 1: []}
    errors: list[BaseException] = []

    def work(which: int) -> None:
        try:
            sph, images = cases[which]
            baker = IncrementalBaker(images)
            tri = sph.spherical[0]
            start = tri.normals.copy()
            for step in range(6):
                tri.normals = start if step % 2 == 0 else start * [1.0, 0.98, 1.0]
                results[which].append((step % 2, baker.bake(sph, stg)))
            tri.normals = start
        except BaseException as exc:  # noqa: BLE001 -- reported by the main thread
            errors.append(exc)

    with parallel.using_threads(2, always=True):
        other = threading.Thread(target=work, args=(1,))
        other.start()
        work(0)
        other.join(timeout=120)
    assert not other.is_alive() and not errors
    for which in (0, 1):
        firsts = [r for moved, r in results[which] if not moved]
        for r in firsts:
            assert_same(r, want[which])
        moved = [r for m, r in results[which] if m]
        assert not np.array_equal(moved[0].rgb, want[which].rgb)  # the edit showed
        for r in moved[1:]:
            assert_same(r, moved[0])
