"""The bake: known answers, bounds, ordering, coverage, supersampling, incremental re-bakes."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.baking.incremental import IncrementalBaker
from litsphere.core.baking.raster_setup import projected_bounds
from litsphere.core.files.images import SourceImage
from litsphere.core.geometry import capture, spheremap, synthetic
from litsphere.core.geometry.capture import PlanarTriangle, SphericalTriangle
from litsphere.core.projectfile.model import Sphere
from tests.core_helpers import OCTANT, flat_image, ramp_image, sphere_of


def reference_points(tri: np.ndarray, points, midpoints, normals: np.ndarray) -> np.ndarray:
    """Brute force: for each normal (N, 3), the piece whose gnomonic weights are all >= 0 and its
    planar point; NaN outside the triangle. Independent of the bake's sign tests and bounds."""
    sph = capture.spherical_pieces(tri)
    pla = capture.planar_pieces(points, midpoints)
    out = np.full((len(normals), 2), np.nan)
    whole = capture.gnomonic_weights(normals, capture.normalize_normals(tri))
    inside = (whole >= -1e-9).all(axis=1)
    for p in (3, 0, 1, 2):
        w = capture.gnomonic_weights(normals, sph[p])
        here = inside & (w >= -1e-9).all(axis=1) & np.isnan(out[:, 0])
        out[here] = w[here] @ pla[p]
    return out


def test_flat_colour_known_answer():
    colour = (0.1, 0.4, 0.7)
    res = bake_sphere(sphere_of([OCTANT], fill="none"), {"art": flat_image(colour)})
    n, inside = spheremap.texel_normals(64)
    octant = inside & (n[..., 0] > 0) & (n[..., 1] > 0)
    assert np.allclose(res.rgb[octant], colour, atol=1e-6)
    assert (res.coverage[octant] == 1.0).all()
    assert (res.coverage[~octant] == 0.0).all()
    assert (res.rgb[~octant] == 0.0).all()


def test_bake_matches_brute_force_mapping():
    """Every covered texel shows the ramp at the planar point of the reference mapping."""
    tri = capture.normalize_normals(np.array([[0.1, 0.1, 1.0], [0.9, 0.2, 0.4], [0.2, 0.8, 0.5]]))
    pts, mids = ((6.0, 6.0), (58.0, 12.0), (20.0, 60.0)), (0.3, 0.5, 0.8)
    img = ramp_image(64)
    res = bake_sphere(sphere_of([tri], pts, mids, resolution=96, fill="none"), {"art": img})
    n, inside = spheremap.texel_normals(96)
    ref = reference_points(tri, pts, mids, n[inside])
    covered = res.coverage[inside] > 0
    assert np.array_equal(covered, ~np.isnan(ref[:, 0]))
    got = res.rgb[inside][covered][:, :2] * 64  # the ramp encodes the planar point
    assert np.abs(got - ref[covered]).max() < 1e-3


def test_bounds_include_bulging_arcs():
    """The arc between two far-apart vertices bulges above both: the bake must reach it."""
    tri = capture.normalize_normals(
        np.array([[0.95, 0.25, 0.2], [-0.95, 0.25, 0.2], [0.0, -0.3, 0.95]])
    )
    x0, x1, y0, y1 = projected_bounds(tri)
    assert y1 > tri[:, 1].max() + 0.1
    res = bake_sphere(sphere_of([tri], resolution=96, fill="none"), {"art": flat_image()})
    n, inside = spheremap.texel_normals(96)
    ref = ~np.isnan(reference_points(tri, ((8, 8), (56, 8), (32, 56)), (0.5,) * 3, n[inside])[:, 0])
    assert np.array_equal(res.coverage[inside] > 0, ref)
    assert (n[res.coverage > 0][:, 1] > tri[:, 1].max() + 0.1).any()


