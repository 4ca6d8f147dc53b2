"""A real editor process for the kill-and-recover test (tests/test_editor_recovery.py).

``python editor_crash_child.py PROJECT STATUS EDITS`` opens the editor on PROJECT under the ImGui
Test Engine with autosave on (every 0.2 s instead of 20 s), makes EDITS undoable edits one after
the other, and after each writes STATUS (JSON: how many edits so far and the project as of the
last one). Then it keeps drawing frames until it is killed: the test kills it with SIGKILL, so
nothing of a clean exit (which removes the recovery file) ever runs.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

from editor_helpers import frames, run_editor

from litsphere.core.projectfile.project import Project
from litsphere.editor.state import files

#: Longest the child waits to be killed before it exits on its own (a test that died).
LIFETIME_S = 120.0


def write_status(path: Path, edits: int, current: dict) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps({"edits": edits, "current": current}), encoding="utf-8")
    os.replace(tmp, path)


def edit(state, k: int) -> None:
    """Edit number k (0-based): instance a triangle, change the blur, move a midpoint."""
    if k % 3 == 0:
        state.select_planar(state.sphere.planar[0].id)
        state.instance()
    elif k % 3 == 1:
        state.set_sphere_field("blur", 0.5 + 0.25 * k)
    else:
        state.select_planar(state.sphere.planar[0].id)
        state.set_midpoint(0, 0.3 + 0.01 * k)


def main() -> None:
    project, status, count = Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3])
    files.AUTOSAVE_SECONDS = 0.2

    def body(ctx, app):
        frames(ctx, 3)
        for k in range(count):
            edit(app.state, k)
            frames(ctx, 2)
            write_status(status, k + 1, app.state.history.current)
        end = time.monotonic() + LIFETIME_S
        while time.monotonic() < end:  # autosave runs every frame; wait for the kill
            frames(ctx, 1)
            time.sleep(0.02)

    run_editor(Project.load(project), body, autosave=True)


if __name__ == "__main__":
    main()
