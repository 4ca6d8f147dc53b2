"""Circle captures as editor state verbs (no window): sets in the file, density changes in place,
bad entries from a file ignored or clamped."""

from __future__ import annotations

import math

import numpy as np
import pytest

from litsphere.core.geometry.circle import RINGS_RANGE, Circle
from litsphere.core.projectfile.project import ImageRef
from litsphere.editor.state import captures, files
from litsphere.editor.state.state import EditorState


@pytest.fixture
def state(test_data) -> EditorState:
    project = files.empty_project()
    project.images["art"] = ImageRef(path=(test_data / "art" / "apple.png").resolve())
    st = EditorState(project)
    st.image_name = "art"
    return st


def test_a_capture_is_one_step_of_ordinary_triangles_whose_vertices_project_their_normals(state):
    circle = Circle(258.0, 290.0, 190.0, ry=150.0)
    cs = captures.capture(state, circle, rings=3, sectors=10)
    sphere = state.sphere
    assert len(sphere.planar) == len(sphere.spherical) == 10 * (2 * 3 - 1)
    assert state.history.undo_label == "Circle capture" and len(state.history.undo_stack) == 1
    for p, s in zip(sphere.planar, sphere.spherical, strict=True):
        assert s.planar == p.id and p.id.startswith(cs.prefix) and p.image == "art"
        assert np.allclose(p.points, circle.project(s.normals))  # P(Si) = Pi
    data = state.project.to_dict()["spheres"]["sphere"]["captures"]
    assert data == {cs.prefix: {"image": "art", "circle": [258.0, 290.0, 190.0, 150.0, 0.0],
                                "rings": 3, "sectors": 10}}


def test_density_change_keeps_the_sets_place_in_the_drawing_order(state):
    captures.capture(state, Circle(258.0, 290.0, 190.0), rings=2, sectors=6)
    pid = state.add_planar([[10.0, 10.0], [60.0, 12.0], [30.0, 50.0]])  # drawn over the set
    before = state.project.to_dict()
    state.select_planar(state.sphere.planar[0].id)
    assert captures.set_density(state, rings=4)
    sphere = state.sphere
    assert sphere.planar[-1].id == pid and sphere.spherical[-1].planar == pid
    assert len(sphere.planar) == 6 * 7 + 1
    assert state.history.undo_label == "Set rings"
    assert not captures.set_density(state, rings=4)  # no change, no step
    state.undo()
    assert state.project.to_dict() == before


def test_a_tiny_circle_is_a_click_not_a_capture(state):
    before = state.project.to_dict()
    assert captures.capture(state, Circle(100.0, 100.0, 1.0)) is None
    assert state.project.to_dict() == before and not state.history.undo_stack
    assert state.last_message.level == "warning"


def test_a_circle_too_small_for_its_density_is_refused_with_a_warning(state):
    """4 px across at 64 rings x 256 sectors: thousands of triangles would be lines (what
    `litsphere capture` refuses too); at 2 x 6 the same circle captures, and raising its
    density to the maximum afterwards is refused the same way, the set left as it was."""
    tiny = Circle(100.0, 100.0, 4.0)
    before = state.project.to_dict()
    assert captures.capture(state, tiny, rings=RINGS_RANGE[1], sectors=256) is None
    assert state.project.to_dict() == before and not state.history.undo_stack
    assert state.last_message.level == "warning" and "too small" in state.last_message.text
    assert captures.capture(state, tiny, rings=2, sectors=6) is not None
    kept = state.project.to_dict()
    state.select_planar(state.sphere.planar[0].id)
    assert not captures.set_density(state, rings=RINGS_RANGE[1], sectors=256)
    assert state.project.to_dict() == kept and "too small" in state.last_message.text


@pytest.mark.parametrize("entry", [
    "not a dict", {"image": "art"}, {"image": "art", "circle": [1, 2, 3]},
    {"image": "art", "circle": [1, 2, float("nan"), 3, 0]},
    {"image": "art", "circle": [1, 2, -5, 3, 0]}, {"image": 7, "circle": [1, 2, 3, 3, 0]},
    {"image": "art", "circle": ["a", 2, 3, 3, 0]},
])
def test_a_bad_captures_entry_from_a_file_is_ignored(state, entry):
    captures.capture(state, Circle(258.0, 290.0, 190.0), rings=2, sectors=6)
    prefix = next(iter(state.sphere.extra["captures"]))
    state.sphere.extra["captures"][prefix] = entry
    state.select_planar(state.sphere.planar[0].id)
    assert captures.selected(state) is None
    assert not captures.set_density(state, rings=3)


def test_a_files_absurd_density_is_clamped(state):
    captures.capture(state, Circle(258.0, 290.0, 190.0), rings=2, sectors=6)
    prefix = next(iter(state.sphere.extra["captures"]))
    state.sphere.extra["captures"][prefix]["rings"] = 10 ** 9
    state.select_planar(state.sphere.planar[0].id)
    cs = captures.selected(state)
    assert cs.rings == RINGS_RANGE[1] and not math.isnan(cs.circle.r)
    assert captures.set_density(state, rings=10 ** 9) is False  # already at the bound
    assert captures.set_density(state, rings=3)
    assert len(state.sphere.planar) == 6 * 5
