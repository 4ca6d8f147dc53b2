"""Every action answered, nothing stale (issue 21, item 2): adding a sphere keeps the shown art;
the status line names the latest edit, a capture's density change and an instance say what they
did; the bake time is in an artist's words."""

from __future__ import annotations

import time

from editor_helpers import copy_demo

from litsphere.core.geometry.circle import Circle
from litsphere.core.projectfile.project import Project
from litsphere.editor.state import captures
from litsphere.editor.state.actions import Actions
from litsphere.editor.state.state import EditorState
from litsphere.editor.windows import status_bar


class _App:
    def __init__(self, state):
        self.state = state


def _state(tmp_path) -> EditorState:
    return EditorState(Project.load(copy_demo(tmp_path, resolution=32)))


def test_adding_a_sphere_keeps_the_image_shown(tmp_path):
    st = _state(tmp_path)
    images = list(st.project.images)
    st.image_name = images[-1]  # not the first, nor the edited sphere's
    actions = Actions(_App(st))
    actions.add_sphere()
    assert st.image_name == images[-1]
    assert st.sphere.planar == [] and "Added lit sphere" in st.last_message.text
    st.select_sphere("apple")  # a sphere with triangles shows its own art
    assert st.image_name == "apple"


def test_the_status_line_names_the_latest_edit_not_an_older_message(tmp_path):
    st = _state(tmp_path)
    st.info("Loaded image x.png as 'x'")
    assert status_bar.message_text(st, time.time()) == ("info", "Loaded image x.png as 'x'")
    time.sleep(0.01)
    st.set_sphere_field("blur", 2.0)  # an edit without a message of its own
    level, text = status_bar.message_text(st, time.time())
    assert level == "info" and text == st.history.last_commit[0] and "x.png" not in text
    assert status_bar.message_text(st, time.time() + 60.0) is None  # and it goes in time


def test_density_changes_and_instances_say_what_they_did(tmp_path):
    st = _state(tmp_path)
    st.image_name = "apple"
    name = st.sphere_name
    cs = captures.capture(st, Circle(248.0, 298.0, 160.0), rings=4, sectors=16)
    st.select_sphere("orange")  # the set stays adjustable with another sphere edited before
    st.select_sphere(name)
    st.select_planar(None)
    assert captures.set_density(st, rings=3, prefix=cs.prefix)  # no triangle selected
    assert st.last_message.text == "Set rings: 3 rings x 16 sectors, 80 triangles"
    assert status_bar.message_text(st, time.time())[1] == st.last_message.text
    st.select_planar(st.sphere.planar[0].id)
    Actions(_App(st)).instance()
    assert st.last_message.text.startswith(f"Instanced {st.selected_planar!r}: 2 spherical")


def test_the_bake_time_is_in_words():
    assert status_bar.bake_text(2347.2, "numpy") == (
        "Lit sphere updated in 2.3 s on the CPU (slow path: the fast kernels are not ready)")
    assert status_bar.bake_text(35.0, "GPU") == "Lit sphere updated in 35 ms on the GPU"
    assert status_bar.bake_text(35.0, "kernels") == "Lit sphere updated in 35 ms on the CPU"
