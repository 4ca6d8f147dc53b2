"""Soft seams (issue 13): off by default, the seams' jump falls while detail away from them stays."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from litsphere.core.baking.bake import bake_sphere
from litsphere.core.baking.blur import disk_blur
from litsphere.core.baking.incremental import IncrementalBaker
from litsphere.core.baking.seams import KEY, figures, geometry, owner_map
from litsphere.core.files.images import load_image
from litsphere.core.geometry.synthetic import exact_capture, rings_sectors
from litsphere.core.projectfile.project import Project, Sphere
from litsphere.errors import InputError
from tests.test_core_project import GOOD


@pytest.fixture(scope="module")
def wood(test_data):
    planar, spherical = exact_capture(rings_sectors(3, 8), 62.0, (535.0, 235.0), "art", "half")
    sphere = Sphere(128, 0.0, "pull-push", planar, spherical, name="wood")
    return sphere, {"art": load_image(test_data / "art" / "coffee.png")}


def test_owner_map_known_answer():
    octant = np.eye(3)
    other = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    owner = owner_map([octant, other], 64)
    # texel (col 48, row 16): x > 0, y > 0 -> the first; (col 16, row 16): x < 0 -> the second
    assert owner[16, 48] == 0 and owner[16, 16] == 1 and owner[48, 48] == -1


def _owner_map_everywhere(triangles, r):
    """The owner map by its definition: every triangle tested at every texel of the disk."""
    from litsphere.core.geometry.capture import gnomonic_weights, normalize_normals
    from litsphere.core.geometry.spheremap import texel_normals
    from litsphere.tolerances import TOL

    n, inside = texel_normals(r)
    owner = np.full(inside.shape, -1, np.int32)
    for t, tri in enumerate(triangles):
        tri = normalize_normals(np.asarray(tri, dtype=np.float64))
        w = gnomonic_weights(n, tri)
        owner[inside & np.all(w >= -TOL.inside_slack, axis=-1) & (n @ tri.sum(axis=0) > 0)] = t
    return owner


def test_owner_map_tests_each_triangle_over_its_box_only(monkeypatch):
    """A project of many small triangles: each is tested over its projected bounds (plus a
    texel), so the texels tested are about the triangles' area, not n·R² (2000 triangles at
    512² took 46 s: a project file could stall a bake for hours), with the same owners as
    testing every texel, small, large, rim and random triangles alike."""
    from litsphere.core.baking import seams
    from litsphere.core.geometry.circle import disk_triangles

    rng = np.random.default_rng(5)
    small = []
    for _ in range(300):
        c = rng.normal(size=3)
        c[2] = abs(c[2]) + 0.3
        t = c + rng.normal(size=(3, 3)) * 0.02
        t[:, 2] = np.abs(t[:, 2])
        small.append(t * rng.uniform(0.5, 3.0))
    tested = []
    real = seams.gnomonic_weights
    monkeypatch.setattr(seams, "gnomonic_weights", lambda n, tri: tested.append(len(n)) or real(n, tri))
    owner = owner_map(small, 256)
    inside = int(np.count_nonzero(seams.texel_normals(256)[1]))
    assert len(tested) == 300 and sum(tested) < 300 * inside / 50, sum(tested) / inside
    monkeypatch.setattr(seams, "gnomonic_weights", real)
    assert np.array_equal(owner, _owner_map_everywhere(small, 256))
    for tris in (list(disk_triangles(8, 32)), [np.eye(3), [[0, 0, 1], [-1, 0, 0], [0, 1, 0]]],
                 [rng.normal(size=(3, 3)) * [1, 1, 0] + [0, 0, 1e-3] for _ in range(20)]):
        for r in (16, 33, 128):
            assert np.array_equal(owner_map(tris, r), _owner_map_everywhere(tris, r))


def test_off_by_default_and_at_zero_the_bake_is_unchanged(wood):
    sphere, images = wood
    plain = bake_sphere(sphere, images).rgb
    zero = copy.deepcopy(sphere)
    zero.extra[KEY] = 0.0
    assert np.array_equal(bake_sphere(zero, images).rgb, plain)


def test_soft_seams_lower_the_jump_and_keep_the_detail_unlike_the_global_blur(wood):
    sphere, images = wood
    plain = bake_sphere(sphere, images).rgb
    soft_sphere = copy.deepcopy(sphere)
    soft_sphere.extra[KEY] = 6.0
    soft = bake_sphere(soft_sphere, images).rgb
    geo = geometry([s.normals for s in sphere.spherical], 128, 6.0)
    before, after = figures(plain, plain, geo, 12.0), figures(soft, plain, geo, 12.0)
    assert after.jump < 0.4 * before.jump
    assert after.detail > 0.97  # away from the seams the sphere is untouched
    # the global blur that lowers the jump as much throws the detail away everywhere
    sigma = 0.5
    while figures(disk_blur(plain, sigma), plain, geo, 12.0).jump > after.jump:
        sigma *= 1.25
    assert figures(disk_blur(plain, sigma), plain, geo, 12.0).detail < 0.5


def test_incremental_bakes_follow_the_width_and_the_triangles(wood):
    sphere, images = wood
    s = copy.deepcopy(sphere)
    baker = IncrementalBaker(images)
    first = baker.bake(s).rgb
    s.extra[KEY] = 5.0
    second = baker.bake(s).rgb
    assert not np.array_equal(first, second)
    assert baker.bake(s).rgb is second  # nothing changed: the same result
    s.spherical[3].normals = s.spherical[3].normals * np.array([1.0, 1.0, 1.02])  # a drag
    dragged = baker.bake(s).rgb
    assert np.array_equal(dragged, bake_sphere(copy.deepcopy(s), images).rgb)


@pytest.mark.parametrize("bad", ["3", -1.0, 90.0, float("nan"), True])
def test_a_bad_width_is_an_input_error_naming_the_file(tmp_path, bad):
    data = copy.deepcopy(GOOD)
    data["spheres"]["skin"][KEY] = bad
    f = tmp_path / "p.litsphere.json"
    f.write_text(json.dumps(data))
    with pytest.raises(InputError, match="seam_width") as err:
        Project.load(f)
    assert err.value.path is not None


def test_the_key_round_trips_and_is_absent_when_unused(tmp_path):
    (tmp_path / "p.litsphere.json").write_text(json.dumps(GOOD))
    p = Project.load(tmp_path / "p.litsphere.json")
    assert KEY not in json.dumps(p.to_dict())
    p.spheres["skin"].extra[KEY] = 4.5
    q = Project.load(p.save(tmp_path / "q.litsphere.json"))
    assert q.spheres["skin"].extra[KEY] == 4.5


def test_without_the_key_the_bake_runs_no_seam_step(wood, monkeypatch):
    import litsphere.core.baking.bake as bake

    def boom(*a, **k):
        raise AssertionError("seam step ran")

    monkeypatch.setattr(bake, "soften_seams", boom)
    sphere, images = wood
    bake_sphere(sphere, images)  # no seam_width: the step is not even called
    on = copy.deepcopy(sphere)
    on.extra[KEY] = 2.0
    with pytest.raises(AssertionError, match="seam step"):
        bake_sphere(on, images)
