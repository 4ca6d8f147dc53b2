"""Opening a big mesh: the editor keeps drawing and says what it loads, instead of freezing."""

from __future__ import annotations

import json
import re
import time

import pytest
from editor_helpers import copy_demo, frames, run_editor

from litsphere.core.projectfile.project import Project
from litsphere.editor import gpu as gpu_mod
from litsphere.editor.windows.preview import busy_text

pytestmark = pytest.mark.gui

#: Longest the test waits for the bunny (2.6 MB, 75k faces) to load.
WAIT_S = 120.0
#: How long the test's mesh load takes at least.
SLOW_S = 1.5


@pytest.fixture(autouse=True)
def _private_config(tmp_path, monkeypatch):
    monkeypatch.setenv("LITSPHERE_CONFIG_DIR", str(tmp_path / "config"))


def _with_meshes(tmp_path, meshes: list[dict]) -> Project:
    project_file = copy_demo(tmp_path)
    data = json.loads(project_file.read_text())
    data["meshes"] = meshes
    project_file.write_text(json.dumps(data))
    return Project.load(project_file)


def test_a_big_mesh_loads_while_the_editor_draws_and_says_so(display, tmp_path, test_data,
                                                             monkeypatch):
    bunny = test_data / "meshes" / "bunny00.off"
    assert bunny.stat().st_size > gpu_mod.ASYNC_BYTES
    real_load = gpu_mod.load_mesh

    def slow_load(path):  # the bunny reads in 0.1-0.3 s now: make it a load worth showing
        time.sleep(SLOW_S)
        return real_load(path)

    monkeypatch.setattr(gpu_mod, "load_mesh", slow_load)
    project = _with_meshes(tmp_path, [{"path": str(bunny), "parts": {"*": "skin"}}])
    out = {"busy_frames": 0, "texts": []}

    def body(ctx, app):
        end = time.monotonic() + WAIT_S
        frames(ctx, 1)
        while time.monotonic() < end:
            loading = app.loading()
            if loading:
                out["busy_frames"] += 1
                out["texts"].append(busy_text(loading))
            elif app.gpu is not None and app.gpu.renderer.meshes:
                break
            frames(ctx, 1)
        frames(ctx, 3)
        out["meshes"] = len(app.gpu.renderer.meshes)
        out["faces"] = app.gpu.renderer.meshes[0].face_count if out["meshes"] else 0
        out["preview"] = app._preview_tex is not None  # the Preview window drew it

    run_editor(project, body)
    assert out["busy_frames"] >= 3  # frames went on, saying so, while it loaded
    assert re.fullmatch(r"[|/\\-] Loading bunny00\.off\.\.\. \d+ s", out["texts"][0]), out["texts"][0]
    assert out["meshes"] == 1 and out["faces"] == 75408 and out["preview"]


def test_a_big_broken_mesh_is_reported_once(display, tmp_path):
    bad = tmp_path / "broken.off"
    bad.write_bytes(b"OFF\n3 1 0\n" + b"1e9999 zz 0\n" * 200_000)  # > ASYNC_BYTES, unreadable
    assert bad.stat().st_size > gpu_mod.ASYNC_BYTES
    project = _with_meshes(tmp_path, [{"path": str(bad), "parts": {"*": "skin"}}])
    out = {}

    def body(ctx, app):
        end = time.monotonic() + WAIT_S
        frames(ctx, 2)
        while app.loading() and time.monotonic() < end:
            frames(ctx, 1)
        frames(ctx, 5)
        out["errors"] = dict(app.gpu.mesh_errors)
        out["messages"] = [m.text for m in app.state.messages if m.level == "error"]
        out["meshes"] = len(app.gpu.renderer.meshes)

    run_editor(project, body)
    assert list(out["errors"]) == [bad] and out["meshes"] == 0
    assert sum(str(bad.name) in m for m in out["messages"]) == 1, out["messages"]
