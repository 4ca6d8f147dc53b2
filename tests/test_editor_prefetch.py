"""The editor's start (issue 21, item 5): mesh files parse on a background thread from the first
frame."""

from __future__ import annotations

import threading
from pathlib import Path
from types import SimpleNamespace

from litsphere.editor import gpu as gpu_module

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

