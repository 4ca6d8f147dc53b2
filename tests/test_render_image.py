"""What the renderer draws: the lit-sphere identity, normal decoding, the perspective lookup,
back faces, MSAA, large offsets (GL, headless)."""

from __future__ import annotations

import numpy as np
import pytest
from render_helpers import (
    icosphere_mesh,
    normal_matcap,
    silhouette_pixels,
    sphere_view_normals,
    uniform_matcap,
)

from litsphere.bench import figures
from litsphere.core.files.colour import srgb8_to_linear
from litsphere.core.files.images import load_sphere_png
from litsphere.render.camera import OrbitCamera
from litsphere.render.meshio.meshes import build_mesh
from litsphere.render.renderer import SceneRenderer

pytestmark = pytest.mark.gl


@pytest.fixture
def renderer(gl_ctx):
    r = SceneRenderer(gl_ctx)
    yield r
    r.release()


def test_identity_sphere_reproduces_the_lit_sphere(renderer, test_data):
    """tools/figures.py (llvmpipe, 512² metal_shiny, icosphere 6 = 81,920 faces), inside r < 0.97
    of the disk: mean |error| 0.011 codes, 99th percentile 1, max 2."""
    err = figures.identity(renderer, load_sphere_png(test_data / "matcaps" / "metal_shiny.png"), 6)
    assert err.mean < 0.015 and err.p99 <= 1 and err.max <= 2, err


def test_identity_error_falls_as_the_sphere_is_refined(renderer, test_data):
    lit = load_sphere_png(test_data / "matcaps" / "metal_shiny.png")
    means = [figures.identity(renderer, lit, sub).mean for sub in (3, 4, 5)]
    assert means[0] > 2 * means[1] > 4 * means[2], means


@pytest.mark.parametrize("ortho", [True, False])
def test_check_normal_decodes_to_view_space_normals(renderer, test_data, ortho):
    """check_normal+y.png holds n*0.5+0.5 (2.2 gamma); the rendered colours decode to the
    sphere's own view-space normals. tools/figures.py: median 0.53° (ortho) and 0.52°
    (perspective), 95th percentile 0.97° (the PNG itself is within 0.6°, tests/data/LICENSES.md),
    away from the silhouette."""
    err = figures.normal_decode(renderer, load_sphere_png(test_data / "matcaps" / "check_normal+y.png"), ortho)
    assert err.median < 0.6 and err.p95 < 1.05, err
    _, hit = sphere_view_normals(OrbitCamera(yaw=20, pitch=10, ortho=ortho).fit((0, 0, 0), 1.0), (256, 256))
    assert (renderer.read()[~hit] == (0, 0, 0)).all()  # background untouched


def test_perspective_lookup_meets_the_rim_plain_does_not(renderer):
    """fov 60: the sphere subtends 28 degrees, so its silhouette normals have |xy| = cos 28 = 0.88
    in view space. `plain` samples there (inside the map's rim); `perspective` samples the rim.
    Measured |xy| at silhouette pixels: plain 0.81-0.86, perspective 0.99-1.00."""
    renderer.set_meshes([icosphere_mesh(5)])
    renderer.set_sphere("n", normal_matcap(256))
    renderer.assign(None, "*", "n")
    cam = OrbitCamera(fov=60, yaw=20, pitch=10).fit((0, 0, 0), 1.0)
    _, hit = sphere_view_normals(cam, (256, 256))
    sil = silhouette_pixels(hit)
    radius = {}
    for lookup in ("plain", "perspective"):
        renderer.render(cam, (256, 256), lookup=lookup, msaa=1)
        dec = srgb8_to_linear(renderer.read()) * 2 - 1
        radius[lookup] = np.hypot(dec[..., 0], dec[..., 1])[sil]
    assert np.percentile(radius["plain"], 95) < 0.9
    assert np.percentile(radius["perspective"], 5) > 0.97


def test_perspective_lookup_equals_plain_under_ortho(renderer):
    renderer.set_meshes([icosphere_mesh(4)])
    renderer.set_sphere("n", normal_matcap(128))
    renderer.assign(None, "*", "n")
    cam = OrbitCamera(ortho=True, yaw=30)
    renderer.render(cam, (128, 128), lookup="plain")
    a = renderer.read()
    renderer.render(cam, (128, 128), lookup="perspective")
    np.testing.assert_array_equal(a, renderer.read())
    assert not any(v.perspective for v in renderer.last_plan.variants)


def test_back_faces_are_flipped(renderer):
    """A square facing away from the camera shows its inside with the flipped (front) normal."""
    v = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], float)
    front = build_mesh([("q", v, np.array([[0, 1, 2], [0, 2, 3]]), None)])
    back = build_mesh([("q", v, np.array([[0, 2, 1], [0, 3, 2]]), None)])
    out = []
    for mesh in (front, back):
        renderer.set_meshes([mesh])
        renderer.set_sphere("n", normal_matcap(64))
        renderer.assign(None, "*", "n")
        renderer.render(OrbitCamera(ortho=True), (32, 32), msaa=1)
        out.append(renderer.read()[16, 16].astype(int))
    # Both show the normal facing the viewer: (0, 0, 1) -> linear (0.5, 0.5, 1.0).
    expected = np.round(255 * (np.array([0.5, 0.5, 1.0]) ** (1 / 2.4) * 1.055 - 0.055)).astype(int)
    for px in out:
        assert np.abs(px - expected).max() <= 2, (px, expected)


