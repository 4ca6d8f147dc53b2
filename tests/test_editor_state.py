"""Editor state without a window: snapshot undo (drags as one step), triangle edits, geometry."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from editor_helpers import DEMO

from litsphere.core.projectfile.project import Project
from litsphere.editor.state import geometry
from litsphere.editor.state.history import History
from litsphere.editor.state.state import Drag, EditorState


@pytest.fixture()
def state() -> EditorState:
    return EditorState(Project.load(DEMO / "demo.litsphere.json"))


def test_history_commit_undo_redo_and_no_op_commits():
    h = History({"v": 0})
    assert not h.commit({"v": 0}, "nothing")
    assert h.commit({"v": 1}, "one") and h.commit({"v": 2}, "two")
    assert h.undo() == {"v": 1} and h.undo() == {"v": 0} and h.undo() is None
    assert h.redo() == {"v": 1} and h.redo_label == "two"
    h.commit({"v": 5}, "branch")
    assert h.redo() is None and h.undo() == {"v": 1}


def test_history_snapshots_are_copies():
    snap = {"a": [1, 2]}
    h = History(snap)
    h.commit({"a": [1, 2, 3]}, "x")
    restored = h.undo()
    restored["a"].append(99)
    assert h.current == {"a": [1, 2]}


def test_drag_of_many_frames_is_one_undo_step(state):
    before = copy.deepcopy(state.project.to_dict())
    planar = state.sphere.planar[0]
    state.select_planar(planar.id)
    state.drag = Drag("planar_vertex", 0)
    for _ in range(10):  # ten frames of dragging, each a live change
        planar.points[0] = planar.points[0] + np.array([1.0, 0.5])
        state.changed()
    state.drag = None
    assert state.commit("Move vertex")
    assert len(state.history.undo_stack) == 1
    after = copy.deepcopy(state.project.to_dict())
    assert state.undo() and state.project.to_dict() == before
    assert state.redo() and state.project.to_dict() == after


def test_add_planar_places_spherical_over_uncovered_normals(state):
    r = 64
    cov = np.zeros((r, r), np.float32)
    cov[:, : r // 2] = 1.0  # the left half of the disk is covered
    state.coverage[state.sphere_name] = cov
    n_sph = len(state.sphere.spherical)
    pid = state.add_planar([[10, 10], [60, 12], [30, 50]])
    assert pid is not None and state.selected_planar == pid
    sph = state.sphere.spherical[-1]
    assert len(state.sphere.spherical) == n_sph + 1 and sph.planar == pid
    assert np.allclose(np.linalg.norm(sph.normals, axis=1), 1.0)
    assert np.all(sph.normals[:, 2] >= 0)
    assert sph.normals[:, 0].mean() > 0.2  # placed on the free (right) side
    assert state.history.undo_label == "Add triangle"


def test_instance_then_delete_round_trip(state):
    planar = state.sphere.planar[0]
    state.select_planar(planar.id)
    before = copy.deepcopy(state.project.to_dict())
    k = state.instance()
    assert state.sphere.spherical[k].planar == planar.id
    assert state.delete_selected()
    assert state.project.to_dict() == before  # the planar one still has other instances
    state.undo()
    state.undo()
    assert state.project.to_dict() == before


def test_rename_and_delete_sphere_follow_mesh_parts(state):
    assert state.rename_sphere("skin", "flesh")
    parts = state.project.meshes[0].parts
    assert "skin" not in parts.values() and "flesh" in parts.values()
    assert state.delete_sphere("flesh")
    assert "flesh" not in state.project.meshes[0].parts.values()
    assert not state.rename_sphere("pear", "apple")  # taken
    assert state.last_message.level == "error"


def test_image_view_round_trip_and_zoom_keeps_anchor():
    v = geometry.ImageView(canvas_pos=(100, 50), canvas_size=(400, 300))
    v.fit(200, 100)
    p = np.array([[0.0, 0.0], [200.0, 100.0], [37.5, 12.25]])
    assert np.allclose(v.to_image(v.to_screen(p)), p)
    s = v.to_screen([50.0, 50.0])
    v.zoom_at(s, 2.5)
    assert np.allclose(v.to_screen([50.0, 50.0]), s)


def test_disk_view_clamps_to_the_hemisphere():
    v = geometry.DiskView(canvas_pos=(0, 0), canvas_size=(200, 200))
    n = v.screen_to_normal([[100, 100], [500, 100], [100, 0]])
    assert np.allclose(n[0], [0, 0, 1])
    assert np.allclose(n[1], [1, 0, 0])  # outside the disk -> on the rim
    assert np.allclose(n[2], [0, 1, 0])  # screen up is +y
    m = np.array([0.3, -0.4, np.sqrt(1 - 0.25)])
    assert np.allclose(v.screen_to_normal(v.normal_to_screen(m)), m)


def test_great_arc_is_on_the_sphere_and_in_the_plane():
    a, b = np.array([1.0, 0, 0]), np.array([0, 0.6, 0.8])
    arc = geometry.great_arc(a, b, 17)
    assert np.allclose(np.linalg.norm(arc, axis=1), 1.0)
    assert np.allclose(arc @ np.cross(a, b), 0.0)
    assert np.allclose(arc[0], a) and np.allclose(arc[-1], b)


def test_segment_parameter_and_hit_tests():
    assert geometry.segment_parameter([0, 0], [10, 0], [2.5, 7]) == pytest.approx(0.25)
    assert geometry.segment_parameter([0, 0], [10, 0], [-5, 0]) == 0.0
    tri = np.array([[0, 0], [10, 0], [0, 10]])
    assert geometry.in_planar_triangle(tri, [2, 2]) and not geometry.in_planar_triangle(tri, [8, 8])
    sph = np.array([[0, 0, 1.0], [1, 0, 0], [0, 1, 0]])
    assert geometry.in_spherical_triangle(sph, np.array([0.3, 0.3, 0.9]) / np.linalg.norm([0.3, 0.3, 0.9]))
    assert not geometry.in_spherical_triangle(sph, np.array([-0.5, 0.1, 0.86]))
    assert geometry.nearest([[0, 0], [5, 5]], [4, 4], 3.0) == 1
    assert geometry.nearest([[0, 0], [5, 5]], [20, 20], 3.0) is None


def test_undo_after_save_as_into_another_folder_keeps_images(tmp_path, monkeypatch):
    from editor_helpers import copy_demo

    from litsphere.editor.state import files

    class FakeApp:  # files.save needs only .state, .recent and .fail
        recent: list = []

        def __init__(self, state):
            self.state = state

        def fail(self, text):
            raise AssertionError(text)

    state = EditorState(Project.load(copy_demo(tmp_path)))
    state.select_planar(state.sphere.planar[0].id)
    before = state.project.to_dict()
    state.instance()
    elsewhere = tmp_path / "deep" / "er"
    elsewhere.mkdir(parents=True)
    monkeypatch.setenv("LITSPHERE_CONFIG_DIR", str(tmp_path / "cfg"))
    assert files.save(FakeApp(state), elsewhere / "p.litsphere.json")
    assert state.undo()
    images = state.project.source_images()  # the paths still find the art
    assert set(images) == set(before["images"])
    assert len(state.sphere.spherical) == len(before["spheres"][state.sphere_name]["spherical"])
