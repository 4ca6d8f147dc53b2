"""Kill and recover: a real editor process makes edits, dies by SIGKILL, and the next start offers
the autosaved work with the last edit in it (the writers themselves are tested elsewhere)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from editor_helpers import click_dialog, copy_demo, frames, run_editor

from litsphere.core.projectfile.project import Project
from litsphere.editor.state import userdirs

pytestmark = [pytest.mark.gui, pytest.mark.slow]

TESTS = Path(__file__).resolve().parent
EDITS = 5
#: Longest the test waits for the child to start, edit and autosave its last edit.
WAIT_S = 90.0


def _read_json(path: Path):
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def test_sigkill_then_restart_offers_the_last_edit(display, tmp_path, monkeypatch):
    config = tmp_path / "config"
    monkeypatch.setenv("LITSPHERE_CONFIG_DIR", str(config))
    monkeypatch.setenv("LITSPHERE_FILE_DIALOG", "builtin")
    project_file = copy_demo(tmp_path)
    on_disk = project_file.read_bytes()
    status = tmp_path / "status.json"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]))
    child = subprocess.Popen(
        [sys.executable, str(TESTS / "editor_crash_child.py"), str(project_file), str(status),
         str(EDITS)],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )
    try:
        end, last, saved = time.monotonic() + WAIT_S, None, None
        while time.monotonic() < end and child.poll() is None:
            st = _read_json(status)
            rec = _read_json(userdirs.recovery_path())
            if st and st["edits"] == EDITS and rec and rec.get("project") == st["current"]:
                last, saved = st["current"], rec
                break
            time.sleep(0.05)
        assert child.poll() is None, f"the editor exited early: {child.stderr.read().decode()[-2000:]}"
        assert last is not None, "the last edit never reached the recovery file"
        child.send_signal(signal.SIGKILL)
        assert child.wait(timeout=30) == -signal.SIGKILL
    finally:
        if child.poll() is None:
            child.kill()
            child.wait(timeout=30)
        child.stderr.close()

    assert project_file.read_bytes() == on_disk  # the project itself was never touched
    assert saved["project_path"] == str(project_file)
    before = Project.load(project_file).to_dict()
    assert last != before  # the edits are real, and only the recovery file has them
    out = {}

    def next_session(ctx, app):
        frames(ctx, 2)
        out["offer"] = getattr(app.dialog, "text", "")
        out["before"] = app.state.project.to_dict()
        click_dialog(ctx, "Please confirm", "Recover")
        frames(ctx, 2)
        out["recovered"] = app.state.project.to_dict()
        out["dirty"] = app.state.dirty
        out["path"] = app.state.path
        app.state.undo()  # recovered work starts a new history: nothing to undo past it
        out["after_undo"] = app.state.project.to_dict()

    run_editor(Project.load(project_file), next_session, recover=True)
    assert "did not close cleanly" in out["offer"] and str(project_file) in out["offer"]
    assert out["before"] == before  # the offer comes first; nothing is replaced unasked
    assert out["recovered"] == last
    edited = next(iter(before["spheres"]))  # the child edits the sphere the editor opens on
    spheres = last["spheres"][edited]
    assert spheres["blur"] == 0.5 + 0.25 * 4 and len(spheres["spherical"]) == \
        len(before["spheres"][edited]["spherical"]) + 2  # edits 0 and 3 instanced
    assert out["dirty"] and Path(out["path"]) == project_file
    assert out["after_undo"] == last
