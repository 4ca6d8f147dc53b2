"""The editor's start (issue 21, item 5): mesh files parse on a background thread from the first
frame, and the GPU trial waits until every lit sphere is shown."""

from __future__ import annotations

import threading
from pathlib import Path
from types import SimpleNamespace

import pytest
from editor_helpers import copy_demo, frames, run_editor

from litsphere.core.projectfile.project import Project
from litsphere.editor import gpu as gpu_module
from litsphere.editor.baking import Baking

REPO = Path(__file__).resolve().parents[1]
BUNNY = REPO / "examples" / "demo" / "bunny00.off"


class Renderer:
    def __init__(self):
        self.meshes = None

    def set_meshes(self, meshes):
        self.meshes = meshes


def fake_gpu() -> SimpleNamespace:
    """What Gpu.sync_meshes reads and writes, without a GL context."""
    return SimpleNamespace(meshes={}, mesh_errors={}, _loading={}, _mesh_list=None, _pool=None,
                           renderer=Renderer(), _executor=lambda: None)


def test_a_prefetched_mesh_is_taken_over_not_loaded_again(monkeypatch):
    calls = []
    real = gpu_module.load_mesh
    started = threading.Event()

    def counting(path):
        calls.append(threading.current_thread().name)
        started.set()
        return real(path)

    monkeypatch.setattr(gpu_module, "load_mesh", counting)
    monkeypatch.setattr(gpu_module, "_prefetched", {})
    gpu_module.prefetch_meshes([BUNNY])
    assert started.wait(30)
    fake = fake_gpu()
    sync = gpu_module.Gpu.sync_meshes
    for _ in range(600):  # the prefetch's job, taken over by the first sync, done in a while
        assert sync(fake, [BUNNY]) == []
        if BUNNY in fake.meshes:
            break
        threading.Event().wait(0.05)
    assert BUNNY in fake.meshes and fake.renderer.meshes == [fake.meshes[BUNNY]]
    assert calls == ["mesh-prefetch_0"]  # once, on the prefetch thread
    assert gpu_module._prefetched == {}


def test_a_prefetched_missing_mesh_is_an_error_line_once(monkeypatch, tmp_path):
    monkeypatch.setattr(gpu_module, "_prefetched", {})
    missing = tmp_path / "gone.obj"
    gpu_module.prefetch_meshes([missing])
    gpu_module._prefetched[missing].future.exception(timeout=30)
    fake = fake_gpu()
    errors = []
    for _ in range(3):
        errors += gpu_module.Gpu.sync_meshes(fake, [missing])
    assert len(errors) == 1 and "gone.obj" in errors[0] and missing in fake.mesh_errors


@pytest.mark.gui
def test_the_gpu_trial_waits_until_every_sphere_is_shown(display, tmp_path, monkeypatch):
    """A cold start shows the demo first: no CPU/GPU trial runs while a sphere is a draft (or
    before the second frame), then exactly one runs."""
    monkeypatch.setenv("LITSPHERE_CONFIG_DIR", str(tmp_path / "config"))
    monkeypatch.setenv("LITSPHERE_CACHE_DIR", str(tmp_path / "cache"))  # nothing remembered
    seen = []

    def record(self, ctx, trial=None, gpu=None):
        if self.choice is not None:  # as the real one: once
            return
        seen.append((self._app.frame_count, list(self.drafts())))
        self.choice = object()  # chosen: the CPU bakes, as after a trial that chose it

    monkeypatch.setattr(Baking, "choose_bake", record)
    out = {}

    def body(ctx, app):
        app.baking._app = app
        for _ in range(200):
            frames(ctx, 1)
            if seen:
                break
        frames(ctx, 3)
        out["drafts_before"] = app.baking.drafts()

    run_editor(Project.load(copy_demo(tmp_path, resolution=None)), body)
    assert len(seen) == 1, seen
    frame, drafts = seen[0]
    assert frame >= 2 and drafts == [], seen
