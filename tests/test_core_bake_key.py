"""One key for what a bake reads (issue 19, item 2): every field the schema marks ``bake``, taken
from the schema (not listed here), changes the key and makes the editor bake again; the soft
seams slider's field (``seam_width``) did not (editor.baking.sphere_key was hand-listed)."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from editor_helpers import DEMO

from litsphere.core.baking.incremental import IncrementalBaker
from litsphere.core.projectfile import bake_key, schema
from litsphere.core.projectfile.project import Project
from litsphere.editor.baking import Baking
from litsphere.editor.state.imagecache import ImageCache
from litsphere.editor.state.state import EditorState


def _other(f: schema.Field, value, sphere):
    """A different value the file accepts for field ``f`` (by kind, not by name: a new kind of
    bake field fails here until the test knows how to change it)."""
    if f.kind == "int":
        return value + 1 if value < f.hi else value - 1
    if f.kind == "number":
        hi = sphere.resolution if isinstance(f.hi, str) else f.hi
        return float(value) / 2 + hi / 4 if value else min(hi, 3.0)
    if f.kind == "choice":
        return next(c for c in f.choices if c != value)
    if f.kind == "vectors":
        out = np.array(value, dtype=np.float64)
        out.flat[0] = (out.flat[0] * 0.5 + 0.25) if f.hi == 1.0 else out.flat[0] + 3.0
        return out
    if f.kind == "name":
        return value + "_renamed"
    raise AssertionError(f"the test cannot change bake field {f.level}.{f.key} ({f.kind})")


def _cases():
    for level, fields in bake_key.BAKE_FIELDS.items():
        for f in fields:
            if f.kind != "list":  # the triangle lists: their elements' fields are listed too
                yield pytest.param(f, id=f"{level}.{f.key}")


@pytest.fixture()
def setup():
    project = Project.load(DEMO / "demo.litsphere.json")
    for sphere in project.spheres.values():
        sphere.resolution = 64
    state = EditorState(project)
    images = ImageCache().get(project, lambda m: None)
    return state, images


def test_every_bake_field_of_the_schema_is_covered():
    """The fields a bake reads: the sphere's own (seam_width included) and its triangles'."""
    keys = {(f.level, f.key) for fields in bake_key.BAKE_FIELDS.values() for f in fields}
    assert {("sphere", "resolution"), ("sphere", "blur"), ("sphere", "fill"),
            ("sphere", "seam_width"), ("planar", "points"), ("planar", "midpoints"),
            ("planar", "image"), ("spherical", "normals"), ("spherical", "planar")} <= keys
    assert ("sphere", "captures") not in keys  # the editor's bookkeeping: no bake reads it


@pytest.mark.parametrize("f", list(_cases()))
def test_changing_a_bake_field_changes_the_key_and_the_editor_bakes_again(setup, f):
    state, images = setup
    name = state.sphere_name
    sphere = state.sphere
    baking = Baking(asynchronous=False, warm=False)
    baking.update(state, images)
    assert name in baking.results
    before = bake_key.sphere_key(sphere, images)
    if f.level == "sphere":
        target = sphere
    elif f.level == "planar":
        target = sphere.planar[0]
    else:
        target = sphere.spherical[0]
    if f.key == "image":  # another image of the project
        new = next(n for n in state.project.images if n != target.image)
    elif f.key == "planar" and f.level == "spherical":  # another planar triangle
        new = next(p.id for p in sphere.planar if p.id != target.planar)
    else:
        new = _other(f, f.get(target), sphere)
    if f.key == "id":  # renamed with its instances, as the editor would
        for t in sphere.spherical:
            if t.planar == target.id:
                t.planar = new
    if f.optional_key:
        target.extra[f.key] = new
    else:
        setattr(target, f.attr, new)
    state.changed()
    assert bake_key.sphere_key(sphere, images) != before
    assert name in baking.update(state, images), f"{f.level}.{f.key}: the editor did not re-bake"


def test_equal_spheres_have_equal_keys_and_images_count(setup):
    state, images = setup
    sphere = state.sphere
    twin = copy.deepcopy(sphere)
    assert bake_key.sphere_key(twin) == bake_key.sphere_key(sphere)
    other = dict(images)
    used = sphere.planar[0].image
    other[used] = copy.copy(images[used])  # a new SourceImage object: the file changed
    assert bake_key.sphere_key(sphere, other) != bake_key.sphere_key(sphere, images)
    assert bake_key.sphere_key(sphere, images)[:3] == bake_key.sphere_key(sphere)


def test_the_incremental_baker_bakes_the_soft_seams_change(setup):
    """Its result key holds the schema's sphere fields: seam_width changes the result."""
    state, images = setup
    sphere = state.sphere
    baker = IncrementalBaker(images)
    plain = baker.bake(sphere).rgb.copy()
    sphere.extra["seam_width"] = 12.0
    seamed = baker.bake(sphere).rgb
    assert np.abs(seamed - plain).max() > 1e-3
