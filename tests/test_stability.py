"""Stability across the whole pipeline (issue 5, item 5): capture -> numpy and GPU bake -> fill ->
blur -> render, on hard input. Every case asserts finite output and the right warning or error.

Cases that fail because of a bug in another module are marked ``xfail(strict=True)`` with the
module named, so the suite goes red the day the bug is fixed (then remove the mark).
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from bench_helpers import const_image, render_mesh, sphere_of, textured_image, textured_rgb, unit
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import near_degenerate_spherical_triangles, planar_triangles

from litsphere.core.baking.bake import BakeSettings, bake_sphere
from litsphere.core.files.colour import linear_to_srgb
from litsphere.core.files.images import SourceImage
from litsphere.core.geometry.synthetic import exact_capture, rings_sectors
from litsphere.core.projectfile.model import Sphere
from litsphere.core.projectfile.project import Project
from litsphere.errors import DegenerateWarning, InputError
from litsphere.tolerances import TOL

GREY = (0.5, 0.3, 0.2)


def both_bakes(gl_ctx, sphere, images, st=None):
    """(numpy BakeResult, GPU BakeResult), warnings recorded (and returned) for each."""
    from litsphere.render.gpu_bake import gpu_bake

    with warnings.catch_warnings(record=True) as wa:
        warnings.simplefilter("always")
        a = bake_sphere(sphere, images, st)
    with warnings.catch_warnings(record=True) as wb:
        warnings.simplefilter("always")
        b = gpu_bake(sphere, images, st, ctx=gl_ctx)
    return a, b, wa, wb


def assert_finite_pair(a, b):
    for r in (a, b):
        assert np.all(np.isfinite(r.rgb)) and r.rgb.dtype == np.float32
        assert np.all((r.rgb >= 0) & (r.rgb <= 1))
        assert np.all((r.coverage >= 0) & (r.coverage <= 1))
    assert np.abs(a.rgb - b.rgb).max() <= TOL.gpu_bake_agreement
    assert a.skipped == b.skipped


# --------------------------------------------------------------------------- degenerate triangles


@pytest.mark.gl
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(near_degenerate_spherical_triangles(), planar_triangles(size=32), st.sampled_from([1, 2]))
def test_near_degenerate_triangles_bake_and_render(gl_ctx, tri, planar, k):
    points, mids = planar
    img = textured_image(32, 32, seed=1)
    sphere = sphere_of([(tri, points, mids)], resolution=32)
    a, b, wa, wb = both_bakes(gl_ctx, sphere, {"a": img}, BakeSettings(resolution=32, supersample=k))
    assert_finite_pair(a, b)
    # A skipped triangle is announced, by both bakes, with the same DegenerateWarning.
    for res, caught in ((a, wa), (b, wb)):
        assert [str(w.message) for w in caught if w.category is DegenerateWarning] == res.warnings
        assert len([w for w in res.warnings if "skipped" in w]) == len(res.skipped)
    img8 = render_mesh(gl_ctx, "sphere", a.rgb)[0]
    assert img8.dtype == np.uint8


@pytest.mark.gl
@pytest.mark.parametrize("normals, reason", [
    ([[0, 0, 1], [0, 0, 1], [1, 0, 0]], "coincide"),
    ([[1, 0, 0], [0.6, 0, 0.8], [0, 0, 1]], "great circle"),
    ([[1, 0, 0], [0, 0, 1], [-1, 0, 0]], "antipodal"),
    ([[0, 0, 0], [0, 0, 1], [1, 0, 0]], "zero"),
    ([[0, 0, 1], [1, 0, 0], [0, 0.3, -0.9]], "faces away"),
    ([[np.nan, 0, 1], [0, 0, 1], [1, 0, 0]], "not finite"),
])
def test_degenerate_triangle_skipped_by_both_bakes(gl_ctx, normals, reason):
    good = unit(np.array([[0, 0, 1.0], [0.6, 0, 0.8], [0, 0.6, 0.8]]))
    pts = np.array([[2.0, 2.0], [14.0, 3.0], [6.0, 13.0]])
    sphere = sphere_of([(np.array(normals, float), pts, None), (good, pts, None)], resolution=32)
    a, b, wa, wb = both_bakes(gl_ctx, sphere, {"a": textured_image(16, 16)})
    assert a.skipped == b.skipped == [0]
    assert reason in a.warnings[0] and b.warnings == a.warnings
    assert any(w.category is DegenerateWarning for w in wa) and any(w.category is DegenerateWarning for w in wb)
    assert_finite_pair(a, b)
    assert a.coverage.max() == 1.0  # the good triangle still bakes


# --------------------------------------------------------------------------- rim and back-facing


@pytest.mark.gl
@pytest.mark.parametrize("lookup", ["plain", "perspective"])
def test_rim_capture_renders_without_black_at_the_silhouette(gl_ctx, lookup):
    """A constant colour captured over the whole hemisphere (rim vertices at z = 0): every pixel
    of a rendered sphere, silhouette included, shows that colour -- the fill keeps black out of
    the texels beyond the disk that bilinear and mipmapped look-ups reach."""
    planar, spherical = exact_capture(rings_sectors(4, 8), 8.0, (8.0, 8.0), "a")
    sphere = Sphere(resolution=64, planar=planar, spherical=spherical, name="rim")
    a = bake_sphere(sphere, {"a": const_image(16, 16, GREY)})
    assert np.all(np.isfinite(a.rgb))
    img, obj = render_mesh(gl_ctx, "sphere", a.rgb, lookup=lookup)
    want = np.round(255 * linear_to_srgb(GREY))
    assert obj.sum() > 1000
    assert np.abs(img[obj].astype(int) - want).max() <= 1


@pytest.mark.gl
@pytest.mark.parametrize("lookup", ["plain", "perspective"])
def test_back_facing_interpolated_normals_give_rim_colours(gl_ctx, lookup):
    """Normals that face away from the viewer after interpolation (here: a quad whose vertex
    normals point backwards) look up the rim, never NaN or black."""
    from litsphere.render.meshio.meshes import Mesh, MeshPart

    ramp = np.zeros((32, 32, 3), np.float32)
    ramp[..., 0] = np.linspace(0.2, 1.0, 32)[None, :]
    ramp[..., 1] = 0.4
    ramp[..., 2] = np.linspace(1.0, 0.2, 32)[:, None]
    pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    nrm = unit(np.array([[-0.3, -0.2, -1.0], [0.3, -0.2, -1.0], [0.3, 0.2, -1.0], [-0.3, 0.2, -1.0]])).astype(np.float32)
    part = MeshPart(name="q", positions=pos, normals=nrm, indices=np.array([[0, 1, 2], [0, 2, 3]], np.uint32))
    mesh = Mesh(parts=[part], centre=np.zeros(3), radius=float(np.sqrt(2)), path=None)
    img, obj = render_mesh(gl_ctx, mesh, ramp, lookup=lookup)
    assert obj.sum() > 1000
    lo = np.round(255 * linear_to_srgb((0.2, 0.4, 0.2))) - 2
    assert np.all(img[obj] >= lo)  # every pixel takes some colour of the map; none black


@pytest.mark.gl
def test_zero_length_normals_in_a_mesh_render_finite_colours(gl_ctx):
    """Opposite faces that cancel give a zero smooth normal: the mesh stores a unit normal and
    the render shows colours of the lit sphere (no NaN, no black)."""
    from litsphere.render.meshio.meshes import build_mesh

    v = np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0], [0, 0, -0.5]], float)
    f = np.array([[0, 1, 2], [0, 2, 1], [0, 1, 3]])  # two faces that cancel: zero smooth normals
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DegenerateWarning)
        mesh = build_mesh([("z", v, f, None)])
    nrm = mesh.parts[0].normals
    assert np.all(np.isfinite(nrm)) and np.allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-5)
    img, obj = render_mesh(gl_ctx, mesh, np.full((16, 16, 3), GREY, np.float32), lookup="plain")
    want = np.round(255 * linear_to_srgb(GREY))
    assert np.abs(img[obj].astype(int) - want).max() <= 1


# --------------------------------------------------------------------------- offsets and sizes


@pytest.mark.gl
def test_mesh_offset_by_1e6_renders_like_the_original(gl_ctx):
    import trimesh

    from litsphere.render.meshio.meshes import build_mesh

    ico = trimesh.creation.icosphere(subdivisions=3)
    near = build_mesh([("s", ico.vertices, ico.faces, None)])
    far = build_mesh([("s", ico.vertices + [1e6, -1e6, 1e6], ico.faces, None)])
    ramp = np.random.default_rng(0).random((32, 32, 3)).astype(np.float32)
    a, _ = render_mesh(gl_ctx, near, ramp)
    b, _ = render_mesh(gl_ctx, far, ramp)
    diff = np.abs(a.astype(int) - b.astype(int))
    assert np.mean(diff > 1) < 1e-3 and np.all(np.isfinite(far.parts[0].positions))


@pytest.mark.gl
def test_planar_points_offset_by_1e6_are_holes(gl_ctx):
    tri = unit(np.array([[0, 0, 1.0], [0.6, 0, 0.8], [0, 0.6, 0.8]]))
    pts = np.array([[2.0, 2.0], [14.0, 3.0], [6.0, 13.0]]) + 1e6
    sphere = sphere_of([(tri, pts, None)], resolution=32)
    a, b, _, _ = both_bakes(gl_ctx, sphere, {"a": const_image(16, 16, GREY)})
    assert_finite_pair(a, b)
    assert a.coverage.max() == 0.0 == b.coverage.max()


@pytest.mark.gl
@pytest.mark.parametrize("shape", [(1, 1), (1, 300), (300, 1)])
def test_one_pixel_and_strip_images(gl_ctx, shape):
    h, w = shape
    tri = unit(np.array([[0, 0, 1.0], [0.9, 0, 0.4], [0, 0.9, 0.4]]))
    pts = np.array([[0.0, 0.0], [w, 0.0], [0.0, h]], float)
    sphere = sphere_of([(tri, pts, None)], resolution=48)
    a, b, _, _ = both_bakes(gl_ctx, sphere, {"a": const_image(h, w, GREY)})
    assert_finite_pair(a, b)
    covered = a.coverage > 0.99
    assert covered.sum() > 50
    assert np.abs(a.rgb[covered] - np.array(GREY, np.float32)).max() < 1e-5


@pytest.mark.slow
def test_8192_square_source_image():
    """A huge source (8192², 2 GB in float32 with its premultiplied copy): baking a piece of it
    is finite and samples the right place (a horizontal ramp)."""
    s = 8192
    rgb = np.empty((s, s, 3), np.float32)
    rgb[...] = np.linspace(0, 1, s, dtype=np.float32)[None, :, None]
    img = SourceImage(rgb, np.ones((s, s), np.float32))
    tri = unit(np.array([[0, 0, 1.0], [0.9, 0, 0.4], [0, 0.9, 0.4]]))
    sphere = sphere_of([(tri, np.array([[0.0, 0], [s, 0], [0, s]]), None)], resolution=32)
    a = bake_sphere(sphere, {"a": img})
    assert np.all(np.isfinite(a.rgb)) and a.coverage.max() == 1.0
    del img, rgb
    # The normal S1 maps to the right end of the ramp: red grows along +x on the sphere map.
    row = a.rgb[10, :, 0][a.coverage[10] > 0.99]
    assert len(row) > 5 and np.all(np.diff(row) > 0)


@pytest.mark.slow
def test_8192_sphere_map():
    """The largest map the file format allows (8192²) bakes, finite, with fill 'none' (3 s, ~3 GB;
    with pull-push it takes ~26 s and ~9 GB here, too much for CI -- measured, not tested)."""
    tri = unit(np.array([[0, 0, 1.0], [0.1, 0, 1], [0, 0.1, 1]]))
    sphere = sphere_of([(tri, np.array([[0.0, 0], [16, 0], [0, 16]]), None)], resolution=8192)
    a = bake_sphere(sphere, {"a": const_image(16, 16, GREY)}, BakeSettings(resolution=8192, fill="none"))
    assert a.rgb.shape == (8192, 8192, 3) and np.all(np.isfinite(a.rgb))
    covered = a.coverage > 0.99
    assert 5e4 < covered.sum() < 8192**2 / 50
    assert np.abs(a.rgb[covered] - np.array(GREY, np.float32)).max() < 1e-5


def test_resolution_bounds_8192():
    assert BakeSettings(resolution=8192).resolution == 8192
    with pytest.raises(ValueError, match="resolution"):
        BakeSettings(resolution=8193)


# --------------------------------------------------------------------------- all hole


@pytest.mark.gl
def test_all_hole_spheres_through_the_pipeline(gl_ctx):
    tri_bad = np.array([[1.0, 0, 0], [0, 0, 1], [-1.0, 0, 0]])
    pts = np.array([[2.0, 2.0], [14.0, 3.0], [6.0, 13.0]])
    for sphere in (Sphere(resolution=32, name="empty"), sphere_of([(tri_bad, pts, None)], resolution=32)):
        for fill in ("pull-push", "nearest", "none"):
            st = BakeSettings(resolution=32, fill=fill, blur=1.0)
            a, b, _, _ = both_bakes(gl_ctx, sphere, {"a": const_image(16, 16, GREY)}, st)
            assert_finite_pair(a, b)
            assert a.coverage.max() == 0.0 and a.warnings
            img, obj = render_mesh(gl_ctx, "sphere", a.rgb)
            assert obj.sum() > 0  # renders (black), no error


# --------------------------------------------------------------------------- NaN anywhere


@pytest.mark.gl
def test_nan_in_planar_points_and_midpoints(gl_ctx):
    tri = unit(np.array([[0, 0, 1.0], [0.6, 0, 0.8], [0, 0.6, 0.8]]))
    pts = np.array([[2.0, 2.0], [np.nan, 3.0], [6.0, 13.0]])
    sphere = sphere_of([(tri, pts, None), (tri, pts[[0, 0, 2]] + [[0, 0], [5, 0], [0, 0]], [0.5, np.nan, 0.5])],
                       resolution=32)
    a, b, _, _ = both_bakes(gl_ctx, sphere, {"a": textured_image(16, 16)})
    assert_finite_pair(a, b)


@pytest.mark.gl
def test_nan_in_source_pixels_gives_a_finite_bake(gl_ctx):
    """Non-finite source pixels are holes (like transparent ones), in both bakes."""
    img = const_image(16, 16, GREY)
    img.rgb[5:9, 5:9] = np.nan
    img.alpha[0, 0] = np.inf
    tri = unit(np.array([[0, 0, 1.0], [0.9, 0, 0.4], [0, 0.9, 0.4]]))
    sphere = sphere_of([(tri, np.array([[0.0, 0], [16, 0], [0, 16]]), None)], resolution=32)
    a, b, _, _ = both_bakes(gl_ctx, sphere, {"a": img})
    assert_finite_pair(a, b)
    assert 0 < a.coverage[a.coverage > 0].min() < 1.0  # the NaN pixels left a (partial) hole


def test_nan_in_project_file_names_the_file(tmp_path):
    doc = {"litsphere": 1, "images": {"a": "a.png"}, "spheres": {"s": {
        "resolution": 32, "blur": 0.0, "fill": "pull-push",
        "planar": [{"id": "t", "image": "a", "points": [[0, 0], [4, 0], [0, 4]], "midpoints": [0.5, 0.5, 0.5]}],
        "spherical": [{"planar": "t", "normals": [[0, 0, 1], [1, 0, 0], [0, 1, "NaN"]]}]}}, "meshes": []}
    path = tmp_path / "p.json"
    path.write_text(json.dumps(doc).replace('"NaN"', "NaN"))
    with pytest.raises(InputError) as err:
        Project.load(path)
    assert "p.json" in str(err.value)


def test_nan_in_a_mesh_file_names_the_file(tmp_path):
    from litsphere.render.meshio.meshes import load_mesh

    path = tmp_path / "bad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n")
    with pytest.raises(InputError) as err:
        load_mesh(path)
    assert "bad.obj" in str(err.value)


@pytest.mark.gl
def test_nan_in_render_inputs_is_refused(gl_ctx):
    from litsphere.render.meshio.meshes import build_mesh
    from litsphere.render.renderer import SceneRenderer

    with pytest.raises(InputError, match="NaN"):
        build_mesh([("n", np.array([[0, 0, 0], [1, 0, 0], [0, np.nan, 0]], float), np.array([[0, 1, 2]]), None)])
    r = SceneRenderer(gl_ctx)
    with pytest.raises(ValueError, match="NaN"):
        r.set_sphere("x", np.full((8, 8, 3), np.nan, np.float32))
    with pytest.raises(ValueError):
        BakeSettings(blur=float("nan"))


@pytest.mark.parametrize("field", ["yaw", "pitch", "fov", "distance_scale"])
def test_nan_camera_settings_are_refused(field):
    from litsphere.render.camera import OrbitCamera

    with pytest.raises(ValueError, match=field):
        OrbitCamera(**{field: float("nan")}).fit(np.zeros(3), 1.0).view()


# --------------------------------------------------------------------------- float32 vs float64


@pytest.mark.gl
@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.integers(0, 2**31 - 1))
def test_float32_and_float64_inputs_agree_through_both_bakes(gl_ctx, seed):
    """Geometry and art handed over in float32 (as a user's numpy data may be) bake like the
    same numbers in float64, in both bakes: the colours of a textured image (every sample
    position shows) where both cover, and the coverage itself."""
    rng = np.random.default_rng(seed)
    tris = rings_sectors(2, 4)
    pts = [rng.random((3, 2)) * 24 for _ in tris]
    rgb64 = textured_rgb(24, 24, seed, dtype=np.float64)
    img64 = SourceImage(rgb64, np.ones((24, 24)), None, "a")
    img32 = SourceImage(rgb64.astype(np.float32), np.ones((24, 24), np.float32), None, "a")
    s64 = sphere_of([(t, p, None) for t, p in zip(tris, pts, strict=True)], resolution=40)
    s32 = sphere_of([(t.astype(np.float32), p.astype(np.float32), None) for t, p in zip(tris, pts, strict=True)],
                    resolution=40)
    st = BakeSettings(resolution=40, fill="none")
    a64, b64, _, _ = both_bakes(gl_ctx, s64, {"a": img64}, st)
    a32, b32, _, _ = both_bakes(gl_ctx, s32, {"a": img32}, st)
    assert a64.coverage.sum() > 100  # the texture is really sampled
    for x in (a32, b32, b64):
        both = (x.coverage > 0.999) & (a64.coverage > 0.999)
        assert both.sum() > 0.9 * (a64.coverage > 0.999).sum()
        assert np.abs(x.rgb[both] - a64.rgb[both]).max() <= TOL.dtype_agreement
        assert np.abs(x.coverage - a64.coverage).mean() <= TOL.dtype_coverage_agreement


# --------------------------------------------------------------------------- seams


@pytest.mark.gl
@pytest.mark.parametrize("k", [2, 3])
def test_supersampled_bake_of_a_seamless_capture_has_no_seams(gl_ctx, k):
    """Triangles that share an edge inside a texel add up to full coverage (composite per
    sub-sample, then average), in both bakes: no dark seams even without a fill."""
    from litsphere.core.geometry.spheremap import texel_centres

    planar, spherical = exact_capture(rings_sectors(4, 8), 64.0, (64.0, 64.0), "a")
    sphere = Sphere(resolution=128, planar=planar, spherical=spherical, name="seams")
    st = BakeSettings(resolution=128, supersample=k, fill="none")
    a, b, _, _ = both_bakes(gl_ctx, sphere, {"a": const_image(128, 128, GREY)}, st)
    assert_finite_pair(a, b)
    xy = texel_centres(128)
    inner = np.hypot(xy[..., 0], xy[..., 1]) < 0.6
    for res in (a, b):
        assert res.coverage[inner].min() > 0.999
        assert np.abs(res.rgb[inner] - np.array(GREY, np.float32)).max() < 1e-5
