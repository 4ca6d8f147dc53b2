"""Parts get their own lit spheres (name, material, '*' default, solid fallback); picking (GL)."""

from __future__ import annotations

import numpy as np
import pytest
from render_helpers import uniform_matcap

from litsphere.core.files.colour import linear_to_srgb8 as encode_srgb8
from litsphere.render.camera import OrbitCamera
from litsphere.render.meshio.meshes import load_mesh
from litsphere.render.renderer import SceneRenderer

pytestmark = pytest.mark.gl

RED, GREEN, BLUE = (0.8, 0.05, 0.05), (0.05, 0.8, 0.05), (0.05, 0.05, 0.8)


def three_boxes_obj(tmp_path):
    """Three unit cubes along x: groups left / middle / right; materials a / b / b."""
    lines, base = [], 0
    for name, mat, x in (("left", "a", -3.0), ("middle", "b", 0.0), ("right", "b", 3.0)):
        for dx in (-0.5, 0.5):
            for dy in (-0.5, 0.5):
                for dz in (-0.5, 0.5):
                    lines.append(f"v {x + dx} {dy} {dz}")
        lines += [f"g {name}", f"usemtl {mat}"]
        quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
        for q in quads:
            lines.append("f " + " ".join(str(base + i + 1) for i in q))
        base += 8
    path = tmp_path / "boxes.obj"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def scene(gl_ctx, tmp_path):
    r = SceneRenderer(gl_ctx)
    r.set_meshes([load_mesh(three_boxes_obj(tmp_path))])
    for name, rgb in (("red", RED), ("green", GREEN), ("blue", BLUE)):
        r.set_sphere(name, uniform_matcap(rgb))
    yield r
    r.release()


