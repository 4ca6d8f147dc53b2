"""Tints (issue 23): a tinted part is shaded diffuse x colour + specular in linear light, and a
scene with no tint compiles no tint code, binds no second texture and splits nothing."""

from __future__ import annotations

import numpy as np
import pytest
from render_helpers import icosphere_mesh, silhouette_pixels, sphere_view_normals
from test_render_features import FakeMesh, FakePart, all_code

from litsphere.core.files.colour import linear_to_srgb, srgb_to_linear
from litsphere.core.shading.specular import DiffuseSpecular
from litsphere.render.camera import OrbitCamera
from litsphere.render.features import DIFFUSE, SPECULAR, Variant, plan_scene
from litsphere.render.renderer import SceneRenderer
from litsphere.render.shaders import build_program
from litsphere.render.tint import check_colour

TINT_CODE = ("uniform sampler2D u_specular", "uniform vec3 u_tint", "rgb * u_tint")
RED = (0.8, 0.1, 0.05)


# -- plans and generated programs (no GL) ----------------------------------------------------------
def test_a_scene_without_tint_has_no_tint_code_or_second_texture():
    for kw in ({}, {"tint_of": lambda mi, p: None}):
        plan = plan_scene([FakeMesh()], lambda mi, p: "clay", msaa=1, **kw)
        assert not any(m in all_code(plan) for m in TINT_CODE)
        assert plan.textures == ("clay",) and plan.passes == ("colour",)


def test_a_tinted_part_gets_the_tint_code_and_the_two_passes_in_the_same_pass():
    mesh = FakeMesh(parts=[FakePart("skin"), FakePart("cloth")])
    plan = plan_scene([mesh], lambda mi, p: "s", msaa=4,
                      tint_of=lambda mi, p: RED if p.name == "skin" else None,
                      stick_of=lambda mi, p: tuple(np.eye(3).ravel()))
    assert plan.passes == ("colour", "resolve", "copy")
    assert plan.textures[:2] == ("s" + DIFFUSE, "s" + SPECULAR)
    tinted = [d for d in plan.draws if d.variant.tint]
    assert [d.tint for d in tinted] == [RED]
    assert not tinted[0].variant.stick  # a tinted part's detail does not stick
    vs, fs = plan.sources()[tinted[0].variant]
    assert "texture(u_sphere, uv).rgb * u_tint + texture(u_specular, uv).rgb" in fs
    assert "uniform sampler2D u_detail" not in fs
    other = [d.variant for d in plan.draws if not d.variant.tint][0]
    assert not any(m in "".join(plan.sources()[other]) for m in TINT_CODE)


def test_solid_and_pick_draws_ignore_tint():
    plan = plan_scene([FakeMesh()], lambda mi, p: None, tint_of=lambda mi, p: RED)
    assert not any(m in all_code(plan) for m in TINT_CODE) and plan.textures == ()
    pick = plan_scene([FakeMesh()], lambda mi, p: "s", pick=True, tint_of=lambda mi, p: RED)
    assert not any(m in all_code(pick) for m in TINT_CODE)


@pytest.mark.parametrize("bad", [(1, 2), (0.1, float("nan"), 0), (-0.1, 0, 0), "red"])
def test_a_bad_colour_is_refused(bad):
    with pytest.raises(ValueError, match="colour"):
        check_colour(bad)


@pytest.mark.gl
def test_the_tint_variant_compiles(gl_ctx):
    program = build_program(gl_ctx, "matcap.glsl", Variant(tint=True).defines())
    assert {"u_sphere", "u_specular", "u_tint"} <= set(program)


# -- rendered ---------------------------------------------------------------------------------------
def passes(r: int = 128) -> DiffuseSpecular:
    """A diffuse that varies over the disk and a grey highlight: (R, R, 3) each."""
    c = (np.arange(r) + 0.5) / r * 2 - 1
    x, y = np.meshgrid(c, -c)
    diffuse = np.stack([0.2 + 0.5 * (x + 1) / 2, 0.3 + 0.4 * (y + 1) / 2, 0.5 + 0 * x], -1)
    spec = 0.4 * np.exp(-((x + 0.3) ** 2 + (y - 0.3) ** 2) / 0.02)
    return DiffuseSpecular(diffuse.astype(np.float32),
                           np.repeat(spec[..., None], 3, -1).astype(np.float32))


