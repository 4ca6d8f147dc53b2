"""The editor when a save or an export fails (issue 9, items 5 and 8): it says what failed (a
message naming the file and the problem, an error dialog), keeps the unsaved work (still dirty,
the autosave still writes it) and the previous file; exports of every sphere use safe names."""

from __future__ import annotations

import errno
import json
import os

import pytest
from editor_helpers import copy_demo
from write_helpers import FAULTS, Faults, always, fail_on_temp_open, temps

from litsphere.core.files import atomic
from litsphere.core.projectfile.project import Project
from litsphere.editor.baking import Baking
from litsphere.editor.state import files, userdirs
from litsphere.editor.state.state import EditorState


class FakeApp:
    """What files.save / autosave / export_* use of the App: state, recent, fail, the bakes."""

    def __init__(self, state: EditorState):
        self.state = state
        self.recent: list = []
        self.failures: list[str] = []
        self.dialog = None
        self.last_autosave = 0.0
        self.autosaved = None
        self.baking = Baking(asynchronous=False)
        self.images = state.project.source_images()

    def fail(self, text: str) -> None:  # App.fail: a status-bar error and an error dialog
        self.failures.append(text)
        self.state.error(text)


@pytest.fixture
def app(tmp_path, monkeypatch):
    monkeypatch.setenv("LITSPHERE_CONFIG_DIR", str(tmp_path / "cfg"))
    state = EditorState(Project.load(copy_demo(tmp_path, resolution=32)))
    return FakeApp(state)


def edit(app) -> int:
    """One undoable edit (a new spherical triangle); returns the number of triangles now."""
    state = app.state
    state.select_planar(state.sphere.planar[0].id)
    state.instance()
    return len(state.sphere.spherical)


@pytest.mark.parametrize("fault", ["ENOSPC on write", "ENOSPC on fsync", "permission denied",
                                   "read-only file system", "file too large", "EIO on rename"])
def test_failed_save_says_so_and_keeps_the_work(app, monkeypatch, fault):
    target = app.state.path
    before = target.read_bytes()
    count = edit(app)
    assert app.state.dirty
    monkeypatch.setattr(atomic, "os", FAULTS[fault]())
    assert files.save(app) is False
    monkeypatch.setattr(atomic, "os", os)
    (message,) = app.failures
    assert message.startswith(f"Could not save {target}: cannot write: ")
    assert message.count(str(target)) == 1  # the file named once, then the problem
    assert app.state.last_message.level == "error" and app.state.last_message.text == message
    assert target.read_bytes() == before and temps(target.parent) == []
    assert app.state.dirty  # the work is still unsaved, so nothing is lost on quit
    files.autosave(app, now=files.AUTOSAVE_SECONDS + 1)  # and the autosave still has it
    recovered = userdirs.read_recovery()
    assert recovered is not None
    sphere = recovered["project"]["spheres"][app.state.sphere_name]
    assert len(sphere["spherical"]) == count
    assert files.save(app) and not app.state.dirty  # once the disk is fine again
    assert len(Project.load(target).spheres[app.state.sphere_name].spherical) == count


def test_failed_autosave_is_a_warning_and_is_tried_again(app, monkeypatch):
    edit(app)
    monkeypatch.setattr(atomic, "os", Faults(write=always(errno.ENOSPC)))
    files.autosave(app, now=100.0)
    monkeypatch.setattr(atomic, "os", os)
    last = app.state.last_message
    assert last.level == "warning" and "Autosave failed" in last.text
    assert "recovery.litsphere.json: cannot write: no space left on the disk" in last.text
    assert userdirs.read_recovery() is None and app.autosaved is None
    files.autosave(app, now=100.0 + files.AUTOSAVE_SECONDS + 1)
    assert userdirs.read_recovery() is not None


def test_failed_recent_list_does_not_fail_the_save(app, monkeypatch, tmp_path):
    edit(app)
    cfg = tmp_path / "cfg"
    cfg.parent.mkdir(exist_ok=True)
    cfg.write_text("a file where the config folder should be")
    assert files.save(app) and app.failures == []


def test_export_sphere_failure_is_a_message(app, monkeypatch, tmp_path):
    out = tmp_path / "skin.png"
    out.write_bytes(b"previous export")
    monkeypatch.setattr(atomic, "os", Faults(open=fail_on_temp_open(errno.EACCES)))
    assert files.export_sphere(app, out) is False
    monkeypatch.setattr(atomic, "os", os)
    assert app.failures == [f"Could not write {out}: cannot write: permission denied"]
    assert out.read_bytes() == b"previous export"


def test_export_all_uses_safe_names(app, tmp_path):
    project = app.state.project
    first = next(iter(project.spheres))
    for bad in ("../../escape", "/tmp/escape-abs", "", "CON"):
        project.spheres[bad] = project.spheres[first]
    out = tmp_path / "exports"
    assert files.export_all(app, out) == len(project.spheres)
    names = sorted(p.name for p in out.iterdir())
    assert {"_.._escape.png", "_tmp_escape-abs.png", "unnamed.png", "_CON.png"} <= set(names)
    assert len(names) == len(project.spheres) and app.failures == []
    assert not (tmp_path.parent / "escape.png").exists()


def test_export_all_into_a_plain_file_is_a_message(app, tmp_path):
    taken = tmp_path / "taken"
    taken.write_text("x")
    assert files.export_all(app, taken) == 0
    assert app.failures == [f"Could not export to {taken}: cannot write: is a file, not a folder"]


def test_recovery_file_is_json_of_the_edit(app):
    """The autosave writes through the atomic writer too: its file is whole JSON."""
    edit(app)
    files.autosave(app, now=files.AUTOSAVE_SECONDS + 1)
    data = json.loads(userdirs.recovery_path().read_text())
    assert data["project"] == app.state.history.current