def test_later_triangle_covers_earlier():
    red, blue = flat_image((1, 0, 0), name="red"), flat_image((0, 0, 1), name="blue")
    big = np.array([[1.0, 0, 0.05], [0, 1.0, 0.05], [0, 0, 1.0]])
    small = capture.normalize_normals(np.array([[0.3, 0.3, 1.0], [0.5, 0.3, 1.0], [0.3, 0.5, 1.0]]))
    planar = [
        PlanarTriangle("r", "red", [[8, 8], [56, 8], [32, 56]]),
        PlanarTriangle("b", "blue", [[8, 8], [56, 8], [32, 56]]),
    ]
    images = {"red": red, "blue": blue}
    for order, top in (((0, 1), "blue"), ((1, 0), "red")):
        tris = [SphericalTriangle("r", big), SphericalTriangle("b", small)]
        sph = Sphere(64, 0.0, "none", planar, [tris[i] for i in order])
        res = bake_sphere(sph, images)
        centre = spheremap.normal_to_texel(capture.normalize_normals(small.sum(axis=0)), 64).astype(
            int
        )
        px = res.rgb[centre[1], centre[0]]
        assert np.allclose(px, (0, 0, 1) if top == "blue" else (1, 0, 0))


def test_transparent_and_out_of_image_samples_are_holes():
    # Left half of the image opaque, right half transparent.
    img = flat_image((0.5, 0.5, 0.5), size=(64, 64))
    img.alpha[:, 32:] = 0.0
    pts = ((0.0, 32.0), (64.0, 32.0), (32.0, 0.0))  # spans both halves
    res = bake_sphere(sphere_of([OCTANT], pts, fill="none"), {"art": img})
    cov = res.coverage[res.coverage > 0]
    assert 0 < len(cov) < (spheremap.texel_normals(64)[1].sum() / 4)
    assert np.all(res.rgb[res.coverage == 0] == 0)
    # Partly outside the image: the outside part is a hole, the inside part is covered.
    out = ((32.0, 32.0), (160.0, 32.0), (32.0, 160.0))
    res2 = bake_sphere(sphere_of([OCTANT], out, fill="none"), {"art": flat_image()})
    n, inside = spheremap.texel_normals(64)
    octant = inside & (n[..., 0] > 0) & (n[..., 1] > 0)
    frac = (res2.coverage[octant] > 0).mean()
    assert 0.02 < frac < 0.6
    assert (
        n[res2.coverage > 0][:, 0].min() > 0.5
    )  # only near S0, whose planar corner is in the image
    assert np.isfinite(res2.rgb).all()


def test_half_transparent_layer_composites_over():
    below, above = flat_image((1, 0, 0), name="a"), flat_image((0, 0, 1), alpha=0.25, name="b")
    planar = [
        PlanarTriangle("a", "a", [[8, 8], [56, 8], [32, 56]]),
        PlanarTriangle("b", "b", [[8, 8], [56, 8], [32, 56]]),
    ]
    sph = Sphere(
        32,
        0.0,
        "pull-push",
        planar,
        [SphericalTriangle("a", OCTANT), SphericalTriangle("b", OCTANT)],
    )
    res = bake_sphere(sph, {"a": below, "b": above})
    n, inside = spheremap.texel_normals(32)
    octant = inside & (n[..., 0] > 0.05) & (n[..., 1] > 0.05)
    assert np.allclose(res.rgb[octant], (0.75, 0, 0.25), atol=1e-6)
    assert np.allclose(res.coverage[octant], 1.0)


def test_supersampling_gives_fractional_coverage_and_area():
    r = 64
    tilted = OCTANT @ _rotation(0.3)  # edges not along texel boundaries
    res1 = bake_sphere(sphere_of([tilted], resolution=r, fill="none"), {"art": flat_image()})
    res4 = bake_sphere(
        sphere_of([tilted], resolution=r, fill="none"),
        {"art": flat_image()},
        BakeSettings(resolution=r, fill="none", supersample=4),
    )
    levels = np.unique(res4.coverage)
    assert np.allclose(levels * 16, np.rint(levels * 16), atol=1e-5)
    assert ((res4.coverage > 0) & (res4.coverage < 1)).sum() > 1.5 * r  # anti-aliased edges
    quarter_disk = np.pi * (r / 2) ** 2 / 4
    assert abs(res4.coverage.sum() - quarter_disk) < abs(res1.coverage.sum() - quarter_disk) + 1
    assert abs(res4.coverage.sum() - quarter_disk) / quarter_disk < 0.01


