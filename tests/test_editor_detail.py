"""The editor's lighting/detail thumbnails and its hand-over of sticky parts (no window)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np

from litsphere.core.files.colour import srgb8_to_linear
from litsphere.core.geometry.synthetic import textured_sphere
from litsphere.core.projectfile.project import Project
from litsphere.core.projectfile.stick import StickView, set_stick
from litsphere.editor.windows.detail_panel import GAIN, THUMB, sync, thumbnails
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


class FakeTexture:
    def __init__(self, size, data):
        self.size, self.data, self.released = size, data, False

    def write(self, data):
        self.data = data

    def release(self):
        self.released = True


class FakeCtx:
    def texture(self, size, components, data):
        return FakeTexture(size, data)


def test_the_thumbnails_are_split_off_the_gui_thread_and_shown_once_made():
    """Thumbs.update starts the split in the background and returns at once; a later update
    shows it (the very thumbnails() images); the same upload is not split again; a new one is,
    and an update without ``start`` (a drag frame) only takes in what is made."""
    import time

    from litsphere.editor.windows.detail_panel import Thumbs

    lighting, detail, _ = textured_sphere(256)
    rgb = np.clip(lighting + detail, 0, 1).astype(np.float32)
    thumbs, ctx = Thumbs(), FakeCtx()

    def settle():
        for _ in range(500):
            if not thumbs.busy:
                return
            time.sleep(0.01)

    thumbs.update(ctx, "s", rgb, 1)
    assert thumbs.busy and not thumbs.textures  # started, not waited for
    settle()
    thumbs.update(ctx, "s", rgb, 1)
    want = thumbnails(rgb)
    assert [t.data for t in thumbs.textures] == [np.ascontiguousarray(w).tobytes() for w in want]
    assert thumbs.key == ("s", 1, rgb.shape) and not thumbs.busy
    thumbs.update(ctx, "s", rgb, 1)
    assert not thumbs.busy  # shown already: nothing to make
    thumbs.update(ctx, "s", rgb * 0.5, 2, start=False)
    assert not thumbs.busy  # a drag frame starts nothing
    thumbs.update(ctx, "s", rgb * 0.5, 3)
    assert thumbs.busy
    first = thumbs.textures[0]
    settle()
    thumbs.update(ctx, "s", rgb * 0.5, 3)
    assert thumbs.textures[0] is first and thumbs.key == ("s", 3, rgb.shape)  # rewritten in place
    assert first.data == np.ascontiguousarray(thumbnails(rgb * 0.5)[0]).tobytes()


class FakeTintRenderer:
    def __init__(self):
        self.calls = []

    def tint(self, mi, part, colour):
        self.calls.append((mi, part, None if colour is None else tuple(round(c, 4) for c in colour)))


def test_part_colours_reach_the_renderer_as_linear_tints_and_only_when_changed(tmp_path):
    from litsphere.core.projectfile.part_colour import read_colours
    from litsphere.editor.state.state import EditorState
    from litsphere.editor.windows import part_colours

    (tmp_path / "p.json").write_text(json.dumps(GOOD))
    state = EditorState(Project.load(tmp_path / "p.json"))
    r = FakeTintRenderer()
    app = SimpleNamespace(state=state, gpu=SimpleNamespace(renderer=r), tinted={})
    assert part_colours.sync(app, [0]) == () and r.calls == []
    assert state.set_part_colour(0, "face", (255, 0, 128), commit=False)  # a picker moving
    assert state.set_part_colour(0, "face", (255, 0, 128)) is False  # unchanged: nothing to do
    assert state.commit("Colour face")  # the picker let go: one undo step
    assert read_colours(state.project.meshes[0].extra) == {"face": (255, 0, 128)}
    key = part_colours.sync(app, [0])
    assert key == (((0, "face"), (255, 0, 128)),)
    assert r.calls == [(0, "face", (1.0, 0.0, 0.2159))]
    assert part_colours.sync(app, [0]) == key and len(r.calls) == 1
    assert state.set_part_colour(0, "face", None)
    assert part_colours.sync(app, [0]) == () and r.calls[-1] == (0, "face", None)
    assert state.set_part_colour(5, "face", (1, 2, 3)) is False  # no such mesh
