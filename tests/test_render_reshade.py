"""render(reuse_geometry=True): a sphere edit re-shades the lookup buffer instead of redrawing meshes.

Every comparison is against a fresh normal render of the same scene, state and camera: the
re-shaded frame must agree within ``TOL.reshade_max_codes`` sRGB codes everywhere and
``TOL.reshade_mean_codes`` on average (over all pixels and channels).
"""

from __future__ import annotations

import numpy as np
import pytest
from render_helpers import icosphere_mesh, normal_matcap, uniform_matcap

from litsphere.core.files.images import load_sphere_png
from litsphere.render.camera import OrbitCamera
from litsphere.render.features import Variant, plan_scene, program_sources
from litsphere.render.meshio.meshes import build_mesh, load_mesh
from litsphere.render.renderer import SceneRenderer
from litsphere.tolerances import TOL

pytestmark = pytest.mark.gl

SIZE = (96, 80)
BG = (0.2, 0.25, 0.3)


@pytest.fixture(scope="module")
def bunny(test_data):
    return load_mesh(test_data / "meshes" / "bunny00.off")


@pytest.fixture(scope="module")
def spheres(test_data):
    m = test_data / "matcaps"
    return {n: load_sphere_png(m / f"{n}.png") for n in ("clay_studio", "jade", "toon")}


@pytest.fixture
def renderer(gl_ctx):
    r = SceneRenderer(gl_ctx)
    yield r
    r.release()


def three_spheres():
    """One mesh, three parts: spheres at x = -2.2, 0, 2.2 named left / middle / right."""
    parts = []
    for name, x in (("left", -2.2), ("middle", 0.0), ("right", 2.2)):
        m = icosphere_mesh(3, offset=(x, 0.0, 0.0))
        p = m.parts[0]
        parts.append((name, p.positions.astype(np.float64) + m.centre, p.indices, None))
    return build_mesh(parts)


def diff_stats(a: np.ndarray, b: np.ndarray) -> tuple[int, float]:
    d = np.abs(a.astype(np.int16) - b.astype(np.int16))
    return int(d.max()), float(d.mean())


def reshade_then_fresh(r, cam, size=SIZE, lookup="plain", msaa=1, bg=BG):
    """(re-shaded image, fresh normal image): the re-shade must not draw the meshes."""
    r.render(cam, size, lookup, msaa, bg, reuse_geometry=True)
    assert r.last_plan.passes == ("reshade",), "the geometry was redrawn"
    img = r.read()
    r.render(cam, size, lookup, msaa, bg)
    return img, r.read()


def assert_close(img, ref, what=""):
    mx, mean = diff_stats(img, ref)
    print(f"reshade vs fresh, {what}: max {mx} codes, mean {mean:.4f}")  # shown with -s
    assert mx <= TOL.reshade_max_codes and mean <= TOL.reshade_mean_codes, (
        f"{what}: max |diff| {mx} codes, mean {mean:.4f}")
    assert (img != (0, 0, 0)).any()  # not a blank frame


@pytest.mark.parametrize("msaa", [1, 4])
@pytest.mark.parametrize("ortho", [False, True])
@pytest.mark.parametrize("lookup", ["plain", "perspective"])
def test_sphere_edit_reshades_like_a_fresh_render(renderer, bunny, spheres, lookup, ortho, msaa):
    r = renderer
    r.set_meshes([bunny])
    r.set_sphere("s", spheres["clay_studio"])
    r.assign(None, "*", "s")
    cam = OrbitCamera(yaw=35, pitch=15, ortho=ortho, fov=50)
    r.render(cam, SIZE, lookup, msaa, BG, reuse_geometry=True)
    assert r.last_plan.passes == ("lookup", "reshade")
    r.set_sphere("s", spheres["jade"])  # the drag: same resolution, new content
    img, ref = reshade_then_fresh(r, cam, lookup=lookup, msaa=msaa)
    assert_close(img, ref, f"{lookup} ortho={ortho} msaa={msaa}")


@pytest.mark.parametrize("msaa", [1, 4])
def test_flat_normals_mesh(renderer, test_data, spheres, msaa):
    r = renderer
    r.set_meshes([load_mesh(test_data / "meshes" / "cow.off", flat=True)])
    r.set_sphere("s", spheres["toon"])
    r.assign(None, "*", "s")
    cam = OrbitCamera(yaw=-40, pitch=20)
    r.render(cam, SIZE, "perspective", msaa, BG, reuse_geometry=True)
    r.set_sphere("s", spheres["clay_studio"])
    img, ref = reshade_then_fresh(r, cam, lookup="perspective", msaa=msaa)
    assert_close(img, ref, f"flat msaa={msaa}")