@pytest.mark.parametrize("supersample", [1, 3])
def test_no_cracks_when_triangles_tile_the_hemisphere(supersample):
    r = 96
    tris = synthetic.rings_sectors(4, 10)
    big = flat_image(size=(256, 256))
    planar, spherical = synthetic.exact_capture(tris, 100.0, (128.0, 128.0))
    sph = Sphere(r, 0.0, "none", planar, spherical)
    res = bake_sphere(
        sph, {"art": big}, BakeSettings(resolution=r, fill="none", supersample=supersample)
    )
    inside = spheremap.disk_mask(r)
    assert (res.coverage[inside] > 0).all()
    if supersample == 1:
        assert (res.coverage[inside] == 1.0).all()


def test_incremental_equals_full_and_rebakes_only_what_changed():
    sph, images = synthetic.synthetic_sphere(3, 8, resolution=64, art_size=128)
    baker = IncrementalBaker(images)
    first = baker.bake(sph)
    assert baker.last_rebaked == len(sph.spherical)
    again = baker.bake(sph)
    assert baker.last_rebaked == 0 and np.array_equal(first.rgb, again.rgb)
    sph.spherical[5].normals = sph.spherical[5].normals @ _rotation(0.05)
    moved = baker.bake(sph)
    assert baker.last_rebaked == 1
    full = bake_sphere(sph, images)
    assert np.array_equal(moved.rgb, full.rgb) and np.array_equal(moved.coverage, full.coverage)
    assert not np.array_equal(moved.rgb, first.rgb)
    sph.planar[2].midpoints[:] = [0.2, 0.8, 0.5]  # edited in place, as the editor does
    baker.bake(sph)
    assert baker.last_rebaked == 1


def test_incremental_drag_sequences_stay_equal_to_full_bakes():
    """Drag one triangle for several frames, then another, then add and delete triangles: every
    frame equals a bake from scratch, bit for bit (the cached below/above composites are right)."""
    sph, images = synthetic.synthetic_sphere(3, 8, resolution=48, art_size=96)
    baker = IncrementalBaker(images)
    baker.bake(sph)
    frames = [(7, 0.03), (7, 0.06), (7, 0.09), (20, -0.04), (20, -0.08), (0, 0.2)]
    for index, angle in frames:
        sph.spherical[index].normals = sph.spherical[index].normals @ _rotation(angle)
        inc = baker.bake(sph)
        assert np.array_equal(inc.rgb, bake_sphere(sph, images).rgb), (index, angle)
    sph.spherical.append(SphericalTriangle(sph.planar[0].id, OCTANT))
    assert np.array_equal(baker.bake(sph).coverage, bake_sphere(sph, images).coverage)
    del sph.spherical[3]
    assert np.array_equal(baker.bake(sph).rgb, bake_sphere(sph, images).rgb)
    sph.spherical[4].normals = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0.0]])  # becomes degenerate
    with pytest.warns(Warning):
        got = baker.bake(sph)
        want = bake_sphere(sph, images)
    assert np.array_equal(got.rgb, want.rgb) and got.skipped == [4]


