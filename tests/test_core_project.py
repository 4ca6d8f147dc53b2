"""Project files: validation messages, round trips, unknown keys, atomic save, bakes, swatches."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from core_helpers import set_at

from litsphere import Project
from litsphere.core.projectfile.project import dumps
from litsphere.core.projectfile.swatches import make_swatch
from litsphere.errors import InputError

GOOD = {
    "litsphere": 1,
    "images": {
        "art": "art.png",
        "sw": {"swatch": "gradient", "colors": [[1, 0, 0], [0, 0, 1]], "size": [32, 16]},
    },
    "spheres": {
        "skin": {
            "resolution": 32,
            "blur": 0.0,
            "fill": "pull-push",
            "planar": [
                {
                    "id": "t0",
                    "image": "art",
                    "points": [[2.0, 2.0], [14.0, 3.0], [8.0, 14.0]],
                    "midpoints": [0.5, 0.5, 0.5],
                }
            ],
            "spherical": [
                {"planar": "t0", "normals": [[0, 0, 1], [0.7071, 0, 0.7071], [0, 0.7071, 0.7071]]}
            ],
        },
        "other": {
            "resolution": 16,
            "planar": [{"id": "g", "image": "sw", "points": [[0, 0], [31, 0], [0, 15]]}],
            "spherical": [{"planar": "g", "normals": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}],
        },
    },
    "meshes": [{"path": "meshes/doll.obj", "parts": {"face": "skin", "*": "other"}}],
}


@pytest.fixture
def project_dir(tmp_path):
    from PIL import Image

    Image.fromarray(np.full((16, 16, 4), [200, 100, 50, 255], np.uint8), "RGBA").save(
        tmp_path / "art.png"
    )
    (tmp_path / "p.litsphere.json").write_text(json.dumps(GOOD))
    return tmp_path


def test_load_bake_and_api(project_dir):
    p = Project.load(project_dir / "p.litsphere.json")
    assert list(p.spheres) == ["skin", "other"]
    img = p.bake("skin")
    assert img.shape == (32, 32, 3) and img.dtype == np.float32
    from litsphere.core.files.colour import srgb_to_linear

    assert p.bake_result("skin").coverage[14, 17] == 1.0
    assert np.allclose(img[14, 17], srgb_to_linear(np.array([200, 100, 50]) / 255.0), atol=1e-5)
    assert p.source_images()["art"] is p.source_images()["art"]  # cached
    assert p.bake_result("other").coverage.sum() > 0
    with pytest.raises(InputError, match="no sphere named 'nope'"):
        p.bake("nope")


def test_roundtrip_is_exact_and_unknown_keys_are_kept(project_dir):
    data = copy.deepcopy(GOOD)
    data["future"] = {"x": 1}
    data["spheres"]["skin"]["tint"] = [1, 2]
    data["spheres"]["skin"]["planar"][0]["label"] = "cheek"
    data["spheres"]["skin"]["spherical"][0]["locked"] = True
    data["meshes"][0]["scale"] = 2
    p = Project.from_dict(data, project_dir)
    d1 = p.to_dict()
    assert d1["future"] == {"x": 1} and d1["spheres"]["skin"]["tint"] == [1, 2]
    assert d1["spheres"]["skin"]["planar"][0]["label"] == "cheek"
    assert d1["spheres"]["skin"]["spherical"][0]["locked"] is True and d1["meshes"][0]["scale"] == 2
    d2 = Project.from_dict(d1, project_dir).to_dict()
    assert d1 == d2
    assert json.loads(dumps(d1)) == d1
    d1["future"]["x"] = 5  # snapshots are independent of the project
    assert p.to_dict()["future"] == {"x": 1}


def test_save_is_atomic_and_rewrites_relative_paths(project_dir):
    p = Project.load(project_dir / "p.litsphere.json")
    p.spheres["skin"].blur = 1.5
    sub = project_dir / "sub"
    sub.mkdir()
    p.save(sub / "q.litsphere.json")
    assert sorted(x.name for x in sub.iterdir()) == ["q.litsphere.json"]
    q = Project.load(sub / "q.litsphere.json")
    assert q.to_dict()["images"]["art"] == "../art.png"
    assert q.spheres["skin"].blur == 1.5
    assert np.array_equal(q.bake("skin"), p.bake("skin"))
    p.save()  # to where it now lives
    assert Project.load(sub / "q.litsphere.json").to_dict() == q.to_dict()
    with pytest.raises(ValueError):
        Project().save()


def _mutate(path, value):
    return set_at(copy.deepcopy(GOOD), path, value, delete=value is KeyError)


S = ("spheres", "skin")
P0 = S + ("planar", 0)
T0 = S + ("spherical", 0)


@pytest.mark.parametrize(
    "path, value, words",
    [
        (("litsphere",), 2, "newer litsphere"),
        (("litsphere",), "1", "field 'litsphere'"),
        (("litsphere",), KeyError, "not a litsphere project"),
        (("images",), [], "field 'images'"),
        (("images", "sw"), {"swatch": "plaid"}, "image 'sw'"),
        (("images", "sw"), {"swatch": "flat", "colors": [[2, 0, 0]]}, "'colors'"),
        (S + ("resolution",), 8, "sphere 'skin', field 'resolution'"),
        (S + ("resolution",), 512.5, "field 'resolution'"),
        (S + ("blur",), -1, "field 'blur'"),
        (S + ("fill",), "smear", "field 'fill'"),
        (P0 + ("id",), 3, "planar triangle 0, field 'id'"),
        (P0 + ("image",), "nope", "planar triangle 0 ('t0'), field 'image'"),
        (P0 + ("points",), [[0, 0], [1, 1]], "field 'points'"),
        (P0 + ("points",), [[0, 0], [1, 1], [2, float("nan")]], "finite"),
        (P0 + ("midpoints",), [0.5, 1.5, 0.5], "field 'midpoints'"),
        (T0 + ("planar",), "zz", "spherical triangle 0, field 'planar'"),
        (T0 + ("normals",), [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "normal 0 is zero"),
        (T0 + ("normals",), [[0, 0, -1], [1, 0, 0], [0, 1, 0]], "faces away"),
        (T0 + ("normals",), [[0, 0, "a"], [1, 0, 0], [0, 1, 0]], "must be a number"),
        (T0 + ("normals",), [[0, 0, float("inf")], [1, 0, 0], [0, 1, 0]], "finite"),
        (("meshes", 0, "parts", "face"), "nope", "mesh 0 (meshes/doll.obj), part 'face'"),
        (("meshes",), {}, "field 'meshes'"),
    ],
)
def test_validation_messages_name_file_sphere_triangle_field(tmp_path, path, value, words):
    f = tmp_path / "bad.litsphere.json"
    f.write_text(json.dumps(_mutate(path, value)))
    with pytest.raises(InputError) as e:
        Project.load(f)
    msg = str(e.value)
    assert str(f) in msg and words in msg, msg
    assert "\n" not in msg


def test_duplicate_planar_id(tmp_path):
    d = copy.deepcopy(GOOD)
    d["spheres"]["skin"]["planar"].append(copy.deepcopy(d["spheres"]["skin"]["planar"][0]))
    with pytest.raises(InputError, match="planar triangle 1 .* earlier"):
        Project.from_dict(d, tmp_path, source=tmp_path / "x.json")


def test_bad_files(tmp_path):
    with pytest.raises(InputError, match="not found"):
        Project.load(tmp_path / "missing.json")
    (tmp_path / "b.json").write_text('{"litsphere": 1,')
    with pytest.raises(InputError, match="not valid JSON.*line 1"):
        Project.load(tmp_path / "b.json")
    (tmp_path / "c.json").write_text("[1, 2]")
    with pytest.raises(InputError, match="must be an object"):
        Project.load(tmp_path / "c.json")
    (tmp_path / "d.json").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(InputError, match="not UTF-8 text"):
        Project.load(tmp_path / "d.json")


def test_missing_image_file_named_at_bake(tmp_path):
    (tmp_path / "p.json").write_text(json.dumps(GOOD))  # no art.png next to it
    p = Project.load(tmp_path / "p.json")
    with pytest.raises(InputError, match="art.png.*image 'art' not found"):
        p.bake("skin")


def test_defaults_and_degenerate_triangles_load(tmp_path):
    d = {
        "litsphere": 1,
        "images": {"a": {"swatch": "flat", "colors": [[0.5, 0.5, 0.5]], "size": [4, 4]}},
        "spheres": {
            "s": {
                "planar": [{"id": "p", "image": "a", "points": [[0, 0], [4, 0], [0, 4]]}],
                "spherical": [{"planar": "p", "normals": [[1, 0, 0], [-1, 0, 0], [0, 1, 0]]}],
            }
        },
    }
    p = Project.from_dict(d, tmp_path)
    s = p.spheres["s"]
    assert (s.resolution, s.blur, s.fill) == (512, 0.0, "pull-push")
    assert np.array_equal(s.planar[0].midpoints, [0.5, 0.5, 0.5])
    with pytest.warns(Warning, match="spherical triangle 0 skipped"):
        res = p.bake_result("s")
    assert res.skipped == [0]


@pytest.mark.parametrize("kind", ["flat", "gradient", "radial", "noise"])
def test_swatches(kind):
    spec = {"swatch": kind, "colors": [[1, 0, 0], [0, 0, 1]], "size": [20, 10], "seed": 3}
    img = make_swatch(spec)
    assert img.size == (20, 10) and np.isfinite(img.rgb).all() and (img.alpha == 1).all()
    if kind == "gradient":
        assert img.rgb[0, 0, 0] > 0.9 and img.rgb[-1, 0, 2] > 0.9
    if kind == "flat":
        assert np.allclose(img.rgb, [1, 0, 0])
    assert np.array_equal(make_swatch(spec).rgb, img.rgb)  # deterministic


def test_bake_loads_only_the_images_its_sphere_uses(project_dir):
    d = copy.deepcopy(GOOD)
    d["images"]["unused"] = "missing.png"
    p = Project.from_dict(d, project_dir)
    assert p.bake("skin").shape == (32, 32, 3)
    assert set(p.source_images(["art"])) == {"art"}
    with pytest.raises(InputError, match="missing.png"):
        p.source_images()


def test_base_dir_follows_the_file_path_and_the_working_folder(tmp_path, monkeypatch):
    """base_dir is remembered (the editor asks several times a frame) but never stale: a new
    file path, a new given folder or (for a relative path) a new working folder resolve again."""
    (tmp_path / "a").mkdir()
    (tmp_path / "b" / "a").mkdir(parents=True)
    monkeypatch.chdir(tmp_path)
    p = Project(path="a/x.litsphere.json")
    assert p.base_dir == (tmp_path / "a").resolve()
    assert p.base_dir is p.base_dir  # remembered
    monkeypatch.chdir(tmp_path / "b")
    assert p.base_dir == (tmp_path / "b" / "a").resolve()
    p.path = tmp_path / "x.litsphere.json"
    assert p.base_dir == tmp_path.resolve()
    q = Project(base_dir=tmp_path / "b")
    assert q.base_dir == (tmp_path / "b").resolve()
    assert q.resolve("img.png") == (tmp_path / "b").resolve() / "img.png"
