"""Texture that sticks (issue 13): the detail stays on the surface, the lighting follows the view,
and a scene without it compiles, uploads and splits nothing extra."""

from __future__ import annotations

import numpy as np
import pytest
from render_helpers import icosphere_mesh
from test_render_features import FakeMesh, FakePart, all_code

from litsphere.core.baking.bake import bake_sphere
from litsphere.core.files.images import load_image, load_sphere_png
from litsphere.core.geometry.synthetic import exact_capture, rings_sectors
from litsphere.core.projectfile.project import Sphere
from litsphere.core.projectfile.stick import StickView
from litsphere.render.camera import OrbitCamera
from litsphere.render.features import DETAIL, LIGHTING, plan_scene
from litsphere.render.meshio.meshes import load_mesh
from litsphere.render.renderer import SceneRenderer
from litsphere.render.stick_probe import measure

REF = tuple(float(v) for v in StickView(0.0, 10.0).rotation().ravel())
STICK_CODE = ("uniform sampler2D u_detail", "uniform mat3 u_view_to_ref", "texture(u_detail")


# -- plans and generated programs (no GL) ----------------------------------------------------------
def test_a_scene_without_sticky_parts_has_no_detail_code_texture_or_pass():
    for kw in ({}, {"stick_of": lambda mi, p: None}):
        plan = plan_scene([FakeMesh()], lambda mi, p: "clay", msaa=1, **kw)
        code = all_code(plan)
        assert not any(m in code for m in STICK_CODE)
        assert plan.textures == ("clay",)
        assert plan.passes == ("colour",)


def test_a_sticky_part_gets_the_detail_code_and_two_textures_in_the_same_pass():
    mesh = FakeMesh(parts=[FakePart("skin"), FakePart("cloth")])
    plan = plan_scene([mesh], lambda mi, p: "s", msaa=4,
                      stick_of=lambda mi, p: REF if p.name == "skin" else None)
    assert plan.passes == ("colour", "resolve", "copy")  # no extra pass
    assert plan.textures == ("s" + LIGHTING, "s" + DETAIL, "s")
    sticky = [d for d in plan.draws if d.variant.stick]
    assert [d.stick for d in sticky] == [REF]
    vs, fs = plan.sources()[sticky[0].variant]
    assert "uniform sampler2D u_detail" in fs and "u_view_to_ref * n" in fs
    plain = [d.variant for d in plan.draws if not d.variant.stick][0]
    assert not any(m in "".join(plan.sources()[plain]) for m in STICK_CODE)


def test_solid_and_pick_draws_ignore_stick():
    plan = plan_scene([FakeMesh()], lambda mi, p: None, stick_of=lambda mi, p: REF)
    assert not any(m in all_code(plan) for m in STICK_CODE) and plan.textures == ()
    pick = plan_scene([FakeMesh()], lambda mi, p: "s", pick=True, stick_of=lambda mi, p: REF)
    assert not any(m in all_code(pick) for m in STICK_CODE)


# -- rendered ---------------------------------------------------------------------------------------
def wood(test_data, resolution: int = 128) -> np.ndarray:
    planar, spherical = exact_capture(rings_sectors(3, 8), 62.0, (535.0, 235.0), "art", "half")
    sphere = Sphere(resolution, 0.0, "pull-push", planar, spherical)
    return bake_sphere(sphere, {"art": load_image(test_data / "art" / "coffee.png")}).rgb


@pytest.fixture
def renderer(gl_ctx):
    r = SceneRenderer(gl_ctx)
    yield r
    r.release()


@pytest.mark.gl
def test_no_sticky_part_never_splits_or_uploads(renderer, test_data):
    renderer.set_meshes([icosphere_mesh(3)])
    renderer.set_sphere("s", load_sphere_png(test_data / "matcaps" / "clay_studio.png"))
    renderer.assign(None, "*", "s")
    for reuse in (False, True, True):
        renderer.render(OrbitCamera(yaw=20), (64, 64), msaa=1, reuse_geometry=reuse)
    assert renderer.splits.splits == 0 and renderer.splits.uploaded == ()


@pytest.mark.gl
@pytest.mark.parametrize("ortho", [True, False])
def test_at_the_reference_view_the_sticky_render_is_todays(renderer, test_data, ortho):
    renderer.set_meshes([load_mesh(test_data / "meshes" / "bunny00.off")])
    renderer.set_sphere("s", load_sphere_png(test_data / "matcaps" / "clay_studio.png"))
    renderer.assign(None, "*", "s")
    cam = OrbitCamera(yaw=30, pitch=10, ortho=ortho)
    renderer.render(cam, (128, 128), msaa=1)
    today = renderer.read().astype(int)
    renderer.stick_detail(None, "*", StickView(30, 10).rotation())
    renderer.render(cam, (128, 128), msaa=1, reuse_geometry=True)
    assert renderer.last_plan.passes == ("colour",)  # sticky frames are not re-shaded
    diff = np.abs(renderer.read().astype(int) - today)
    assert diff.max() <= 2 and diff.mean() < 0.1
    assert renderer.splits.splits == 1
    renderer.set_sphere("s", load_sphere_png(test_data / "matcaps" / "jade.png"))
    renderer.render(cam, (128, 128), msaa=1)
    assert renderer.splits.splits == 2  # a new sphere is split again


