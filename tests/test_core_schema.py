"""The project file's one schema (issue 19, item 1; issue 22, classes 4 and 10): save refuses what
load would refuse, naming the sphere and the field, and leaves the file as it was; load(save(p))
== p for valid projects (a property test); every bound is the schema's."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from litsphere.core.baking.bake import BakeSettings
from litsphere.core.projectfile import limits, schema
from litsphere.core.projectfile.model import (
    ImageRef,
    MeshRef,
    PlanarTriangle,
    Sphere,
    SphericalTriangle,
)
from litsphere.core.projectfile.project import Project
from litsphere.errors import InputError

HUGE = 10**398  # 399 digits: the JSON reader takes it, float() overflows


def good() -> dict:
    return {
        "litsphere": 1,
        "images": {"art": {"swatch": "flat", "colors": [[0.8, 0.4, 0.2]]}},
        "spheres": {"skin": {
            "resolution": 32, "blur": 1.0, "fill": "pull-push", "seam_width": 5.0,
            "planar": [{"id": "t0", "image": "art", "points": [[1, 1], [60, 1], [30, 60]]},
                       {"id": "t1", "image": "art", "points": [[2, 2], [50, 2], [20, 40]]}],
            "spherical": [{"planar": "t0", "normals": [[0, 0, 1], [1, 0, 1], [0, 1, 1]]}],
        }},
        "meshes": [{"path": "doll.obj", "parts": {"*": "skin"},
                    "stick_detail": {"*": {"yaw": 10.0, "pitch": 5.0}}}],
    }


def loaded(tmp_path, data=None) -> tuple[Project, bytes]:
    path = tmp_path / "case.litsphere.json"
    path.write_text(json.dumps(data or good()))
    return Project.load(path), path.read_bytes()


def _set_stick_yaw(p, v):
    p.meshes[0].extra["stick_detail"]["*"]["yaw"] = v


def _cycle(p):
    loop: list = []
    loop.append(loop)
    p.spheres["skin"].extra["notes"] = {"loop": loop}


def _replace_sphere(p):
    p.spheres["skin"] = "skin"


# (what, mutation, words the refusal must hold)
BAD = [
    ("fill bogus", lambda p: setattr(p.spheres["skin"], "fill", "bogus"), "sphere 'skin', field 'fill'"),
    ("resolution 1e9", lambda p: setattr(p.spheres["skin"], "resolution", 10**9),
     "sphere 'skin', field 'resolution'"),
    ("resolution float", lambda p: setattr(p.spheres["skin"], "resolution", 32.0),
     "sphere 'skin', field 'resolution'"),
    ("blur beyond resolution", lambda p: setattr(p.spheres["skin"], "blur", 33.0),
     "sphere 'skin', field 'blur'"),
    ("seam_width 99", lambda p: p.spheres["skin"].extra.update(seam_width=99),
     "sphere 'skin', field 'seam_width'"),
    ("seam_width huge int", lambda p: p.spheres["skin"].extra.update(seam_width=HUGE),
     "field 'seam_width': must be a finite number"),
    ("stick yaw NaN in place", lambda p: _set_stick_yaw(p, math.nan), "stick_detail"),
    ("stick yaw huge int", lambda p: _set_stick_yaw(p, HUGE), "yaw: must be a finite number"),
    ("planar id int", lambda p: setattr(p.spheres["skin"].planar[0], "id", 7),
     "planar triangle 0, field 'id'"),
    ("points beyond 1e7", lambda p: p.spheres["skin"].planar[1].points.__setitem__((0, 0), 2e7),
     "planar triangle 1 ('t1'), field 'points'"),
    ("normals back-facing", lambda p: p.spheres["skin"].spherical[0].normals.__setitem__(
        (0, 2), -1.0), "spherical triangle 0, field 'normals'"),
    ("midpoint 2", lambda p: p.spheres["skin"].planar[0].midpoints.__setitem__(1, 2.0),
     "field 'midpoints'"),
    ("extra non-string key", lambda p: p.spheres["skin"].extra.update({3: "x"}),
     "key that is not a string"),
    ("extra circular", _cycle, "circular reference"),
    ("extra numpy value", lambda p: p.extra.update(when=np.int64(3)), "JSON cannot hold"),
    ("sphere replaced by a string", _replace_sphere, "sphere 'skin' must be a Sphere"),
    ("integer sphere name", lambda p: p.spheres.update({5: p.spheres["skin"]}),
     "sphere names must be strings"),
    ("part names a missing sphere", lambda p: p.meshes[0].parts.update(face="gold"),
     "names sphere \"gold\""),
    ("planar names a missing image", lambda p: setattr(p.spheres["skin"].planar[0], "image", "x"),
     "field 'image'"),
    ("captures rings inf", lambda p: p.spheres["skin"].extra.update(
        captures={"c0_": {"image": "art", "circle": [1, 2, 3, 3, 0], "rings": math.inf}}),
     "field 'captures', entry 'c0_', field 'rings'"),
]


@pytest.mark.parametrize("what,mutate,words", BAD, ids=[b[0] for b in BAD])
def test_save_refuses_what_load_would_refuse_and_leaves_the_file(tmp_path, what, mutate, words):
    project, before = loaded(tmp_path)
    mutate(project)
    with pytest.raises(InputError, match="not saved") as info:
        project.save()
    assert words in str(info.value) and str(project.path) in str(info.value)
    assert project.path.read_bytes() == before
    copy = tmp_path / "copy.litsphere.json"
    with pytest.raises(InputError):
        project.save(copy)
    assert not copy.exists()


@pytest.mark.parametrize("edit,words", [
    (lambda d: d["spheres"]["skin"].update(seam_width=HUGE), "field 'seam_width': must be a finite"),
    (lambda d: d["meshes"][0]["stick_detail"]["*"].update(yaw=HUGE), "yaw: must be a finite"),
    (lambda d: d["meshes"][0]["stick_detail"]["*"].update(pitch=-HUGE), "pitch: must be a finite"),
    (lambda d: d["spheres"]["skin"].update(captures={"c0_": {"image": "art", "rings": math.inf,
                                                              "circle": [1, 2, 3, 3, 0]}}),
     "entry 'c0_', field 'rings': must be a finite"),
    (lambda d: d["spheres"]["skin"].update(captures={"c0_": {"image": "art", "rings": 4,
                                                              "circle": [1, HUGE, 3, 3, 0]}}),
     "entry 'c0_', field 'circle': must be a finite"),
])
def test_load_refuses_numbers_no_arithmetic_takes_naming_file_and_field(tmp_path, edit, words):
    """These were an internal OverflowError (and 'Inspector: OverflowError' every frame)."""
    data = good()
    edit(data)
    path = tmp_path / "case.litsphere.json"
    path.write_text(json.dumps(data))  # Infinity and 399-digit integers are what json writes
    with pytest.raises(InputError) as info:
        Project.load(path)
    assert words in str(info.value) and str(path) in str(info.value)


def test_from_dict_refuses_integer_names():
    data = good()
    data["spheres"] = {1: data["spheres"]["skin"]}
    data["meshes"] = []
    with pytest.raises(InputError, match="sphere names must be strings"):
        Project.from_dict(data)
    data = good()
    data["meshes"][0]["parts"] = {2: "skin"}
    with pytest.raises(InputError, match="part names must be strings"):
        Project.from_dict(data)


def test_unusable_captures_entries_still_load_as_before(tmp_path):
    """A file that loads today loads the same: entries the editor ignores are not refused."""
    data = good()
    data["spheres"]["skin"]["captures"] = {"c0_": "junk", "c1_": {"circle": [1, 2]},
                                           "c2_": {"image": "art", "rings": "many"}}
    project, _ = loaded(tmp_path, data)
    assert project.spheres["skin"].extra["captures"] == data["spheres"]["skin"]["captures"]


def test_the_resolution_range_is_the_schemas_everywhere():
    lo, hi = schema.RESOLUTION.lo, schema.RESOLUTION.hi
    for bad in (lo - 1, hi + 1, 1, 512.0, True):
        with pytest.raises(ValueError, match="resolution"):
            BakeSettings(resolution=bad)  # accepted 1..8192, against its docstring's 16..8192
    assert BakeSettings(resolution=lo).resolution == lo
    assert schema.check_resolution(np.int64(hi)) == hi
    from litsphere.core.files import images
    assert images.MAX_SPHERE_SIDE == hi


def test_blur_has_one_owner():
    assert schema.blur_at(3.0, 64) == 3.0
    assert schema.blur_at(100.0, 64) == 64.0 and schema.blur_at(-1.0, 64) == 0.0
    assert schema.blur_at(math.nan, 64) == 0.0
    assert schema.blur_at(3.0, 64, 128) == 6.0  # bake --resolution: blur scaled by R/resolution
    assert schema.blur_at(64.0, 64, 16) == 16.0
    assert limits.blur_in_bounds(1e9, 32) == 32.0


def test_clamp_follows_the_schema_bounds():
    assert schema.clamp(schema.RESOLUTION, 3) == schema.RESOLUTION.lo
    assert schema.clamp(schema.RESOLUTION, 1e300) == schema.RESOLUTION.hi
    assert schema.clamp(schema.SEAM_WIDTH, HUGE) == schema.SEAM_WIDTH.hi
    assert schema.clamp(schema.SEAM_WIDTH, math.nan) == schema.SEAM_WIDTH.default
    assert schema.clamp(schema.BLUR, 99.0, {"resolution": 32}) == 32.0


# -- the property: load(save(p)) == p; an invalid p is refused before anything is written -------
names = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), min_size=1, max_size=8)
coord = st.floats(-1e7, 1e7, allow_nan=False)
unit = st.floats(0.0, 1.0)
json_leaf = st.none() | st.booleans() | st.integers(-10**30, 10**30) | st.floats(
    allow_nan=False) | st.text(max_size=5)
json_value = st.recursive(json_leaf, lambda c: st.lists(c, max_size=3)
                          | st.dictionaries(st.text(max_size=4), c, max_size=3), max_leaves=8)


@st.composite
def projects(draw) -> Project:
    images = {n: ImageRef(swatch={"swatch": "flat"}) for n in draw(st.lists(names, min_size=1,
                                                                           max_size=3, unique=True))}
    spheres = {}
    for name in draw(st.lists(names, min_size=1, max_size=3, unique=True)):
        res = draw(st.integers(int(schema.RESOLUTION.lo), int(schema.RESOLUTION.hi)))
        planar = [PlanarTriangle(f"t{i}", draw(st.sampled_from(sorted(images))),
                                 np.array(draw(st.lists(coord, min_size=6, max_size=6))),
                                 np.array(draw(st.lists(unit, min_size=3, max_size=3))))
                  for i in range(draw(st.integers(0, 3)))]
        spherical = [SphericalTriangle(draw(st.sampled_from([p.id for p in planar])),
                                       np.array([[0, 0, 1.0], [0.3, 0, 1], [0, 0.3, 1]])
                                       * draw(st.floats(1e-3, 1e3)))
                     for _ in range(draw(st.integers(0, 3) if planar else st.just(0)))]
        extra = draw(st.dictionaries(st.sampled_from(["notes", "colour", "seam_width"]),
                                     json_value, max_size=2))
        if "seam_width" in extra:
            extra["seam_width"] = draw(st.floats(0.0, schema.SEAM_WIDTH.hi))
        spheres[name] = Sphere(res, draw(st.floats(0.0, float(res))),
                               draw(st.sampled_from(schema.FILL.choices)), planar, spherical,
                               name, extra)
    meshes = [MeshRef("m.obj", {"*": draw(st.sampled_from(sorted(spheres)))},
                      {"stick_detail": {"*": {"yaw": draw(st.floats(-1e6, 1e6)),
                                              "pitch": draw(st.floats(-90, 90))}}})]
    return Project(images, spheres, meshes, extra=draw(st.dictionaries(
        st.text(max_size=4).filter(lambda k: k not in schema.model_keys("top")), json_value,
        max_size=2)))


# Each breaks one rule of the schema; all of them are refused by load.
BREAKS = [
    lambda p, s: setattr(s, "resolution", int(schema.RESOLUTION.hi) + 1),
    lambda p, s: setattr(s, "blur", float(s.resolution) * 2 + 1),
    lambda p, s: setattr(s, "fill", "smear"),
    lambda p, s: s.extra.update(seam_width=schema.SEAM_WIDTH.hi + 1),
    lambda p, s: s.extra.update(seam_width=HUGE),
    lambda p, s: s.planar and setattr(s.planar[0], "id", 0) or setattr(s, "blur", math.inf),
    lambda p, s: s.planar and s.planar[0].points.__setitem__((0, 1), 1e8) or setattr(s, "blur", -1),
    lambda p, s: p.meshes[0].extra["stick_detail"]["*"].update(pitch=91.0),
    lambda p, s: p.extra.update({(1, 2): "tuple key"}),
    lambda p, s: p.extra.update(big=10**400),
]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(project=projects(), break_at=st.none() | st.integers(0, len(BREAKS) - 1))
def test_property_save_then_load_is_identity_and_invalid_is_refused_before_writing(
        tmp_path, project, break_at):
    path = tmp_path / "p.litsphere.json"
    path.write_bytes(b"{}\n")  # what is there must survive a refused save
    if break_at is None:
        project.save(path)
        back = Project.load(path)
        assert back.to_dict() == project.to_dict()
        assert back.save(tmp_path / "again.litsphere.json").read_bytes() == path.read_bytes()
    else:
        BREAKS[break_at](project, next(iter(project.spheres.values())))
        with pytest.raises(InputError, match="not saved"):
            project.save(path)
        assert path.read_bytes() == b"{}\n"


@pytest.mark.parametrize("kwargs,words", [
    ({"resolution": 10**9}, "resolution"), ({"resolution": 8}, "resolution"),
    ({"blur": math.nan}, "blur"), ({"blur": 65.0}, "blur"), ({"fill": "bogus"}, "fill"),
    ({"planar": "t0"}, "planar"), ({"name": 3}, "name"),
])
def test_constructing_a_sphere_goes_through_the_schema(kwargs, words):
    with pytest.raises((ValueError, TypeError), match=words):
        Sphere(**{"resolution": 64, **kwargs})


def test_the_editor_reads_unusable_capture_numbers_set_in_place_without_overflow(tmp_path):
    """'Inspector: OverflowError' every frame: int(inf) of rings, float() of a 399-digit circle
    value. Set in place (the reader refuses them in a file), they now clamp or drop the entry."""
    from litsphere.editor.state import captures

    project, _ = loaded(tmp_path)
    sphere = project.spheres["skin"]
    sphere.extra["captures"] = {"t": {"image": "art", "circle": [30, 30, 20, 20, 0],
                                      "rings": math.inf, "sectors": -math.inf},
                                "t1": {"image": "art", "circle": [HUGE, 30, 20, 20, 0]}}
    sets = captures.sets_of(sphere)
    assert set(sets) == {"t"}  # "t1" holds a circle no arithmetic takes: ignored
    assert (sets["t"].rings, sets["t"].sectors) == (schema.field("capture", "rings").hi,
                                                    schema.field("capture", "sectors").lo)