def test_large_offset_renders_like_the_origin(renderer):
    near = icosphere_mesh(4, radius=0.01)
    far = icosphere_mesh(4, radius=0.01, offset=(1e6, -1e6, 2e6))
    imgs = []
    for mesh in (near, far):
        renderer.set_meshes([mesh])
        renderer.set_sphere("n", normal_matcap(128))
        renderer.assign(None, "*", "n")
        renderer.render(OrbitCamera(yaw=10), (96, 96), msaa=1)
        imgs.append(renderer.read().astype(int))
    assert (imgs[1] > 0).any(axis=2).mean() > 0.3  # not a black frame
    assert np.abs(imgs[0] - imgs[1]).max() <= 2


def test_msaa_smooths_the_silhouette(renderer):
    renderer.set_meshes([icosphere_mesh(4)])
    renderer.set_sphere("w", uniform_matcap((1.0, 1.0, 1.0)))
    renderer.assign(None, "*", "w")
    cam = OrbitCamera()
    renderer.render(cam, (64, 64), msaa=1)
    hard = renderer.read()[..., 0]
    renderer.render(cam, (64, 64), msaa=4)
    soft = renderer.read()[..., 0]
    assert set(np.unique(hard)) <= {0, 255}
    partial = soft[(soft > 10) & (soft < 245)]
    assert partial.size > 40  # edge pixels got intermediate coverage
    assert renderer.last_plan.passes == ("colour", "resolve", "copy")
    # Averaged in linear light: 1, 2, 3 of 4 samples give the sRGB codes of 0.25, 0.5, 0.75
    # (137, 188, 225), not 64, 128, 191 as averaging encoded values would.
    linear_codes = np.array([137, 188, 225])
    assert (np.abs(partial[:, None].astype(int) - linear_codes).min(axis=1) <= 1).all()


def test_texture_is_sampled_as_srgb(renderer):
    """A lit sphere of linear 0.2 reads back as its sRGB code (124), not 51."""
    renderer.set_meshes([icosphere_mesh(3)])
    renderer.set_sphere("g", uniform_matcap((0.2, 0.2, 0.2)))
    renderer.assign(None, "*", "g")
    renderer.render(OrbitCamera(), (32, 32), msaa=1)
    assert tuple(renderer.read()[16, 16]) == (124, 124, 124)


def test_set_sphere_reuses_the_texture_when_size_is_unchanged(renderer):
    renderer.set_sphere("s", uniform_matcap((0.1, 0.2, 0.3), 32))
    tex = renderer._spheres["s"]
    renderer.set_sphere("s", uniform_matcap((0.3, 0.2, 0.1), 32))
    assert renderer._spheres["s"] is tex
    renderer.set_sphere("s", uniform_matcap((0.3, 0.2, 0.1), 64))
    assert renderer._spheres["s"].size == (64, 64)


def test_bad_sphere_arrays_are_rejected(renderer):
    with pytest.raises(ValueError, match="shape"):
        renderer.set_sphere("s", np.zeros((4, 8, 3), np.float32))
    with pytest.raises(ValueError, match="NaN"):
        renderer.set_sphere("s", np.full((4, 4, 3), np.nan, np.float32))


def test_fast_encoding_matches_the_exact_curve():
    from litsphere.core.files.colour import linear_to_srgb8 as encode_srgb8
    from litsphere.core.files.colour import linear_to_srgb8_fast as encode_srgb8_fast

    codes = np.arange(256)
    linear = srgb8_to_linear(codes.astype(np.uint8))
    np.testing.assert_array_equal(encode_srgb8_fast(linear), codes)  # code points round-trip
    x = np.random.default_rng(1).random((200, 200, 3)).astype(np.float32)
    diff = np.abs(encode_srgb8_fast(x).astype(int) - encode_srgb8(x))
    assert diff.max() <= 1 and diff.mean() < 0.01


def test_empty_scene_renders_the_background(renderer):
    renderer.render(OrbitCamera(), (8, 8), background=(1.0, 0.0, 0.0))
    assert (renderer.read() == (255, 0, 0)).all()
    assert renderer.pick(4, 4) is None


def test_resizing_keeps_two_targets(renderer):
    renderer.set_meshes([icosphere_mesh(2)])
    for w in range(20, 30):
        renderer.render(OrbitCamera(), (w, 16), msaa=4)
    assert len(renderer._targets) == 2
    assert renderer.read().shape == (16, 29, 3)


def test_sphere_mipmaps_average_in_linear_light(renderer):
    """A black/white checker's coarser levels hold sRGB(0.5) = 187-188, not 128."""
    checker = np.indices((16, 16)).sum(axis=0) % 2
    renderer.set_sphere("c", np.repeat(checker[..., None], 3, axis=2).astype(np.float32))
    tex = renderer._spheres["c"]
    for level in (1, 2, 4):
        side = 16 >> level
        texels = np.frombuffer(tex.read(level=level), np.uint8).reshape(side, side, 4)[..., :3]
        assert np.abs(texels.astype(int) - 188).max() <= 1, (level, texels.min(), texels.max())