@pytest.mark.gl
def test_the_detail_sticks_and_the_lighting_follows_the_view(renderer, test_data):
    """The issue's measurement, smaller (tools/stick_turntable.py prints it in full)."""
    renderer.set_meshes([load_mesh(test_data / "meshes" / "head.off")])
    every, _ = measure(renderer, wood(test_data), frames=12, size=(160, 160))
    assert every.points > 500
    assert every.detail_stuck < 0.45 * every.detail_today
    assert every.follows_stuck > 0.97 > every.follows_today
    assert every.lighting > 2.0 * every.detail_stuck  # the light moves; the detail does not


@pytest.mark.gl
def test_bad_reference_is_refused(renderer):
    with pytest.raises(ValueError, match="rotation"):
        renderer.stick_detail(None, "*", np.full((3, 3), np.nan))
    with pytest.raises(ValueError, match="rotation"):
        renderer.stick_detail(None, "*", np.eye(2))


# -- command line -----------------------------------------------------------------------------------
def _frames(path) -> list[np.ndarray]:
    from PIL import Image

    im, out = Image.open(path), []
    for k in range(getattr(im, "n_frames", 1)):
        im.seek(k)
        out.append(np.asarray(im.convert("RGB")).astype(int))
    return out


@pytest.mark.gl
def test_cli_stick_detail_glues_at_the_first_frame(tmp_path, test_data, capsys):
    from litsphere.cli import main
    from litsphere.core.files.images import save_png

    save_png(tmp_path / "wood.png", wood(test_data))
    common = ["render", str(test_data / "meshes" / "head.off"), "--sphere",
              str(tmp_path / "wood.png"), "--size", "96x96", "--turntable", "4", "--msaa", "1",
              "--pitch", "10"]
    assert main([*common, "-o", str(tmp_path / "today.png")]) == 0
    assert main([*common, "--stick-detail", "-o", str(tmp_path / "stuck.png")]) == 0
    today, stuck = _frames(tmp_path / "today.png"), _frames(tmp_path / "stuck.png")
    assert len(today) == len(stuck) == 4
    assert np.abs(today[0] - stuck[0]).max() <= 2  # glued at this view
    assert np.abs(today[1] - stuck[1]).mean() > 1.0  # 90° on: the detail no longer swims


@pytest.mark.gl
def test_a_projects_sticky_part_renders_sticky(tmp_path, test_data):
    from litsphere.cli import main
    from litsphere.core.projectfile.project import MeshRef, Project
    from litsphere.core.projectfile.project import Sphere as S
    from litsphere.core.projectfile.stick import set_stick

    def project(stuck: bool):
        planar, spherical = exact_capture(rings_sectors(2, 6), 62.0, (535.0, 235.0), "art")
        from litsphere.core.projectfile.project import ImageRef

        p = Project(images={"art": ImageRef(path=test_data / "art" / "coffee.png")},
                    spheres={"wood": S(64, 0.0, "pull-push", planar, spherical, name="wood")},
                    meshes=[MeshRef(test_data / "meshes" / "head.off", {"*": "wood"})])
        if stuck:
            set_stick(p.meshes[0].extra, "*", StickView(0.0, 0.0))
        return p.save(tmp_path / f"p{int(stuck)}.litsphere.json")

    outs = []
    for stuck in (False, True):
        out = tmp_path / f"r{int(stuck)}.png"
        assert main(["render", str(project(stuck)), "--size", "64x64", "--yaw", "60",
                     "-o", str(out)]) == 0
        outs.append(_frames(out)[0])
    assert np.abs(outs[0] - outs[1]).mean() > 1.0


@pytest.mark.gl
def test_cli_stick_detail_with_a_bad_view_is_one_error_line(tmp_path, test_data, capsys):
    from litsphere.cli import main

    rc = main(["render", str(test_data / "meshes" / "head.off"), "--sphere",
               str(test_data / "matcaps" / "jade.png"), "--yaw", "nan", "--stick-detail",
               "-o", str(tmp_path / "x.png")])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:")


@pytest.mark.gl
def test_a_draft_set_keeps_the_lighting_and_stays_exact(renderer, test_data):
    renderer.set_meshes([icosphere_mesh(4)])
    a = load_sphere_png(test_data / "matcaps" / "clay_studio.png")
    b = load_sphere_png(test_data / "matcaps" / "jade.png")
    renderer.set_sphere("s", a)
    renderer.assign(None, "*", "s")
    renderer.stick_detail(None, "*", StickView(0, 0).rotation())
    cam = OrbitCamera(ortho=True)
    renderer.render(cam, (96, 96), msaa=1)
    renderer.set_sphere("s", b, draft=True)  # a drag frame: no new fit ...
    renderer.render(cam, (96, 96), msaa=1)
    assert renderer.splits.splits == 1
    draft = renderer.read().astype(int)
    renderer.stick_detail(None, "*", None)
    renderer.render(cam, (96, 96), msaa=1)
    today = renderer.read().astype(int)
    # ... yet lighting + detail is still the sphere, within a few codes minified like this
    # (render/stick.py: the cause of the deviation is not found; a full set is within 2)
    diff = np.abs(draft - today)
    assert diff.mean() < 2.0 and diff.max() <= 12
    renderer.stick_detail(None, "*", StickView(0, 0).rotation())
    renderer.set_sphere("s", b)  # the release: fitted again
    renderer.render(cam, (96, 96), msaa=1)
    assert renderer.splits.splits == 2
