"""Nothing a person made is lost to a crash older than ~2 s (issue 21, item 6): the recovery
file is written after each committed edit, debounced to one write every AUTOSAVE_SECONDS; the
export dialog proposes ``<sphere>.png``."""

from __future__ import annotations

from pathlib import Path

import pytest
from editor_helpers import copy_demo
from test_editor_saves import FakeApp, edit

from litsphere.core.projectfile.project import Project
from litsphere.editor.state import files, userdirs
from litsphere.editor.state.state import EditorState


@pytest.fixture
def app(tmp_path, monkeypatch):
    monkeypatch.setenv("LITSPHERE_CONFIG_DIR", str(tmp_path / "cfg"))
    return FakeApp(EditorState(Project.load(copy_demo(tmp_path, resolution=32))))


def recovered_count(app) -> int | None:
    data = userdirs.read_recovery()
    if data is None:
        return None
    return len(data["project"]["spheres"][app.state.sphere_name]["spherical"])


def test_an_edit_is_in_the_recovery_file_at_once_and_a_burst_costs_one_write(app):
    assert files.AUTOSAVE_SECONDS <= 2.0
    t = 1000.0
    files.autosave(app, now=t)
    assert recovered_count(app) is None  # nothing to keep yet
    n1 = edit(app)
    files.autosave(app, now=t + 0.1)  # the first edit after a quiet time: written now
    assert recovered_count(app) == n1
    n2 = edit(app)
    files.autosave(app, now=t + 0.1 + files.AUTOSAVE_SECONDS / 2)  # within the debounce
    assert recovered_count(app) == n1
    files.autosave(app, now=t + 0.1 + files.AUTOSAVE_SECONDS)  # at most that much later
    assert recovered_count(app) == n2


def test_export_proposes_the_sphere_name_in_the_project_folder(app):
    folder = app.state.path.parent
    assert Path(files.proposed_path(app, "apple")) == folder / "apple.png"
    assert Path(files.proposed_path(app, "../../x")).parent == folder  # made safe