CAM = OrbitCamera(yaw=0, pitch=0, ortho=True)
SIZE = (240, 80)
# The height spans 2 * 1.05 * r, r = |(3.5, 0.5, 0.5)| (conventions §2); boxes at x = -3, 0, 3.
_PX = SIZE[1] / (2 * 1.05 * np.sqrt(3.5**2 + 0.5**2 + 0.5**2))
CENTRES = {name: (int(SIZE[0] / 2 + x * _PX), SIZE[1] // 2)
           for name, x in (("left", -3.0), ("middle", 0.0), ("right", 3.0))}
GAP = (int(SIZE[0] / 2 - 1.5 * _PX), SIZE[1] // 2)


def colours(r) -> dict[str, tuple[int, ...]]:
    r.render(CAM, SIZE, msaa=1)
    img = r.read()
    return {name: tuple(int(c) for c in img[y, x]) for name, (x, y) in CENTRES.items()}


def code(rgb) -> tuple[int, ...]:
    return tuple(int(c) for c in encode_srgb8(np.array(rgb)))


def test_parts_get_their_own_spheres_and_the_rest_falls_back_to_star(scene):
    scene.assign(0, "left", "red")
    scene.assign(0, "*", "blue")
    got = colours(scene)
    assert got == {"left": code(RED), "middle": code(BLUE), "right": code(BLUE)}


def test_a_part_can_be_named_by_its_material(scene):
    scene.assign(0, "b", "green")
    scene.assign(0, "*", "red")
    assert colours(scene) == {"left": code(RED), "middle": code(GREEN), "right": code(GREEN)}
    scene.assign(0, "right", "blue")  # the part's own name wins over its material
    assert colours(scene)["right"] == code(BLUE)


def test_parts_without_sphere_or_default_are_drawn_solid(scene):
    scene.assign(0, "middle", "green")
    scene.assign(0, "left", "missing-sphere")  # never uploaded: no texture to sample
    got = colours(scene)
    assert got["middle"] == code(GREEN)
    assert got["left"] == got["right"] != (0, 0, 0)
    kinds = {(d.variant.solid, d.sphere) for d in scene.last_plan.draws}
    assert kinds == {(True, None), (False, "green")}
    assert scene.last_plan.textures == ("green",)


def test_pick_names_the_part_under_the_cursor(scene):
    scene.assign(None, "*", "red")
    scene.render(CAM, SIZE, msaa=4)
    for name, (x, y) in CENTRES.items():
        assert scene.pick(x, y) == (0, name)
    assert scene.pick(*GAP) is None  # between the boxes
    assert scene.pick(5, 5) is None
    assert scene.pick(-1, 10) is None and scene.pick(240, 10) is None


def test_pick_with_two_meshes(scene, tmp_path):
    mesh = scene.meshes[0]
    scene.set_meshes([mesh, mesh])
    scene.assign(None, "*", "red")
    scene.render(OrbitCamera(ortho=True, pitch=90), (200, 200), msaa=1)
    # Two identical meshes overlap exactly; the pick still returns a valid (mesh, part).
    got = scene.pick(100, 100)
    assert got is not None and got[0] in (0, 1) and got[1] == "middle"


def test_picking_does_not_disturb_the_frame(scene):
    scene.assign(None, "*", "green")
    scene.render(CAM, SIZE, msaa=1)
    before = scene.read()
    scene.pick(*CENTRES["left"])
    np.testing.assert_array_equal(before, scene.read())


def test_two_meshes_keep_their_places(gl_ctx):
    """Each mesh is stored around its own centre; the scene puts them back where they were."""
    from render_helpers import icosphere_mesh

    r = SceneRenderer(gl_ctx)
    try:
        left = icosphere_mesh(2, radius=0.5, offset=(-2.0, 0.0, 0.0))
        right = icosphere_mesh(2, radius=0.5, offset=(2.0, 0.0, 0.0))
        r.set_meshes([left, right])
        r.set_sphere("red", uniform_matcap(RED))
        r.assign(0, "*", "red")
        centre, radius = r.bounds()
        np.testing.assert_allclose(centre, 0.0, atol=1e-6)
        assert radius == pytest.approx(2.5, abs=1e-6)
        r.render(OrbitCamera(ortho=True), (200, 100), msaa=1)
        # height 100 spans 2 * 1.05 * 2.5: the spheres' centres at x = -2, 2 are 38 px off centre
        px = int(round(100 / (2 * 1.05 * 2.5) * 2))
        assert r.pick(100 - px, 50) == (0, "sphere") and r.pick(100 + px, 50) == (1, "sphere")
        assert r.pick(100, 50) is None
        img = r.read()
        assert tuple(img[50, 100 - px]) == code(RED)
        assert tuple(img[50, 100 + px]) != code(RED)  # mesh 1 has no sphere: solid grey
    finally:
        r.release()



@pytest.mark.gl
def test_renderer_and_gpu_bake_survive_a_second_context(gl_ctx):
    """Another context made (and released) in the same process must not blank our frames:
    moderngl draws into whichever context is current."""
    import moderngl
    from bench_helpers import const_image, render_mesh, sphere_of

    from litsphere.render.gpu_bake import gpu_bake

    tri = np.array([[1.0, 0, 0], [0.6, 0.8, 0], [0, 0, 1.0]])
    sphere = sphere_of([(tri, np.array([[4.0, 4], [20, 6], [10, 20]]), None)], resolution=32)
    images = {"a": const_image(32, 32, (0.5, 0.3, 0.2))}
    matcap = uniform_matcap((0.2, 0.6, 0.9))
    bake_before = gpu_bake(sphere, images, ctx=gl_ctx).rgb
    frame_before = render_mesh(gl_ctx, "sphere", matcap)[0]
    other = moderngl.create_standalone_context(backend="egl")
    other.release()
    np.testing.assert_array_equal(gpu_bake(sphere, images, ctx=gl_ctx).rgb, bake_before)
    np.testing.assert_array_equal(render_mesh(gl_ctx, "sphere", matcap)[0], frame_before)
    assert bake_before.max() > 0.4 and frame_before.max() > 100
