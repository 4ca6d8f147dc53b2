"""The edit verbs of EditorState without a window or GL: what each changes, one undo step that
undo and redo restore exactly, the unsaved flag, the revision the bake scheduler watches, and
that no window writes the project itself."""

from __future__ import annotations

import ast
import copy
from pathlib import Path

import numpy as np
import pytest
from editor_helpers import DEMO

from litsphere.core.baking.seams import KEY as SEAM_KEY
from litsphere.core.projectfile.project import Project
from litsphere.core.projectfile.stick import StickView, read_stick
from litsphere.editor.baking import Baking
from litsphere.editor.state import geometry
from litsphere.editor.state.imagecache import ImageCache
from litsphere.editor.state.state import EditorState

EDITOR = Path(__file__).resolve().parents[1] / "litsphere" / "editor"


@pytest.fixture()
def state() -> EditorState:
    st = EditorState(Project.load(DEMO / "demo.litsphere.json"), sphere="skin")
    st.select_spherical(0)  # skin: one planar triangle instanced four times
    return st


def _skin(st):
    return st.project.spheres["skin"]


# Each case: (verb applied to the state, what it must have changed, the undo label).
CASES = {
    "move_planar_vertex": (
        lambda st: st.move_planar_vertex(1, [40.5, -3.25]),
        lambda st: np.array_equal(st.planar.points[1], [40.5, -3.25]), "Move vertex"),
    "move_planar": (
        lambda st: st.move_planar([[1, 2], [30, 4], [5, 60]]),
        lambda st: np.array_equal(st.planar.points, [[1, 2], [30, 4], [5, 60]]), "Move triangle"),
    "set_midpoint": (
        lambda st: st.set_midpoint(2, 0.8),
        lambda st: st.planar.midpoints[2] == 0.8, "Slide midpoint"),
    "move_spherical_vertex": (
        lambda st: st.move_spherical_vertex(0, [0.0, 3.0, 4.0]),
        lambda st: np.allclose(st.spherical.normals[0], [0.0, 0.6, 0.8], atol=1e-15),
        "Move spherical vertex"),
    "move_spherical": (
        lambda st: st.move_spherical(np.eye(3)),
        lambda st: np.array_equal(st.spherical.normals, np.eye(3)), "Move spherical triangle"),
    "set_planar_image": (
        lambda st: st.set_planar_image("lemon"),
        lambda st: st.planar.image == "lemon" and st.image_name == "lemon", "Change image"),
    "resolution": (
        lambda st: st.set_sphere_field("resolution", 64),
        lambda st: _skin(st).resolution == 64 and _skin(st).blur == 2.0, "Set resolution"),
    "blur": (
        lambda st: st.set_sphere_field("blur", 3.5),
        lambda st: _skin(st).blur == 3.5, "Set blur"),
    "fill": (
        lambda st: st.set_sphere_field("fill", "none"),
        lambda st: _skin(st).fill == "none", "Set fill"),
    "seam_width": (
        lambda st: st.set_sphere_field("seam_width", 7.123),
        lambda st: _skin(st).extra.get(SEAM_KEY) == 7.12, "Set soft seams"),
    "name": (
        lambda st: st.set_sphere_field("name", "peach"),
        lambda st: "peach" in st.project.spheres and st.sphere_name == "peach"
        and st.project.meshes[0].parts["peach"] == "peach", "Rename lit sphere"),
    "stick_detail": (
        lambda st: st.stick_detail(0, "peach", StickView(12.0, -5.0)),
        lambda st: read_stick(st.project.meshes[0].extra) == {"peach": StickView(12.0, -5.0)},
        "Stick detail of peach"),
    "set_swatch_colours": (
        lambda st: st.set_swatch_colours("stem_palette", [[0.1, 0.2, 0.3], [0.9, 0.8, 0.7]]),
        lambda st: st.project.images["stem_palette"].swatch["colors"]
        == [[0.1, 0.2, 0.3], [0.9, 0.8, 0.7]], "Recolour swatch stem_palette"),
    "add_planar": (
        lambda st: st.add_planar([[10, 10], [60, 12], [30, 50]]) is not None,
        lambda st: len(_skin(st).planar) == 2 and len(_skin(st).spherical) == 5, "Add triangle"),
    "instance": (
        lambda st: st.instance() == 4,
        lambda st: len(_skin(st).spherical) == 5 and _skin(st).spherical[4].planar
        == _skin(st).planar[0].id, "Instance triangle"),
    "delete_selected": (
        lambda st: st.delete_selected(),
        lambda st: len(_skin(st).spherical) == 3 and len(_skin(st).planar) == 1,
        "Delete triangle"),
    "add_sphere": (
        lambda st: st.add_sphere() == "sphere",
        lambda st: "sphere" in st.project.spheres and st.sphere_name == "sphere", "Add lit sphere"),
    "duplicate_sphere": (
        lambda st: st.duplicate_sphere() == "skin_2",
        lambda st: "skin_2" in st.project.spheres
        and len(st.project.spheres["skin_2"].spherical) == 4, "Duplicate lit sphere"),
    "delete_sphere": (
        lambda st: st.delete_sphere("skin"),
        lambda st: "skin" not in st.project.spheres
        and st.project.meshes[0].parts["peach"] == st.sphere_name, "Delete lit sphere"),
    "assign_part": (
        lambda st: st.assign_part(1, "*", "skin"),
        lambda st: st.project.meshes[1].parts["*"] == "skin", "Give * the lit sphere skin"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_each_verb_is_one_undo_step_that_undo_and_redo_restore_exactly(state, name):
    verb, effect, label = CASES[name]
    before, rev = copy.deepcopy(state.project.to_dict()), state.revision
    assert not state.dirty and not effect(state)
    assert verb(state) is True
    assert effect(state)
    assert state.revision > rev and state.dirty
    assert state.history.undo_label == label and len(state.history.undo_stack) == 1
    after = copy.deepcopy(state.project.to_dict())
    assert after != before
    assert state.undo() and state.project.to_dict() == before and not state.dirty
    assert state.redo() and state.project.to_dict() == after and state.dirty
    state.mark_saved()
    assert not state.dirty


@pytest.mark.parametrize("name, verb", [
    ("nothing selected", lambda st: (st.select_planar(None), st.move_planar_vertex(0, [1, 1]))[1]),
    ("NaN point", lambda st: st.move_planar_vertex(0, [np.nan, 1.0])),
    ("point beyond a file's bound", lambda st: st.move_planar_vertex(0, [2e7, 1.0])),
    ("the point already there", lambda st: st.move_planar_vertex(0, st.planar.points[0].copy())),
    ("NaN midpoint", lambda st: st.set_midpoint(0, float("nan"))),
    ("zero normal", lambda st: st.move_spherical_vertex(0, [0.0, 0.0, 0.0])),
    ("infinite normal", lambda st: st.move_spherical_vertex(0, [np.inf, 0.0, 1.0])),
    ("one bad row", lambda st: st.move_spherical([[0, 0, 1], [1, 0, 0], [0, 0, 0]])),
    ("unknown image", lambda st: st.set_planar_image("no such image")),
    ("unknown fill", lambda st: st.set_sphere_field("fill", "smear")),
    ("same blur", lambda st: st.set_sphere_field("blur", 2.0)),
    ("NaN seam width", lambda st: st.set_sphere_field("seam_width", float("nan"))),
    ("taken name", lambda st: st.set_sphere_field("name", "apple")),
    ("no such mesh", lambda st: st.stick_detail(5, "peach", StickView(0.0, 0.0))),
    ("not a swatch", lambda st: st.set_swatch_colours("apple", [[0, 0, 0]])),
])
def test_a_verb_that_changes_nothing_bumps_no_revision_and_records_no_step(state, name, verb):
    before, rev = state.project.to_dict(), state.revision
    assert verb(state) is False
    assert state.project.to_dict() == before
    assert state.revision == rev and not state.history.undo_stack and not state.dirty


def test_values_are_made_ones_the_file_accepts(state, tmp_path):
    sphere = _skin(state)
    assert state.set_sphere_field("blur", 1e6) and sphere.blur == sphere.resolution
    assert state.set_sphere_field("blur", float("nan")) and sphere.blur == 0.0
    assert state.set_sphere_field("resolution", 3) and sphere.resolution == 16
    state.set_sphere_field("blur", 12.0)
    assert state.set_sphere_field("resolution", 100000) and sphere.resolution == 8192
    assert state.set_sphere_field("seam_width", 1e9) and sphere.extra[SEAM_KEY] == 45.0
    assert state.set_sphere_field("seam_width", -2.0) and SEAM_KEY not in sphere.extra
    assert state.set_midpoint(1, 7.0) and state.planar.midpoints[1] == 1.0
    assert state.move_spherical_vertex(2, [1e308, 0.0, -5.0])  # a typed absurd direction
    assert np.array_equal(state.spherical.normals[2], [1.0, 0.0, 0.0])
    assert state.set_sphere_field("seam_width", 1e9)
    state.project.save(tmp_path / "bounds.litsphere.json")  # the file's own checks on load
    back = Project.load(tmp_path / "bounds.litsphere.json").spheres["skin"]
    assert (back.resolution, back.blur, back.extra[SEAM_KEY]) == (8192, 12.0, 45.0)
    with pytest.raises(ValueError):
        state.set_sphere_field("colour", 1)


def test_front_unit_is_the_unit_direction_on_the_front_hemisphere():
    rng = np.random.default_rng(3)
    for v in rng.normal(size=(50, 3)) * 10.0 ** rng.integers(-8, 300, size=(50, 1)):
        n = geometry.front_unit(v)
        w = np.array([v[0], v[1], max(v[2], 0.0)])
        if np.max(np.abs(w)) <= 1e-9:
            assert n is None
            continue
        assert np.isclose(np.linalg.norm(n), 1.0, atol=1e-15) and n[2] >= 0.0
        assert np.allclose(np.cross(n, w / np.max(np.abs(w))), 0.0, atol=1e-12)  # same direction


def test_a_drag_of_live_edits_is_one_undo_step_named_after_its_kind(state):
    before = copy.deepcopy(state.project.to_dict())
    state.select_planar(state.sphere.planar[0].id)
    state.begin_drag("planar_vertex", 2)
    assert state.dirty  # a held handle is unsaved work
    revs = [state.revision]
    for k in range(8):  # eight drag frames
        assert state.move_planar_vertex(2, [100.0 + k, 50.0 - k], commit=False)
        assert not state.move_planar_vertex(2, [100.0 + k, 50.0 - k], commit=False)  # again
        revs.append(state.revision)
    assert np.all(np.diff(revs) == 1) and not state.history.undo_stack
    assert state.end_drag() and state.drag is None
    assert state.history.undo_label == "Move vertex" and len(state.history.undo_stack) == 1
    assert np.array_equal(state.planar.points[2], [107.0, 43.0])
    assert state.undo() and state.project.to_dict() == before


def test_a_slider_drag_records_nothing_itself_and_asks_for_the_exact_bake(state):
    state.begin_drag("slider")
    assert state.set_sphere_field("blur", 4.0, commit=False)
    rev = state.revision
    assert not state.end_drag() and state.revision == rev + 1
    assert not state.history.undo_stack
    assert state.commit("Set blur") and state.history.undo_label == "Set blur"


def test_glue_detail_moves_only_the_parts_that_stick(state):
    state.stick_detail(0, "peach", StickView(1.0, 2.0))
    assert state.glue_detail([(0, "peach"), (0, "apple"), (7, "x")], StickView(30.0, 40.0))
    assert read_stick(state.project.meshes[0].extra) == {"peach": StickView(30.0, 40.0)}
    assert state.history.undo_label == "Glue detail at the current view"
    assert state.stick_detail(0, "peach", None) and not read_stick(state.project.meshes[0].extra)


def test_the_bake_scheduler_rebakes_after_a_verb_and_not_after_a_no_op(state):
    for sphere in state.project.spheres.values():
        sphere.resolution = 32
    state.commit("Small spheres")  # what undo goes back to
    errors: list[str] = []
    images = ImageCache().get(state.project, errors.append)
    b = Baking(asynchronous=False, warm=False)
    assert set(b.update(state, images)) == set(state.project.spheres) and not errors
    assert b.update(state, images) == []
    old = b.rgb("skin").copy()
    assert state.move_spherical_vertex(0, [0.3, 0.3, 0.9])
    assert b.update(state, images) == ["skin"]  # only the edited sphere
    assert not np.array_equal(b.rgb("skin"), old)
    assert not state.move_spherical_vertex(0, [0.3, 0.3, 0.9])
    assert b.update(state, images) == []
    state.undo()  # a new project object: it may bake the other spheres again too
    assert "skin" in b.update(state, images) and np.array_equal(b.rgb("skin"), old)


# ---------------------------------------------------------------------- no window writes
#: Fields of the project's data model (core.model) that only EditorState's verbs may write.
MODEL_FIELDS = {"points", "normals", "midpoints", "planar", "spherical", "resolution", "blur",
                "fill", "extra", "image", "swatch", "parts", "meshes", "spheres", "images",
                "name", "id"}  # (not "path": a dialog's typed path is its own)
MUTATORS = {"append", "extend", "insert", "remove", "pop", "clear", "update", "setdefault",
            "__setitem__", "sort", "reverse"}
#: Editor modules that draw windows (ImGui) and so must edit through the state's verbs.
WINDOWS = ("inspector", "hemisphere", "source_art", "detail_panel", "spheres_parts", "menus",
           "dialogs", "status_bar", "layout", "preview")


def _chain(node) -> list[str]:
    """Attribute names along a target: ``a.b[0].c`` -> ["a", "b", "c"]."""
    names = []
    while isinstance(node, (ast.Attribute, ast.Subscript)):
        if isinstance(node, ast.Attribute):
            names.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        names.append(node.id)
    return names[::-1]


def model_writes(source: str) -> list[str]:
    """Lines of ``source`` that write a model field: assignment to (or into) one, a mutating
    call on one, ``del`` of one, ``setattr``, or the core.stick/seams writers."""
    found = []
    for node in ast.walk(ast.parse(source)):
        targets = []
        if isinstance(node, (ast.Assign, ast.AugAssign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
        elif isinstance(node, ast.Delete):
            targets = node.targets
        flat = []
        for t in targets:
            flat.extend(t.elts if isinstance(t, ast.Tuple) else [t])
        for t in flat:
            if isinstance(t, (ast.Attribute, ast.Subscript)) and set(_chain(t)[1:]) & MODEL_FIELDS:
                found.append(f"{node.lineno}: writes {'.'.join(_chain(t))}")
        if isinstance(node, ast.Call):
            f = node.func
            if isinstance(f, ast.Attribute) and f.attr in MUTATORS \
                    and set(_chain(f.value)[1:]) & MODEL_FIELDS:
                found.append(f"{node.lineno}: calls {'.'.join(_chain(f))}")
            if isinstance(f, ast.Name) and f.id in {"setattr", "set_stick"}:
                found.append(f"{node.lineno}: calls {f.id}")
    return found


def test_the_scan_finds_each_kind_of_direct_write():
    src = """
def gui(app, planar, sph, sphere, ref):
    planar.points[1] = p
    sph.normals[:] = n
    planar.midpoints[0] += 0.1
    sphere.blur, x = 2.0, 1
    sphere.extra["seam_width"] = 3
    sphere.extra.pop("seam_width", None)
    app.state.sphere.planar.append(t)
    del sphere.spherical[0]
    setattr(sphere, "fill", "none")
    set_stick(ref.extra, "a", None)
    app.state.project.meshes[0].parts["*"] = "skin"
    app.rename_text = ""
    view.fitted_for = None
    state.pending.append((1, 2))
"""
    lines = [int(s.split(":")[0]) for s in model_writes(src)]
    assert sorted(set(lines)) == list(range(3, 14))


@pytest.mark.parametrize("module", WINDOWS)
def test_no_window_writes_the_project_itself(module):
    path = next(EDITOR.rglob(f"{module}.py"))
    assert path.exists()
    assert model_writes(path.read_text()) == [], f"{path.name}: edit through EditorState's verbs"


def test_every_module_that_draws_a_window_is_scanned():
    drawing = {p.stem for p in EDITOR.rglob("*.py")
               if any(isinstance(n, ast.FunctionDef) and n.name == "gui"
                      for n in ast.parse(p.read_text()).body)}
    assert drawing and drawing <= set(WINDOWS), sorted(drawing - set(WINDOWS))