@pytest.fixture
def renderer(gl_ctx):
    r = SceneRenderer(gl_ctx)
    yield r
    r.release()


def ortho_sphere(renderer, size=128):
    cam = OrbitCamera(ortho=True).fit((0, 0, 0), 1.0)
    renderer.render(cam, (size, size), msaa=1)
    normals, hit = sphere_view_normals(cam, (size, size))
    return renderer.read().astype(np.float64), normals, hit & ~silhouette_pixels(hit)


def lookup(img: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Nearest texel of img (R, R, 3) at each normal's disk point."""
    r = img.shape[0]
    col = np.clip(((0.5 + 0.5 * normals[..., 0]) * r).astype(int), 0, r - 1)
    row = np.clip(((0.5 - 0.5 * normals[..., 1]) * r).astype(int), 0, r - 1)
    return img[row, col]


@pytest.mark.gl
def test_an_ortho_sphere_shows_diffuse_times_colour_plus_specular(renderer):
    p = passes()
    renderer.set_meshes([icosphere_mesh(5)])
    renderer.set_sphere("s", p.combined())
    renderer.set_passes("s", p.diffuse, p.specular)
    renderer.assign(None, "*", "s")
    colour = srgb_to_linear(np.array([200, 120, 40]) / 255.0)
    renderer.tint(None, "*", colour)
    got, normals, inner = ortho_sphere(renderer)
    want = np.round(255 * linear_to_srgb(np.clip(lookup(p.tinted(colour), normals), 0, 1)))
    d = np.abs(got[..., :3] - want)[inner]
    assert np.median(d) <= 1.0 and np.percentile(d, 99) <= 6.0
    assert renderer.passes.splits == 0  # the given passes, not a split
    # white tint: the lit sphere itself
    renderer.tint(None, "*", (1.0, 1.0, 1.0))
    white, _, _ = ortho_sphere(renderer)
    renderer.tint(None, "*", None)
    plain, _, _ = ortho_sphere(renderer)
    assert np.abs(white - plain)[inner].max() <= 2.0
    assert renderer.last_plan.textures == ("s",)


@pytest.mark.gl
def test_no_tinted_part_never_splits_or_uploads_and_a_tinted_one_splits_once(renderer):
    p = passes()
    renderer.set_meshes([icosphere_mesh(3)])
    renderer.set_sphere("s", p.combined())
    renderer.assign(None, "*", "s")
    for reuse in (False, True, True):
        renderer.render(OrbitCamera(yaw=20), (64, 64), msaa=1, reuse_geometry=reuse)
    assert renderer.passes.splits == 0 and renderer.passes.uploaded == ()
    renderer.tint(None, "*", RED)
    for reuse in (False, True):
        renderer.render(OrbitCamera(yaw=20), (64, 64), msaa=1, reuse_geometry=reuse)
    assert renderer.passes.splits == 1 and renderer.passes.uploaded == ("s",)
    assert renderer.last_plan.textures == ("s" + DIFFUSE, "s" + SPECULAR)


# -- the light turned on the GPU (the Preview's light control) -------------------------------------
LIGHT_CODE = ("uniform mat3 u_turn", "uniform vec3 u_sh[25]", "vec3 sh_fit(")


def test_a_scene_without_a_turned_light_has_no_light_code():
    plan = plan_scene([FakeMesh()], lambda mi, p: "clay", msaa=1)
    assert not any(m in all_code(plan) for m in LIGHT_CODE)
    lit = plan_scene([FakeMesh()], lambda mi, p: "clay", msaa=1, light=True)
    assert all(m in all_code(lit) for m in LIGHT_CODE)
    assert lit.textures == ("clay" + DIFFUSE, "clay" + SPECULAR) and lit.passes == ("colour",)
    assert not any(m in all_code(plan_scene([FakeMesh()], lambda mi, p: None, light=True))
                   for m in LIGHT_CODE)  # a solid part: nothing to turn


@pytest.mark.gl
@pytest.mark.parametrize("yaw, pitch", [(30.0, 10.0), (-50.0, 0.0)])
def test_the_gpu_turns_the_light_as_the_cpu_does(renderer, yaw, pitch):
    from litsphere.bench.split import CASES, capture_case
    from litsphere.core.shading.light import turn_light
    from litsphere.core.shading.specular import split_specular

    rgb = capture_case(CASES[0], 128, 256)
    renderer.set_meshes([icosphere_mesh(5)])
    renderer.set_sphere("s", rgb)
    renderer.assign(None, "*", "s")
    renderer.set_light((yaw, pitch))
    gpu, _, inner = ortho_sphere(renderer)
    assert renderer.last_plan.variants[0].light
    renderer.set_light(None)
    renderer.set_sphere("s", np.clip(turn_light(split_specular(rgb), yaw, pitch).combined(), 0, 1))
    cpu, _, _ = ortho_sphere(renderer)
    assert renderer.last_plan.textures == ("s",)
    d = np.abs(gpu - cpu)[..., :3][inner]
    assert np.median(d) <= 1.0 and np.percentile(d, 99) <= 8.0, (np.median(d), np.percentile(d, 99))
    with pytest.raises(ValueError, match="yaw"):
        renderer.set_light((float("nan"), 0.0))


@pytest.mark.gl
def test_in_the_background_a_split_never_stalls_a_frame_and_the_last_passes_show_meanwhile(
        renderer, monkeypatch):
    """The editor's renderer (``passes.background``): the first tinted frame draws at once from
    the sphere itself (no specular), the split arrives later through poll(); a new sphere keeps
    the last passes on screen until its own split is done; an outdated split is dropped."""
    import threading

    from litsphere.render import tint as tint_module

    gate = threading.Event()
    real = tint_module.split_specular

    def held(rgb):  # a split that takes as long as the test says
        assert gate.wait(30)
        return real(rgb)

    monkeypatch.setattr(tint_module, "split_specular", held)
    renderer.passes.background = True
    p = passes()
    renderer.set_meshes([icosphere_mesh(5)])
    renderer.set_sphere("s", p.combined())
    renderer.assign(None, "*", "s")
    renderer.tint(None, "*", (1.0, 1.0, 1.0))
    first, normals, inner = ortho_sphere(renderer)  # returns with the split still held
    assert renderer.passes.pending() and renderer.passes.uploaded == ()
    renderer.tint(None, "*", None)
    plain, _, _ = ortho_sphere(renderer)
    assert np.abs(first - plain)[inner].max() <= 2.0  # white over the sphere itself: the same
    renderer.tint(None, "*", (1.0, 1.0, 1.0))
    gate.set()
    for _ in range(300):
        renderer.passes.poll()
        if not renderer.passes.pending():
            break
        threading.Event().wait(0.02)
    assert renderer.passes.uploaded == ("s",) and renderer.passes.generation == 1
    gate.clear()
    renderer.set_sphere("s", 0.5 * p.combined())  # re-baked: the old passes stay meanwhile
    ortho_sphere(renderer)
    assert renderer.passes.uploaded == ("s",) and renderer.passes.pending()
    renderer.set_sphere("s", 0.25 * p.combined())  # and again before that split was done
    ortho_sphere(renderer)
    gate.set()
    for _ in range(300):
        renderer.passes.poll()
        if not renderer.passes.pending():
            break
        threading.Event().wait(0.02)
    assert renderer.passes.generation == 2  # the outdated split was dropped, the last one shown
    quarter, _, _ = ortho_sphere(renderer)
    renderer.tint(None, "*", None)
    want, _, _ = ortho_sphere(renderer)
    assert np.abs(quarter - want)[inner].mean() <= 1.5
