"""The editor's lighting/detail thumbnails and its hand-over of sticky parts (no window)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np

from litsphere.core.colour import srgb8_to_linear
from litsphere.core.project import Project
from litsphere.core.stick import StickView, set_stick
from litsphere.core.synthetic import textured_sphere
from litsphere.editor.detail_panel import GAIN, THUMB, sync, thumbnails
from tests.test_core_project import GOOD


def test_thumbnails_are_the_split_of_the_shrunk_sphere():
    lighting, detail, _ = textured_sphere(256)
    rgb = np.clip(lighting + detail, 0, 1)
    sphere, light, shown = thumbnails(rgb)
    assert sphere.shape == light.shape == shown.shape == (THUMB, THUMB, 3)
    back = srgb8_to_linear(light) + (srgb8_to_linear(shown) - 0.5) / GAIN
    err = np.abs(np.clip(back, 0, 1) - srgb8_to_linear(sphere))
    assert np.median(err) < 2 / 255  # lighting + detail is the sphere (where GAIN does not clip)


class FakeRenderer:
    def __init__(self):
        self.calls = []

    def stick_detail(self, mi, part, rot):
        self.calls.append((mi, part, None if rot is None else np.asarray(rot).shape))


def test_sync_gives_the_renderer_only_what_changed(tmp_path):
    (tmp_path / "p.json").write_text(json.dumps(GOOD))
    project = Project.load(tmp_path / "p.json")
    r = FakeRenderer()
    app = SimpleNamespace(state=SimpleNamespace(project=project),
                          gpu=SimpleNamespace(renderer=r), stuck={})
    assert sync(app, [0]) == () and r.calls == []
    set_stick(project.meshes[0].extra, "face", StickView(10, 5))
    key = sync(app, [0])
    assert key == (((0, "face"), (10.0, 5.0)),) and r.calls == [(0, "face", (3, 3))]
    assert sync(app, [0]) == key and len(r.calls) == 1  # unchanged: nothing sent
    assert sync(app, [None]) == () and r.calls[-1] == (0, "face", None)  # mesh failed to load