def _rotation(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def test_empty_sphere_is_all_hole():
    res = bake_sphere(Sphere(32, 0.0, "pull-push", [], []), {})
    assert res.rgb.shape == (32, 32, 3) and res.rgb.dtype == np.float32
    assert not res.rgb.any() and not res.coverage.any()
    assert "no spherical triangles" in res.warnings[0]


def test_fill_and_blur_apply_after_compositing():
    sph, images = synthetic.synthetic_sphere(2, 6, resolution=64, art_size=128)
    plain = bake_sphere(sph, images, BakeSettings(resolution=64, fill="none"))
    filled = bake_sphere(sph, images, BakeSettings(resolution=64))
    full = plain.coverage == 1.0
    assert np.array_equal(plain.rgb[full], filled.rgb[full])  # fill leaves covered texels alone
    corner = filled.rgb[0, 0]
    assert corner.max() > 0.02  # outside the disk gets colour
    blurred = bake_sphere(sph, images, BakeSettings(resolution=64, blur=2.0))
    assert np.abs(np.diff(blurred.rgb, axis=1)).mean() < np.abs(np.diff(filled.rgb, axis=1)).mean()


def test_srgb_knob_differs_and_nearest_filter_runs():
    sph, images = synthetic.synthetic_sphere(3, 8, resolution=48, art_size=96)
    lin = bake_sphere(sph, images, BakeSettings(resolution=48))
    srgb = bake_sphere(sph, images, BakeSettings(resolution=48, colour="srgb"))
    near = bake_sphere(sph, images, BakeSettings(resolution=48, filter="nearest"))
    assert 0 < np.abs(lin.rgb - srgb.rgb).max() < 0.1
    assert np.abs(lin.rgb - near.rgb).mean() < 0.01


@pytest.mark.parametrize(
    "bad",
    [
        dict(resolution=0),
        dict(fill="smear"),
        dict(supersample=0),
        dict(filter="cubic"),
        dict(blur=-1.0),
        dict(colour="hsv"),
    ],
)
def test_bake_settings_validate(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        BakeSettings(**bad)


def test_missing_planar_or_image_is_skipped_with_warning():
    sph = sphere_of([OCTANT, OCTANT])
    sph.spherical[1].planar = "nope"
    with pytest.warns(Warning, match="spherical triangle 1 .*'nope'"):
        res = bake_sphere(sph, {"art": flat_image()})
    assert res.skipped == [1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = bake_sphere(sph, {})
    assert res.skipped == [0, 1] and not res.coverage.any()


def test_source_image_premultiplied_cache():
    img = SourceImage(np.full((2, 2, 3), 0.5, np.float32), np.array([[1, 0], [0.5, 1]], np.float32))
    pm = img.premultiplied()
    assert np.allclose(pm[0, 1], 0) and np.allclose(pm[1, 0], [0.25, 0.25, 0.25, 0.5])
    planes = img.premultiplied_planes()
    assert img.premultiplied_planes() is planes  # cached
    assert np.shares_memory(pm, planes)  # the (H, W, 4) view costs no second copy
    assert np.array_equal(planes, pm.reshape(-1, 4).T)


def test_large_grids_bake_the_same_without_the_cached_z_plane(monkeypatch):
    from litsphere.core.baking import raster

    sph, images = synthetic.synthetic_sphere(3, 8, resolution=64, art_size=128)
    cached = bake_sphere(sph, images, BakeSettings(64, supersample=2)).rgb
    monkeypatch.setattr(raster, "CACHED_GRID", 0)
    raster._axes.cache_clear()
    try:
        fresh = bake_sphere(sph, images, BakeSettings(64, supersample=2)).rgb
    finally:
        raster._axes.cache_clear()
    assert np.array_equal(cached, fresh)


@pytest.mark.parametrize("k", [2, 3])
def test_supersampled_triangles_sharing_an_edge_add_up_to_full_coverage(k):
    """Layers composite per sub-sample: where two triangles share an edge inside a texel, their
    coverages add up (0.25 + 0.75 = 1), no seam; the texel mean comes after the composite."""
    planar, spherical = synthetic.exact_capture(synthetic.rings_sectors(4, 8), 64.0, (64.0, 64.0))
    sph = Sphere(96, 0.0, "none", planar, spherical)
    res = bake_sphere(
        sph, {"art": flat_image(size=(128, 128))}, BakeSettings(96, fill="none", supersample=k)
    )
    xy = spheremap.texel_centres(96)
    inner = np.hypot(xy[..., 0], xy[..., 1]) < 0.9
    assert res.coverage[inner].min() > 0.999
    baker = IncrementalBaker({"art": flat_image(size=(128, 128))})
    st = BakeSettings(96, fill="pull-push", supersample=k)
    baker.bake(sph, st)
    sph.spherical[9].normals = sph.spherical[9].normals @ _rotation(0.05)
    moved = baker.bake(sph, st)
    assert baker.last_rebaked == 1
    full = bake_sphere(sph, {"art": baker.images["art"]}, st)
    assert np.array_equal(moved.rgb, full.rgb) and np.array_equal(moved.coverage, full.coverage)


def test_supersample_grid_is_bounded():
    with pytest.raises(ValueError, match="resolution × supersample"):
        BakeSettings(resolution=2048, supersample=4)
    assert BakeSettings(resolution=8192).supersample == 1


def test_non_finite_source_pixels_are_holes():
    img = flat_image((0.5, 0.5, 0.5))
    img.rgb[20:40, 20:40] = np.nan
    img.alpha[0:10, :] = np.inf
    res = bake_sphere(sphere_of([OCTANT], ((0, 0), (64, 0), (0, 64)), fill="none"), {"art": img})
    assert np.isfinite(res.rgb).all() and np.isfinite(res.coverage).all()
    n, inside = spheremap.texel_normals(64)
    octant = inside & (n[..., 0] > 0.02) & (n[..., 1] > 0.02)
    assert (res.coverage[octant] == 0).any() and (res.coverage[octant] == 1).any()
    filled = bake_sphere(sphere_of([OCTANT], ((0, 0), (64, 0), (0, 64))), {"art": img})
    assert np.isfinite(filled.rgb).all()


def test_naive_srgb_bakes_encode_each_source_image_once(monkeypatch):
    """The "srgb" knob samples an sRGB copy of the art, made once per image and shared by every
    baker (one-shot bake_sphere calls included), and dropped with the image."""
    import gc

    from litsphere.core.baking import bake as bake_module

    calls = []
    real = bake_module.linear_to_srgb

    def counting(x):
        calls.append(np.shape(x))
        return real(x)

    monkeypatch.setattr(bake_module, "linear_to_srgb", counting)
    planar, spherical = synthetic.exact_capture(synthetic.rings_sectors(2, 4), 16.0, (16.0, 16.0), "a")
    sphere = Sphere(resolution=32, planar=planar, spherical=spherical, name="s")
    image = SourceImage(np.full((32, 32, 3), 0.25, np.float32), np.ones((32, 32), np.float32), None, "a")
    st = BakeSettings(resolution=32, colour="srgb")
    first = bake_sphere(sphere, {"a": image}, st)
    second = bake_sphere(sphere, {"a": image}, st)
    assert calls.count((32, 32, 3)) == 1  # the art was encoded once for both bakes
    np.testing.assert_array_equal(first.rgb, second.rgb)
    n = len(bake_module._SRGB_VIEWS)
    del image
    gc.collect()
    assert len(bake_module._SRGB_VIEWS) == n - 1


def test_the_opaque_shortcut_of_the_transparency_probe_gives_the_sampled_answer():
    """degenerate.sampling_problem on an opaque image tests the probe points against the image's
    rectangle instead of sampling them: the same answer as sampling, also for triangles that
    straddle an edge or a corner, lie outside, or hold a NaN."""
    from litsphere.core.baking.sampling import sample
    from litsphere.core.geometry import degenerate

    image = SourceImage(np.full((40, 64, 3), 0.3, np.float32), np.ones((40, 64), np.float32), None, "o")
    assert image.opaque
    rng = np.random.default_rng(5)
    flagged = 0
    for k in range(3000):
        centre = rng.uniform(-40.0, 110.0, 2)
        pts = centre + rng.normal(0.0, [1.0, 4.0, 30.0][k % 3], (3, 2))
        if k % 97 == 0:
            pts[k % 3, k % 2] = np.nan
        w, h = image.size
        box_out = (pts[:, 0].max() < 0 or pts[:, 0].min() > w or pts[:, 1].max() < 0
                   or pts[:, 1].min() > h)
        sampled = np.any(sample(image, degenerate._WEIGHTS @ pts)[:, 3] > 0.0)
        want = None if (not box_out and sampled) else "problem"
        got = degenerate.sampling_problem(pts, image)
        assert (got is None) == (want is None), pts
        flagged += got is not None
    assert 200 < flagged < 2800  # both answers are exercised
