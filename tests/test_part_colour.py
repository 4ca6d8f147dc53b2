"""The optional part key `colour` of mesh entries (core/projectfile/part_colour.py): read and checked at
load, kept through save, used by `litsphere render`."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from litsphere.core.projectfile.part_colour import linear, read_colours, set_colour
from litsphere.core.projectfile.project import Project
from litsphere.errors import InputError


def project_file(tmp_path, colour=None):
    Image.fromarray(np.full((40, 40, 3), 128, np.uint8)).save(tmp_path / "art.png")
    (tmp_path / "two.obj").write_text(
        "v -2 -0.5 0\nv -1 -0.5 0\nv -1 0.5 0\nv -2 0.5 0\nv 1 -0.5 0\nv 2 -0.5 0\nv 2 0.5 0\n"
        "v 1 0.5 0\ng left\nf 1 2 3 4\ng right\nf 5 6 7 8\n")
    mesh = {"path": "two.obj", "parts": {"*": "grey"}}
    if colour is not None:
        mesh["colour"] = colour
    data = {"litsphere": 1, "images": {"art": "art.png"},
            "spheres": {"grey": {"resolution": 32, "blur": 0.0, "fill": "pull-push",
                                 "planar": [{"id": "t", "image": "art",
                                             "points": [[2, 2], [38, 2], [20, 38]],
                                             "midpoints": [0.5, 0.5, 0.5]}],
                                 "spherical": [{"planar": "t", "normals": [[0, 0, 1], [1, 0, 0.2],
                                                                           [0, 1, 0.2]]}]}},
            "meshes": [mesh]}
    path = tmp_path / "p.litsphere.json"
    path.write_text(json.dumps(data))
    return path


def test_read_set_and_round_trip(tmp_path):
    path = project_file(tmp_path, {"left": [200, 40, 30], "*": "#8090a0"})
    project = Project.load(path)
    extra = project.meshes[0].extra
    assert read_colours(extra) == {"left": (200, 40, 30), "*": (0x80, 0x90, 0xA0)}
    set_colour(extra, "right", (1, 2, 3))
    set_colour(extra, "*", None)
    project.save(path)
    again = Project.load(path)
    assert read_colours(again.meshes[0].extra) == {"left": (200, 40, 30), "right": (1, 2, 3)}
    set_colour(again.meshes[0].extra, "left", None)
    set_colour(again.meshes[0].extra, "right", None)
    assert "colour" not in again.meshes[0].extra  # no part coloured: no key
    assert np.allclose(linear((255, 0, 128)), (1.0, 0.0, 0.2158605), atol=1e-6)
    with pytest.raises(ValueError, match="colour"):
        set_colour({}, "x", (0, 0, 256))


@pytest.mark.parametrize("bad", [[1, 2], [1, 2, 300], [1.5, 2, 3], [True, 0, 0], "#12345",
                                 "red", None, 7])
def test_a_bad_colour_is_refused_at_load_naming_the_part(tmp_path, bad):
    path = project_file(tmp_path, {"left": bad} if bad is not None else [1, 2, 3])
    with pytest.raises(InputError) as info:
        Project.load(path)
    msg = str(info.value)
    assert "p.litsphere.json" in msg and "colour" in msg
    if bad is not None:
        assert "'left'" in msg


@pytest.mark.gl
def test_render_tints_the_projects_coloured_parts(tmp_path):
    from litsphere.cli import main

    path = project_file(tmp_path, {"left": [255, 0, 0]})
    out = tmp_path / "o.png"
    assert main(["render", str(path), "-o", str(out), "--size", "80x40", "--ortho",
                 "--msaa", "1"]) == 0
    img = np.asarray(Image.open(out).convert("RGB")).astype(int)
    left, right = img[20, 26], img[20, 54]
    assert left[1] < 0.5 * right[1] and left[2] < 0.5 * right[2]  # green and blue multiplied by 0
    assert abs(int(left[0]) - int(right[0])) <= 40  # red kept (the specular adds a little)
    # --colour replaces the project's colours
    assert main(["render", str(path), "-o", str(out), "--size", "80x40", "--ortho",
                 "--msaa", "1", "--colour", "255,255,255"]) == 0
    img = np.asarray(Image.open(out).convert("RGB")).astype(int)
    assert np.abs(img[20, 26] - img[20, 54]).max() <= 2


def test_the_schema_owns_the_key_and_the_bake_does_not_read_it(tmp_path):
    from litsphere.core.projectfile import bake_key, schema

    f = schema.field("mesh", "colour")
    assert f.optional_key and not f.bake and f.default == {}
    assert all(g.key != "colour" for fields in bake_key.BAKE_FIELDS.values() for g in fields)
    # a tint changes no bake: the sphere's key is the same with and without colours
    p = Project.load(project_file(tmp_path, {"left": [1, 2, 3]}))
    key = bake_key.sphere_key(p.spheres["grey"])
    set_colour(p.meshes[0].extra, "left", (9, 9, 9))
    assert bake_key.sphere_key(p.spheres["grey"]) == key
