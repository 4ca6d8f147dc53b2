"""Programs are assembled from what the scene uses: an unused feature adds no code, pass, texture."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from litsphere.render.features import Variant, plan_scene, program_sources
from litsphere.render.shaders import build_program

# Code that belongs to exactly one feature, as it appears in the generated sources.
MARKERS = {
    "perspective": "normalize(-v_position)",
    "flat": "dFdx(v_position)",
    "solid": "uniform vec3 u_colour",
    "pick": "out float f_id",
    "texture": "uniform sampler2D u_sphere",
    "normals": "in vec3 in_normal",
    "encode": "vec3 encode_srgb(",
}


@dataclass
class FakePart:
    name: str
    material: str | None = None


@dataclass
class FakeMesh:
    parts: list = field(default_factory=lambda: [FakePart("body")])
    flat: bool = False


def all_code(plan) -> str:
    return "\n".join(vs + fs for vs, fs in plan.sources().values())


def present(code: str) -> set[str]:
    return {k for k, m in MARKERS.items() if m in code}


def test_plain_scene_has_only_the_plain_lookup():
    plan = plan_scene([FakeMesh()], lambda mi, p: "clay", lookup="plain", msaa=1)
    assert plan.passes == ("colour",)
    assert plan.textures == ("clay",)
    assert len(plan.variants) == 1
    assert present(all_code(plan)) == {"texture", "normals", "encode"}
    vs, fs = program_sources(plan.variants[0])
    assert "v_position" not in vs + fs  # not even the varying the perspective lookup needs


def test_scene_using_everything():
    meshes = [FakeMesh([FakePart("skin"), FakePart("eyes")]), FakeMesh([FakePart("x")], flat=True)]
    spheres = {"skin": "s1", "x": "s2"}  # "eyes" has none: solid
    plan = plan_scene(meshes, lambda mi, p: spheres.get(p.name), lookup="perspective", msaa=4)
    assert plan.passes == ("colour", "resolve", "copy")
    assert plan.textures == ("s1", "s2")
    # multisampled: the sRGB target encodes, so no variant carries the shader's encode
    assert set(plan.variants) == {Variant(perspective=True, encode=False),
                                  Variant(solid=True, encode=False),
                                  Variant(perspective=True, flat=True, encode=False)}
    assert present(all_code(plan)) == {"perspective", "flat", "solid", "texture", "normals"}


def test_flat_mesh_reads_no_normal_buffer():
    (variant,) = plan_scene([FakeMesh(flat=True)], lambda mi, p: "s").variants
    assert not variant.needs_normals
    assert present("".join(program_sources(variant))) == {"flat", "texture", "encode"}


def test_perspective_lookup_is_dropped_under_ortho():
    plan = plan_scene([FakeMesh()], lambda mi, p: "s", lookup="perspective", ortho=True)
    assert present(all_code(plan)) == {"texture", "normals", "encode"}


def test_solid_only_scene_has_no_texture():
    plan = plan_scene([FakeMesh()], lambda mi, p: None, msaa=1)
    assert plan.textures == ()
    assert present(all_code(plan)) == {"solid", "encode"}


def test_pick_plan_is_its_own_pass():
    plan = plan_scene([FakeMesh(), FakeMesh(flat=True)], lambda mi, p: "s", lookup="perspective",
                      msaa=8, pick=True)
    assert plan.passes == ("pick",) and plan.msaa == 1 and plan.textures == ()
    assert present(all_code(plan)) == {"pick"}


def test_bad_plan_arguments():
    with pytest.raises(ValueError, match="lookup"):
        plan_scene([FakeMesh()], lambda mi, p: "s", lookup="sphere")
    with pytest.raises(ValueError, match="msaa"):
        plan_scene([FakeMesh()], lambda mi, p: "s", msaa=0)


VARIANTS = [Variant(), Variant(perspective=True), Variant(flat=True),
            Variant(perspective=True, flat=True), Variant(solid=True), Variant(pick=True),
            Variant(encode=False), Variant(solid=True, encode=False)]


@pytest.mark.gl
@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: ",".join(v.defines()) or "plain")
def test_every_variant_compiles(gl_ctx, variant):
    program = build_program(gl_ctx, "matcap.glsl", variant.defines())
    names = set(program)
    assert ("u_sphere" in names) == variant.needs_texture
    assert ("in_normal" in names) == variant.needs_normals


@pytest.mark.gl
def test_unused_sphere_is_never_bound(gl_ctx):
    """A sphere that no part uses is uploaded by set_sphere but not part of the frame's plan."""
    from litsphere.render.camera import OrbitCamera
    from litsphere.render.meshio.meshes import build_mesh
    from litsphere.render.renderer import SceneRenderer

    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    r = SceneRenderer(gl_ctx)
    try:
        r.set_meshes([build_mesh([("tri", v, np.array([[0, 1, 2]]), None)])])
        r.set_sphere("used", np.full((8, 8, 3), 0.5, np.float32))
        r.set_sphere("unused", np.full((8, 8, 3), 0.1, np.float32))
        r.assign(0, "tri", "used")
        r.render(OrbitCamera(), (16, 16), msaa=1)
        assert r.last_plan.textures == ("used",)
        assert r.last_plan.passes == ("colour",)
    finally:
        r.release()


def test_only_closed_parts_are_culled():
    mesh = FakeMesh([FakePart("open"), FakePart("shut")])
    mesh.parts[1].closed = True
    plan = plan_scene([mesh], lambda mi, p: "s")
    assert [d.cull for d in plan.draws] == [False, True]