@pytest.mark.parametrize("msaa", [1, 4])
def test_parts_assignment_changes_reshade_only(renderer, spheres, msaa):
    """Two spheres and a solid part; then re-assignments, a part losing its sphere, a sphere
    re-created at another resolution: all without redrawing, all equal to fresh renders."""
    r = renderer
    r.set_meshes([three_spheres()])
    r.set_sphere("a", spheres["clay_studio"])
    r.set_sphere("b", spheres["jade"])
    r.assign(0, "left", "a")
    r.assign(0, "middle", "b")  # right: no sphere -> solid grey
    cam = OrbitCamera(yaw=10, pitch=5)
    size = (120, 60)
    r.render(cam, size, "plain", msaa, BG, reuse_geometry=True)
    assert r.last_plan.passes == ("lookup", "reshade")
    assert r.last_plan.textures == ("a", "b")

    r.assign(0, "right", "a")  # the solid part gets a sphere (its lookup was stored anyway)
    img, ref = reshade_then_fresh(r, cam, size, msaa=msaa)
    assert_close(img, ref, "right gets a")
    r.assign(0, "left", None)  # left loses its sphere: solid grey
    img, ref = reshade_then_fresh(r, cam, size, msaa=msaa)
    assert_close(img, ref, "left loses its sphere")
    y = size[1] // 2
    xs = [x for x in range(size[0]) if r.pick(x, y) == (0, "left")]
    assert len(xs) > 10
    left = img[y, xs[len(xs) // 2]]
    assert np.all(np.abs(left.astype(int) - 118) <= 1)  # SOLID_GREY 0.18 linear = code 118
    r.assign(0, "left", "b")
    r.set_sphere("b", normal_matcap(512))  # re-created at another resolution (256 -> 512)
    img, ref = reshade_then_fresh(r, cam, size, msaa=msaa)
    assert_close(img, ref, "b re-created at 512")
    r.set_sphere("b", normal_matcap(64))
    img, ref = reshade_then_fresh(r, cam, size, msaa=msaa)
    assert_close(img, ref, "b re-created at 64")


def test_sphere_resolution_change_mipmap_level(renderer, bunny):
    """The editor drags at 256² and releases at 512²: the stored derivatives are in uv units, so
    the re-shade picks the mip level the normal pass picks at either resolution."""
    r = renderer
    r.set_meshes([bunny])
    r.set_sphere("s", normal_matcap(256))
    r.assign(None, "*", "s")
    cam = OrbitCamera(yaw=80)
    r.render(cam, SIZE, "plain", 1, BG, reuse_geometry=True)
    for res in (512, 256, 1024):
        r.set_sphere("s", normal_matcap(res))
        img, ref = reshade_then_fresh(r, cam)
        assert_close(img, ref, f"{res}²")


def test_geometry_changes_redraw(renderer, bunny, spheres, test_data):
    """Camera, size, lookup, meshes, a part added: the meshes are drawn again (the result is
    the fresh render's, not the stale buffer's)."""
    r = renderer
    r.set_meshes([bunny])
    r.set_sphere("s", spheres["clay_studio"])
    r.assign(None, "*", "s")
    cam = OrbitCamera(yaw=0)
    r.render(cam, SIZE, reuse_geometry=True)
    stale = r.read()

    def redrawn(cam, size=SIZE, lookup="plain", msaa=4):
        r.render(cam, size, lookup, msaa, reuse_geometry=True)
        assert r.last_plan.passes == ("lookup", "reshade")
        img = r.read()
        r.render(cam, size, lookup, msaa)
        assert_close(img, r.read(), "after a geometry change")
        return img

    cam.yaw = 40.0  # the same camera object, changed
    moved = redrawn(cam)
    assert diff_stats(moved, stale)[0] > 50
    redrawn(OrbitCamera(yaw=40, distance_scale=1.2))  # a new camera: fitted anew, farther
    redrawn(cam, size=(64, 48))
    redrawn(cam, lookup="perspective")
    redrawn(cam, msaa=1)
    r.set_meshes([load_mesh(test_data / "meshes" / "cow.off")])
    cow = redrawn(OrbitCamera(yaw=40))
    r.set_meshes([bunny, icosphere_mesh(2, offset=(0.3, 0.0, 0.0))])
    both = redrawn(OrbitCamera(yaw=40))
    assert diff_stats(cow, both)[0] > 50


def test_geometry_key_names_what_the_buffer_depends_on():
    from litsphere.render.reshade import geometry_key

    m = three_spheres()
    meshes = [m]
    view, proj = np.eye(4), np.diag([1.0, 1.0, -1.0, 1.0])
    base = (view, proj, (64, 48), 4, "plain", False, 1, meshes)
    k = geometry_key(*base)
    assert k == geometry_key(view.copy(), proj.copy(), (64, 48), 4, "plain", False, 1, meshes)
    changed = [
        (view + 1e-9, *base[1:]), (view, proj * 2, *base[2:]), (*base[:2], (64, 49), *base[3:]),
        (*base[:3], 1, *base[4:]), (*base[:4], "perspective", *base[5:]),
        (*base[:5], True, *base[6:]), (*base[:6], 2, meshes), (*base[:7], list(meshes)),
    ]
    for args in changed:
        assert geometry_key(*args) != k
    m.parts.append(m.parts[0])  # one part more in the same mesh object
    assert geometry_key(*base) != k
    m.parts.pop()
    m.parts[0].closed = not m.parts[0].closed  # culled or not: other visible faces
    assert geometry_key(*base) != k


def test_same_texture_object_and_pick_after_reshade(renderer, spheres):
    r = renderer
    r.set_meshes([three_spheres()])
    r.set_sphere("a", spheres["clay_studio"])
    r.assign(None, "*", "a")
    cam = OrbitCamera(yaw=0, pitch=0, ortho=True)
    size = (120, 40)
    first = r.render(cam, size, msaa=4, reuse_geometry=True)
    again = r.render(cam, size, msaa=4, reuse_geometry=True)
    normal = r.render(cam, size, msaa=4)
    assert first is again is normal
    r.render(cam, size, msaa=4, reuse_geometry=True)
    assert r.last_plan.passes == ("reshade",)
    row = [r.pick(x, size[1] // 2) for x in range(size[0])]
    seen = [hit[1] for k, hit in enumerate(row) if hit is not None and hit != row[k - 1]]
    assert seen == ["left", "middle", "right"]
    assert row[size[0] // 2] == (0, "middle") and row[0] is None
    r.set_meshes([icosphere_mesh(2)])  # picking follows the new meshes too
    r.render(cam, size, msaa=4, reuse_geometry=True)
    assert r.pick(size[0] // 2, size[1] // 2) == (0, "sphere")


def test_release_and_render_again(renderer, spheres):
    r = renderer
    r.set_meshes([icosphere_mesh(3)])
    r.set_sphere("a", spheres["jade"])
    r.assign(None, "*", "a")
    cam = OrbitCamera()
    r.render(cam, SIZE, reuse_geometry=True)
    r.release()
    assert r._lookup is None and not r.meshes
    r.set_meshes([icosphere_mesh(3)])
    r.set_sphere("a", spheres["jade"])
    r.assign(None, "*", "a")
    r.render(cam, SIZE, msaa=1, background=BG, reuse_geometry=True)
    assert r.last_plan.passes == ("lookup", "reshade")
    img, ref = reshade_then_fresh(r, cam)
    assert_close(img, ref, "after release")


def test_background_and_empty_scene(renderer, spheres):
    r = renderer
    r.set_meshes([icosphere_mesh(2)])
    r.assign(None, "*", "a")  # "a" does not exist yet: solid
    cam = OrbitCamera(yaw=20)
    for msaa in (1, 4):
        for bg in ((0.0, 0.0, 0.0), (0.3, 0.5, 0.7), (1.0, 1.0, 1.0)):
            r.render(cam, SIZE, msaa=msaa, background=bg, reuse_geometry=True)
            img, ref = reshade_then_fresh(r, cam, msaa=msaa, bg=bg)
            assert_close(img, ref, f"background {bg} msaa={msaa}")
            assert tuple(img[0, 0]) == tuple(ref[0, 0])
    r.render(cam, SIZE, msaa=1, background=BG, reuse_geometry=True)
    r.set_sphere("a", uniform_matcap((0.5, 0.2, 0.1)))  # appears: the solid part gets it
    img, ref = reshade_then_fresh(r, cam)
    assert_close(img, ref, "sphere appears")


def test_more_spheres_than_the_pass_takes_draws_normally(renderer):
    from litsphere.render.reshade import MAX_SPHERES

    parts = []
    for k in range(MAX_SPHERES + 1):
        m = icosphere_mesh(1, radius=0.4, offset=(k - MAX_SPHERES / 2, 0.0, 0.0))
        parts.append((f"p{k}", m.parts[0].positions.astype(np.float64) + m.centre,
                      m.parts[0].indices, None))
    r = renderer
    r.set_meshes([build_mesh(parts)])
    for k in range(MAX_SPHERES + 1):
        r.set_sphere(f"s{k}", uniform_matcap((0.1 * k, 0.5, 0.2)))
        r.assign(0, f"p{k}", f"s{k}")
    r.render(OrbitCamera(), SIZE, reuse_geometry=True)
    assert r.last_plan.passes == ("colour", "resolve", "copy")
    r.assign(0, "p0", None)
    r.render(OrbitCamera(), SIZE, reuse_geometry=True)
    assert r.last_plan.passes == ("lookup", "reshade")


def test_normal_frames_keep_no_lookup_buffer(renderer, spheres):
    r = renderer
    r.set_meshes([icosphere_mesh(2)])
    r.set_sphere("a", spheres["jade"])
    r.assign(None, "*", "a")
    for msaa in (1, 4):
        r.render(OrbitCamera(), SIZE, msaa=msaa)
        assert r.last_plan.passes == (("colour",) if msaa == 1 else ("colour", "resolve", "copy"))
        assert not any(v.lookup_buffer for v in r.last_plan.variants)
    r.pick(10, 10)
    assert r._lookup is None  # no lookup target was ever made


def test_lookup_variant_sources_without_gpu():
    """The geometry pass of a re-shadable frame samples no texture and encodes nothing; the
    normal variants have no lookup code; a plan without reuse has no lookup pass."""

    class Part:
        name, material, closed = "body", None, False

    class Mesh:
        parts, flat = [Part()], False

    plan = plan_scene([Mesh()], lambda mi, p: None, lookup="perspective", msaa=4, reshade=True)
    assert plan.passes == ("lookup", "reshade")
    (v,) = plan.variants
    assert v.lookup_buffer and v.perspective and v.needs_normals and not v.needs_texture
    vs, fs = program_sources(v)
    assert "uvec2 f_lookup" in fs and "normalize(-v_position)" in fs
    assert "sampler2D" not in fs and "encode_srgb" not in fs and "u_colour" not in fs
    again = plan_scene([Mesh()], lambda mi, p: "x", msaa=1, reshade=True, geometry=False)
    assert again.passes == ("reshade",) and again.textures == ("x",)
    normal = plan_scene([Mesh()], lambda mi, p: "x", lookup="perspective", msaa=4)
    assert normal.passes == ("colour", "resolve", "copy")
    for variant in (Variant(), Variant(perspective=True, flat=True), Variant(solid=True),
                    Variant(pick=True), Variant(encode=False)):
        assert "f_lookup" not in "".join(program_sources(variant))


@pytest.mark.parametrize("n_parts", [31, 40])
def test_many_parts_table_and_masks(renderer, spheres, n_parts):
    """Up to 31 parts the pass matches ids by bit masks, beyond by a table: both re-shade
    assignments like a fresh render."""
    from litsphere.render.reshade import MASK_IDS

    parts = []
    for k in range(n_parts):
        m = icosphere_mesh(1, radius=0.45, offset=(k % 8 - 3.5, k // 8 - 2.0, 0.0))
        parts.append((f"p{k}", m.parts[0].positions.astype(np.float64) + m.centre,
                      m.parts[0].indices, None))
    r = renderer
    r.set_meshes([build_mesh(parts)])
    names = list(spheres)
    for name in names:
        r.set_sphere(name, spheres[name])
    cam = OrbitCamera(ortho=True)
    size = (96, 64)
    r.render(cam, size, msaa=4, reuse_geometry=True)
    for shift in range(2):
        for k in range(n_parts):
            r.assign(0, f"p{k}", None if (k + shift) % 4 == 3 else names[(k + shift) % 4])
        img, ref = reshade_then_fresh(r, cam, size, msaa=4)
        assert_close(img, ref, f"{n_parts} parts, shift {shift}")
    assert (n_parts + 1 > MASK_IDS) == (n_parts == 40)


@pytest.mark.parametrize("msaa", [2, 3, 16])
def test_sample_counts_the_driver_changes(renderer, bunny, spheres, msaa):
    """Asked-for samples are rounded down to a power of two within the driver's maximum, and the
    driver may make more than asked for (llvmpipe makes 4 for 2): the re-shade counts the
    lookup target's real samples, so it still matches the normal frame."""
    r = renderer
    r.set_meshes([bunny])
    r.set_sphere("s", spheres["jade"])
    r.assign(None, "*", "s")
    cam = OrbitCamera(yaw=-20)
    r.render(cam, SIZE, msaa=msaa, background=BG, reuse_geometry=True)
    assert r._lookup.samples >= r.last_plan.msaa
    r.set_sphere("s", spheres["toon"])
    img, ref = reshade_then_fresh(r, cam, msaa=msaa)
    assert_close(img, ref, f"msaa={msaa} (lookup target: {r._lookup.samples} samples)")


def test_draft_reshade_shades_one_sample_of_a_multisample_buffer(renderer, bunny, spheres):
    """draft=True (the editor's drag frames): the MSAA buffer kept, one sample shaded per pixel:
    like the full re-shade inside the mesh, aliased like a single-sample frame at its edges."""
    r = renderer
    r.set_meshes([bunny])
    r.set_sphere("s", spheres["clay_studio"])
    r.assign(None, "*", "s")
    cam = OrbitCamera(yaw=35, pitch=15, fov=50)
    r.render(cam, SIZE, "plain", 4, BG, reuse_geometry=True)
    r.set_sphere("s", spheres["jade"])
    tex = r.render(cam, SIZE, "plain", 4, BG, reuse_geometry=True, draft=True)
    assert r.last_plan.passes == ("reshade",)  # no mesh drawn for the draft either
    draft = r.read()
    assert r.render(cam, SIZE, "plain", 4, BG, reuse_geometry=True) is tex  # same texture
    full = r.read()
    r.render(cam, SIZE, "plain", 1, BG)
    single = r.read()
    d_full = np.abs(draft.astype(int) - full.astype(int)).max(axis=2)
    from scipy.ndimage import binary_erosion

    agree = np.abs(full.astype(int) - single.astype(int)).max(axis=2) <= TOL.reshade_max_codes
    interior = binary_erosion(agree, np.ones((3, 3), bool))  # away from every edge
    assert interior.mean() > 0.5
    # one sample = all of them inside (but where two triangles share a pixel: a few codes)
    assert np.percentile(d_full[interior], 99) <= TOL.reshade_max_codes
    assert d_full[interior].mean() <= TOL.reshade_mean_codes
    assert 0.0 < np.mean(d_full > TOL.reshade_max_codes) < 0.15  # the edges are not averaged
    # as aliased as a one-sample frame: about as many edge pixels differ from the full one
    n_single = np.mean(np.abs(single.astype(int) - full.astype(int)).max(axis=2) > 2)
    assert 0.5 * n_single < np.mean(d_full > TOL.reshade_max_codes) < 2.0 * n_single


def test_a_draft_upload_skips_the_mipmaps_until_the_next_exact_frame(renderer, bunny, spheres):
    """set_sphere(draft=True) (a drag frame) samples the base level alone; the next frame
    rendered without draft builds the mipmaps again, so it equals a frame of a plain upload bit
    for bit, also when no exact upload came (a drag at full resolution ends without one)."""
    r = renderer
    r.set_meshes([bunny])
    r.assign(None, "*", "s")
    cam = OrbitCamera(yaw=35, pitch=15, fov=50, distance_scale=6.0)  # far: mip levels > 0
    r.set_sphere("s", spheres["jade"])
    r.render(cam, SIZE, "plain", 1, BG)
    exact = r.read()
    tex = r._spheres["s"]
    assert tex.filter[0] == 0x2703  # LINEAR_MIPMAP_LINEAR
    r.set_sphere("s", spheres["toon"], draft=True)
    r.set_sphere("s", spheres["jade"], draft=True)
    assert r._spheres["s"] is tex and tex.filter == (0x2601, 0x2601)  # LINEAR: no mipmaps
    r.render(cam, SIZE, "plain", 1, BG, draft=True)
    draft = r.read()
    assert tex.filter[0] == 0x2601  # a draft frame keeps the draft
    d = np.abs(draft.astype(int) - exact.astype(int))
    assert d.max() > 0  # the base level alone (minified: aliased), not the mipmapped look ...
    assert d.mean() < 8.0  # ... of the same sphere
    r.render(cam, SIZE, "plain", 1, BG)
    assert tex.filter[0] == 0x2703
    np.testing.assert_array_equal(r.read(), exact)
