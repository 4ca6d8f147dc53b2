"""Incremental re-bakes (IncrementalBaker, BlurCache): every frame of a sequence of one-triangle
edits equals a bake from scratch bit for bit, with fill, blur and supersampling; the re-blur
stays near the edit."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from litsphere.demo import demo_path

from litsphere.core.baking import incremental
from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.baking.blur import (
    BlurCache,
    changed_box,
    disk_blur_planes,
    gaussian_planes,
    gaussian_radius,
)
from litsphere.core.baking.fill import nearest_fill_planes, pull_push_planes
from litsphere.core.baking.incremental import IncrementalBaker
from litsphere.core.geometry import spheremap, synthetic
from litsphere.core.projectfile.project import Project

DEMO = demo_path()  # the bundled demo project


def holey_sphere(resolution: int, fill: str = "pull-push", blur: float = 0.0):
    """A 3 x 10 rings x sectors capture with every fifth triangle left out (uncovered holes inside
    the disk) and a transparent band and blot in the art (holes inside triangles)."""
    sph, images = synthetic.synthetic_sphere(3, 10, resolution, 128, fill=fill, blur=blur)
    del sph.spherical[::5]
    art = images["art"]
    art.alpha[60:68, :] = 0.0
    art.alpha[20:40, 80:100] = 0.0
    return sph, images


def demo_skin():
    project = Project.load(DEMO)
    return project.spheres["skin"], project.source_images()


def _rotate_towards(n: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """n rotated by ``angle`` about ``axis`` (Rodrigues), kept on the front hemisphere (z >= 0)."""
    k = axis / np.linalg.norm(axis)
    out = n * np.cos(angle) + np.cross(k, n) * np.sin(angle) + k * (k @ n) * (1 - np.cos(angle))
    out[2] = max(out[2], 0.0)
    return out / np.linalg.norm(out)


def apply_edit(sph, edit) -> int:
    """Apply one editor-like edit in place; returns how many spherical triangles it changed."""
    kind, which, corner, a, b = edit
    if kind == "spherical":
        tri = sph.spherical[which % len(sph.spherical)]
        n = tri.normals.copy()
        n[corner] = _rotate_towards(n[corner], np.array([a, b, 0.3]), 0.15 * (a - b))
        tri.normals = n
        return 1
    planar = sph.planar[which % len(sph.planar)]
    if kind == "planar":
        planar.points[corner] += (12.0 * a, 12.0 * b)
    else:  # a midpoint slider
        planar.midpoints[corner] = (a + 1.0) / 2.0
    return sum(t.planar == planar.id for t in sph.spherical)


edits = st.tuples(
    st.sampled_from(["spherical", "spherical", "planar", "midpoint"]),
    st.integers(0, 200),
    st.integers(0, 2),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
)


def assert_same(got, want) -> None:
    assert np.array_equal(got.coverage, want.coverage)
    assert np.array_equal(got.rgb, want.rgb), float(np.abs(got.rgb - want.rgb).max())
    assert got.skipped == want.skipped


@settings(max_examples=40, deadline=None)
@given(
    kind=st.sampled_from(["holey", "holey", "skin"]),
    resolution=st.sampled_from([64, 97, 128, 200]),
    blur=st.sampled_from([0.0, 1.0, 2.5]),
    fill=st.sampled_from(["pull-push", "nearest", "none"]),
    supersample=st.sampled_from([1, 2]),
    colour=st.sampled_from(["linear", "linear", "srgb"]),
    frames=st.lists(edits, min_size=1, max_size=5),
)
def test_random_edit_sequences_equal_fresh_bakes(
    kind, resolution, blur, fill, supersample, colour, frames
):
    sph, images = holey_sphere(resolution) if kind == "holey" else demo_skin()
    stg = BakeSettings(
        resolution=resolution, blur=blur, fill=fill, supersample=supersample, colour=colour
    )
    baker = IncrementalBaker(images)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # an edit may make a triangle degenerate: skipped in both
        before = baker.bake(sph, stg)
        kept = before.rgb.copy()
        for edit in frames:
            changed = apply_edit(sph, edit)
            got = baker.bake(sph, stg)
            assert_same(got, bake_sphere(sph, images, stg))
            assert baker.last_rebaked <= changed
        # The first result is not touched by later frames (the editor may still be drawing it).
        assert np.array_equal(before.rgb, kept)


@pytest.mark.slow
@pytest.mark.parametrize(("case", "supersample"), [("skin", 1), ("84", 1), ("84", 2)])
def test_drag_at_512_with_fill_and_blur_is_exact_and_local(case, supersample):
    """The bench's case: one spherical vertex dragged over several frames at 512², fill and blur 2."""
    if case == "skin":
        sph, images = demo_skin()
    else:
        sph, images = synthetic.synthetic_sphere(4, 12, 512, 512)
    stg = BakeSettings(resolution=512, blur=2.0, fill="pull-push", supersample=supersample)
    baker = IncrementalBaker(images)
    baker.bake(sph, stg)
    tri = sph.spherical[len(sph.spherical) // 2]
    start = tri.normals.copy()
    for angle in (0.01, 0.03, -0.02):
        n = start.copy()
        n[0] = _rotate_towards(n[0], np.array([0.3, 1.0, 0.2]), angle)
        tri.normals = n
        got = baker.bake(sph, stg)
        assert baker.last_rebaked == 1
        assert_same(got, bake_sphere(sph, images, stg))
        if case == "skin":  # a quarter of the disk: over REBLUR_AREA, blurred from scratch
            assert baker.last_reblurred is None
            continue
        rows, cols = baker.last_reblurred
        area = (rows.stop - rows.start) * (cols.stop - cols.start)
        # One of 84 triangles: the re-blur covers a small part of the image.
        assert 0 < area < 0.1 * 512 * 512


def test_planar_edit_of_the_demo_skin_rebakes_its_four_instances(monkeypatch):
    # One spherical triangle of the skin changes ~30 % of the grid: let that re-blur (the
    # default REBLUR_AREA blurs it from scratch) to see the cache a skipped call left.
    monkeypatch.setattr(incremental, "REBLUR_AREA", 0.5)
    sph, images = demo_skin()
    stg = BakeSettings(resolution=128, blur=2.0)
    baker = IncrementalBaker(images)
    baker.bake(sph, stg)
    assert len(sph.planar) == 1 and len(sph.spherical) == 4
    sph.planar[0].points[1] += (5.0, -3.0)
    got = baker.bake(sph, stg)
    assert baker.last_rebaked == 4
    # All four quarters of the disk changed: the whole image is blurred from scratch (None: all
    # of it), without patching the re-blur cache, which a smaller edit then uses again.
    assert baker.last_reblurred is None
    assert_same(got, bake_sphere(sph, images, stg))
    sph.spherical[0].normals[0] = _rotate_towards(sph.spherical[0].normals[0],
                                                  np.array([0.3, 1.0, 0.2]), 0.01)
    got = baker.bake(sph, stg)
    assert baker.last_rebaked == 1 and baker.last_reblurred is not None
    assert_same(got, bake_sphere(sph, images, stg))


def test_settings_change_between_frames_rebuilds_the_caches():
    sph, images = holey_sphere(96)
    baker = IncrementalBaker(images)
    for stg in (
        BakeSettings(resolution=96, blur=1.0),
        BakeSettings(resolution=96, blur=2.5),
        BakeSettings(resolution=96, blur=2.5, fill="nearest"),
        BakeSettings(resolution=64, blur=2.5, fill="nearest"),
        BakeSettings(resolution=64, blur=0.0),
        BakeSettings(resolution=64, blur=1.0, fill="none"),
    ):
        assert_same(baker.bake(sph, stg), bake_sphere(sph, images, stg))
        apply_edit(sph, ("spherical", 3, 1, 0.4, -0.2))
        assert_same(baker.bake(sph, stg), bake_sphere(sph, images, stg))


def test_changed_box_known_answers():
    a = np.zeros((3, 10, 12), np.float32)
    b = a.copy()
    assert changed_box(a, b) is None
    b[1, 2, 3] = 1.0
    b[2, 6, 9] = -0.0  # equal to 0.0: not a change
    b[0, 7, 5] = 1e-30
    assert changed_box(a, b) == (slice(2, 8), slice(3, 6))
    where = np.ones((10, 12), bool)
    where[7, 5] = False
    assert changed_box(a, b, where) == (slice(2, 3), slice(3, 4))


@pytest.mark.parametrize("sigma", [0.6, 1.0, 2.5])
def test_disk_blur_cache_reblurs_the_dilated_change_and_equals_a_full_blur(sigma):
    rng = np.random.default_rng(1)
    r = 80
    img = rng.random((3, r, r)).astype(np.float32)
    cache = BlurCache()
    assert np.array_equal(disk_blur_planes(img, sigma, cache=cache), disk_blur_planes(img, sigma))
    rad = gaussian_radius(sigma)
    img[:, 30:36, 41:50] = rng.random((3, 6, 9))
    got = disk_blur_planes(img, sigma, cache=cache)
    assert cache.last_box == (slice(30 - rad, 36 + rad), slice(41 - rad, 50 + rad))
    assert np.array_equal(got, disk_blur_planes(img, sigma))
    img[:, 0:3, 0:3] = 5.0  # a corner outside the disk: m = 0 there, nothing to re-blur
    got = disk_blur_planes(img, sigma, cache=cache)
    assert cache.last_box == (slice(0, 0), slice(0, 0))
    assert np.array_equal(got, disk_blur_planes(img, sigma))
    img[:, 38:42, r - 3 :] = 0.25  # at the rim and the image's edge
    got = disk_blur_planes(img, sigma, cache=cache)
    assert cache.last_box[1].stop == r
    assert np.array_equal(got, disk_blur_planes(img, sigma))


def test_plain_gaussian_cache_equals_a_full_gaussian():
    rng = np.random.default_rng(2)
    img = rng.random((3, 50, 61)).astype(np.float32)
    cache = BlurCache()
    first = gaussian_planes(img, 1.5, cache=cache)
    for r0, c0 in ((0, 0), (20, 30), (45, 55)):
        img[:, r0 : r0 + 5, c0 : c0 + 6] = rng.random((3, 5, 6)) if r0 != 45 else 0.0
        got = gaussian_planes(img, 1.5, cache=cache)
        assert np.array_equal(got, gaussian_planes(img, 1.5))
    assert not np.array_equal(first, got)
    got[:] = 0.0  # the returned array is the caller's: the cache does not see this
    assert np.array_equal(gaussian_planes(img, 1.5, cache=cache), gaussian_planes(img, 1.5))


@pytest.mark.parametrize("fill", ["pull-push", "nearest"])
def test_opening_and_closing_a_gap_inside_the_disk(fill):
    """A tiled sphere has no hole inside the disk (the fill skips its push or its distance
    transform); dragging a triangle away opens one, dragging it back closes it again."""
    sph, images = synthetic.synthetic_sphere(3, 8, 96, 128, fill=fill, blur=1.0)
    baker = IncrementalBaker(images)
    stg = BakeSettings.for_sphere(sph)
    first = baker.bake(sph, stg)
    assert (first.coverage[spheremap.disk_mask(96)] == 1.0).all()
    tri = sph.spherical[10]
    start = tri.normals.copy()
    for scale in (0.97, 0.9, 1.0):
        centre = start.sum(axis=0) / np.linalg.norm(start.sum(axis=0))
        n = centre + scale * (start - centre)
        tri.normals = n / np.linalg.norm(n, axis=1, keepdims=True)
        got = baker.bake(sph, stg)
        assert_same(got, bake_sphere(sph, images, stg))
        holes = (got.coverage < 1.0) & spheremap.disk_mask(96)
        assert holes.any() == (scale < 1.0)
    assert np.array_equal(got.rgb, first.rgb)


@pytest.mark.parametrize("fill", ["pull-push", "nearest"])
def test_fill_where_fills_only_the_holes_it_names(fill):
    """``where``: the holes it covers get exactly the colour of a fill without it; the others keep
    the premultiplied input (pull-push; the nearest fill fills them all as long as it runs);
    with no hole under it, the input comes back unchanged."""
    rng = np.random.default_rng(3)
    w = (rng.random((40, 40)) > 0.4).astype(np.float32)
    w[w > 0] = rng.choice([0.5, 1.0], int((w > 0).sum())).astype(np.float32)
    p = rng.random((3, 40, 40)).astype(np.float32) * w
    where = spheremap.disk_mask(40)

    def run(**kw):
        if fill == "pull-push":
            return pull_push_planes(p, w, **kw)
        return nearest_fill_planes(p, w, **kw)

    full, part = run(), run(where=where)
    assert np.array_equal(part[:, where], full[:, where])
    outside = ~where & (w == 0)
    assert np.array_equal(part[:, outside], (p if fill == "pull-push" else full)[:, outside])
    w[where] = 1.0  # nothing left to fill inside: the input itself
    p[:, where] = rng.random((3, int(where.sum())))
    assert np.array_equal(run(where=where)[:, where], p[:, where])
    assert not np.array_equal(run()[:, ~where], p[:, ~where])
